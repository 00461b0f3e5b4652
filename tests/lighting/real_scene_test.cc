// The tree build on a real scene (San Miguel, ../shared): every cell the scene touches, with
// counts and times printed; skipped when ../shared is absent.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "scene/load.h"
#include "tests/lighting/gi_test_util.h"

namespace gloam {
namespace {

TEST(GiRealScene, SanMiguelCellsMeetTheBudgetAndTheInvariant) {
  const std::string shared = test::SharedDir();
  const std::string path = shared + "/scenes/san-miguel/san-miguel.glb";
  if (shared.empty() || !std::filesystem::is_regular_file(path)) GTEST_SKIP() << "../shared not found";
  const Scene scene = LoadScene(path);
  std::vector<vec3> soup;
  Bounds3 bounds;
  for (const Instance& inst : scene.instances) {
    const Mesh& m = scene.meshes[inst.mesh];
    for (uint32_t i : m.indices) {
      const vec3 p(inst.worldFromObject * glm::dvec4(m.px[i], m.py[i], m.pz[i], 1.0));
      soup.push_back(p);
      bounds.Extend(p);
    }
  }
  const ivec3 lo = CellKeyOf(bounds.lo - 2.5f), hi = CellKeyOf(bounds.hi + 2.5f);
  std::vector<test::TestCell> cells;
  auto zero = [](int, int, ivec3) { return 0.0f; };
  const auto start = std::chrono::steady_clock::now();
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) cells.push_back(test::MakeCell(soup, ivec3(x, y, z), zero));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ San Miguel ] %zu triangles, bounds (%.1f %.1f %.1f)..(%.1f %.1f %.1f), %zu cells, %.0f ms with payload\n",
              soup.size() / 3, bounds.lo.x, bounds.lo.y, bounds.lo.z, bounds.hi.x, bounds.hi.y, bounds.hi.z,
              cells.size(), ms);
  std::vector<const CellView*> views;
  for (const test::TestCell& c : cells) {
    const TreeBuildStats& s = c.stats;
    std::printf("  cell (%d,%d,%d): top 16x%dx16, %u nodes (%u L1), %u leaves; %u before budget, %u refinements "
                "dropped; %u triangles; build %.0f ms; file %.1f MB\n",
                c.tree.key.x, c.tree.key.y, c.tree.key.z, c.tree.topDims.y, c.tree.numNodes(), s.presentL1,
                c.tree.numLeaves, s.pointsBeforeBudget, s.droppedSubdivisions, s.trianglesUsed, s.milliseconds,
                double(c.buffer.size()) / 1e6);
    EXPECT_LE(c.tree.numData(), kGiDefaultBudget);
    EXPECT_TRUE(c.tree.budgetMet);
    EXPECT_EQ(ValidateCell(c.buffer.data(), c.buffer.size()), "");
    views.push_back(&c.view);
  }
  EXPECT_GT(test::CheckDilation(views), 1000);
}

}  // namespace
}  // namespace gloam
