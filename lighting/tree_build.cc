#include "lighting/tree_build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "core/check.h"
#include "core/error.h"

namespace gloam {
namespace {

constexpr int kN1 = 64;          // L1 voxels a cell is wide
constexpr int kBand = kN1 + 2;   // with the 2 m band: L1 coordinates -1..64
constexpr int kTriChunk = 256;
// Candidate voxel ranges from bounds are widened by this (voxel units) against rounding; the
// exact test then decides.
constexpr double kRangeEps = 1e-6;   // triangles a binning task takes (fixed: the result must not depend on it)

int CellIndex(int x, int y, int z) { return x + kN1 * (y + kN1 * z); }
int BandIndex(int x, int y, int z) { return (x + 1) + kBand * ((y + 1) + kBand * (z + 1)); }
ivec3 CellCoord(int i) { return ivec3(i % kN1, (i / kN1) % kN1, i / (kN1 * kN1)); }

struct Triangle {
  dvec3 a, b, c;
};
// Triangle t of a soup, in double.
Triangle TriangleAt(std::span<const vec3> soup, uint32_t t) {
  return {dvec3(soup[3 * size_t(t)]), dvec3(soup[3 * size_t(t) + 1]), dvec3(soup[3 * size_t(t) + 2])};
}

// One projection test of the separating axis theorem: the triangle's extent along `axis` against
// the box's (half extents h, centred at the origin).
bool SeparatedAlong(const dvec3& axis, const dvec3& v0, const dvec3& v1, const dvec3& v2, const dvec3& h) {
  const double p0 = glm::dot(axis, v0), p1 = glm::dot(axis, v1), p2 = glm::dot(axis, v2);
  const double r = h.x * std::abs(axis.x) + h.y * std::abs(axis.y) + h.z * std::abs(axis.z);
  return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
}

// The leaf mask of a subdivided L1 voxel: its L2 slots whose delta2-enlarged box a triangle of
// `tris` overlaps. Each triangle tests only the slots its bounds reach that are not set yet.
uint64_t LeafMask(std::span<const vec3> soup, const uint32_t* tris, uint32_t count, const dvec3& voxelLo,
                  double delta2) {
  uint64_t mask = 0;
  for (uint32_t k = 0; k < count && mask != ~uint64_t(0); ++k) {
    const Triangle t = TriangleAt(soup, tris[k]);
    const dvec3 lo = (glm::min(t.a, glm::min(t.b, t.c)) - voxelLo - delta2) * 2.0;
    const dvec3 hi = (glm::max(t.a, glm::max(t.b, t.c)) - voxelLo + delta2) * 2.0;
    const ivec3 slo(glm::clamp(glm::ceil(lo - kRangeEps) - 1.0, dvec3(0), dvec3(3)));
    const ivec3 shi(glm::clamp(glm::floor(hi + kRangeEps), dvec3(0), dvec3(3)));
    for (int z = slo.z; z <= shi.z; ++z)
      for (int y = slo.y; y <= shi.y; ++y)
        for (int x = slo.x; x <= shi.x; ++x) {
          const int s = ChildSlot(x, y, z);
          if ((mask >> s) & 1) continue;
          const dvec3 llo = voxelLo + dvec3(x, y, z) * 0.5 - delta2;
          if (TriangleOverlapsBox(t.a, t.b, t.c, llo, llo + (0.5 + 2 * delta2))) mask |= uint64_t(1) << s;
        }
  }
  return mask;
}

template <class Fn>
void ForEachNeighbour(ivec3 v, Fn&& fn) {
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx | dy | dz) fn(v + ivec3(dx, dy, dz));
}
bool InCell(ivec3 v) { return glm::all(glm::greaterThanEqual(v, ivec3(0))) && glm::all(glm::lessThan(v, ivec3(kN1))); }

}  // namespace

