// LSAO on G-buffers with known answers: open planes at any angle, sky borders, screen borders,
// depth ranges, random (hostile) G-buffers, the interleave pattern, thread determinism, and the
// error against the brute-force screen-space reference.
#include <gtest/gtest.h>
#include <hwy/targets.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "raster/raster.h"
#include "scene/builtin.h"
#include "screenspace/lsao.h"

namespace gloam {
namespace {
constexpr double kPi = 3.14159265358979323846;

// The 20 x 20 m plane of the sphere-on-plane scene, alone, scaled by `scale`.
Scene OpenPlane(double scale) {
  Scene s = MakeSphereOnPlane();
  s.instances.pop_back();
  s.instances[0].worldFromObject = glm::scale(dmat4(1.0), dvec3(scale)) * s.instances[0].worldFromObject;
  return s;
}

GBuffer Rasterize(const Scene& s, const FrameContext& frame) {
  GBuffer gb;
  Rasterizer().Render(s, frame, {}, gb);
  return gb;
}

struct Range {
  float lo = 2, hi = -1;
  int covered = 0;
};
Range CoveredRange(const GBuffer& gb, const Plane<float>& ao) {
  Range r;
  for (int y = 0; y < gb.height; ++y)
    for (int x = 0; x < gb.width; ++x) {
      if (!gb.coverage.at(x, y)) continue;
      ++r.covered;
      r.lo = std::min(r.lo, ao.at(x, y));
      r.hi = std::max(r.hi, ao.at(x, y));
    }
  return r;
}

// A plane seen from 1.5 m at angles 0..85 degrees from its normal is unoccluded: samples on a
// pixel's own slice lie on its tangent, and AO is a ratio to the unoccluded value over the same
// slices. What remains: line samples beside the pixel's slice (whole-pixel lines pass up to
// 1.5 px away; samples within 6 px along the line are skipped) see the plane rise off-slice.
// Bound: AO >= 0.98 (measured minimum 0.986).
TEST(Lsao, OpenPlaneAtAnyAngleIsUnoccluded) {
  const Scene s = OpenPlane(1.0);
  for (double deg : {0.0, 30.0, 60.0, 75.0, 85.0}) {
    const double a = deg * kPi / 180.0;
    const dvec3 eye(0, 1.5 * std::cos(a), 1.5 * std::sin(a));
    const Camera cam = Camera::LookAt("c", eye, {0, 0, 0}, deg == 0 ? dvec3(0, 0, -1) : dvec3(0, 1, 0), 50);
    const FrameContext frame = FrameContext::Make(cam, 96, 64);
    const GBuffer gb = Rasterize(s, frame);
    for (const bool half : {false, true}) {  // half: the 2x2 mean is exact on a plane
      LsaoSettings settings;
      settings.halfResolution = half;
      Plane<float> ao;
      Lsao().Run(gb, frame, settings, &ao);
      const Range r = CoveredRange(gb, ao);
      ASSERT_GT(r.covered, 96 * 64 / 3) << deg;
      EXPECT_GE(r.lo, 0.98f) << deg << " degrees" << (half ? ", half resolution" : "");
      EXPECT_LE(r.hi, 1.0f);
    }
  }
}

// Sky pixels are exactly 1 and change nothing next to them: the plane under a horizon gives the
// same AO in its last row below the sky as a plane seen without sky.
TEST(Lsao, SkyPixelsGetNoAoAndPoisonNoNeighbour) {
  const Scene s = OpenPlane(1.0);
  const Camera cam = Camera::LookAt("horizon", {0, 1.0, 6}, {0, 0.6, -10}, {0, 1, 0}, 60);
  const FrameContext frame = FrameContext::Make(cam, 120, 80);
  const GBuffer gb = Rasterize(s, frame);
  Plane<float> ao;
  Lsao().Run(gb, frame, LsaoSettings{}, &ao);
  int sky = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 120; ++x) {
      if (gb.coverage.at(x, y)) {
        EXPECT_TRUE(std::isfinite(ao.at(x, y)));
        EXPECT_GE(ao.at(x, y), 0.985f) << x << "," << y;  // the far edge too (measured >= 0.989)
      } else {
        ++sky;
        EXPECT_EQ(ao.at(x, y), 1.0f);
      }
    }
  EXPECT_GT(sky, 120 * 10);
}

// From 1 cm to 10 km: the same view of a plane scaled by 1e-2 .. 1e4 (camera, near plane and
// radius scaled alike) is unoccluded and finite.
TEST(Lsao, DepthRangesFromACentimetreToTenKilometres) {
  for (double scale : {0.01, 1.0, 100.0, 10000.0}) {
    const Scene s = OpenPlane(scale);
    const Camera cam = Camera::LookAt("c", dvec3(0, 1.5, 2.0) * scale, {0, 0, 0}, {0, 1, 0}, 50, 0.05 * scale * 0.1);
    const FrameContext frame = FrameContext::Make(cam, 64, 48);
    const GBuffer gb = Rasterize(s, frame);
    LsaoSettings settings;
    settings.radius = 2.0 * scale;
    Plane<float> ao;
    Lsao().Run(gb, frame, settings, &ao);
    const Range r = CoveredRange(gb, ao);
    ASSERT_GT(r.covered, 64 * 48 / 2) << scale;
    EXPECT_GE(r.lo, 0.99f) << "scale " << scale;
  }
}

// A step edge: a 0.5 m platform on the floor, seen from above and behind its front edge, so
// the top's edge pixels border, on screen, the floor near the platform's foot, which is occluded
// (a real corner). The filter must not carry that darkness across the edge (depth and normal
// rejection): top pixels next to the edge keep their unfiltered value within 0.01 and stay
// above 0.97, while their floor neighbours across the edge are below 0.9 on average.
TEST(Lsao, StepEdgeGivesNoHaloAcrossTheFilter) {
  Scene s = OpenPlane(1.0);
  s.meshes.push_back(MakeBoxMesh(vec3(1.0f, 0.25f, 1.0f), 0));
  s.instances.push_back(Instance{uint32_t(s.meshes.size() - 1), glm::translate(dmat4(1.0), dvec3(0, 0.25, 0)), "platform"});
  const uint32_t platform = uint32_t(s.instances.size() - 1);
  const Camera cam = Camera::LookAt("edge", {0, 1.5, 0.3}, {0, 0, 2.2}, {0, 1, 0}, 45);
  const FrameContext frame = FrameContext::Make(cam, 128, 96);
  const GBuffer gb = Rasterize(s, frame);
  Plane<float> on, off;
  Lsao().Run(gb, frame, LsaoSettings{}, &on);
  LsaoSettings noFilter;
  noFilter.filter = false;
  Lsao().Run(gb, frame, noFilter, &off);
  auto top = [&](int x, int y) {
    return gb.coverage.at(x, y) && gb.instanceId.at(x, y) == platform && gb.normalY.at(x, y) > 0.9f;
  };
  int edge = 0, across = 0;
  double acrossSum = 0;
  for (int y = 1; y < 95; ++y)
    for (int x = 1; x < 127; ++x) {
      if (!top(x, y)) continue;
      bool nextToEdge = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (top(x + dx, y + dy)) continue;
          nextToEdge = true;
          if (gb.coverage.at(x + dx, y + dy) && gb.instanceId.at(x + dx, y + dy) == 0) {
            acrossSum += off.at(x + dx, y + dy);
            ++across;
          }
        }
      if (!nextToEdge) continue;
      ++edge;
      EXPECT_NEAR(on.at(x, y), off.at(x, y), 0.01f) << x << "," << y;
      EXPECT_GE(on.at(x, y), 0.97f) << x << "," << y;
    }
  EXPECT_GT(edge, 50);
  ASSERT_GT(across, 50);
  EXPECT_LT(acrossSum / across, 0.9);  // the test has contrast across the edge
}

