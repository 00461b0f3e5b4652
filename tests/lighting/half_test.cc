// binary16 conversion: exhaustive over all halves, a sweep of floats against an independent
// nearest-half search (round half to even).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <vector>

#include "lighting/half.h"

namespace gloam {
namespace {

// Value of a half from its fields, in double.
double HalfValue(uint16_t h) {
  const int e = (h >> 10) & 0x1F, m = h & 0x3FF;
  const double mag = e == 0 ? std::ldexp(double(m), -24) : std::ldexp(1.0 + m / 1024.0, e - 15);
  return (h & 0x8000) ? -mag : mag;
}

TEST(GiHalf, EveryHalfConvertsExactlyAndBack) {
  int nans = 0;
  for (uint32_t i = 0; i < 65536; ++i) {
    const uint16_t h = uint16_t(i);
    const float f = HalfToFloat(h);
    const int e = (h >> 10) & 0x1F;
    if (e == 31 && (h & 0x3FF)) {
      ++nans;
      EXPECT_TRUE(std::isnan(f)) << i;
      EXPECT_EQ(FloatToHalf(f), h | 0x0200) << i;  // quiet, payload and sign kept
      continue;
    }
    if (e == 31) {
      EXPECT_TRUE(std::isinf(f)) << i;
      EXPECT_EQ(std::signbit(f), (h & 0x8000) != 0);
    } else {
      EXPECT_EQ(double(f), HalfValue(h)) << i;
    }
    EXPECT_EQ(FloatToHalf(f), h) << i;
  }
  EXPECT_EQ(nans, 2 * 1023);
}

// Nearest half of a finite float by binary search over the ordered positive halves (0x0000 ..
// 0x7BFF), ties to the even code; at or beyond 65520 (the midpoint to the next power) infinity.
uint16_t NearestHalf(float f) {
  static const std::vector<double> values = [] {
    std::vector<double> v;
    for (uint32_t h = 0; h <= 0x7BFF; ++h) v.push_back(HalfValue(uint16_t(h)));
    v.push_back(65536.0);  // stands for infinity: the next binade's first value
    return v;
  }();
  const double a = std::abs(double(f));
  const uint16_t sign = std::signbit(f) ? 0x8000 : 0;
  const size_t hi = size_t(std::lower_bound(values.begin(), values.end(), a) - values.begin());
  if (hi == values.size()) return sign | 0x7C00;
  size_t best = hi;
  if (hi > 0) {
    const double dl = a - values[hi - 1], dh = values[hi] - a;
    if (dl < dh || (dl == dh && ((hi - 1) & 1) == 0)) best = hi - 1;
  }
  return uint16_t(sign | (best == 0x7C00 ? 0x7C00 : best));
}

TEST(GiHalf, FloatsRoundToNearestEven) {
  // A sweep of all float bit patterns with a prime stride, and every half's neighbourhood:
  // the half itself, the exact midpoints to the next half (ties) and one float ulp either side.
  uint64_t checked = 0;
  for (uint64_t x = 0; x < (1ull << 32); x += 4099) {
    const float f = std::bit_cast<float>(uint32_t(x));
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(HalfToFloat(FloatToHalf(f))));
      continue;
    }
    if (std::isinf(f)) {
      EXPECT_EQ(FloatToHalf(f), std::signbit(f) ? 0xFC00 : 0x7C00);
      continue;
    }
    ASSERT_EQ(FloatToHalf(f), NearestHalf(f)) << std::hexfloat << f;
    ++checked;
  }
  for (uint32_t h = 0; h < 0x7C00; ++h) {
    const double lo = HalfValue(uint16_t(h)), hi = h + 1 == 0x7C00 ? 65536.0 : HalfValue(uint16_t(h + 1));
    const float mid = float((lo + hi) / 2);  // exact: a midpoint has at most 12 significant bits
    ASSERT_EQ(double(mid), (lo + hi) / 2);
    for (float f : {float(lo), mid, std::nextafter(mid, 0.0f), std::nextafter(mid, 1e9f)})
      for (float s : {f, -f}) {
        ASSERT_EQ(FloatToHalf(s), NearestHalf(s)) << std::hexfloat << s;
        ++checked;
      }
  }
  // Spot values.
  EXPECT_EQ(FloatToHalf(1.0f), 0x3C00);
  EXPECT_EQ(FloatToHalf(65504.0f), 0x7BFF);
  EXPECT_EQ(FloatToHalf(65519.99f), 0x7BFF);
  EXPECT_EQ(FloatToHalf(65520.0f), 0x7C00);
  EXPECT_EQ(FloatToHalf(std::ldexp(1.0f, -24)), 0x0001);
  EXPECT_EQ(FloatToHalf(std::ldexp(1.0f, -25)), 0x0000);                      // tie to even 0
  EXPECT_EQ(FloatToHalf(std::ldexp(1.5f, -25)), 0x0001);
  EXPECT_EQ(FloatToHalf(std::ldexp(1.5f, -24)), 0x0002);                      // 1.5 units: tie to even 2
  EXPECT_EQ(FloatToHalf(-0.0f), 0x8000);
  EXPECT_EQ(FloatToHalf(1.0f + std::ldexp(1.0f, -11)), 0x3C00);               // tie to even
  EXPECT_EQ(FloatToHalf(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3C02);
  EXPECT_EQ(FloatToHalf(std::ldexp(1023.5f, -24)), 0x0400);                   // carry into the smallest normal
  EXPECT_GT(checked, 1000000u);
}

}  // namespace
}  // namespace gloam
