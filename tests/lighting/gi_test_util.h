// Shared by the GI tree tests: small scenes, synthetic payloads and an independent brute-force
// occupancy (all triangles x all voxels, no binning) with dense per-level grids.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include <gtest/gtest.h>

#include "lighting/gi_file.h"
#include "lighting/gi_lookup.h"
#include "lighting/half.h"
#include "lighting/tree_build.h"
#include "tests/lighting/gi_world_util.h"
#include "tests/test_support.h"

namespace gloam::test {

inline void AddQuad(std::vector<vec3>& soup, vec3 a, vec3 b, vec3 c, vec3 d) {
  for (const vec3& v : {a, b, c, a, c, d}) soup.push_back(v);  // (insert of a list trips a GCC 12 false warning)
}
// Axis-aligned box as 12 triangles.
inline void AddBox(std::vector<vec3>& soup, vec3 lo, vec3 hi) {
  const vec3 p[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                     {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  const int f[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {3, 2, 6, 7}, {0, 3, 7, 4}, {1, 2, 6, 5}};
  for (const auto& q : f) AddQuad(soup, p[q[0]], p[q[1]], p[q[2]], p[q[3]]);
}
// A 24 m x 24 m floor at y = 10.3 in cell (0, 0, 0).
inline std::vector<vec3> FloorScene() {
  std::vector<vec3> s;
  AddQuad(s, {20, 10.3f, 20}, {44, 10.3f, 20}, {44, 10.3f, 44}, {20, 10.3f, 44});
  return s;
}
// A wall tilted 30 degrees from vertical, in cell (0, 0, 0). (Scenes stay above y = 8 m so that
// every L0 point a query near them needs is inside the cell.)
inline std::vector<vec3> TiltedWallScene() {
  std::vector<vec3> s;
  AddQuad(s, {60.2f, 11.1f, 40.3f}, {60.2f, 11.1f, 55.7f}, {66.2f, 21.49f, 55.7f}, {66.2f, 21.49f, 40.3f});
  return s;
}
// A thin box straddling the border x = 128 between cells (0, 0, 0) and (1, 0, 0).
inline std::vector<vec3> BorderBoxScene() {
  std::vector<vec3> s;
  AddBox(s, {126.9f, 13.1f, 60.2f}, {129.1f, 14.3f, 60.45f});
  return s;
}

constexpr uint32_t kTestComponents = kGiLocalIrr | kGiSunTransport | kGiSkyTransport | kGiProbeVis;
constexpr int kTestKtod = 2;
constexpr int kTestShPlanes = 12 + 12 * kTestKtod + 48;

// A value per (plane, level, point) that differs almost everywhere: catches any index mix-up.
inline float HashValue(int plane, int level, ivec3 v) {
  uint32_t h = Hash32(uint32_t(plane) * 0x9E3779B1u ^ Hash32(uint32_t(level) + 7u * Hash32(uint32_t(v.x) ^
                                                                   Hash32(uint32_t(v.y) ^ Hash32(uint32_t(v.z))))));
  return float(int(h % 20001u) - 10000) / 1000.0f;
}

// Brute-force occupancy of one cell, by the rules of tree_build.h (no coarsening), as dense
// per-level grids of cell-local lattice points.
struct DenseOccupancy {
  ivec3 key{0};
  int layer0 = 0, gy = 16;
  std::vector<uint8_t> l1;        // 64^3: present L1 voxel
  std::vector<uint8_t> l2;        // 256^3: present leaf
  std::vector<uint8_t> refined;   // 64^3: subdivided (in cell)
  static int I1(ivec3 v) { return v.x + 64 * (v.y + 64 * v.z); }
  static int I2(ivec3 v) { return v.x + 256 * (v.y + 256 * v.z); }
  bool Has(int level, ivec3 v) const {
    const int n = kGiCellVoxels[level];
    if (glm::any(glm::lessThan(v, ivec3(0))) || glm::any(glm::greaterThanEqual(v, ivec3(n)))) return false;
    if (level == 0) return v.y >= layer0 && v.y < layer0 + gy;
    return level == 1 ? l1[I1(v)] != 0 : l2[I2(v)] != 0;
  }
};

inline DenseOccupancy BruteOccupancy(const std::vector<vec3>& soup, ivec3 key, double d1 = 0.25, double d2 = 0.125,
                                     int margin = 1) {
  DenseOccupancy o;
  o.key = key;
  o.l1.assign(64 * 64 * 64, 0);
  o.refined.assign(64 * 64 * 64, 0);
  o.l2.assign(size_t(256) * 256 * 256, 0);
  const dvec3 origin = dvec3(key) * 128.0;
  auto any = [&](dvec3 lo, dvec3 hi) {
    for (size_t t = 0; t + 2 < soup.size(); t += 3)
      if (TriangleOverlapsBox(dvec3(soup[t]), dvec3(soup[t + 1]), dvec3(soup[t + 2]), lo, hi)) return true;
    return false;
  };
  auto inCell = [](ivec3 v) { return glm::all(glm::greaterThanEqual(v, ivec3(0))) && glm::all(glm::lessThan(v, ivec3(64))); };
  for (int z = -1; z <= 64; ++z)
    for (int y = -1; y <= 64; ++y)
      for (int x = -1; x <= 64; ++x) {
        const dvec3 lo = origin + dvec3(x, y, z) * 2.0;
        if (!any(lo - d1, lo + 2.0 + d1)) continue;
        const ivec3 v(x, y, z);
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
              if (inCell(v + ivec3(dx, dy, dz))) o.l1[DenseOccupancy::I1(v + ivec3(dx, dy, dz))] = 1;
        if (!inCell(v)) continue;
        o.refined[DenseOccupancy::I1(v)] = 1;
        for (int s = 0; s < 64; ++s) {
          const ivec3 w = v * 4 + ivec3(s & 3, (s >> 2) & 3, s >> 4);
          const dvec3 llo = origin + dvec3(w) * 0.5;
          if (any(llo - d2, llo + 0.5 + d2)) o.l2[DenseOccupancy::I2(w)] = 1;
        }
      }
  int lo = 16, hi = -1;
  for (int i = 0; i < 64 * 64 * 64; ++i)
    if (o.l1[i]) {
      lo = std::min(lo, (i / 64 % 64) >> 2);
      hi = std::max(hi, (i / 64 % 64) >> 2);
    }
  if (hi < 0) {
    o.layer0 = 0;
    o.gy = 16;
  } else {
    o.layer0 = std::max(0, lo - margin);
    o.gy = std::min(15, hi + margin) - o.layer0 + 1;
  }
  return o;
}

// Tree + payload + buffer of one cell.
struct TestCell {
  CellTree tree;
  TreeBuildStats stats;
  CellBuffer buffer;
  CellView view;
};
inline TestCell MakeCell(const std::vector<vec3>& soup, ivec3 key, const PayloadFn& fn,
                         const TreeBuildSettings& settings = {}, uint32_t components = kTestComponents) {
  TestCell c;
  c.tree = BuildCellTree(soup, key, settings, &c.stats);
  c.buffer = LinearizeCell(c.tree, MakePayload(c.tree, components, kTestKtod, fn));
  c.view = CellView(c.buffer);
  return c;
}

// Every L1 node with leaves has all 26 L1 neighbours, looked up through the cells' resolver
// (neighbours in cells not given are skipped). Returns the number of subdivided nodes checked.
inline int CheckDilation(const std::vector<const CellView*>& cells) {
  const CellListResolver r(cells);
  int checked = 0;
  for (const CellView* c : cells) {
    std::vector<DataPoint> pts(c->numData());
    for (uint32_t i = 0; i < c->numNodes(); ++i) {  // recover each L1 node's coordinates
      const VoxelNode n = c->nodes()[i];
      if (i < uint32_t(c->topDims().x * c->topDims().y * c->topDims().z)) {
        const int t = int(i);
        pts[i] = {0, ivec3(t % 16, c->topLayer0() + t / 16 % c->topDims().y, t / (16 * c->topDims().y))};
      }
      if (IsTerminal(n)) continue;
      for (int s = 0; s < 64; ++s)
        if (HasChild(n, s)) pts[ChildIndex(n, s)] = {1, pts[i].v * 4 + ivec3(s & 3, (s >> 2) & 3, s >> 4)};
    }
    for (uint32_t i = 0; i < c->numNodes(); ++i) {
      const VoxelNode n = c->nodes()[i];
      if (!IsTerminal(n) || n.childMask == 0) continue;
      ++checked;
      const ivec3 w = pts[i].v + c->key() * 64;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if (!r.CellAt(CellKeyOfLattice(1, w + ivec3(dx, dy, dz)))) continue;
            EXPECT_GE(r.Find(1, w + ivec3(dx, dy, dz)).index, 0)
                << "L1 " << w.x + dx << "," << w.y + dy << "," << w.z + dz << " missing next to a subdivided node";
          }
    }
  }
  return checked;
}

}  // namespace gloam::test
