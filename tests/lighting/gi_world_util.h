// Shared by the GI tests and perf/gi_bench.cc (no GoogleTest here): synthetic payloads and the
// cells of a whole triangle soup.
#pragma once
#include <algorithm>
#include <cstdint>
#include <functional>
#include <vector>

#include "lighting/gi_file.h"
#include "lighting/tree_build.h"
#include "scene/scene.h"

namespace gloam::test {

// Payload of every data point from a function of (plane index over all SH planes, level, cell-
// local lattice point); SH planes are numbered LocalIrr 0..11, SunTransport 12.., SkyTransport
// after (of the components present).
using PayloadFn = std::function<float(int plane, int level, ivec3 v)>;
inline CellPayload MakePayload(const CellTree& tree, uint32_t components, int sunKeyframes, const PayloadFn& fn) {
  CellPayload pay;
  pay.Allocate(tree.numData(), components, sunKeyframes);
  for (int k = 0; k < pay.sunKeyframes; ++k) pay.sunTimes[k] = 6.0f + 2.0f * float(k);
  const std::vector<DataPoint> points = ListDataPoints(tree);
  int base = 0;
  for (int c = 0; c < 3; ++c) {
    if (!(components >> c & 1)) continue;
    const int planes = GiComponentPlanes(c, pay.sunKeyframes);
    for (int p = 0; p < planes; ++p)
      for (uint32_t i = 0; i < tree.numData(); ++i) pay.Set(c, p, i, fn(base + p, points[i].level, points[i].v));
    base += planes;
  }
  for (size_t i = 0; i < pay.probeVis.size(); ++i) pay.probeVis[i] = uint8_t(i * 7);
  // Clearances in [0, 1.25 s_L] from the payload function's planes 1000..1005 (so roughly a
  // third of the corners are hidden from a random point in their lattice cell).
  if (components & kGiClearance)
    for (int p = 0; p < 6; ++p)
      for (uint32_t i = 0; i < tree.numData(); ++i) {
        const float u = std::min(std::max((fn(1000 + p, points[i].level, points[i].v) + 10.0f) / 20.0f, 0.0f), 1.0f);
        pay.Set(kGiClearanceBit, p, i, 1.25f * u * kGiLevelSize[points[i].level]);
      }
  return pay;
}

// The triangles of every instance, world space, and their bounds.
inline std::vector<vec3> SceneSoup(const Scene& scene, Bounds3* bounds) {
  std::vector<vec3> soup;
  for (const Instance& inst : scene.instances) {
    const Mesh& m = scene.meshes[inst.mesh];
    for (uint32_t i : m.indices) {
      const vec3 p(inst.worldFromObject * glm::dvec4(m.px[i], m.py[i], m.pz[i], 1.0));
      soup.push_back(p);
      bounds->Extend(p);
    }
  }
  return soup;
}

// Payload from the world position of each data point's centre.
using WorldPayloadFn = std::function<float(int plane, vec3 centre)>;

// The buffers of every cell within 2.5 m of the soup's bounds (the dilation reaches 2 m + delta).
inline std::vector<CellBuffer> BuildWorldCells(const std::vector<vec3>& soup, const Bounds3& bounds,
                                               uint32_t components, int sunKeyframes, const WorldPayloadFn& fn) {
  std::vector<CellBuffer> out;
  const ivec3 lo(glm::floor((bounds.lo - 2.5f) / kGiCellSize)), hi(glm::floor((bounds.hi + 2.5f) / kGiCellSize));
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        const ivec3 key(x, y, z);
        const CellTree tree = BuildCellTree(soup, key, TreeBuildSettings{});
        auto local = [&](int plane, int level, ivec3 v) { return fn(plane, DataPointCentre(key, {level, v})); };
        out.push_back(LinearizeCell(tree, MakePayload(tree, components, sunKeyframes, local)));
      }
  return out;
}

}  // namespace gloam::test
