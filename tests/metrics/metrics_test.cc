// Image metrics against values computed by hand on tiny images.
#include "metrics/metrics.h"

#include <gtest/gtest.h>

#include "tests/test_support.h"

#include <cmath>
#include <limits>
#include <vector>

#include "core/error.h"

namespace gloam {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

uint32_t Hash(uint32_t a) { return test::Hash32(a); }
// Deterministic value in [0, 1).
float Unit(uint32_t seed) { return float(Hash(seed) >> 8) * (1.0f / 16777216.0f); }

Plane<float> Constant(int w, int h, float v) {
  Plane<float> p(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) p.at(x, y) = v;
  return p;
}

// A textured image in [0, 1]: a smooth gradient plus hashed detail.
Plane<float> Textured(int w, int h, uint32_t seed) {
  Plane<float> p(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      p.at(x, y) = 0.5f * float(x + y) / float(w + h) + 0.5f * Unit(seed * 7919u + uint32_t(y * w + x));
  return p;
}

Plane<float> Copy(const Plane<float>& p) {
  Plane<float> c;
  p.CopyTo(c);
  return c;
}

TEST(Metrics, IdenticalImagesHaveNoError) {
  const Plane<float> a = Textured(13, 9, 1);
  const Plane<float> b = Copy(a);
  const ImageMetrics m = ComputeMetrics(a, b);
  EXPECT_EQ(m.rmse, 0.0);
  EXPECT_EQ(m.mae, 0.0);
  EXPECT_EQ(m.relMse, 0.0);
  EXPECT_EQ(m.maxError, 0.0);
  EXPECT_EQ(m.ssim, 1.0);  // exactly: numerator and denominator are the same products
  EXPECT_TRUE(std::isinf(m.psnr) && m.psnr > 0);
  EXPECT_EQ(m.maxErrorX, 0);  // ties keep the first pixel
  EXPECT_EQ(m.maxErrorY, 0);
  EXPECT_EQ(m.pixels, 13u * 9u);
  EXPECT_EQ(m.nonFinite, 0u);
  EXPECT_EQ(m.maskedOut, 0u);
  EXPECT_EQ(FormatMetric(m.psnr), "inf");
}

// Reference r = k / 16 for pixel k = x + 4 y of a 4 x 4 image, test = r + 1/4 (all exact in float).
TEST(Metrics, ConstantOffsetOnA4x4Image) {
  Plane<float> ref(4, 4), test(4, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      ref.at(x, y) = float(x + 4 * y) / 16.0f;
      test.at(x, y) = ref.at(x, y) + 0.25f;
    }
  const ImageMetrics m = ComputeMetrics(test, ref);
  EXPECT_EQ(m.rmse, 0.25);
  EXPECT_EQ(m.mae, 0.25);
  EXPECT_EQ(m.maxError, 0.25);
  EXPECT_EQ(m.mse, 0.0625);
  EXPECT_EQ(m.peak, 15.0 / 16.0);
  // 10 log10((15/16)^2 / (1/16)) = 10 log10(14.0625)
  EXPECT_NEAR(m.psnr, 11.480625354554377, 1e-12);
  EXPECT_NEAR(m.psnr, 10.0 * std::log10(14.0625), 1e-12);
  // relMSE = (1/16) sum_k (1/16) / ((k/16)^2 + 0.01)
  EXPECT_NEAR(m.relMse, 1.1128781876241638, 1e-12);
  // One 4 x 4 window; the offset leaves the variances and the covariance equal, so
  // SSIM = (2 mx my + C1) / (mx^2 + my^2 + C1), mx = 23/32, my = 15/32, C1 = (0.01 * 15/16)^2.
  const double mx = 23.0 / 32, my = 15.0 / 32, c1 = (0.01 * 15 / 16) * (0.01 * 15 / 16);
  EXPECT_NEAR(m.ssim, (2 * mx * my + c1) / (mx * mx + my * my + c1), 1e-12);
  EXPECT_NEAR(m.ssim, 0.9151294938269968, 1e-12);
  EXPECT_EQ(m.ssimWindows, 1u);
  EXPECT_EQ(m.pixels, 16u);
}

TEST(Metrics, SinglePixelDifferenceGivesTheMaxLocation) {
  const Plane<float> ref = Constant(9, 7, 0.5f);
  Plane<float> test = Copy(ref);
  test.at(5, 3) = 1.0f;   // |d| = 0.5
  test.at(2, 1) = 0.25f;  // |d| = 0.25
  const ImageMetrics m = ComputeMetrics(test, ref);
  EXPECT_EQ(m.maxError, 0.5);
  EXPECT_EQ(m.maxErrorX, 5);
  EXPECT_EQ(m.maxErrorY, 3);
  EXPECT_EQ(m.maxErrorChannel, 0);
  EXPECT_DOUBLE_EQ(m.rmse, std::sqrt((0.25 + 0.0625) / 63.0));
  EXPECT_DOUBLE_EQ(m.mae, 0.75 / 63.0);
  EXPECT_DOUBLE_EQ(m.relMse, (0.25 + 0.0625) / (0.25 + 0.01) / 63.0);
  EXPECT_DOUBLE_EQ(m.psnr, 10.0 * std::log10(0.25 / ((0.25 + 0.0625) / 63.0)));
  EXPECT_LT(m.ssim, 1.0);

  // A tie keeps the first in raster order.
  test.at(1, 6) = 0.0f;
  test.at(8, 2) = 0.0f;
  const ImageMetrics t = ComputeMetrics(test, ref);
  EXPECT_EQ(t.maxError, 0.5);
  EXPECT_EQ(t.maxErrorX, 8);
  EXPECT_EQ(t.maxErrorY, 2);
}

TEST(Metrics, MaskExcludesPixels) {
  const Plane<float> ref = Textured(12, 10, 2);
  Plane<float> test = Copy(ref);
  Plane<uint8_t> mask(12, 10);
  mask.Fill(1);
  for (int x = 0; x < 12; ++x) mask.at(x, 0) = 0;  // the first row is out
  test.at(3, 0) = 100.0f;                          // a huge error outside the mask
  test.at(4, 5) += 0.125f;                         // the only error inside
  const ImageMetrics m = ComputeMetrics(test, ref, &mask);
  EXPECT_EQ(m.pixels, 108u);
  EXPECT_EQ(m.maskedOut, 12u);
  EXPECT_EQ(m.maxErrorX, 4);
  EXPECT_EQ(m.maxErrorY, 5);
  EXPECT_NEAR(m.maxError, 0.125, 1e-7);
  EXPECT_NEAR(m.mae, m.maxError / 108.0, 1e-15);
  const ImageMetrics all = ComputeMetrics(test, ref);
  EXPECT_EQ(all.maxError, double(100.0f) - double(ref.at(3, 0)));
  EXPECT_EQ(all.maskedOut, 0u);

  // A float mask: > 0.5 selects; 0.5 and NaN do not.
  Plane<float> fm = Constant(3, 1, 0.0f);
  fm.at(0, 0) = 0.5f;
  fm.at(1, 0) = 0.51f;
  fm.at(2, 0) = kNaN;
  const Plane<uint8_t> bm = MaskFromPlane(fm);
  EXPECT_EQ(bm.at(0, 0), 0);
  EXPECT_EQ(bm.at(1, 0), 1);
  EXPECT_EQ(bm.at(2, 0), 0);
  EXPECT_EQ(CountSelected(bm), 1u);
}

TEST(Metrics, NonFinitePixelsAreCountedAndExcluded) {
  const Plane<float> ref = Constant(4, 4, 0.5f);
  Plane<float> test = Constant(4, 4, 0.75f);
  Plane<float> ref2 = Copy(ref);
  test.at(1, 1) = kNaN;
  ref2.at(2, 3) = kInf;
  const ImageMetrics m = ComputeMetrics(test, ref2);
  EXPECT_EQ(m.nonFinite, 2u);
  EXPECT_EQ(m.pixels, 14u);
  EXPECT_EQ(m.rmse, 0.25);
  EXPECT_EQ(m.mae, 0.25);
  EXPECT_EQ(m.maxError, 0.25);
  EXPECT_EQ(m.peak, 0.5);  // the inf is not the peak
  EXPECT_TRUE(std::isfinite(m.ssim));

  // Nothing finite: every statistic NaN, not an error.
  const Plane<float> nan = Constant(2, 2, kNaN);
  const ImageMetrics n = ComputeMetrics(nan, Constant(2, 2, 1.0f));
  EXPECT_EQ(n.pixels, 0u);
  EXPECT_EQ(n.nonFinite, 4u);
  EXPECT_TRUE(std::isnan(n.rmse) && std::isnan(n.psnr) && std::isnan(n.ssim) && std::isnan(n.maxError));
  EXPECT_EQ(n.maxErrorX, -1);
  EXPECT_EQ(FormatMetric(n.rmse), "nan");
}

TEST(Metrics, ZeroReferencePeakIsOne) {
  const ImageMetrics m = ComputeMetrics(Constant(3, 3, 0.5f), Constant(3, 3, 0.0f));
  EXPECT_EQ(m.peak, 1.0);
  EXPECT_DOUBLE_EQ(m.psnr, 10.0 * std::log10(1.0 / 0.25));
  EXPECT_DOUBLE_EQ(m.relMse, 0.25 / 0.01);
}

TEST(Metrics, BadInputThrows) {
  const Plane<float> a = Constant(4, 4, 0.0f), b = Constant(4, 3, 0.0f);
  EXPECT_THROW(ComputeMetrics(a, b), InputError);
  Plane<uint8_t> empty(4, 4);  // all zero
  EXPECT_THROW(ComputeMetrics(a, a, &empty), InputError);
  try {
    ComputeMetrics(a, a, &empty);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("selects no pixels"), std::string::npos) << e.what();
  }
  Plane<uint8_t> small(2, 2);
  small.Fill(1);
  EXPECT_THROW(ComputeMetrics(a, a, &small), InputError);
  EXPECT_THROW(ComputeMetrics({&a, &a}, {&a}), InputError);
  EXPECT_THROW(ComputeMetrics(std::vector<const Plane<float>*>{}, std::vector<const Plane<float>*>{}), InputError);
  try {
    ComputeMetrics(a, b);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("4x4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("4x3"), std::string::npos) << e.what();
  }
}

TEST(Metrics, SsimOfInvertedAndNoisyImages) {
  const Plane<float> ref = Textured(64, 48, 3);
  Plane<float> inverted(64, 48), noisy(64, 48);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      inverted.at(x, y) = 1.0f - ref.at(x, y);
      // Uniform noise in [-0.01, 0.01): about 2 % of the image's range.
      noisy.at(x, y) = ref.at(x, y) + 0.02f * (Unit(99991u + uint32_t(y * 64 + x)) - 0.5f);
    }
  const ImageMetrics inv = ComputeMetrics(inverted, ref);
  const ImageMetrics noi = ComputeMetrics(noisy, ref);
  // Inverting makes the covariance negative: SSIM below 0, far under the 0.5 the issue asks for.
  EXPECT_LT(inv.ssim, 0.5);
  EXPECT_LT(inv.ssim, 0.0);
  // Noise of 2 % of the range (variance 3.3e-5 against the image's ~0.02) barely moves SSIM.
  EXPECT_GT(noi.ssim, 0.99);
  EXPECT_LT(noi.ssim, 1.0);
  // 64 x 48: 15 x 11 windows of 8 x 8 at stride 4.
  EXPECT_EQ(noi.ssimWindows, 15u * 11u);
}

TEST(Metrics, SsimWindowsCoverTheEdges) {
  // 21 wide: origins 0, 4, 8, 12 and 13 (flush with the edge); 12 high: 0, 4.
  const Plane<float> a = Textured(21, 12, 4);
  EXPECT_EQ(ComputeMetrics(a, a).ssimWindows, 10u);
  // Smaller than a window: one window of the whole image.
  const Plane<float> b = Textured(3, 5, 5);
  EXPECT_EQ(ComputeMetrics(b, b).ssimWindows, 1u);
  // A window counts only when at least half its pixels are counted.
  Plane<uint8_t> mask(8, 8);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) mask.at(x, y) = x < 3;  // 24 of 64
  const Plane<float> c = Textured(8, 8, 6);
  const ImageMetrics m = ComputeMetrics(c, c, &mask);
  EXPECT_EQ(m.ssimWindows, 0u);
  EXPECT_TRUE(std::isnan(m.ssim));
  EXPECT_EQ(m.rmse, 0.0);
  for (int y = 0; y < 8; ++y) mask.at(3, y) = 1;  // 32 of 64
  EXPECT_EQ(ComputeMetrics(c, c, &mask).ssimWindows, 1u);
  EXPECT_EQ(ComputeMetrics(c, c, &mask).ssim, 1.0);
}

