// Internal to lighting/: the sun-visibility pass's row (shadow.h). SunRowScalar (shadow.cc, the
// scalar lookup per pixel) and SunRow (shadow_kernels.cc, Highway) give the same bits.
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
  ShadowAtlasView atlas;
  ShadowFilter filter;
  float* out = nullptr;
};

constexpr int kSunBandRows = 4;
// Row y; returns the pixels that needed a lookup and adds those whose filter was widened to *wide.
long SunRowScalar(const SunRowContext& c, int y, long* wide);
long SunRow(const SunRowContext& c, int y, long* wide);  // Highway

}  // namespace gloam::shadow_detail
