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

}  // namespace gloam::test::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <gtest/gtest.h>
#include <hwy/targets.h>

namespace gloam::test {
HWY_EXPORT(Log2Array);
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