// A dome (a sphere of radius R centred on the plane) seen from straight above: its height field
// is the dome itself, so screen space can be exact. A plane point at distance H R from its
// centre sees it cover the cosine-weighted fraction
// F(H) = (atan(1 / sqrt(H^2 - 1)) - sqrt(H^2 - 1) / H^2) / pi (the form factor to a sphere
// centred in the receiver's plane; checked by Monte Carlo), so AO = 1 - F without falloff.
// Bounds: brute force within 0.003, LSAO within 0.008 (measured at 160x160: at most 0.0008 and
// 0.003, at H = 1.5, 2, 3 where AO = 0.926, 0.971, 0.992).
TEST(Lsao, DomeOnAPlaneMatchesTheFormFactor) {
  const double R = 1.0;
  Scene s = MakeSphereOnPlane();
  s.meshes[1] = MakeSphereMesh(float(R), 128, 64, 1);
  s.instances[1].worldFromObject = dmat4(1.0);  // centred on the plane
  const Camera cam = Camera::LookAt("top", {0, 14, 0}, {0, 0, 0}, {0, 0, -1}, 30);
  const FrameContext frame = FrameContext::Make(cam, 160, 160);
  const GBuffer gb = Rasterize(s, frame);
  LsaoSettings settings;
  settings.falloff = false;
  Plane<float> ao, brute;
  Lsao().Run(gb, frame, settings, &ao);
  RenderScreenSpaceAoReference(gb, frame, settings, 32, &brute);
  for (double H : {1.5, 2.0, 3.0}) {
    const double root = std::sqrt(H * H - 1);
    const double expected = 1.0 - (std::atan(1.0 / root) - root / (H * H)) / kPi;
    const glm::dvec4 c = frame.clipFromWorld * glm::dvec4(H * R, 0, 0, 1);
    const int px = int((c.x / c.w * 0.5 + 0.5) * 160), py = int((0.5 - c.y / c.w * 0.5) * 160);
    // The mean over the 4 pixels around the point (whose distances straddle H R).
    double lsaoMean = 0, bruteMean = 0;
    for (int k = 0; k < 4; ++k) {
      lsaoMean += ao.at(px + k % 2, py + k / 2) / 4.0;
      bruteMean += brute.at(px + k % 2, py + k / 2) / 4.0;
    }
    EXPECT_NEAR(bruteMean, expected, 0.003) << "H = " << H;
    EXPECT_NEAR(lsaoMean, expected, 0.008) << "H = " << H;
  }
}

