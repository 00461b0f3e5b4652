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
  // Optional (all or none): EvalSpecularRadiance at each covered pixel, v towards the pixel's
  // point on the near plane, normalised as shade.h does (s (1 / sqrt(max(s.s, 1e-20)))).
  const float* roughness = nullptr;
  float *specR = nullptr, *specG = nullptr, *specB = nullptr;
};
// The unit direction from p towards the pixel's near-plane point pn (shade.h's v).
inline vec3 TowardsViewer(vec3 p, vec3 pn) {
  const vec3 s(pn.x - p.x, pn.y - p.y, pn.z - p.z);
  const float len2 = (s.x * s.x + s.y * s.y) + s.z * s.z;
  const float inv = 1.0f / std::sqrt(std::max(len2, 1e-20f));
  return vec3(s.x * inv, s.y * inv, s.z * inv);
}

constexpr int kGiBandRows = 4;
long GiBand(const GiRowContext& c, int y0, int y1);  // Highway; returns the covered pixels

// GiAtlas's fills (Highway): for f < count, out[12 f + k] = ((0 + t[8 f] v0[k]) + t[8 f + 1] v1[k])
// + ..., v_j = values + 12 src[8 f + j]; the sum of Interpolator::FillPlain, per value k.
void EvalFills(const float* t, const int32_t* src, size_t count, const float* values, float* out);

}  // namespace gloam::gi_detail
