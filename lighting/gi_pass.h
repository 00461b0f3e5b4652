// The per-pixel GI pass: irradiance from the relit world atlas at every covered G-buffer pixel.
//
// - Reads: depth (reversed Z), normalX/Y/Z (world space, unit), coverage; writes out[0..2] =
//   E RGB (gi_irradiance.h, deringed), 0 where coverage is 0. `out` planes are (re)allocated to
//   the G-buffer's size when they differ.
// - World position of pixel (x, y): NDC (ndcX, ndcY) = ((x + 0.5) 2 / W - 1, (y + 0.5) (-2 / H)
//   + 1) and depth d through worldFromClip = inverse(clipFromWorld) computed in double and
//   rounded once to float; then float arithmetic in a fixed order (gi_pass_kernels.h PixelWorld),
//   the same on every target.
// - The atlas must be relit (GiAtlas::Relight).
// - reference = false: Highway, vectors of consecutive pixels of a row sampled in place (the
//   sampler of SampleIrradianceBatch), oneTBB over bands of 4 rows; reference = true: the
//   scalar SampleIrradiance per pixel. Both give the same bits, for any thread count.
#pragma once
#include "core/camera.h"
#include "core/gbuffer.h"
#include "lighting/gi_atlas.h"

namespace gloam {

struct GiPassStats {
  long covered = 0;          // pixels sampled
  double milliseconds = 0;   // wall time of the pass
};

// `specular` (3 planes, when given) gets EvalSpecularRadiance (gi_irradiance.h) of the same
// interpolated SH at each covered pixel, towards the camera's reflection direction; 0 elsewhere.
void RenderGi(const GiAtlas& atlas, const GBuffer& gbuffer, const FrameContext& frame, Plane<float> out[3],
              GiPassStats* stats = nullptr, bool reference = false, Plane<float>* specular = nullptr);

}  // namespace gloam