// Every 3x3 block, at any offset, gathers each of the 18 slices exactly once.
TEST(Lsao, InterleaveCoversEverySliceOncePer3x3Block) {
  for (int oy = 0; oy < 3; ++oy)
    for (int ox = 0; ox < 3; ++ox) {
      int seen[18] = {};
      for (int y = oy; y < oy + 3; ++y)
        for (int x = ox; x < ox + 3; ++x) {
          int slices[18];
          const int n = Lsao::GatheredSlices(x + 30, y + 51, 18, true, slices);
          EXPECT_EQ(n, 2);
          for (int i = 0; i < n; ++i) ++seen[slices[i]];
        }
      for (int k = 0; k < 18; ++k) EXPECT_EQ(seen[k], 1) << "slice " << k << " offset " << ox << "," << oy;
    }
}

// Hostile G-buffers: random depths (0, denormal-small, 1, in between), random and zero normals,
// random coverage. Every output is finite and within [0.03, 1], and sky is exactly 1.
TEST(Lsao, RandomGBuffersGiveFiniteValuesInRange) {
  uint64_t state = 99;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return uint32_t(state >> 32);
  };
  const Camera cam = Camera::LookAt("c", {0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 60);
  const FrameContext frame = FrameContext::Make(cam, 53, 37);
  GBuffer gb;
  gb.Allocate(53, 37);
  for (int trial = 0; trial < 4; ++trial) {
    for (int y = 0; y < 37; ++y)
      for (int x = 0; x < 53; ++x) {
        const uint32_t r = next();
        const float depths[] = {0.0f, 1e-38f, 1.0f, 0.5f, float(next() % 1000) / 1000.0f};
        gb.depth.at(x, y) = depths[r % 5];
        gb.coverage.at(x, y) = (r >> 3) % 4 != 0;
        const float nx = float(int(next() % 201) - 100) / 100.0f, ny = float(int(next() % 201) - 100) / 100.0f;
        const float nz = float(int(next() % 201) - 100) / 100.0f;
        const float l = std::sqrt(nx * nx + ny * ny + nz * nz);
        const bool zero = (r >> 6) % 7 == 0 || l == 0;
        gb.normalX.at(x, y) = zero ? 0 : nx / l;
        gb.normalY.at(x, y) = zero ? 0 : ny / l;
        gb.normalZ.at(x, y) = zero ? 0 : nz / l;
      }
    LsaoSettings settings;
    settings.interleave = trial % 2 == 0;
    settings.filter = trial < 2;
    Plane<float> ao;
    Lsao().Run(gb, frame, settings, &ao);
    for (int y = 0; y < 37; ++y)
      for (int x = 0; x < 53; ++x) {
        const float v = ao.at(x, y);
        ASSERT_TRUE(std::isfinite(v)) << x << "," << y;
        ASSERT_GE(v, 0.03f);
        ASSERT_LE(v, 1.0f);
        if (!gb.coverage.at(x, y) || !(gb.depth.at(x, y) > 0)) {
          ASSERT_EQ(v, 1.0f);
        }
      }
  }
}

