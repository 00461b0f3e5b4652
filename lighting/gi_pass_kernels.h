// Internal to lighting/: the per-row work of RenderGi (gi_pass.h). GiRowScalar (gi_pass.cc, one
// row) and GiBand (gi_kernels.cc, Highway, rows [y0, y1)) give the same bits: world positions come from core/pixel.h's PixelWorld's
// operations in PixelWorld's order on every lane, and the sampler pair of gi_irradiance.h.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/pixel.h"
#include "lighting/gi_irradiance.h"

namespace gloam::gi_detail {

struct GiRowContext {
  int width = 0, height = 0;
  int strideF = 0, strideB = 0;  // of the float planes (inputs and outputs) and of coverage
  const float *depth = nullptr, *normalX = nullptr, *normalY = nullptr, *normalZ = nullptr;
  const uint8_t* coverage = nullptr;
  float worldFromClip[16] = {};  // column-major, inverse(clipFromWorld) rounded once to float
  const GiFlatWorld* world = nullptr;
  float *outR = nullptr, *outG = nullptr, *outB = nullptr;
  // Optional (all or none): EvalSpecularRadiance at each covered pixel, v = TowardsViewer(view,
  // p) (core/pixel.h).
  const float* roughness = nullptr;
  float *specR = nullptr, *specG = nullptr, *specB = nullptr;
  ViewRule view;
};

constexpr int kGiBandRows = 4;
long GiBand(const GiRowContext& c, int y0, int y1);  // Highway; returns the covered pixels

// GiAtlas's fills (Highway): for f < count, out[12 f + k] = ((0 + t[8 f] v0[k]) + t[8 f + 1] v1[k])
// + ..., v_j = values + 12 src[8 f + j]; the sum of Interpolator::FillPlain, per value k.
void EvalFills(const float* t, const int32_t* src, size_t count, const float* values, float* out);

}  // namespace gloam::gi_detail