bool TriangleOverlapsBox(const dvec3& a, const dvec3& b, const dvec3& c, const dvec3& boxLo, const dvec3& boxHi) {
  const dvec3 centre = (boxLo + boxHi) * 0.5;
  const dvec3 h = (boxHi - boxLo) * 0.5;
  const dvec3 v0 = a - centre, v1 = b - centre, v2 = c - centre;
  // Box face normals: the bounds.
  for (int i = 0; i < 3; ++i) {
    if (std::min({v0[i], v1[i], v2[i]}) > h[i] || std::max({v0[i], v1[i], v2[i]}) < -h[i]) return false;
  }
  // The triangle's plane.
  const dvec3 e0 = v1 - v0, e1 = v2 - v1, e2 = v0 - v2;
  const dvec3 n = glm::cross(e0, e1);
  const double d = glm::dot(n, v0);
  const double r = h.x * std::abs(n.x) + h.y * std::abs(n.y) + h.z * std::abs(n.z);
  if (std::abs(d) > r) return false;
  // The 9 cross products of box axes and triangle edges.
  const dvec3 edges[3] = {e0, e1, e2};
  for (const dvec3& e : edges) {
    if (SeparatedAlong(dvec3(0, -e.z, e.y), v0, v1, v2, h)) return false;
    if (SeparatedAlong(dvec3(e.z, 0, -e.x), v0, v1, v2, h)) return false;
    if (SeparatedAlong(dvec3(-e.y, e.x, 0), v0, v1, v2, h)) return false;
  }
  return true;
}

std::vector<DataPoint> ListDataPoints(const CellTree& tree) {
  std::vector<DataPoint> points(tree.numData());
  const ivec3 g = tree.topDims;
  for (int z = 0, t = 0; z < g.z; ++z)
    for (int y = 0; y < g.y; ++y)
      for (int x = 0; x < g.x; ++x, ++t) points[t] = {0, ivec3(x, tree.topLayer0 + y, z)};
  // Breadth-first: a node's index is below its children's, so parents are listed first.
  for (uint32_t i = 0; i < tree.numNodes(); ++i) {
    const VoxelNode n = tree.nodes[i];
    for (int s = 0; s < 64; ++s) {
      if (!HasChild(n, s)) continue;
      const DataPoint& p = points[i];
      points[ChildIndex(n, s)] = {p.level + 1, p.v * 4 + ivec3(s & 3, (s >> 2) & 3, s >> 4)};
    }
  }
  return points;
}