TEST(Lsao, SameBitsForAnyThreadCount) {
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 4);
  const Scene s = MakeBuiltinRoom();
  const FrameContext frame = FrameContext::Make(s.cameras[0], 160, 90);
  const GBuffer gb = Rasterize(s, frame);
  Plane<float> one, three;
  tbb::task_arena(1).execute([&] { Lsao().Run(gb, frame, LsaoSettings{}, &one); });
  tbb::task_arena(3).execute([&] { Lsao().Run(gb, frame, LsaoSettings{}, &three); });
  for (int y = 0; y < 90; ++y) ASSERT_EQ(std::memcmp(&one.at(0, y), &three.at(0, y), 160 * sizeof(float)), 0) << y;
}

// LSAO approximates the brute-force screen-space definition (every pixel, 32 slices). Bounds
// are the measured values plus a margin, so a regression fails: sphere over a plane RMSE 0.024,
// mean within 0.008; the room RMSE 0.062 with LSAO 0.045 brighter on average (0.790 against
// 0.745): the hull keeps one occluder per line sample, where the brute force tries every pixel.
TEST(Lsao, CloseToTheBruteForceScreenSpaceReference) {
  const struct {
    Scene (*make)();
    double maxRmse, maxMeanDiff;
  } cases[] = {{MakeSphereOnPlane, 0.035, 0.02}, {MakeBuiltinRoom, 0.075, 0.06}};
  for (const auto& c : cases) {
    const Scene s = c.make();
    const FrameContext frame = FrameContext::Make(s.cameras[0], 160, 90);
    const GBuffer gb = Rasterize(s, frame);
    Plane<float> ao, ref;
    Lsao().Run(gb, frame, LsaoSettings{}, &ao);
    RenderScreenSpaceAoReference(gb, frame, LsaoSettings{}, 32, &ref);
    double se = 0, meanAo = 0, meanRef = 0;
    int n = 0;
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 160; ++x) {
        if (!gb.coverage.at(x, y)) continue;
        const double d = double(ao.at(x, y)) - ref.at(x, y);
        se += d * d;
        meanAo += ao.at(x, y);
        meanRef += ref.at(x, y);
        ++n;
      }
    const double rmse = std::sqrt(se / n);
    EXPECT_LT(rmse, c.maxRmse) << s.name;
    EXPECT_LT(meanAo / n, 1.0) << s.name;
    EXPECT_NEAR(meanAo / n, meanRef / n, c.maxMeanDiff) << s.name;
  }
}

