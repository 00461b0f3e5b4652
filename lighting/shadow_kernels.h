// Internal to lighting/: the sun-visibility pass's rows (shadow.h). SunRowScalar (shadow.cc, the
// scalar lookup per pixel) and SunBand (shadow_kernels.cc, Highway) give the same bits.
#pragma once
#include <cstdint>

#include "lighting/shadow.h"

namespace gloam::shadow_detail {

struct SunRowContext {
  int width = 0, height = 0;
  int strideF = 0, strideB = 0;  // of the float planes (inputs and the output) and of coverage
  const float *depth = nullptr, *normalX = nullptr, *normalY = nullptr, *normalZ = nullptr;
  const uint8_t* coverage = nullptr;
  float worldFromClip[16] = {};
  float toSun[3] = {};
  int cascades = 0;
  const ShadowMapView* views = nullptr;
  // The pixel's view distance from its depth (perspective: zNear / depth; orthographic: zFar -
  // depth (zFar - zNear); Matrix cameras: 0) picks the first cascade to try: the one whose slice
  // holds it (splits rounded to float; slice k when splits[k] <= distance, for k >= 1).
  int projection = 0;  // 0 perspective, 1 orthographic, 2 matrix
  float zNear = 0, zFar = 0;
  float splits[kMaxSunCascades + 1] = {};
  ShadowAtlasView atlas;
  ShadowFilter filter;
  float* out = nullptr;
};

constexpr int kSunBandRows = 4;
// The first cascade a pixel of reversed-Z depth `depth` tries (above).
inline int FirstCascade(const SunRowContext& c, float depth) {
  const float dist = c.projection == 0 ? c.zNear / depth : c.projection == 1 ? c.zFar - depth * (c.zFar - c.zNear) : 0.0f;
  int k = 0;
  for (int j = 1; j < c.cascades; ++j) k += dist >= c.splits[j] ? 1 : 0;
  return k;
}
// SunReceiverBounds's rows [y0, y1): grows rect[k] by the pixels that pick cascade k.
void BoundsRowsScalar(const SunRowContext& c, int y0, int y1, TexelRect* rects);
void BoundsRows(const SunRowContext& c, int y0, int y1, TexelRect* rects);  // Highway
// Row y; returns the pixels that needed a lookup and adds those whose filter was widened to *wide.
long SunRowScalar(const SunRowContext& c, int y, long* wide);
// Rows [y0, y1) (Highway); the same.
long SunBand(const SunRowContext& c, int y0, int y1, long* wide);

}  // namespace gloam::shadow_detail
