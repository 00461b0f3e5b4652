// Topology build: the overlap test, occupancy against an all-triangles x all-voxels brute force,
// the partial-dilation invariant across cell borders, budget coarsening and determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>

#include "core/error.h"
#include "lighting/gi_lookup.h"
#include "tests/lighting/gi_test_util.h"

namespace gloam {
namespace {

using test::BorderBoxScene;
using test::FloorScene;
using test::TiltedWallScene;

TEST(GiBuild, TriangleBoxOverlapIsExactOnTheSeparatingAxes) {
  const dvec3 lo(0), hi(1);
  // The plane x + y + z = 3 touches the corner (1, 1, 1): closed boxes overlap; at 3.01 it misses
  // although the bounds overlap (the plane axis separates).
  EXPECT_TRUE(TriangleOverlapsBox({3, 0, 0}, {0, 3, 0}, {0, 0, 3}, lo, hi));
  EXPECT_FALSE(TriangleOverlapsBox({3.01, 0, 0}, {0, 3.01, 0}, {0, 0, 3.01}, lo, hi));
  EXPECT_TRUE(TriangleOverlapsBox({2, 0, 0}, {0, 2, 0}, {0, 0, 2}, lo, hi));
  // Plane z = 0.5 crosses the box and the bounds overlap, but the hypotenuse x + y = 2.6 keeps
  // the triangle off the corner (1, 1): only an edge-cross axis separates.
  EXPECT_FALSE(TriangleOverlapsBox({0.8, 1.8, 0.5}, {1.8, 0.8, 0.5}, {1.8, 1.8, 0.5}, lo, hi));
  EXPECT_TRUE(TriangleOverlapsBox({0.5, 1.5, 0.5}, {1.5, 0.5, 0.5}, {1.8, 1.8, 0.5}, lo, hi));
  // Face touching, face separated by a hair, triangle enclosing the box's cross-section.
  EXPECT_TRUE(TriangleOverlapsBox({1, 0.2, 0.2}, {1, 0.8, 0.2}, {1, 0.5, 0.8}, lo, hi));
  EXPECT_FALSE(TriangleOverlapsBox({1.000001, 0.2, 0.2}, {1.000001, 0.8, 0.2}, {1.000001, 0.5, 0.8}, lo, hi));
  EXPECT_TRUE(TriangleOverlapsBox({-10, -10, 0.5}, {10, -10, 0.5}, {0, 10, 0.5}, lo, hi));
}

// The tree's occupancy decoded from its layout, as dense grids.
test::DenseOccupancy Decode(const CellTree& t) {
  test::DenseOccupancy o;
  o.key = t.key;
  o.layer0 = t.topLayer0;
  o.gy = t.topDims.y;
  o.l1.assign(64 * 64 * 64, 0);
  o.l2.assign(size_t(256) * 256 * 256, 0);
  for (const DataPoint& d : ListDataPoints(t)) {
    if (d.level == 1) ++o.l1[test::DenseOccupancy::I1(d.v)];
    if (d.level == 2) ++o.l2[test::DenseOccupancy::I2(d.v)];
  }
  return o;
}

void ExpectSameOccupancy(const std::vector<vec3>& soup, ivec3 key, const char* name) {
  TreeBuildStats st;
  const CellTree t = BuildCellTree(soup, key, {}, &st);
  const test::DenseOccupancy got = Decode(t), want = test::BruteOccupancy(soup, key);
  EXPECT_EQ(got.layer0, want.layer0) << name;
  EXPECT_EQ(got.gy, want.gy) << name;
  EXPECT_TRUE(got.l1 == want.l1) << name;  // also: no L1 point listed twice (counts are 0/1)
  EXPECT_TRUE(got.l2 == want.l2) << name;
  EXPECT_EQ(t.droppedSubdivisions, 0u);
  std::printf("[ %s cell (%d,%d,%d) ] top 16x%dx16, %u nodes (%u L1, %u subdivided, %u band), %u leaves, %.1f ms\n",
              name, key.x, key.y, key.z, t.topDims.y, t.numNodes(), st.presentL1, st.subdividedL1,
              st.bandSubdividedL1, t.numLeaves, st.milliseconds);
}

TEST(GiBuild, OccupancyEqualsBruteForce) {
  ExpectSameOccupancy(FloorScene(), ivec3(0), "floor");
  ExpectSameOccupancy(TiltedWallScene(), ivec3(0), "tilted wall");
  ExpectSameOccupancy(BorderBoxScene(), ivec3(0), "border box");
  ExpectSameOccupancy(BorderBoxScene(), ivec3(1, 0, 0), "border box");
}

TEST(GiBuild, DilationInvariantHoldsAcrossCellBorders) {
  auto zero = [](int, int, ivec3) { return 0.0f; };
  const test::TestCell floor = test::MakeCell(FloorScene(), ivec3(0), zero);
  const test::TestCell wall = test::MakeCell(TiltedWallScene(), ivec3(0), zero);
  const test::TestCell a = test::MakeCell(BorderBoxScene(), ivec3(0), zero);
  const test::TestCell b = test::MakeCell(BorderBoxScene(), ivec3(1, 0, 0), zero);
  // The floor [20, 44] m touches L1 x, z = 9..22 (the end voxels through the margins): 14 x 14.
  EXPECT_EQ(test::CheckDilation({&floor.view}), 14 * 14);
  EXPECT_EQ(test::CheckDilation({&wall.view}), 88);
  // The box's L1 voxels with leaves: x = 63 (cell 0) and 0 (cell 1), y = 6, 7, z = 30.
  EXPECT_EQ(test::CheckDilation({&a.view, &b.view}), 4);
  // Both cells hold the other side's ring: x = 63 of cell 0 next to x = 0 of cell 1.
  EXPECT_GE(a.view.Find(1, ivec3(63, 8, 31)), 0);
  EXPECT_GE(b.view.Find(1, ivec3(0, 8, 31)), 0);
  EXPECT_EQ(a.view.Find(1, ivec3(63, 9, 31)), -1);
}

// A 128 m floor: 4096 subdivided L1 voxels of 16 leaves each exceed the default 65,536 budget.
TEST(GiBuild, BudgetCoarseningKeepsTheBudgetAndTheInvariant) {
  std::vector<vec3> soup;
  test::AddQuad(soup, {0, 10.3f, 0}, {128, 10.3f, 0}, {128, 10.3f, 128}, {0, 10.3f, 128});
  TreeBuildStats st;
  const CellTree t = BuildCellTree(soup, ivec3(0), {}, &st);
  std::printf("[ full floor ] %u points before budget, %u after (%u nodes, %u leaves), %u refinements dropped, %.1f ms\n",
              st.pointsBeforeBudget, t.numData(), t.numNodes(), t.numLeaves, st.droppedSubdivisions, st.milliseconds);
  EXPECT_EQ(st.pointsBeforeBudget, 768u + 3 * 4096 + 16 * 4096);
  EXPECT_LE(t.numData(), kGiDefaultBudget);
  EXPECT_TRUE(t.budgetMet);
  // A drop frees its 16 leaves and at most itself and 26 ring nodes; it stops once it fits.
  const uint32_t excess = st.pointsBeforeBudget - kGiDefaultBudget;
  EXPECT_GE(t.droppedSubdivisions, excess / 43);
  EXPECT_LE(t.droppedSubdivisions, (excess + 15) / 16);
  EXPECT_GT(t.numData() + 43, kGiDefaultBudget);
  EXPECT_EQ(st.droppedLeaves, 16 * st.droppedSubdivisions);
  CellPayload pay;
  pay.Allocate(t.numData(), kGiLocalIrr, 0);
  const CellBuffer buf = LinearizeCell(t, pay);
  ASSERT_EQ(ValidateCell(buf.data(), buf.size()), "");
  const CellView v(buf);
  EXPECT_NE(v.header().flags & kGiFlagCoarsened, 0u);
  EXPECT_GT(test::CheckDilation({&v}), 3000);
}

// Leaf counts per subdivided L1 voxel (in-cell index) of a tree.
std::map<int, int> RefinedLeaves(const CellTree& t) {
  std::map<int, int> m;
  const std::vector<DataPoint> pts = ListDataPoints(t);
  for (uint32_t i = t.topCount(); i < t.numNodes(); ++i)
    if (t.nodes[i].childMask) m[test::DenseOccupancy::I1(pts[i].v)] = std::popcount(t.nodes[i].childMask);
  return m;
}

TEST(GiBuild, CoarseningDropsFewestLeavesFirst) {
  std::vector<vec3> soup = TiltedWallScene();
  test::AddBox(soup, {80.3f, 2.2f, 80.1f}, {83.1f, 4.7f, 81.3f});
  TreeBuildStats full;
  const CellTree t0 = BuildCellTree(soup, ivec3(0), {}, &full);
  TreeBuildSettings s;
  s.budget = full.pointsBeforeBudget - 300;
  const CellTree t1 = BuildCellTree(soup, ivec3(0), s);
  EXPECT_LE(t1.numData(), s.budget);
  EXPECT_GT(t1.droppedSubdivisions, 0u);
  const std::map<int, int> before = RefinedLeaves(t0), after = RefinedLeaves(t1);
  int maxDropped = -1, minKept = 1 << 30;
  for (const auto& [i, n] : before) {
    if (after.count(i))
      minKept = std::min(minKept, n);
    else
      maxDropped = std::max(maxDropped, n);
  }
  EXPECT_GE(maxDropped, 0);
  EXPECT_LE(maxDropped, minKept);
  for (const auto& [i, n] : after) EXPECT_EQ(before.at(i), n);  // kept voxels keep all their leaves
  CellPayload pay;
  pay.Allocate(t1.numData(), kGiLocalIrr, 0);
  const CellBuffer buf = LinearizeCell(t1, pay);
  const CellView v(buf);
  EXPECT_GT(test::CheckDilation({&v}), 10);

  // An unreachable budget keeps the minimum (the top grid and the band's ring) and says so.
  std::vector<vec3> floor;
  test::AddQuad(floor, {0, 10.3f, 0}, {128, 10.3f, 0}, {128, 10.3f, 128}, {0, 10.3f, 128});
  s.budget = 1000;
  const CellTree t2 = BuildCellTree(floor, ivec3(0), s);
  EXPECT_FALSE(t2.budgetMet);
  EXPECT_EQ(t2.numLeaves, 0u);
  EXPECT_EQ(t2.droppedSubdivisions, 4096u);
  // Ring of the band voxels x = -1, x = 64, z = -1, z = 64 at y = 5: the border columns of L1
  // layers 4..6 inside the cell.
  EXPECT_EQ(t2.numNodes(), 768u + 3 * (64 * 64 - 62 * 62));
}

// A busier scene: a tessellated sphere, the floor and the border box.
std::vector<vec3> BusyScene() {
  std::vector<vec3> s = FloorScene();
  const std::vector<vec3> box = BorderBoxScene();
  s.insert(s.end(), box.begin(), box.end());
  const vec3 c(70.3f, 20.1f, 64.7f);
  const float r = 9.7f;
  const int nu = 48, nv = 24;
  auto at = [&](int i, int j) {
    const float th = 3.14159265f * float(j) / nv, ph = 6.2831853f * float(i) / nu;
    return c + r * vec3(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
  };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) test::AddQuad(s, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  return s;
}

TEST(GiBuild, ByteIdenticalForAnyThreadCountAndTriangleOrder) {
  const std::vector<vec3> soup = BusyScene();
  auto bytes = [&](const std::vector<vec3>& s, int threads) {
    TreeBuildSettings st;
    st.threads = threads;
    TreeBuildStats stats;
    const CellTree t = BuildCellTree(s, ivec3(0), st, &stats);
    std::printf("[ busy scene, %d thread(s) ] %zu triangles, %u nodes, %u leaves, %.1f ms\n", threads, s.size() / 3,
                t.numNodes(), t.numLeaves, stats.milliseconds);
    const CellBuffer b = LinearizeCell(t, test::MakePayload(t, test::kTestComponents, test::kTestKtod, test::HashValue));
    return std::vector<uint8_t>(b.data(), b.data() + b.size());
  };
  const std::vector<uint8_t> one = bytes(soup, 1);
  EXPECT_EQ(bytes(soup, 3), one);
  std::vector<vec3> shuffled;  // triangles in reverse order, vertices rotated
  for (size_t t = soup.size() / 3; t-- > 0;)
    for (int k : {1, 2, 0}) shuffled.push_back(soup[3 * t + k]);
  EXPECT_EQ(bytes(shuffled, 2), one);
}

TEST(GiBuild, RejectsBadInput) {
  std::vector<vec3> soup = FloorScene();
  soup.pop_back();
  EXPECT_THROW(BuildCellTree(soup, ivec3(0)), InputError);
  soup = FloorScene();
  soup[4].y = NAN;
  try {
    BuildCellTree(soup, ivec3(0));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 4 is not finite"), std::string::npos) << e.what();
  }
  TreeBuildSettings s;
  s.delta2 = 0.5;
  EXPECT_THROW(BuildCellTree(FloorScene(), ivec3(0), s), std::invalid_argument);
}

TEST(GiBuild, EmptyCellHasTheFullTopGrid) {
  const CellTree t = BuildCellTree({}, ivec3(3, -1, 2));
  EXPECT_EQ(t.topDims, ivec3(16, 16, 16));
  EXPECT_EQ(t.numNodes(), 4096u);
  EXPECT_EQ(t.numLeaves, 0u);
}

}  // namespace
}  // namespace gloam