TEST(Lsao, InvalidSettingsAreRejected) {
  LsaoSettings s;
  EXPECT_EQ(s.Validate(), "");
  s.directions = 20;
  EXPECT_NE(s.Validate().find("multiple of 18"), std::string::npos);
  s.interleave = false;
  EXPECT_EQ(s.Validate(), "");
  s.directions = 3;
  EXPECT_NE(s.Validate().find("even"), std::string::npos);
  s = LsaoSettings{};
  s.radius = -1;
  EXPECT_NE(s.Validate().find("radius"), std::string::npos);
  s = LsaoSettings{};
  s.stepPixels = 0;
  EXPECT_NE(s.Validate().find("step"), std::string::npos);
  s = LsaoSettings{};
  s.stackSize = 12;
  EXPECT_NE(s.Validate().find("stack"), std::string::npos);
  GBuffer gb;
  gb.Allocate(8, 8);
  gb.Clear();
  Plane<float> ao;
  const FrameContext frame = FrameContext::Make(Camera::LookAt("c", {0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 60), 8, 8);
  EXPECT_THROW(Lsao().Run(gb, frame, s, &ao), std::invalid_argument);
  Lsao().Run(gb, frame, LsaoSettings{}, &ao);  // an empty frame: all sky
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) EXPECT_EQ(ao.at(x, y), 1.0f);
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {
// The SIMD sweep (its occluders), gather, filter and horizon-marching baseline give the bits of
// their scalar twins on every compiled target: the
// room, the sphere, and hostile random G-buffers; with and without the interleave and the
// filter, lerp and weighted falloff, the near-field sample on and off.
// The kernels' test inputs: the room and the sphere on its plane at 157 x 91 (odd sizes: partial
// vectors), the room at 158 x 90 (even: the half-resolution run takes it), and a random 41 x 29
// G-buffer (holes, sky pixels, normals in the view plane).
std::vector<std::pair<GBuffer, FrameContext>> KernelInputs(uint64_t state) {
  std::vector<std::pair<GBuffer, FrameContext>> inputs;
  for (Scene (*make)() : {MakeBuiltinRoom, MakeSphereOnPlane}) {
    const Scene s = make();
    const FrameContext frame = FrameContext::Make(s.cameras[0], 157, 91);
    inputs.emplace_back(Rasterize(s, frame), frame);
  }
  {
    const Scene s = MakeBuiltinRoom();
    const FrameContext frame = FrameContext::Make(s.cameras[0], 158, 90);
    inputs.emplace_back(Rasterize(s, frame), frame);
  }
  const FrameContext frame = FrameContext::Make(Camera::LookAt("c", {0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 60), 41, 29);
  GBuffer gb;
  gb.Allocate(41, 29);
  for (int y = 0; y < 29; ++y)
    for (int x = 0; x < 41; ++x) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const uint32_t r = uint32_t(state >> 32);
      gb.depth.at(x, y) = (r % 5) ? float(r % 1000 + 1) / 1001.0f : 0.0f;
      gb.coverage.at(x, y) = (r >> 5) % 3 != 0;
      const float a = float(r >> 12) * 1e-6f;
      gb.normalX.at(x, y) = std::cos(a);
      gb.normalY.at(x, y) = std::sin(a);
      gb.normalZ.at(x, y) = 0;
    }
  inputs.emplace_back(std::move(gb), frame);
  return inputs;
}

TEST(Lsao, SimdMatchesScalarBitForBitOnEveryTarget) {
  const std::vector<std::pair<GBuffer, FrameContext>> inputs = KernelInputs(7);
  LsaoSettings variants[6];
  variants[4].stackSize = 4;  // a stack that overflows often: the ring's wrap-around
  variants[5].halfResolution = true;  // its downsample, the half-size run and the upsample
  variants[2].stackSize = 32;
  variants[1].interleave = false;
  variants[1].filter = false;
  variants[2].falloffLerp = true;
  variants[3].nearFieldPixels = 0;
  variants[3].falloff = false;
  for (const auto& [gb, frame] : inputs)
    for (const LsaoSettings& settings : variants) {
      Plane<float> ref;
      Lsao scalar;
      scalar.Run(gb, frame, settings, &ref, nullptr, true);
      for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
        hwy::SetSupportedTargetsForTest(target);
        Plane<float> ao;
        Lsao simd;
        simd.Run(gb, frame, settings, &ao);
        ASSERT_EQ(simd.occluders(), scalar.occluders()) << hwy::TargetName(target) << ": the sweep differs";
        for (int y = 0; y < frame.height; ++y)
          ASSERT_EQ(std::memcmp(&ao.at(0, y), &ref.at(0, y), size_t(frame.width) * sizeof(float)), 0)
              << hwy::TargetName(target) << " row " << y;
      }
      hwy::SetSupportedTargetsForTest(0);
    }
  // The horizon-marching baseline too.
  for (const auto& [gb, frame] : inputs)
    for (const LsaoSettings& settings : {variants[0], variants[2], variants[3]}) {
      Plane<float> ref;
      RenderHorizonAo(gb, frame, settings, 4, 8, &ref, true);
      for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
        hwy::SetSupportedTargetsForTest(target);
        Plane<float> ao;
        RenderHorizonAo(gb, frame, settings, 4, 8, &ao);
        for (int y = 0; y < frame.height; ++y)
          ASSERT_EQ(std::memcmp(&ao.at(0, y), &ref.at(0, y), size_t(frame.width) * sizeof(float)), 0)
              << "horizon marching, " << hwy::TargetName(target) << " row " << y;
      }
      hwy::SetSupportedTargetsForTest(0);
    }
}
// The screen-space diffuse's winners and E_ss: the Highway kernels give the scalar twins' bits on
// every target, for the interleaved variants (weighted and lerped falloff, no near field with
// the facing weight, a small stack), on rasterized scenes and a random G-buffer with a random lit buffer; every value
// is finite and >= 0, and 0 where there is no geometry.
TEST(LsaoDiffuse, SimdMatchesScalarBitForBitAndStaysFinite) {
  const std::vector<std::pair<GBuffer, FrameContext>> inputs = KernelInputs(11);
  uint64_t state = 12;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return uint32_t(state >> 32);
  };
  LsaoSettings variants[5];
  variants[4].halfResolution = true;
  variants[1].falloffLerp = true;
  variants[2].nearFieldPixels = 0;
  variants[2].falloff = false;
  variants[2].diffuseFacing = true;
  variants[3].stackSize = 4;
  variants[3].filter = false;
  for (LsaoSettings& v : variants) v.diffuse = true;
  // The firefly clamp on two of them (the random lit buffer reaches 10): E_ss <= pi x the cap on
  // the rasterized scenes.
  const float caps[5] = {0.0f, 2.0f, 0.0f, 0.0f, 2.0f};
  int winners = 0;
  int input = -1;
  for (const auto& [gb, frame] : inputs) {
    ++input;
    Plane<uint32_t> lit;
    lit.Allocate(frame.width, frame.height);
    for (int y = 0; y < frame.height; ++y)
      for (int x = 0; x < frame.width; ++x) {
        float rgb[3];
        for (float& v : rgb) v = (next() % 4) ? float(next() % 10000) * 1e-3f : 0.0f;
        lit.at(x, y) = scalar::EncodeRgbe(rgb[0], rgb[1], rgb[2]);
      }
    const Plane<uint32_t>& litP = lit;
    for (int vi = 0; vi < 5; ++vi) {
      const LsaoSettings& settings = variants[vi];
      const float cap = caps[vi];
      Plane<float> ao, ref[3];
      Plane<float>* refP[3] = {&ref[0], &ref[1], &ref[2]};
      Lsao scalar;
      scalar.Run(gb, frame, settings, &ao, nullptr, true);
      scalar.ResolveDiffuse(litP, refP, nullptr, true, cap);
      for (int32_t w : scalar.winners()) winners += w >= 0;
      for (int k = 0; k < 3; ++k)
        for (int y = 0; y < frame.height; ++y)
          for (int x = 0; x < frame.width; ++x) {
            const float e = ref[k].at(x, y);
            ASSERT_TRUE(std::isfinite(e) && e >= 0.0f) << x << "," << y << ": " << e;
            if (cap > 0.0f && input < 3) {  // rasterized scenes (the random normals lie in the view plane)
              ASSERT_LE(e, 3.1416f * cap * 1.0001f) << x << "," << y;
            }
            if (!gb.coverage.at(x, y) || !(gb.depth.at(x, y) > 0)) {
              ASSERT_EQ(e, 0.0f);
            }
          }
      for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
        hwy::SetSupportedTargetsForTest(target);
        Plane<float> aoS, ss[3];
        Plane<float>* ssP[3] = {&ss[0], &ss[1], &ss[2]};
        Lsao simd;
        simd.Run(gb, frame, settings, &aoS);
        simd.ResolveDiffuse(litP, ssP, nullptr, false, cap);
        ASSERT_EQ(simd.winners(), scalar.winners()) << hwy::TargetName(target);
        ASSERT_EQ(simd.winnerWeights(), scalar.winnerWeights()) << hwy::TargetName(target);
        for (int k = 0; k < 3; ++k)
          for (int y = 0; y < frame.height; ++y)
            ASSERT_EQ(std::memcmp(&ss[k].at(0, y), &ref[k].at(0, y), size_t(frame.width) * sizeof(float)), 0)
                << hwy::TargetName(target) << " channel " << k << " row " << y;
      }
      hwy::SetSupportedTargetsForTest(0);
    }
  }
  EXPECT_GT(winners, 10000);  // the rasterized scenes have occluders
}

