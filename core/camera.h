// Camera and FrameContext: what a frame is rendered from.
//
// A Camera is a pose (worldFromView) and a projection. Perspective projections use reversed Z with
// an infinite far plane: z_clip = zNear, w_clip = -z_view, so depth = zNear / -z_view (1 at the
// near plane, tending to 0 far away). Orthographic: depth = (zFar + z_view) / (zFar - zNear),
// 1 at the near plane, 0 at the far plane. `Matrix` takes clipFromWorld as given (the parametric
// benchmark scenes use it); its z must already follow the reversed convention (greater = nearer).
#pragma once
#include <string>

#include "core/math.h"

namespace gloam {

struct Camera {
  enum class Projection { Perspective, Orthographic, Matrix };
  std::string name;
  Projection projection = Projection::Perspective;
  dmat4 worldFromView{1.0};
  double vfovRadians = 1.0;  // perspective: full vertical field of view
  double zNear = 0.05;       // metres, > 0
  double zFar = 1000.0;      // orthographic only
  double xmag = 1, ymag = 1;  // orthographic half extents, metres
  double aspect = 0;          // width / height the camera was made for; 0: use the image's
  dmat4 clipFromWorldGiven{1.0};  // Matrix only

  static Camera LookAt(const std::string& name, dvec3 position, dvec3 target, dvec3 up,
                       double vfovDegrees, double zNear = 0.05);
};

// Everything a pass needs to know about the frame besides the G-buffer.
struct FrameContext {
  int width = 0, height = 0;
  Camera camera;
  dmat4 viewFromWorld{1.0}, clipFromView{1.0}, clipFromWorld{1.0};
  uint32_t frameIndex = 0;

  static FrameContext Make(const Camera& camera, int width, int height, uint32_t frameIndex = 0);
  // Distance along the view axis (-z_view, metres) of a perspective depth value; infinity for 0.
  double ViewDistanceFromDepth(float depth) const { return camera.zNear / double(depth); }
};

}  // namespace gloam
