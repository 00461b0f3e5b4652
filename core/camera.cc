#include "core/camera.h"

#include <cmath>

namespace gloam {

Camera Camera::LookAt(const std::string& name, dvec3 position, dvec3 target, dvec3 up,
                      double vfovDegrees, double zNear) {
  Camera c;
  c.name = name;
  c.worldFromView = glm::inverse(glm::lookAtRH(position, target, up));
  c.vfovRadians = vfovDegrees * 3.14159265358979323846 / 180.0;
  c.zNear = zNear;
  return c;
}

FrameContext FrameContext::Make(const Camera& camera, int width, int height, uint32_t frameIndex) {
  FrameContext f;
  f.width = width;
  f.height = height;
  f.camera = camera;
  f.frameIndex = frameIndex;
  f.viewFromWorld = glm::inverse(camera.worldFromView);
  const double aspect = double(width) / double(height);
  dmat4 p(0.0);
  switch (camera.projection) {
    case Camera::Projection::Perspective: {
      const double fy = 1.0 / std::tan(camera.vfovRadians * 0.5);
      p[0][0] = fy / aspect;
      p[1][1] = fy;
      p[3][2] = camera.zNear;  // z_clip = zNear
      p[2][3] = -1.0;          // w_clip = -z_view
      break;
    }
    case Camera::Projection::Orthographic: {
      const double ymag = camera.ymag;
      const double xmag = ymag * aspect;
      p[0][0] = 1.0 / xmag;
      p[1][1] = 1.0 / ymag;
      const double range = camera.zFar - camera.zNear;
      p[2][2] = 1.0 / range;
      p[3][2] = camera.zFar / range;
      p[3][3] = 1.0;
      break;
    }
    case Camera::Projection::Matrix:
      f.viewFromWorld = dmat4(1.0);
      p = camera.clipFromWorldGiven;
      break;
  }
  f.clipFromView = p;
  f.clipFromWorld = p * f.viewFromWorld;
  return f;
}

}  // namespace gloam
