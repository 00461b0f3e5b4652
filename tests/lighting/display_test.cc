// The compose's tables and the display transform: the split-sum DFG table against its build and
// against brute-force integration, PBR Neutral at its documented points, the sRGB table against
// core/color.h's exact encoder, automatic exposure, and the Highway display kernel against its
// scalar twin on every target.
#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/bsdf.h"
#include "core/color.h"
#include "lighting/dfg.h"
#include "lighting/tonemap.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

TEST(Dfg, CommittedTableIsItsBuild) {
  const DfgTable built = BuildDfgTable(kDfgSamples);
  const DfgTable& t = Dfg();
  for (int i = 0; i < kDfgNv * kDfgRough; ++i) {
    ASSERT_NEAR(t.a[i], built.a[i], 2e-6f) << i;
    ASSERT_NEAR(t.b[i], built.b[i], 2e-6f) << i;
  }
  for (int i = 0; i < kDfgNv; ++i) ASSERT_NEAR(t.fd[i], built.fd[i], 2e-6f) << i;
}

// A + B is the lobe's albedo with F = 1: at most 1 (single scattering loses energy at high
// roughness), close to 1 for a mirror seen head on; B (the Fresnel part) vanishes head on.
TEST(Dfg, EnergyAndLimits) {
  const DfgTable& t = Dfg();
  for (int i = 0; i < kDfgNv; ++i)
    for (int j = 0; j < kDfgRough; ++j) {
      const float a = t.a[i * kDfgRough + j], b = t.b[i * kDfgRough + j];
      EXPECT_GE(a, 0.0f);
      EXPECT_GE(b, 0.0f);
      EXPECT_LE(a + b, 1.0f + 1e-4f) << i << "," << j;
    }
  const DfgTerms mirror = LookupDfg(t, 1.0f, 0.0f);
  EXPECT_NEAR(mirror.a + mirror.b, 1.0f, 0.01f);
  EXPECT_LT(mirror.b, 0.01f);
  // The diffuse weight 1 - <Fc>: 1 - (1 - vh)^5 averaged, below 1, lower at grazing view.
  EXPECT_GT(LookupDfg(t, 1.0f, 0.5f).fd, LookupDfg(t, 0.05f, 0.5f).fd);
  EXPECT_LT(LookupDfg(t, 1.0f, 0.5f).fd, 1.0f);
  EXPECT_GT(LookupDfg(t, 0.05f, 0.5f).fd, 0.6f);
}

// Brute force: uniform hemisphere directions, the BSDF's own evaluation (core/bsdf.h), at a few
// table entries; agreement to 1 % of the lobe's albedo.
TEST(Dfg, AgreesWithBruteForceIntegration) {
  for (const auto& [nv, r] : {std::pair{0.9f, 0.5f}, std::pair{0.5f, 0.8f}, std::pair{0.25f, 0.3f}, std::pair{0.75f, 1.0f}}) {
    const vec3 wo(std::sqrt(1 - nv * nv), 0, nv);
    bsdf::MetallicRoughness f0 = bsdf::MetallicRoughness::Make(vec3(0.0f), r, 1.0f);  // F0 = 0: B alone
    bsdf::MetallicRoughness f1 = bsdf::MetallicRoughness::Make(vec3(1.0f), r, 1.0f);  // F0 = 1: A + B
    double sum0 = 0, sum1 = 0;
    const int n = 512;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        // Uniform in (cos theta, phi): pdf 1 / (2 pi).
        const double c = (a + 0.5) / n, phi = 2 * 3.14159265358979323846 * (b + 0.5) / n, s = std::sqrt(1 - c * c);
        const vec3 wi(float(s * std::cos(phi)), float(s * std::sin(phi)), float(c));
        const vec3 h = glm::normalize(wo + wi);
        const float vh = std::max(0.0f, glm::dot(wo, h));
        sum0 += double(bsdf::EvalCos(f0, wi.z, wo.z, h.z, vh).x);
        sum1 += double(bsdf::EvalCos(f1, wi.z, wo.z, h.z, vh).x);
      }
    const double scale = 2 * 3.14159265358979323846 / (double(n) * n);
    const DfgTerms t = LookupDfg(Dfg(), nv, r);
    EXPECT_NEAR(sum0 * scale, t.b, 0.01 + 0.03 * t.b) << nv << "," << r;
    EXPECT_NEAR(sum1 * scale, t.a + t.b, 0.01 + 0.03 * (t.a + t.b)) << nv << "," << r;
  }
}

