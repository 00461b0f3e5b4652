// The SIMD layer: exact math twins agree bit for bit on every compiled target, with a stated
// error bound against the true function; ISA selection.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "tests/core/simd_test.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "simd/math-inl.h"
#include "simd/math_scalar.h"
#include "simd/simd.h"

HWY_BEFORE_NAMESPACE();
namespace gloam::test::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// out[i] = Log2(in[i]); n is a multiple of 16.
void Log2Array(const float* in, float* out, size_t n) {
  const hn::ScalableTag<float> d;
  for (size_t i = 0; i < n; i += hn::Lanes(d))
    hn::StoreU(gloam::HWY_NAMESPACE::Log2(d, hn::LoadU(d, in + i)), d, out + i);
}

// Packs rgb (3 floats a colour) into RGBE words and decodes them again; n is a multiple of 16.
void RgbeArray(const float* rgb, uint32_t* packed, float* decoded, size_t n) {
  const hn::ScalableTag<float> d;
  const hn::RebindToUnsigned<decltype(d)> du;
  for (size_t i = 0; i < n; i += hn::Lanes(d)) {
    hn::Vec<decltype(d)> r, g, b;
    hn::LoadInterleaved3(d, rgb + 3 * i, r, g, b);
    const auto v = gloam::HWY_NAMESPACE::EncodeRgbe(d, r, g, b);
    hn::StoreU(v, du, packed + i);
    hn::Vec<decltype(d)> out[3];
    gloam::HWY_NAMESPACE::DecodeRgbe(d, v, out);
    hn::StoreInterleaved3(out[0], out[1], out[2], d, decoded + 3 * i);
  }
}

}  // namespace gloam::test::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <gtest/gtest.h>
#include <hwy/targets.h>

namespace gloam::test {
HWY_EXPORT(Log2Array);
HWY_EXPORT(RgbeArray);
namespace {

std::vector<float> Log2Inputs() {
  std::vector<float> v;
  // Every power of two the LOD code can see, their neighbours, and a dense sweep of [1, 2).
  for (int e = -99; e <= 99; ++e) {
    const float p = std::ldexp(1.0f, e);
    v.push_back(p);
    v.push_back(std::nextafter(p, 0.0f));
    v.push_back(std::nextafter(p, 1e38f));
  }
  for (int i = 0; i < 4096; ++i) v.push_back(1.0f + i / 4096.0f);
  for (int i = 0; i < 2048; ++i) v.push_back(std::exp(float(i) * 0.05f - 50.0f));
  while (v.size() % 16) v.push_back(1.0f);
  return v;
}

// Absolute error < 3e-5 over the range the texture LOD uses (1e-30 .. 1e30), and every target
// gives the scalar twin's bits.
TEST(SimdMath, Log2IsExactTwinOnEveryTargetWithinBound) {
  const std::vector<float> in = Log2Inputs();
  std::vector<float> ref(in.size());
  double maxErr = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    ref[i] = scalar::Log2(in[i]);
    maxErr = std::max(maxErr, std::abs(double(ref[i]) - std::log2(double(in[i]))));
  }
  EXPECT_LT(maxErr, 3e-5);
  int targets = 0;
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    std::vector<float> out(in.size());
    HWY_DYNAMIC_DISPATCH(Log2Array)(in.data(), out.data(), in.size());
    EXPECT_EQ(std::memcmp(out.data(), ref.data(), out.size() * 4), 0) << hwy::TargetName(target);
    ++targets;
  }
  hwy::SetSupportedTargetsForTest(0);
  EXPECT_GE(targets, 2) << "expected at least one SIMD target besides the fallback";
}

// The shared-exponent colour of the screen-space diffuse's lit buffer: every target packs the
// scalar twin's words and decodes its floats; a round trip is within 2^-8 of the largest channel
// (the format's rounding) from 2^-100 to 1e12 and beyond; zero, negatives, NaN and tiny colours
// pack as 0.
TEST(SimdMath, RgbeIsExactTwinOnEveryTargetWithinBound) {
  std::vector<float> rgb;
  uint32_t h = 1;
  auto next = [&] { return (h = h * 1664525u + 1013904223u) >> 8; };
  for (int e = -105; e <= 127; ++e)
    for (int i = 0; i < 8; ++i) {
      const float big = std::ldexp(1.0f + float(next() % 1000) / 1000.0f, e);
      rgb.insert(rgb.end(), {big, big * float(next() % 1000) / 1000.0f, big * float(next() % 7) / 7.0f});
      std::swap(rgb[rgb.size() - 3], rgb[rgb.size() - 1 - next() % 3]);
    }
  rgb.insert(rgb.end(), {0.0f, 0.0f, 0.0f, -1.0f, 2.0f, 0.5f, std::nanf(""), 1.0f, 1.0f, 1e-35f, 1e-36f, 0.0f,
                         255.9f / 256.0f, 0.0f, 1.0f});
  while (rgb.size() % 48) rgb.insert(rgb.end(), {0.25f, 0.5f, 1.0f});
  const size_t n = rgb.size() / 3;
  std::vector<uint32_t> ref(n);
  std::vector<float> refDecoded(3 * n);
  double worst = 0;
  for (size_t i = 0; i < n; ++i) {
    ref[i] = scalar::EncodeRgbe(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]);
    scalar::DecodeRgbe(ref[i], &refDecoded[3 * i]);
    float m = 0;
    for (int k = 0; k < 3; ++k) m = std::max(m, std::isnan(rgb[3 * i + k]) ? 0.0f : rgb[3 * i + k]);
    if (!(m >= 7.9e-31f)) {
      EXPECT_EQ(ref[i], 0u) << i;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const float want = rgb[3 * i + k] > 0.0f ? rgb[3 * i + k] : 0.0f;
      worst = std::max(worst, std::abs(double(refDecoded[3 * i + k]) - want) / m);
    }
  }
  EXPECT_LE(worst, 1.0 / 256.0 + 1e-7);
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    std::vector<uint32_t> packed(n);
    std::vector<float> decoded(3 * n);
    HWY_DYNAMIC_DISPATCH(RgbeArray)(rgb.data(), packed.data(), decoded.data(), n);
    EXPECT_EQ(packed, ref) << hwy::TargetName(target);
    EXPECT_EQ(std::memcmp(decoded.data(), refDecoded.data(), decoded.size() * 4), 0) << hwy::TargetName(target);
  }
  hwy::SetSupportedTargetsForTest(0);
}

TEST(SimdIsa, ParseAndSelect) {
  Isa isa;
  EXPECT_TRUE(ParseIsa("avx2", &isa));
  EXPECT_EQ(isa, Isa::Avx2);
  EXPECT_FALSE(ParseIsa("neon", &isa));
  EXPECT_FALSE(ParseIsa("", &isa));
  ASSERT_TRUE(SelectIsa(Isa::Scalar));  // the fallback is always compiled and runnable
  EXPECT_TRUE(CurrentTargetName() == "SCALAR" || CurrentTargetName() == "EMU128") << CurrentTargetName();
  ASSERT_TRUE(SelectIsa(Isa::Best));
  EXPECT_NE(CurrentTargetName(), "SCALAR");
}

}  // namespace
}  // namespace gloam::test
#endif
