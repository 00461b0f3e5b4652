// Node packing, popcount rank and the breadth-first layout on a hand-worked tree.
#include <gtest/gtest.h>

#include <cstring>

#include "lighting/tree_build.h"
#include "lighting/voxel_tree.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

TEST(GiNode, PacksMaskOffsetAndTerminalIn12Bytes) {
  EXPECT_EQ(offsetof(VoxelNode, childMask), 0u);
  EXPECT_EQ(offsetof(VoxelNode, offsetTerminal), 8u);
  const VoxelNode n = MakeNode(0x8000000000000001ull, 0x7FFFFFFFu, true);
  uint8_t bytes[12];
  std::memcpy(bytes, &n, 12);
  const uint8_t want[12] = {0x01, 0, 0, 0, 0, 0, 0, 0x80, 0xFF, 0xFF, 0xFF, 0xFF};
  for (int i = 0; i < 12; ++i) EXPECT_EQ(bytes[i], want[i]) << i;
  EXPECT_EQ(ChildOffset(n), 0x7FFFFFFFu);
  EXPECT_TRUE(IsTerminal(n));
  const VoxelNode m = MakeNode(0, 12345, false);
  EXPECT_EQ(m.offsetTerminal, 12345u);
  EXPECT_FALSE(IsTerminal(m));
  VoxelNode arr[3];
  EXPECT_EQ(reinterpret_cast<uint8_t*>(&arr[2]) - reinterpret_cast<uint8_t*>(&arr[0]), 24);
}

TEST(GiNode, SlotRankAndIndex) {
  EXPECT_EQ(ChildSlot(0, 0, 0), 0);
  EXPECT_EQ(ChildSlot(3, 0, 0), 3);
  EXPECT_EQ(ChildSlot(0, 1, 0), 4);
  EXPECT_EQ(ChildSlot(1, 2, 3), 57);
  EXPECT_EQ(ChildSlot(3, 3, 3), 63);
  for (uint32_t k = 0; k < 200; ++k) {
    const uint64_t mask = (uint64_t(test::Hash32(k)) << 32 | test::Hash32(k + 1000)) & (k % 3 ? ~0ull : 0xF0F0ull);
    const VoxelNode n = MakeNode(mask, 1000 + k, k & 1);
    uint32_t naive = 0;
    for (int s = 0; s < 64; ++s) {
      EXPECT_EQ(ChildRank(mask, s), naive);
      EXPECT_EQ(ChildIndex(n, s), 1000 + k + naive);
      naive += (mask >> s) & 1;
    }
  }
  EXPECT_EQ(ChildRank(~0ull, 63), 63u);
  EXPECT_EQ(ChildRank(0b1011, 3), 2u);
}

// One tiny triangle near (5.1, 9.3, 70.7) with zero margins: L1 voxel (2, 4, 35) is subdivided
// with one leaf (10, 18, 141); its 27-voxel block x 1..3, y 3..5, z 34..36 is present; the top
// grid covers layers 0..2 (L1 y 3..5 are layers 0 and 1, plus one layer of margin).
TEST(GiNode, BreadthFirstLayoutOfAHandWorkedTree) {
  const std::vector<vec3> soup = {{5.10f, 9.30f, 70.70f}, {5.12f, 9.30f, 70.70f}, {5.10f, 9.32f, 70.72f}};
  TreeBuildSettings st;
  st.delta1 = 0;
  st.delta2 = 0;
  const CellTree t = BuildCellTree(soup, ivec3(0), st);
  ASSERT_EQ(t.topLayer0, 0);
  ASSERT_EQ(t.topDims, ivec3(16, 3, 16));
  const uint32_t top = 768;
  ASSERT_EQ(t.numNodes(), top + 27);
  ASSERT_EQ(t.numLeaves, 1u);
  // L0 nodes with children: (0,0,8) 6 children, (0,1,8) 12, (0,0,9) 3, (0,1,9) 6; index x + 16 (y + 3 z).
  auto maskOf = [](int ylo, int yhi, int zlo, int zhi) {  // children x 1..3 (cx 1..3)
    uint64_t m = 0;
    for (int cz = zlo; cz <= zhi; ++cz)
      for (int cy = ylo; cy <= yhi; ++cy)
        for (int cx = 1; cx <= 3; ++cx) m |= 1ull << ChildSlot(cx, cy, cz);
    return m;
  };
  struct Want {
    uint32_t index;
    uint64_t mask;
    uint32_t offset;
  };
  const Want want[4] = {{384, maskOf(3, 3, 2, 3), 768},
                        {400, maskOf(0, 1, 2, 3), 774},
                        {432, maskOf(3, 3, 0, 0), 786},
                        {448, maskOf(0, 1, 0, 0), 789}};
  uint32_t next = top;
  for (uint32_t i = 0; i < top; ++i) {
    const VoxelNode n = t.nodes[i];
    EXPECT_FALSE(IsTerminal(n)) << i;
    EXPECT_EQ(ChildOffset(n), next) << i;
    uint64_t m = 0;
    for (const Want& w : want)
      if (w.index == i) {
        m = w.mask;
        EXPECT_EQ(ChildOffset(n), w.offset);
      }
    EXPECT_EQ(n.childMask, m) << i;
    next += uint32_t(std::popcount(n.childMask));
  }
  // L1 nodes: all terminal; node 400's slot 50 (cx 2, cy 0, cz 3) is its 8th child: node 781.
  for (uint32_t i = top; i < t.numNodes(); ++i) {
    const VoxelNode n = t.nodes[i];
    EXPECT_TRUE(IsTerminal(n));
    EXPECT_EQ(ChildOffset(n), i <= 781 ? 795u : 796u) << i;
    EXPECT_EQ(n.childMask, i == 781 ? 1ull << ChildSlot(2, 2, 1) : 0ull) << i;
  }
  EXPECT_EQ(ChildIndex(t.nodes[400], 50), 781u);
  const std::vector<DataPoint> pts = ListDataPoints(t);
  EXPECT_EQ(pts[781].level, 1);
  EXPECT_EQ(pts[781].v, ivec3(2, 4, 35));
  EXPECT_EQ(pts[795].level, 2);
  EXPECT_EQ(pts[795].v, ivec3(10, 18, 141));
  EXPECT_EQ(pts[400].v, ivec3(0, 1, 8));
  const vec3 c = DataPointCentre(ivec3(0), pts[795]);
  EXPECT_EQ(c, vec3(5.25f, 9.25f, 70.75f));
}

}  // namespace
}  // namespace gloam