// PBR Neutral's documented behaviour: exact below the compression start but for the 0.04
// offset (and its quadratic toe under 0.08), the start 0.76 a fixed point, a shoulder to 1 that
// keeps a grey grey and desaturates bright colours.
TEST(ToneMap, PbrNeutralAtItsDocumentedPoints) {
  auto grey = [](float v) {
    float c[3] = {v, v, v};
    PbrNeutralRgb(c);
    EXPECT_EQ(c[0], c[1]);
    EXPECT_EQ(c[1], c[2]);
    return c[0];
  };
  EXPECT_EQ(grey(0.0f), 0.0f);
  EXPECT_NEAR(grey(0.04f), 6.25f * 0.04f * 0.04f, 1e-7f);
  EXPECT_NEAR(grey(0.08f), 0.04f, 1e-7f);
  EXPECT_NEAR(grey(0.18f), 0.14f, 1e-7f);
  EXPECT_NEAR(grey(0.5f), 0.46f, 1e-7f);
  EXPECT_NEAR(grey(0.8f), 0.76f, 1e-6f);
  EXPECT_NEAR(grey(1.0f), 1.0f - 0.0576f / 0.44f, 1e-6f);
  float last = 0;
  for (float v = 0.01f; v < 1000.0f; v *= 1.1f) {
    const float g = grey(v);
    EXPECT_GT(g, last) << v;
    EXPECT_LT(g, 1.0f) << v;
    last = g;
  }
  float c[3] = {4.0f, 1.0f, 0.5f};
  PbrNeutralRgb(c);
  EXPECT_GT(c[0], c[1]);
  EXPECT_GT(c[1], c[2]);
  EXPECT_LT(c[0], 1.0f);
  EXPECT_GT(c[2] / c[0], 0.5f / 4.0f);  // desaturated towards white
}

TEST(ToneMap, SrgbTableIsTheExactEncoder) {
  for (uint32_t bits = 0; bits <= 0x3F800000u; bits += 977) {
    float x;
    std::memcpy(&x, &bits, 4);
    ASSERT_EQ(SrgbCode(x), LinearToSrgb(x)) << x;
  }
  // Around every code boundary, 3 floats each side.
  for (int c = 0; c < 255; ++c) {
    float lo = 0, hi = 1;
    for (int it = 0; it < 60; ++it) {
      const float m = 0.5f * (lo + hi);
      (LinearToSrgb(m) <= c ? lo : hi) = m;
    }
    float x = lo;
    for (int k = 0; k < 3; ++k) x = std::nextafter(x, 0.0f);
    for (int k = 0; k < 7; ++k, x = std::nextafter(x, 2.0f)) ASSERT_EQ(SrgbCode(x), LinearToSrgb(x)) << c << " " << x;
  }
  EXPECT_EQ(SrgbCode(std::nanf("")), 0);
  EXPECT_EQ(SrgbCode(-1.0f), 0);
  EXPECT_EQ(SrgbCode(5.0f), 255);
}

TEST(ToneMap, AutoExposureMapsTheMedianToMiddleGrey) {
  for (const float lum : {0.01f, 0.18f, 3.0f, 12345.0f}) {
    Plane<float> p[3];
    for (auto& q : p) {
      q.Allocate(64, 32);
      q.Fill(lum);
    }
    const float ev = AutoExposureEv(p, nullptr);
    EXPECT_EQ(ev * 8.0f, std::floor(ev * 8.0f));   // a multiple of 1/8
    EXPECT_NEAR(lum * ExposureScale(ev), 0.18f, 0.18f * 0.1f) << lum;  // within the bin's width
  }
  Plane<float> black[3];
  for (auto& q : black) q.Allocate(8, 8);
  EXPECT_EQ(AutoExposureEv(black, nullptr), 0.0f);
  EXPECT_EQ(ExposureScale(3.0f), 8.0f);
  EXPECT_EQ(ExposureScale(-2.5f), float(std::exp2(-2.5)));
  EXPECT_EQ(ExposureScale(1.25f), float(std::exp2(1.25)));
}

TEST(ToneMap, HighwayEqualsScalarOnEveryTarget) {
  Plane<float> p[3];
  for (int c = 0; c < 3; ++c) {
    p[c].Allocate(101, 37);
    for (int y = 0; y < 37; ++y)
      for (int x = 0; x < 101; ++x) {
        const uint32_t h = test::Hash32(uint32_t(x + 131 * y + 7919 * c));
        p[c].at(x, y) = (h % 17 == 0) ? std::nanf("") : float(h % 100000) * 1e-4f * float(1 + (h >> 28));
      }
  }
  for (const DisplayMode mode : {DisplayMode::ToneMapped, DisplayMode::Linear}) {
    std::vector<uint8_t> ref, out;
    ToneMapToSrgb(p, 0.7f, mode, &ref, true);
    for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
      hwy::SetSupportedTargetsForTest(target);
      ToneMapToSrgb(p, 0.7f, mode, &out);
      EXPECT_EQ(out, ref) << hwy::TargetName(target);
    }
    hwy::SetSupportedTargetsForTest(0);
  }
}

}  // namespace
}  // namespace gloam