CellTree BuildCellTree(std::span<const vec3> triangleSoup, ivec3 key, const TreeBuildSettings& settings,
                       TreeBuildStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  if (!(settings.delta1 >= 0 && settings.delta1 <= 2 && settings.delta2 >= 0 && settings.delta2 <= 0.5))
    throw std::invalid_argument("BuildCellTree: delta1 must be in [0, 2] m and delta2 in [0, 0.5] m");
  if (settings.delta2 > settings.delta1)
    throw std::invalid_argument("BuildCellTree: delta2 must not exceed delta1 (leaves are found through L1 bins)");
  if (settings.marginLayers < 0 || settings.budget == 0 || settings.budget > kGiMaxIndex)
    throw std::invalid_argument("BuildCellTree: marginLayers >= 0 and budget in [1, 2^31) required");
  if (triangleSoup.size() % 3 != 0)
    throw InputError("triangle soup", std::to_string(triangleSoup.size()) + " vertices, not a multiple of 3");
  for (size_t i = 0; i < triangleSoup.size(); ++i)
    if (!std::isfinite(triangleSoup[i].x) || !std::isfinite(triangleSoup[i].y) || !std::isfinite(triangleSoup[i].z))
      throw InputError("triangle soup", "vertex " + std::to_string(i) + " is not finite");

  const dvec3 origin = dvec3(key) * double(kGiCellSize);
  const double d1 = settings.delta1;
  TreeBuildStats st;
  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);

  // 1. Triangles near the cell (its box with the 2 m band and delta1), in soup order.
  std::vector<uint32_t> near;
  const dvec3 nearLo = origin - (2.0 + d1), nearHi = origin + (double(kGiCellSize) + 2.0 + d1);
  if (triangleSoup.size() / 3 > kGiMaxIndex) throw InputError("triangle soup", "more than 2^31 triangles");
  for (uint32_t i = 0; i < uint32_t(triangleSoup.size() / 3); ++i) {
    const Triangle t = TriangleAt(triangleSoup, i);
    const dvec3 lo = glm::min(t.a, glm::min(t.b, t.c)), hi = glm::max(t.a, glm::max(t.b, t.c));
    if (glm::all(glm::lessThanEqual(lo, nearHi)) && glm::all(glm::greaterThanEqual(hi, nearLo))) near.push_back(i);
  }
  st.trianglesUsed = uint32_t(near.size());

  // 2. Bin triangles to the L1 voxels (cell + band) whose delta1-enlarged box they overlap: each
  //    task bins a fixed chunk of triangles; chunks are concatenated in order.
  const size_t chunks = (near.size() + kTriChunk - 1) / kTriChunk;
  std::vector<std::vector<std::pair<int, uint32_t>>> chunkPairs(chunks);  // (band index, triangle index)
  arena.execute([&] {
    tbb::parallel_for(size_t(0), chunks, [&](size_t ch) {
      auto& out = chunkPairs[ch];
      const size_t end = std::min(near.size(), (ch + 1) * kTriChunk);
      for (size_t k = ch * kTriChunk; k < end; ++k) {
        const uint32_t ti = near[k];
        const Triangle t = TriangleAt(triangleSoup, ti);
        const dvec3 lo = glm::min(t.a, glm::min(t.b, t.c)) - origin - d1;
        const dvec3 hi = glm::max(t.a, glm::max(t.b, t.c)) - origin + d1;
        // Voxel x can overlap when 2 x + 2 >= lo and 2 x <= hi. Clamped in double first: a huge
        // triangle must not overflow the int conversion.
        const ivec3 vlo(glm::clamp(glm::ceil(lo * 0.5 - kRangeEps) - 1.0, dvec3(-1), dvec3(kN1)));
        const ivec3 vhi(glm::clamp(glm::floor(hi * 0.5 + kRangeEps), dvec3(-1), dvec3(kN1)));
        for (int z = vlo.z; z <= vhi.z; ++z)
          for (int y = vlo.y; y <= vhi.y; ++y)
            for (int x = vlo.x; x <= vhi.x; ++x) {
              const dvec3 blo = origin + dvec3(x, y, z) * 2.0 - d1;
              if (TriangleOverlapsBox(t.a, t.b, t.c, blo, blo + (2.0 + 2 * d1)))
                out.emplace_back(BandIndex(x, y, z), ti);
            }
      }
    });
  });
  std::vector<uint8_t> subdivided(size_t(kBand) * kBand * kBand, 0);
  std::vector<uint32_t> binStart(size_t(kN1) * kN1 * kN1 + 1, 0);  // CSR of in-cell bins
  for (const auto& pairs : chunkPairs)
    for (const auto& [b, ti] : pairs) {
      subdivided[b] = 1;
      const ivec3 v(b % kBand - 1, (b / kBand) % kBand - 1, b / (kBand * kBand) - 1);
      if (InCell(v)) ++binStart[CellIndex(v.x, v.y, v.z) + 1];
    }
  std::partial_sum(binStart.begin(), binStart.end(), binStart.begin());
  std::vector<uint32_t> binTris(binStart.back());
  {
    std::vector<uint32_t> fill(binStart.begin(), binStart.end() - 1);
    for (const auto& pairs : chunkPairs)
      for (const auto& [b, ti] : pairs) {
        const ivec3 v(b % kBand - 1, (b / kBand) % kBand - 1, b / (kBand * kBand) - 1);
        if (InCell(v)) binTris[fill[CellIndex(v.x, v.y, v.z)]++] = ti;
      }
  }
  chunkPairs.clear();

  // 3. Leaves of the in-cell subdivided voxels.
  std::vector<int> refinedList;  // in-cell indices, ascending
  for (int i = 0; i < kN1 * kN1 * kN1; ++i)
    if (binStart[i + 1] > binStart[i]) refinedList.push_back(i);
  std::vector<uint64_t> leafMask(size_t(kN1) * kN1 * kN1, 0);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), refinedList.size(), [&](size_t k) {
      const int i = refinedList[k];
      const dvec3 lo = origin + dvec3(CellCoord(i)) * 2.0;
      leafMask[i] = LeafMask(triangleSoup, binTris.data() + binStart[i], binStart[i + 1] - binStart[i], lo, settings.delta2);
    });
  });
  st.subdividedL1 = uint32_t(refinedList.size());

  // 4. Partial dilation: how many subdivided voxels (cell or band) need each in-cell voxel.
  std::vector<uint8_t> refined(size_t(kN1) * kN1 * kN1, 0), need(size_t(kN1) * kN1 * kN1, 0);
  for (int i : refinedList) refined[i] = 1;
  for (int z = -1; z <= kN1; ++z)
    for (int y = -1; y <= kN1; ++y)
      for (int x = -1; x <= kN1; ++x) {
        if (!subdivided[BandIndex(x, y, z)]) continue;
        if (!InCell(ivec3(x, y, z))) ++st.bandSubdividedL1;
        ForEachNeighbour(ivec3(x, y, z), [&](ivec3 u) {
          if (InCell(u)) ++need[CellIndex(u.x, u.y, u.z)];
        });
      }
  uint32_t presentL1 = 0, leaves = 0;
  int layerLo = 16, layerHi = -1;
  for (int i = 0; i < kN1 * kN1 * kN1; ++i) {
    if (!refined[i] && !need[i]) continue;
    ++presentL1;
    leaves += uint32_t(std::popcount(leafMask[i]));
    layerLo = std::min(layerLo, CellCoord(i).y >> 2);
    layerHi = std::max(layerHi, CellCoord(i).y >> 2);
  }

  // 5. Vertical extent of the top grid.
  CellTree tree;
  tree.key = key;
  tree.delta1 = float(settings.delta1);
  tree.delta2 = float(settings.delta2);
  tree.budget = settings.budget;
  if (layerHi < 0) {
    layerLo = 0;
    layerHi = 15;
  } else {
    layerLo = std::max(0, layerLo - settings.marginLayers);
    layerHi = std::min(15, layerHi + settings.marginLayers);
  }
  tree.topLayer0 = layerLo;
  tree.topDims = ivec3(16, layerHi - layerLo + 1, 16);
  const uint32_t top = tree.topCount();
  st.pointsBeforeBudget = top + presentL1 + leaves;

  // 6. Budget: drop refinements, fewest leaves first.
  if (top + presentL1 + leaves > settings.budget) {
    std::vector<int> order = refinedList;
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return std::popcount(leafMask[a]) < std::popcount(leafMask[b]); });
    for (int i : order) {
      if (top + presentL1 + leaves <= settings.budget) break;
      leaves -= uint32_t(std::popcount(leafMask[i]));
      st.droppedLeaves += uint32_t(std::popcount(leafMask[i]));
      leafMask[i] = 0;
      refined[i] = 0;
      ++st.droppedSubdivisions;
      ForEachNeighbour(CellCoord(i), [&](ivec3 u) {
        if (!InCell(u)) return;
        const int j = CellIndex(u.x, u.y, u.z);
        if (--need[j] == 0 && !refined[j]) --presentL1;
      });
      if (!need[i]) --presentL1;
    }
    tree.droppedSubdivisions = st.droppedSubdivisions;
    tree.budgetMet = top + presentL1 + leaves <= settings.budget;
  }

  // 7. Breadth-first layout.
  const uint32_t numNodes = top + presentL1;
  tree.nodes.resize(top);
  std::vector<int> l1Voxels;  // in-cell index of each L1 node, in node order
  l1Voxels.reserve(presentL1);
  for (int z = 0, t = 0; z < 16; ++z)
    for (int y = layerLo; y <= layerHi; ++y)
      for (int x = 0; x < 16; ++x, ++t) {
        uint64_t mask = 0;
        const uint32_t offset = top + uint32_t(l1Voxels.size());
        for (int s = 0; s < 64; ++s) {
          const int i = CellIndex(4 * x + (s & 3), 4 * y + ((s >> 2) & 3), 4 * z + (s >> 4));
          if (refined[i] || need[i]) {
            mask |= uint64_t(1) << s;
            l1Voxels.push_back(i);
          }
        }
        tree.nodes[t] = MakeNode(mask, offset, false);
      }
  GLOAM_CHECK(l1Voxels.size() == presentL1);
  uint32_t leafRun = 0;
  for (int i : l1Voxels) {
    tree.nodes.push_back(MakeNode(leafMask[i], numNodes + leafRun, true));
    leafRun += uint32_t(std::popcount(leafMask[i]));
  }
  GLOAM_CHECK(leafRun == leaves);
  tree.numLeaves = leaves;
  st.presentL1 = presentL1;
  st.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = st;
  return tree;
}

}  // namespace gloam
