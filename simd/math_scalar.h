// Scalar twins of simd/math-inl.h: the same operations in the same order, so they give the same
// bits as every SIMD target (with -ffp-contract=off). Used by reference implementations.
#pragma once
#include <cstdint>
#include <cmath>
#include <cstring>

namespace gloam::scalar {

// log2(x) for x > 0 finite (normal numbers); absolute error < 3e-5 (the series stops at s^7:
// its tail is below 1.6e-5; tests/core measures 2.1e-5). Not for denormals (callers
// clamp their argument to >= 1e-30).
inline float Log2(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, 4);
  const float exponent = float(int32_t(bits >> 23) - 127);
  const uint32_t mbits = (bits & 0x007FFFFFu) | 0x3F800000u;
  float m;
  std::memcpy(&m, &mbits, 4);
  // ln(m) = 2 atanh(s), s = (m - 1) / (m + 1) in [0, 1/3): s + s^3/3 + s^5/5 + s^7/7.
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float series = s * (1.0f + s2 * (0.33333333f + s2 * (0.2f + s2 * 0.14285715f)));
  return exponent + series * 2.8853900817779268f;  // 2 / ln 2
}

// acos(x) for x in [-1, 1] (clamped), from sqrt and a degree-7 polynomial (Abramowitz and Stegun
// 4.4.46: |error| <= 2e-8 in exact arithmetic; in float about 3e-7 rad).
inline float Acos(float x) {
  x = x < -1.0f ? -1.0f : x;
  x = x > 1.0f ? 1.0f : x;
  const float a = x < 0.0f ? -x : x;
  float p = -0.0012624911f;
  p = p * a + 0.0066700901f;
  p = p * a + -0.0170881256f;
  p = p * a + 0.0308918810f;
  p = p * a + -0.0501743046f;
  p = p * a + 0.0889789874f;
  p = p * a + -0.2145988016f;
  p = p * a + 1.5707963050f;
  const float r = std::sqrt(1.0f - a) * p;
  return x < 0.0f ? 3.14159265358979f - r : r;
}

// The angle between unit vectors u and v from their dot product and |u - v|^2: Acos(dot) where
// that is well conditioned (dot <= 0.9), else 2 asin(|u - v| / 2) by its series (|u - v| / 2 <=
// 0.23: the tail after 5 terms is below 1e-8 relative). Small angles keep their few ulps that
// acos near 1 loses (dot's rounding of 6e-8 is an angle error of 6e-8 / sin(angle)): an edge of
// a small, distant area light subtends milliradians.
inline float UnitAngle(float dot, float chord2) {
  const float x = 0.5f * std::sqrt(chord2);
  const float x2 = x * x;
  const float series = x * (1.0f + x2 * (0.16666667f + x2 * (0.075f + x2 * (0.044642857f + x2 * 0.030381944f))));
  return dot > 0.9f ? 2.0f * series : Acos(dot);
}

// Shared-exponent RGB in 32 bits (Radiance's RGBE): 8-bit mantissas m_r, m_g, m_b in bytes 0,
// 1, 2 and a biased exponent x in byte 3: c_k = m_k 2^(x - 136). Encoding rounds to nearest
// (error <= 2^-8 of the largest channel: its mantissa is in [128, 256); the other channels keep
// that absolute error).
// Negative channels and NaN encode as 0; a largest channel below 2^-100 encodes the whole colour
// as 0 (x = 0 means 0). For buffers a kernel gathers: one 32-bit read a colour.
inline uint32_t EncodeRgbe(float r, float g, float b) {
  r = r > 0.0f ? r : 0.0f;
  g = g > 0.0f ? g : 0.0f;
  b = b > 0.0f ? b : 0.0f;
  const float m = r > g ? (r > b ? r : b) : (g > b ? g : b);
  if (!(m >= 7.88860905e-31f)) return 0;  // 2^-100
  uint32_t bits;
  std::memcpy(&bits, &m, 4);
  const int32_t e = int32_t((bits >> 23) & 255u) - 126;  // m in [2^(e-1), 2^e)
  const uint32_t scaleBits = uint32_t(135 - e) << 23;    // 2^(8 - e)
  float scale;
  std::memcpy(&scale, &scaleBits, 4);
  auto q = [&](float c) {
    const float v = std::floor(c * scale + 0.5f);
    return uint32_t(v < 255.0f ? v : 255.0f);
  };
  return q(r) | (q(g) << 8) | (q(b) << 16) | (uint32_t(e + 128) << 24);
}
inline void DecodeRgbe(uint32_t v, float* rgb) {
  const uint32_t x = v >> 24;
  if (x == 0) {
    rgb[0] = rgb[1] = rgb[2] = 0.0f;
    return;
  }
  const uint32_t scaleBits = (x - 9u) << 23;  // 2^(x - 136)
  float scale;
  std::memcpy(&scale, &scaleBits, 4);
  for (int k = 0; k < 3; ++k) rgb[k] = float((v >> (8 * k)) & 255u) * scale;
}

}  // namespace gloam::scalar