TEST(Metrics, ChannelGroupsAverageOverChannels) {
  const Plane<float> r = Textured(10, 10, 7);
  Plane<float> t0 = Copy(r), t1 = Copy(r), t2 = Copy(r);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) {
      t0.at(x, y) = r.at(x, y) + 0.125f;
      t1.at(x, y) = r.at(x, y) - 0.25f;
    }
  t2.at(6, 7) = r.at(6, 7) + 0.5f;
  const ImageMetrics m = ComputeMetrics({&t0, &t1, &t2}, {&r, &r, &r});
  EXPECT_EQ(m.channels, 3);
  EXPECT_EQ(m.pixels, 100u);
  // Per-sample |d| is exact to float rounding of r + d; compare with a tolerance.
  EXPECT_NEAR(m.mse, (0.015625 * 100 + 0.0625 * 100 + 0.25) / 300.0, 2e-7);
  EXPECT_NEAR(m.mae, (0.125 * 100 + 0.25 * 100 + 0.5) / 300.0, 2e-7);
  EXPECT_NEAR(m.maxError, 0.5, 1e-7);
  EXPECT_EQ(m.maxErrorX, 6);
  EXPECT_EQ(m.maxErrorY, 7);
  EXPECT_EQ(m.maxErrorChannel, 2);
  // SSIM: the mean of the channels' SSIMs (same peak: the reference channels are equal).
  const double s0 = ComputeMetrics(t0, r).ssim, s1 = ComputeMetrics(t1, r).ssim, s2 = ComputeMetrics(t2, r).ssim;
  EXPECT_DOUBLE_EQ(m.ssim, (s0 + s1 + s2) / 3.0);
  // A NaN in one channel removes the pixel from every channel.
  t1.at(0, 0) = kNaN;
  const ImageMetrics n = ComputeMetrics({&t0, &t1, &t2}, {&r, &r, &r});
  EXPECT_EQ(n.pixels, 99u);
  EXPECT_EQ(n.nonFinite, 1u);
}

TEST(Metrics, AbsErrorPlaneIsTheMaxOverChannels) {
  const Plane<float> r = Constant(3, 2, 0.5f);
  Plane<float> a = Copy(r), b = Copy(r);
  a.at(0, 0) = 0.75f;
  b.at(0, 0) = 0.0f;
  b.at(2, 1) = kInf;
  const Plane<float> e = AbsErrorPlane({&a, &b}, {&r, &r});
  EXPECT_EQ(e.at(0, 0), 0.5f);
  EXPECT_EQ(e.at(1, 0), 0.0f);
  EXPECT_TRUE(std::isnan(e.at(2, 1)));
  EXPECT_THROW(AbsErrorPlane({&a}, {&r, &r}), InputError);
  // A difference beyond the float range is clamped, not turned into inf (which would read as NaN/inf).
  Plane<float> big = Constant(1, 1, 3e38f), neg = Constant(1, 1, -3e38f);
  EXPECT_EQ(AbsErrorPlane({&big}, {&neg}).at(0, 0), std::numeric_limits<float>::max());
}

}  // namespace
}  // namespace gloam