// The screen-space diffuse's hard cases: no winner is ever a sky pixel (a sky pixel is not an
// occluder), E_ss never exceeds pi times the brightest lit pixel (a thin bright object cannot
// blow up: every winner's weight is a part of its side), and from 1 cm to 10 km (the sphere on
// its plane scaled, camera, near plane and radius alike) it is finite and the same picture: the
// scaled views' E_ss under one radiance L agree with the 1 m view's to 1e-3 pi L.
TEST(LsaoDiffuse, SkyNeverOccludesAndEssIsBoundedAtEveryScale) {
  std::vector<float> unitView;
  for (double scale : {1.0, 0.01, 100.0, 10000.0}) {
    Scene s = MakeSphereOnPlane();
    for (Instance& in : s.instances) in.worldFromObject = glm::scale(dmat4(1.0), dvec3(scale)) * in.worldFromObject;
    const Camera c0 = s.cameras[0];
    Camera cam = c0;
    cam.worldFromView[3] = glm::dvec4(dvec3(c0.worldFromView[3]) * scale, 1.0);
    cam.zNear = c0.zNear * scale;
    const FrameContext frame = FrameContext::Make(cam, 96, 64);
    const GBuffer gb = Rasterize(s, frame);
    LsaoSettings settings;
    settings.diffuse = true;
    settings.radius = 2.0 * scale;
    Lsao lsao;
    Plane<float> ao;
    lsao.Run(gb, frame, settings, &ao);
    Plane<uint32_t> lit;
    lit.Allocate(96, 64);
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 96; ++x) lit.at(x, y) = scalar::EncodeRgbe(1.0f, 1.0f, 1.0f);
    Plane<float> ss[3];
    Plane<float>* ssP[3] = {&ss[0], &ss[1], &ss[2]};
    lsao.ResolveDiffuse(lit, ssP);
    int winners = 0, sky = 0;
    for (size_t i = 0; i < lsao.winners().size(); ++i) {
      const int32_t o = lsao.winners()[i];
      if (o < 0) continue;
      ++winners;
      const int fx = o % ao.rowStride(), fy = o / ao.rowStride();  // y stride + x, the float planes' stride
      ASSERT_TRUE(gb.coverage.at(fx, fy) && gb.depth.at(fx, fy) > 0.0f) << "a winner on the sky at " << fx << "," << fy;
    }
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 96; ++x) {
        sky += !gb.coverage.at(x, y);
        const float e = ss[0].at(x, y);
        ASSERT_TRUE(std::isfinite(e) && e >= 0.0f && e <= 3.1416f * 1.004f) << x << "," << y << " scale " << scale << ": " << e;
      }
    EXPECT_GT(winners, 1000) << scale;
    EXPECT_GT(sky, 100) << scale;
    if (scale == 1.0) {
      for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 96; ++x) unitView.push_back(ss[0].at(x, y));
    } else {
      double worst = 0;
      for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 96; ++x) worst = std::max(worst, double(std::abs(ss[0].at(x, y) - unitView[size_t(y * 96 + x)])));
      EXPECT_LT(worst, 1e-3 * kPi) << "scale " << scale;
    }
  }
}

}  // namespace
}  // namespace gloam
