// Internal to lighting/: the shading pass's row (shade.h). ShadeRowScalar (shade.cc) and ShadeRow
// (shade_kernels.cc, Highway) give the same bits.
#pragma once
#include <cstdint>

#include "core/pixel.h"
#include "lighting/shade.h"

namespace gloam::shade_detail {

struct ShadeContext {
  int width = 0, height = 0;
  int strideF = 0, strideU = 0, strideB = 0;
  const float *depth = nullptr, *nx = nullptr, *ny = nullptr, *nz = nullptr;
  const float *ar = nullptr, *ag = nullptr, *ab = nullptr, *rough = nullptr, *metal = nullptr;
  const uint32_t* material = nullptr;
  const uint8_t* coverage = nullptr;
  float worldFromClip[16] = {};
  ViewRule view;  // v (core/pixel.h)
  // Sun: direction, E_sun, disc radiance and cos of its radius, alpha^2 widening; visibility.
  bool sun = false;
  float toSun[3] = {}, sunE[3] = {}, sunL[3] = {};
  float sunCosMax = 1, sunAlpha2 = 0;
  const float* sunVis = nullptr;  // null: 1
  bool sky = false;
  float zenith[3] = {}, horizon[3] = {}, ground[3] = {};
  const ShadeLight* lights = nullptr;
  int lightCount = 0;
  const ShadeAreaLight* areaLights = nullptr;
  int areaLightCount = 0;
  ShadowAtlasView localAtlas;
  const ShadowMapView* localViews = nullptr;
  ShadowFilter localFilter;
  const float* ao = nullptr;                       // null: 1
  const float* gi[3] = {nullptr, nullptr, nullptr};  // null: 0
  const float* giSpec[3] = {nullptr, nullptr, nullptr};
  const DfgTable* dfg = nullptr;
  const float* emission = nullptr;  // 3 per material; null: none
  uint32_t materials = 0;
  float* out[3] = {nullptr, nullptr, nullptr};
  // Components (all null, or all set).
  float* direct[3] = {nullptr, nullptr, nullptr};
  float* sunDirect[3] = {nullptr, nullptr, nullptr};
  float* localDirect[3] = {nullptr, nullptr, nullptr};
  float* indDiffuse[3] = {nullptr, nullptr, nullptr};
  float* indSpecular[3] = {nullptr, nullptr, nullptr};
  float* emitted[3] = {nullptr, nullptr, nullptr};
  // For the screen-space diffuse (both null, or both set; ShadeInputs).
  uint32_t* litDiffuse = nullptr;  // RGBE (simd/math_scalar.h), strideU
  float* diffuseWeight[3] = {nullptr, nullptr, nullptr};
};

constexpr int kShadeBandRows = 4;
constexpr float kMinNv = 1e-4f, kMinLen2 = 1e-20f;
// Row y; returns the covered pixels and adds the (pixel, light) pairs shaded to *samples.
long ShadeRowScalar(const ShadeContext& c, int y, uint64_t* samples);
long ShadeRow(const ShadeContext& c, int y, uint64_t* samples);  // Highway

// The cube face of a direction from a point light to the receiver: +x 0, -x 1, +y 2, -y 3, +z 4,
// -z 5, by the largest |component| (x before y before z on ties).
inline int CubeFace(float dx, float dy, float dz) {
  const float ax = dx < 0 ? -dx : dx, ay = dy < 0 ? -dy : dy, az = dz < 0 ? -dz : dz;
  if (ax >= ay && ax >= az) return dx >= 0 ? 0 : 1;
  if (ay >= az) return dy >= 0 ? 2 : 3;
  return dz >= 0 ? 4 : 5;
}

}  // namespace gloam::shade_detail
