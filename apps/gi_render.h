// `gloam render --gi DIR`: the GI volume's irradiance at every covered pixel (lighting/gi_pass.h),
// lit by the scene's sun and sky or the command line's (relit, not re-baked).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "apps/light_options.h"
#include "core/camera.h"
#include "core/gbuffer.h"
#include "lighting/gi_atlas.h"
#include "scene/scene.h"

namespace gloam::cli {

struct GiRenderOptions {
  std::string directory;    // empty: no GI
  double radius = 384;      // metres around the camera whose cells are resident
  bool components = false;  // also write sun_indirect, sky and local_indirect
  float time = 0;           // sun keyframe time (--gi-time)
  LightOptions lights;
  // Consumes the current option of `cursor` when it is a GI option.
  bool Parse(ArgCursor& cursor);
};

struct GiRenderResult {
  Plane<float> total[3];
  // With components: the GI's part of each light, named as the path-traced reference's layers
  // (gloam reference --pass irradiance): sun_indirect, sky, local_indirect.
  std::vector<std::pair<std::string, std::unique_ptr<Plane<float>[]>>> parts;
  GiLighting lighting;
  size_t resident = 0, bytes = 0;
  uint32_t components = 0;  // GiComponent bits the resident cells hold
  double relightMs = 0, passMs = 0;
};

// Loads the resident cells around the frame's camera (once) and renders. Throws InputError for
// a folder without cells near the camera or light options the volume cannot honour.
class GiRenderer {
 public:
  GiRenderer(const GiRenderOptions& options, const Scene& scene, const FrameContext& frame);
  void Render(const GBuffer& gbuffer, const FrameContext& frame, GiRenderResult* out);
  // Where the scene's lights and the volume's components disagree, one line each.
  const std::vector<std::string>& notes() const { return notes_; }

 private:
  GiRenderOptions options_;
  GiAtlas atlas_;
  GiLighting lighting_, litWith_;
  std::vector<std::string> notes_;
  uint32_t components_ = 0;
};

extern const char* kGiOptionsHelp;

// An sRGB preview of RGB irradiance: scaled so that the 99th percentile of the covered pixels'
// largest channel maps to 1 (uncovered pixels black).
void WriteExposedPng(const std::string& path, const Plane<float> rgb[3], const GBuffer& gbuffer);

}  // namespace gloam::cli
