// The lit frame: every pass of technique.md §1.2 run in order over one scene and camera, and
// composed (§1.3) into the image Gloam is for. The command line, the tests, the benchmarks and
// the viewer all render through FrameRenderer; none of them runs a pass itself.
//
// A frame, in order (each pass reports its time under its name; PassTimes):
//   raster.*     the G-buffer (raster/raster.h)
//   shadow.*     the sun's cascades fitted to the view (lighting/shadow.h), drawn depth-only by
//                the same rasterizer, each culled to its box; the local lights' maps; then the
//                sun's visibility per pixel (shadow.lookup)
//   lsao.*       line-sweep AO (screenspace/lsao.h), or the horizon-marching baseline
//   gi.*         the GI volume's irradiance and its radiance towards R (lighting/gi_pass.h),
//                relit when the lighting changes (gi.relight), its cells loaded on the first
//                frame (gi.load)
//   shade        direct light and the compose (lighting/shade.h), and the lit diffuse buffer
//   lsao.diffuse the screen-space diffuse from LSAO's occluders, read from that buffer and added
//                to the compose (E_ss, the plane ss_diffuse)
//   tonemap      exposure, PBR Neutral and sRGB into the display image (lighting/tonemap.h)
// Passes run only where needed: no sun, no cascades; no light facing a pixel, no BSDF there; a
// switched-off pass leaves its term out (its debug view then shows 0).
//
// Memory: every plane, map and buffer is allocated by the first frame that needs it and reused
// by the next ones (of the same size), so steady-state frames do not fault pages; the first
// frame's times include that (FrameOutputs::firstFrame).
// Determinism: the output bits depend on the scene and settings only, not on the thread count
// or the SIMD target (each pass's own rule; tests compare the final image).
// Thread safety: one Render at a time per FrameRenderer; it uses oneTBB inside the caller's
// task arena. The scene must outlive the renderer and not change while it renders.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/gbuffer.h"
#include "core/plane.h"
#include "core/timing.h"
#include "lighting/shadow.h"
#include "raster/raster.h"
#include "scene/lights.h"
#include "scene/scene.h"
#include "screenspace/lsao.h"

namespace gloam {

// What the display image shows (the talk's debug views): the final image, or one term alone.
enum class FrameView {
  Final,             // everything, tone-mapped
  Direct,            // direct light (sun and punctual lights), tone-mapped
  IndirectDiffuse,   // AO x the volume's light plus the screen-space diffuse, on the diffuse lobe
  SsDiffuse,         // the screen-space diffuse irradiance E_ss, tone-mapped
  IndirectSpecular,  // the volume's light on the specular lobe
  Emission,          // emitted radiance
  Gi,                // the volume's irradiance E_vol, tone-mapped
  Ao,                // AO, linear
  SunVisibility,     // the cascades' visibility, linear
  Albedo,            // base colour, linear
  Normal,            // world normal, n / 2 + 1/2
};
// Parses final|direct|indirect-diffuse|ss-diffuse|indirect-specular|emission|gi|ao|shadow|albedo|normal.
bool ParseFrameView(const std::string& text, FrameView* view);
const char* FrameViewName(FrameView view);

struct FrameSettings {
  Camera camera;
  int width = 1280, height = 720;
  LightSetup lights;  // usually LightSetup::FromScene(scene) with the user's changes
  uint32_t frameIndex = 0;

  // Depth alone (shadow-map benchmarks): a 4-byte-a-pixel depth target, the plane "depth", no
  // G-buffer (FrameOutputs::gbuffer is null) and no other pass. With `reference`, the scalar
  // rasterizer fills a G-buffer and its depth is copied (the twin's test mode).
  bool depthOnly = false;

  bool ao = true;
  // Its `diffuse` is set by the frame (ssDiffuse). The frame runs LSAO at half resolution by
  // default: at half the time it measures as close to the path tracer as at full (README).
  LsaoSettings lsao = [] {
    LsaoSettings l;
    l.halfResolution = true;
    return l;
  }();
  // The screen-space diffuse (technique.md §2.6): light from LSAO's winning occluders, read from
  // this frame's lit diffuse buffer (lighting/shade.h litDiffuse), added to the indirect diffuse:
  // E = E_direct + AO E_vol + E_ss. Needs LSAO with its 3x3 interleave of 36 directions (not the
  // horizon baseline); otherwise the frame notes that it is off.
  bool ssDiffuse = true;
  int ssDiffuseSlices = 0;  // > 0: E_ss by the brute-force reference over this many slices (slow)
  // The firefly clamp: each occluder's light at most this many times the lit buffer's median
  // (its largest channel, over the exposure's grid of covered pixels); 0: none.
  float ssClamp = 8.0f;  // measured: equal or better than none on every scene (README)
  int horizonSlices = 0, horizonSteps = 0;  // > 0: the horizon-marching baseline instead of LSAO

  // The GI volume baked into giDirectory (gloam bake); empty: no GI.
  bool gi = true;
  std::string giDirectory;
  double giRadius = 384;
  float giTime = 0;
  bool giComponents = false;  // also sun_indirect, sky, local_indirect planes

  bool direct = true;        // sun and punctual lights
  bool shadows = true;       // their shadow maps (off: unshadowed)
  ShadowSettings shadow;
  bool emission = true;      // emissive surfaces shown
  bool specular = true;      // the volume's indirect specular

  std::optional<float> exposureEv;  // none: automatic (lighting/tonemap.h)
  FrameView view = FrameView::Final;
  // Also the terms as planes: direct, sun_direct, local_direct, indirect_diffuse,
  // indirect_specular, emission (and sun_visibility, ao, gi whenever they run).
  bool components = false;

  // Every pass runs its scalar reference twin instead of its Highway kernel (the rasterizer's
  // RasterizeReference, the scalar LSAO, GI, shadow, shading and tone-mapping kernels): the same
  // bits, slowly. For tests.
  bool reference = false;

  // Everything off but the G-buffer: the rasterizer's benchmarks.
  static FrameSettings GBufferOnly(const Camera& camera, int width, int height);
  // "" when valid, else what is wrong, naming the setting.
  std::string Validate() const;
};

struct FramePlane {
  std::string name;  // the EXR layer's name, e.g. "final.R", "ao"
  const Plane<float>* plane = nullptr;
};

struct FrameOutputs {
  const GBuffer* gbuffer = nullptr;  // null with FrameSettings::depthOnly
  std::vector<FramePlane> planes;  // every plane the frame made, in pass order
  std::vector<uint8_t> display;    // the view, sRGB, width x height x 3 bytes
  float exposureEv = 0;            // the EV the display used
  PassTimes times;
  bool firstFrame = false;  // this frame allocated the renderer's memory (its times include that)
  RasterStats raster;
  // Counters that prove what ran: per cascade the instances and triangles it drew, shadowed
  // local lights, GI cells, lookups; name -> value, in a fixed order.
  std::vector<std::pair<std::string, double>> counters;
  std::vector<std::string> notes;  // settings the scene cannot honour, once per renderer
  // The plane named `name`, or null.
  const Plane<float>* Find(const std::string& name) const;
};

class FrameRenderer {
 public:
  explicit FrameRenderer(const Scene& scene);
  ~FrameRenderer();
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;
  // Renders one frame. Throws InputError for settings that fail Validate, and for a GI folder
  // that cannot be read (naming the file).
  void Render(const FrameSettings& settings, FrameOutputs* out);
  const Scene& scene() const { return scene_; }

 private:
  struct Impl;
  const Scene& scene_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gloam
