// Internal to lighting/: the per-row work of RenderGi (gi_pass.h). GiRowScalar (gi_pass.cc, one
// row) and GiBand (gi_kernels.cc, Highway, rows [y0, y1)) give the same bits: world positions come from PixelWorld's
// operations in PixelWorld's order on every lane, and the sampler pair of gi_irradiance.h.
#pragma once
#include <cstdint>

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
};

inline float PixelNdcX(int x, int width) { return (float(x) + 0.5f) * (2.0f / float(width)) - 1.0f; }
inline float PixelNdcY(int y, int height) { return (float(y) + 0.5f) * (-2.0f / float(height)) + 1.0f; }
// World point of NDC (ndcX, ndcY, depth): h = worldFromClip (ndcX, ndcY, depth, 1), summed
// ((m0 x + m4 y) + m8 d) + m12 per row, then h.xyz * (1 / h.w).
inline vec3 PixelWorld(const float* m, float ndcX, float ndcY, float depth) {
  float h[4];
  for (int r = 0; r < 4; ++r) h[r] = ((m[r] * ndcX + m[4 + r] * ndcY) + m[8 + r] * depth) + m[12 + r];
  const float inv = 1.0f / h[3];
  return vec3(h[0] * inv, h[1] * inv, h[2] * inv);
}

constexpr int kGiBandRows = 4;
long GiBand(const GiRowContext& c, int y0, int y1);  // Highway; returns the covered pixels

// GiAtlas's fills (Highway): for f < count, out[12 f + k] = ((0 + t[8 f] v0[k]) + t[8 f + 1] v1[k])
// + ..., v_j = values + 12 src[8 f + j]; the sum of Interpolator::FillPlain, per value k.
void EvalFills(const float* t, const int32_t* src, size_t count, const float* values, float* out);

}  // namespace gloam::gi_detail
