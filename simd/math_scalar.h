// Scalar twins of simd/math-inl.h: the same operations in the same order, so they give the same
// bits as every SIMD target (with -ffp-contract=off). Used by reference implementations.
#pragma once
#include <cstdint>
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

}  // namespace gloam::scalar
