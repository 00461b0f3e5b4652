// Lookup and Sample against a dense-grid reference built from the brute-force occupancy; the
// dilation invariant seen from the sampler; continuity, linear-field reproduction and geometry
// weights.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "lighting/gi_lookup.h"
#include "tests/lighting/gi_test_util.h"

namespace gloam {
namespace {

using test::kTestShPlanes;

// A pseudo-random point in [lo, hi).
vec3 RandomPoint(uint32_t k, vec3 lo, vec3 hi) {
  const vec3 r(float(test::Hash32(3 * k) % 65536u), float(test::Hash32(3 * k + 1) % 65536u),
               float(test::Hash32(3 * k + 2) % 65536u));
  return lo + (hi - lo) * (r / 65536.0f);
}

// The reference: dense per-level occupancy and the payload function itself (rounded to half),
// no tree, no data indices. Single cell: points outside it are missing, L0 clamps to the top grid.
struct DenseReference {
  const test::DenseOccupancy& occ;
  const test::PayloadFn& fn;

  void Payload(int level, ivec3 v, float* out) const {
    for (int p = 0; p < kTestShPlanes; ++p) out[p] = HalfToFloat(FloatToHalf(fn(p, level, v)));
  }
  int Deepest(vec3 local) const {
    for (int level = 2; level >= 0; --level)
      if (occ.Has(level, ivec3(glm::floor(local * kGiLevelInvSize[level])))) return level;
    return -1;
  }
  // gi_lookup.h "Level": one finer than Deepest where that voxel has children and a lattice
  // point of the finer level around the point exists.
  int QueryLevel(vec3 local) const {
    const int d = Deepest(local);
    if (d < 0 || d == 2) return std::max(d, 0);
    const ivec3 v(glm::floor(local * kGiLevelInvSize[d]));
    bool children = false;
    for (int c = 0; c < 64; ++c) children = children || occ.Has(d + 1, 4 * v + ivec3(c & 3, (c >> 2) & 3, c >> 4));
    if (!children) return d;
    const ivec3 j0(glm::floor(local * kGiLevelInvSize[d + 1] - 0.5f));
    for (int c = 0; c < 8; ++c)
      if (occ.Has(d + 1, j0 + ivec3(c & 1, (c >> 1) & 1, c >> 2))) return d + 1;
    return d;
  }
  // Lattice point value: payload, clamp at L0, else plain trilinear of the parent level.
  void Point(int level, ivec3 v, float* out) const {
    if (occ.Has(level, v)) return Payload(level, v, out);
    if (level == 0) return Payload(0, glm::clamp(v, ivec3(0, occ.layer0, 0), ivec3(15, occ.layer0 + occ.gy - 1, 15)), out);
    Interpolate(level - 1, (vec3(v) + 0.5f) * kGiLevelSize[level], nullptr, false, out);
  }
  // Level-L interpolation at local point x: `normalise` for a query (geometry weights when n is
  // given, divided by their sum), else the plain fill (trilinear weights as they are).
  void Interpolate(int level, vec3 x, const vec3* n, bool normalise, float* out) const {
    const vec3 u = x * kGiLevelInvSize[level] - 0.5f, fl = glm::floor(u), f = u - fl;
    float w[8], t[8], val[8][kTestShPlanes];
    for (int c = 0; c < 8; ++c) {
      const ivec3 b(c & 1, (c >> 1) & 1, c >> 2), v = ivec3(fl) + b;
      const vec3 tw = glm::mix(vec3(1.0f) - f, f, vec3(b));
      t[c] = (tw.x * tw.y) * tw.z;
      const vec3 d(b.x ? 1.0f - f.x : -f.x, b.y ? 1.0f - f.y : -f.y, b.z ? 1.0f - f.z : -f.z);  // (x_c - x) / s_L
      const float len = std::sqrt((d.x * d.x + d.y * d.y) + d.z * d.z);
      w[c] = (n && len >= kGiGeometryNear) ? t[c] * std::max(0.0f, ((n->x * d.x + n->y * d.y) + n->z * d.z) / len) : t[c];
      Point(level, v, val[c]);
    }
    if (normalise) {
      float sum = 0, tsum = 0;
      for (int c = 0; c < 8; ++c) sum += w[c], tsum += t[c];
      for (int c = 0; c < 8; ++c) w[c] = sum < 1e-4f ? t[c] * (1.0f / tsum) : w[c] * (1.0f / sum);
    }
    for (int p = 0; p < kTestShPlanes; ++p) {
      float a = 0;
      for (int c = 0; c < 8; ++c) a += w[c] * val[c][p];
      out[p] = a;
    }
  }
};

void SampleValues(const GiSample& s, float* out) {
  std::memcpy(out, s.localIrr, 12 * sizeof(float));
  std::memcpy(out + 12, s.sunTransport, 12 * test::kTestKtod * sizeof(float));
  std::memcpy(out + 12 + 12 * test::kTestKtod, s.skyTransport, 48 * sizeof(float));
}

void CompareWithDense(const std::vector<vec3>& soup, ivec3 key, vec3 lo, vec3 hi, const char* name) {
  const test::TestCell cell = test::MakeCell(soup, key, test::HashValue);
  const test::DenseOccupancy occ = test::BruteOccupancy(soup, key);
  const test::PayloadFn fn = test::HashValue;
  const DenseReference ref{occ, fn};
  const SingleCellResolver r(cell.view);
  int levels[3] = {0, 0, 0}, mismatches = 0, promoted = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const vec3 p = RandomPoint(uint32_t(k) + 77u * uint32_t(key.x), lo, hi);
    const vec3 local = p - cell.view.origin();
    // Lookup: level and the payload behind the data index.
    const GiLookup lk = Lookup(cell.view, p);
    ASSERT_EQ(lk.level, ref.Deepest(local)) << name << " " << p.x << "," << p.y << "," << p.z;
    ASSERT_GE(lk.level, 0);
    ++levels[lk.level];
    const ivec3 v(glm::floor(local * kGiLevelInvSize[lk.level]));
    int base = 0;
    for (int c = 0; c < 3; ++c) {
      const int planes = GiComponentPlanes(c, test::kTestKtod);
      for (int pl = 0; pl < planes; ++pl)
        mismatches += cell.view.ShPlane(c, pl)[lk.index] != FloatToHalf(fn(base + pl, lk.level, v));
      base += planes;
    }
    // Sample, with and without a normal, bit for bit.
    const vec3 nrm = glm::normalize(vec3(0.3f, 1.0f, -0.2f) + RandomPoint(uint32_t(k) + 9999u, vec3(-1), vec3(1)));
    for (const vec3* np : {static_cast<const vec3*>(nullptr), &nrm}) {
      float got[kTestShPlanes], want[kTestShPlanes];
      const GiSample s = Sample(r, p, np);
      const int level = ref.QueryLevel(local);
      ASSERT_EQ(s.level, level);
      promoted += np == nullptr && level > lk.level;
      SampleValues(s, got);
      ref.Interpolate(level, local, np, true, want);
      for (int pl = 0; pl < kTestShPlanes; ++pl) mismatches += std::memcmp(&got[pl], &want[pl], 4) != 0;
    }
  }
  EXPECT_EQ(mismatches, 0) << name;
  EXPECT_GT(levels[2], n / 100) << name;
  EXPECT_GT(levels[1], n / 20) << name;
  EXPECT_GT(promoted, n / 100) << name;
  std::printf("[ %s ] %d points: %d at L0, %d at L1, %d at L2 (Lookup); %d sampled one level finer\n", name, n,
              levels[0], levels[1], levels[2], promoted);
}

TEST(GiLookup, EqualsDenseGridReferenceBitForBit) {
  CompareWithDense(test::FloorScene(), ivec3(0), vec3(16, 6, 16), vec3(48, 15, 48), "floor");
  CompareWithDense(test::TiltedWallScene(), ivec3(0), vec3(57, 9, 37), vec3(70, 25, 59), "tilted wall");
  CompareWithDense(test::BorderBoxScene(), ivec3(0), vec3(123, 10, 57), vec3(128, 17, 64), "border box");
}

// Every point of a fine grid around the geometry: no L1 point of a fill is missing (deepFills)
// and no L0 point needs clamping when all cells are resident.
struct GridCount {
  long points = 0, fills = 0, deepFills = 0, clamps = 0;
};
GridCount SampleGrid(const CellResolver& r, vec3 lo, vec3 hi, float step) {
  GridCount g;
  for (float z = lo.z; z < hi.z; z += step)
    for (float y = lo.y; y < hi.y; y += step)
      for (float x = lo.x; x < hi.x; x += step) {
        GiSampleDebug d;
        Sample(r, vec3(x, y, z), nullptr, &d);
        ++g.points;
        g.fills += d.fills;
        g.deepFills += d.deepFills;
        g.clamps += d.clamps;
      }
  return g;
}

TEST(GiLookup, NoMissingLatticePointAfterDilation) {
  auto zero = [](int, int, ivec3) { return 0.0f; };
  const test::TestCell floor = test::MakeCell(test::FloorScene(), ivec3(0), zero);
  const test::TestCell wall = test::MakeCell(test::TiltedWallScene(), ivec3(0), zero);
  const test::TestCell a = test::MakeCell(test::BorderBoxScene(), ivec3(0), zero);
  const test::TestCell b = test::MakeCell(test::BorderBoxScene(), ivec3(1, 0, 0), zero);
  const CellListResolver both({&a.view, &b.view});
  struct Case {
    const char* name;
    GridCount g;
  };
  const Case cases[] = {
      {"floor corner", SampleGrid(SingleCellResolver(floor.view), {17.03f, 7.81f, 17.07f}, {25, 12.8f, 25}, 0.1f)},
      {"tilted wall", SampleGrid(SingleCellResolver(wall.view), {57.52f, 9.03f, 37.51f}, {69, 24.5f, 43}, 0.15f)},
      {"border box", SampleGrid(both, {124.53f, 11.02f, 57.51f}, {131.5f, 16.5f, 63}, 0.1f)},
  };
  for (const Case& c : cases) {
    std::printf("[ %s ] %ld grid points, %ld corner fills, %ld deep fills, %ld clamps\n", c.name, c.g.points,
                c.g.fills, c.g.deepFills, c.g.clamps);
    EXPECT_GT(c.g.fills, c.g.points / 2) << c.name;  // fills are exercised
    EXPECT_EQ(c.g.deepFills, 0) << c.name;
    EXPECT_EQ(c.g.clamps, 0) << c.name;
  }
  // With only one of the two cells resident, the fills near the border do lack L1 points: the
  // counter sees them (they are then filled from L0).
  const GridCount alone = SampleGrid(SingleCellResolver(a.view), {124.53f, 11.02f, 57.51f}, {127.99f, 16.5f, 63}, 0.1f);
  EXPECT_GT(alone.deepFills, 0);
}

TEST(GiLookup, ReproducesALinearFieldAtEveryLevel) {
  // Values in [1, 1.5): binary16 steps are 2^-10, so each stored value is within 2^-11.
  auto linear = [](int plane, int level, ivec3 v) {
    const vec3 x = (vec3(v) + 0.5f) * kGiLevelSize[level];
    const float cx = float(1 + plane % 3), cz = float(3 - plane % 3);
    return 1.0f + (cx * x.x + 2.0f * x.y + cz * x.z) / 2000.0f;
  };
  const test::TestCell cell = test::MakeCell(test::FloorScene(), ivec3(0), linear);
  const SingleCellResolver r(cell.view);
  int levels[3] = {0, 0, 0};
  float maxErr = 0;
  for (uint32_t k = 0; k < 20000; ++k) {
    const vec3 p = RandomPoint(k, vec3(12, 5, 12), vec3(52, 19, 52));
    GiSampleDebug d;
    const GiSample s = Sample(r, p, nullptr, &d);
    ++levels[s.level];
    EXPECT_EQ(d.clamps, 0);
    float v[kTestShPlanes];
    SampleValues(s, v);
    for (int pl = 0; pl < kTestShPlanes; ++pl) {
      const float cx = float(1 + pl % 3), cz = float(3 - pl % 3);
      const float want = 1.0f + (cx * p.x + 2.0f * p.y + cz * p.z) / 2000.0f;
      maxErr = std::max(maxErr, std::abs(v[pl] - want));
    }
  }
  std::printf("[ linear field ] max |error| %.3g (bound 5e-4); L0 %d, L1 %d, L2 %d\n", maxErr, levels[0], levels[1],
              levels[2]);
  EXPECT_LE(maxErr, 5e-4f);
  EXPECT_GT(levels[0], 1000);
  EXPECT_GT(levels[1], 1000);
  EXPECT_GT(levels[2], 200);
}

// Along random lines in 1 mm steps, Sample (no normal) moves at most by the trilinear gradient
// bound while the level stays the same: sqrt(3) h / s_L times the value range (20).
TEST(GiLookup, ContinuousWithinALevel) {
  const test::TestCell cell = test::MakeCell(test::TiltedWallScene(), ivec3(0), test::HashValue);
  const SingleCellResolver r(cell.view);
  const float h = 1e-3f;
  float worst[3] = {0, 0, 0};
  int levelChanges = 0, bigLevelJumps = 0;
  for (uint32_t line = 0; line < 40; ++line) {
    const vec3 start = RandomPoint(line, vec3(58, 10, 39), vec3(68, 22, 57));
    const vec3 dir = glm::normalize(RandomPoint(line + 500, vec3(-1), vec3(1)));
    GiSample prev = Sample(r, start, nullptr);
    for (int i = 1; i <= 3000; ++i) {
      const GiSample s = Sample(r, start + dir * (h * float(i)), nullptr);
      float jump = 0;
      for (int k = 0; k < 12; ++k) jump = std::max(jump, std::abs(s.localIrr[k] - prev.localIrr[k]));
      for (int k = 0; k < 48; ++k) jump = std::max(jump, std::abs(s.skyTransport[k] - prev.skyTransport[k]));
      const float bound = 1.7321f * h / kGiLevelSize[s.level] * 20.0f + 1e-4f;
      if (s.level == prev.level) {
        worst[s.level] = std::max(worst[s.level], jump / bound);
      } else {
        ++levelChanges;
        bigLevelJumps += jump > 1.7321f * h / 0.5f * 20.0f;
      }
      prev = s;
    }
  }
  std::printf("[ continuity ] worst jump / bound: L0 %.3f, L1 %.3f, L2 %.3f; %d level changes, %d above the L2 bound\n",
              worst[0], worst[1], worst[2], levelChanges, bigLevelJumps);
  for (float w : worst) EXPECT_LE(w, 1.0f);
  EXPECT_GT(levelChanges, 20);
  EXPECT_GT(bigLevelJumps, 0);  // the bound is tight enough to see the jumps where the level changes
}

// A wall at x = 40.3 (normal +x): its leaves' data points sit at x = 40.25, behind the wall for
// points in front. L2 values behind are 1000, every other value 1.
// A wall at x = 40.3 facing +x, and a field of 1000 at the 0.5 m points behind it, 1 elsewhere.
std::vector<vec3> WallSoup() {
  std::vector<vec3> soup;
  test::AddQuad(soup, {40.3f, 2, 30}, {40.3f, 18, 30}, {40.3f, 18, 50}, {40.3f, 2, 50});
  return soup;
}
float BehindTheWall(int, int level, ivec3 v) { return level == 2 && (float(v.x) + 0.5f) * 0.5f < 40.3f ? 1000.0f : 1.0f; }

TEST(GiLookup, GeometryWeightsIgnorePointsBehindTheWall) {
  const test::TestCell cell = test::MakeCell(WallSoup(), ivec3(0), BehindTheWall);
  const SingleCellResolver r(cell.view);
  const vec3 n(1, 0, 0);
  for (uint32_t k = 0; k < 2000; ++k) {
    const vec3 p = RandomPoint(k, vec3(40.31f, 5, 35), vec3(40.49f, 15, 45));
    GiSampleDebug d;
    const GiSample s = Sample(r, p, &n, &d);
    ASSERT_EQ(s.level, 2);
    float sum = 0;
    for (int c = 0; c < 8; ++c) {
      if (glm::dot(n, d.corner[c] - p) <= 0) {
        EXPECT_EQ(d.weight[c], 0.0f) << c;
      }
      sum += d.weight[c];
    }
    EXPECT_NEAR(sum, 1.0f, 1e-6f);
    EXPECT_FALSE(d.fallback);
    EXPECT_NEAR(s.localIrr[0], 1.0f, 1e-5f);
    EXPECT_NEAR(s.skyTransport[47], 1.0f, 1e-5f);
    // Without the normal the points behind leak in.
    EXPECT_GT(Sample(r, p, nullptr).localIrr[0], 100.0f);
  }
  // On the data points' plane every corner has weight 0 (behind, or at t = 0): the fallback
  // returns the plain trilinear weights.
  GiSampleDebug d;
  Sample(r, vec3(40.25f, 9.1f, 40.2f), &n, &d);
  EXPECT_TRUE(d.fallback);
  for (int c = 0; c < 8; ++c) EXPECT_EQ(d.weight[c], d.trilinear[c]);
}

// A floor meets a wall thinner than a voxel. Points on the floor (normal up) beside the wall
// see, by geometry weights alone, the data points behind the wall above the floor: the leak.
// With Clearance those corners (their distance to the wall along +x is 5 cm) are hidden, and
// exactly those; between, a corner fades out linearly over the ramp (checked against a
// hand-computed value).
TEST(GiLookup, ClearanceHidesTheCornersBehindAThinWall) {
  std::vector<vec3> soup = WallSoup();
  test::AddQuad(soup, {30, 10, 30}, {30, 10, 50}, {50, 10, 50}, {50, 10, 30});
  const test::PayloadFn field = BehindTheWall;
  const CellTree tree = BuildCellTree(soup, ivec3(0), TreeBuildSettings{});
  CellPayload pay = test::MakePayload(tree, test::kTestComponents | kGiClearance, test::kTestKtod, field);
  const std::vector<DataPoint> pts = ListDataPoints(tree);
  for (uint32_t i = 0; i < tree.numData(); ++i) {  // the analytic distances to the two planes
    const vec3 x = DataPointCentre(ivec3(0), pts[i]);
    const float s = kGiLevelSize[pts[i].level];
    float c[6] = {s, s, s, s, s, s};
    if (x.x > 40.3f) c[0] = std::min(s, x.x - 40.3f);
    if (x.x < 40.3f) c[1] = std::min(s, 40.3f - x.x);
    if (x.y > 10.0f) c[2] = std::min(s, x.y - 10.0f);
    if (x.y < 10.0f) c[3] = std::min(s, 10.0f - x.y);
    for (int p = 0; p < 6; ++p) pay.Set(kGiClearanceBit, p, i, c[p]);
  }
  const CellBuffer clear = LinearizeCell(tree, pay);
  const CellView clearView(clear);
  const test::TestCell plain = test::MakeCell(soup, ivec3(0), field);
  const SingleCellResolver withClearance(clearView), without(plain.view);
  const vec3 up(0, 1, 0);
  for (uint32_t k = 0; k < 2000; ++k) {
    const vec3 p = RandomPoint(k, vec3(40.37f, 10.0f, 35), vec3(40.49f, 10.0f, 45));
    GiSampleDebug d;
    const GiSample s = Sample(withClearance, p, &up, &d);
    ASSERT_EQ(s.level, 2);
    for (int c = 0; c < 8; ++c) {
      // Behind the wall: 5 cm to it, p at least 12 cm away (beyond the 3.125 cm ramp): hidden.
      // In front: the wall lies beyond p, the floor at p's height: fully visible.
      EXPECT_EQ(d.visibility[c], d.corner[c].x < 40.3f ? kGiClearanceFloor : 1.0f) << c;
    }
    EXPECT_FALSE(d.fallback);
    // The hidden corners keep 1/4096 of their weight: under 0.2 % of the sum here.
    float hiddenShare = 0;
    for (int c = 0; c < 8; ++c) hiddenShare += d.corner[c].x < 40.3f ? d.weight[c] : 0.0f;
    EXPECT_LT(hiddenShare, 0.002f);
    EXPECT_NEAR(s.localIrr[0], 1.0f + 999.0f * hiddenShare, 1e-3f) << p.x;
    EXPECT_GT(Sample(without, p, &up).localIrr[0], 50.0f);  // QB's weights alone leak
  }
  {
    // p.x = 40.32: 7 cm from the corners at x = 40.25, whose clearance is 5 cm: v = (0.05 +
    // 0.03125 - 0.07) / 0.03125 = 0.36 (binary16 stores 0.0499878: within 1e-3).
    GiSampleDebug d;
    Sample(withClearance, vec3(40.32f, 10.0f, 40.1f), &up, &d);
    for (int c = 0; c < 8; ++c)
      if (d.corner[c].x < 40.3f) {
        EXPECT_NEAR(d.visibility[c], 0.36f, 1e-3f) << c;
      }
  }
  // Every corner hidden (clearance 0 everywhere): each keeps 1/4096 of its weight, so the
  // normalised weights are QB's (the same point without Clearance) within rounding, never black.
  CellPayload tight = pay;
  for (uint32_t i = 0; i < tree.numData(); ++i)
    for (int p = 0; p < 6; ++p) tight.Set(kGiClearanceBit, p, i, 0.0f);
  const CellBuffer tb = LinearizeCell(tree, tight);
  const CellView tv(tb);
  for (const vec3* n : {&up, static_cast<const vec3*>(nullptr)}) {
    GiSampleDebug d, plainD;
    const vec3 p(40.6f, 10.1f, 40.1f);
    const GiSample s = Sample(SingleCellResolver(tv), p, n, &d);
    Sample(without, p, n, &plainD);
    EXPECT_FALSE(d.fallback);
    for (int c = 0; c < 8; ++c) {
      EXPECT_EQ(d.visibility[c], kGiClearanceFloor);
      EXPECT_NEAR(d.weight[c], plainD.weight[c], 1e-6f) << c;
    }
    EXPECT_GT(s.localIrr[0], 0.0f);
  }
}

TEST(GiLookup, OutsideTheCellAndTheTopGrid) {
  const test::TestCell cell = test::MakeCell(test::FloorScene(), ivec3(0), test::HashValue);
  const SingleCellResolver r(cell.view);
  EXPECT_EQ(Lookup(cell.view, vec3(-0.01f, 10, 10)).level, -1);
  EXPECT_EQ(Lookup(cell.view, vec3(10, 24.01f, 10)).level, -1);  // above the 3 layers of the top grid
  EXPECT_EQ(Lookup(cell.view, vec3(10, 23.99f, 10)).level, 0);
  EXPECT_EQ(Sample(r, vec3(130, 10, 10), nullptr).level, -1);
  GiSampleDebug d;
  const GiSample s = Sample(r, vec3(10, 60, 10), nullptr, &d);  // in the cell, above the top grid
  EXPECT_EQ(s.level, 0);
  EXPECT_EQ(d.clamps, 8);
  EXPECT_EQ(CellKeyOfLattice(2, ivec3(-1, 255, 256)), ivec3(-1, 0, 1));
  EXPECT_EQ(CellKeyOf(vec3(-0.5f, 127.9f, 128.0f)), ivec3(-1, 0, 1));
}

}  // namespace
}  // namespace gloam
