// Writes small valid GI cell files (lighting/gi_file.h) as seeds for the gi_cell and gi_file
// fuzz targets: the files the bake writes hold 65,536-point trees (hundreds of KB), too large
// for mutation to be effective. Usage: gloam_fuzz_gi_seeds OUT_DIR (fuzz/make_seeds.sh).
#include <cstdio>
#include <string>

#include "core/error.h"
#include "lighting/gi_file.h"

namespace {

using namespace gloam;

// A 16 x gy x 16 top grid whose first `refined` top nodes have L1 children in slots 0 and 21,
// the first of which has leaves in slots 0, 1 and 63.
CellTree SmallTree(ivec3 key, int layer0, int gy, int refined) {
  CellTree t;
  t.key = key;
  t.topLayer0 = layer0;
  t.topDims = ivec3(16, gy, 16);
  const uint32_t top = t.topCount();
  uint32_t next = top;
  for (uint32_t i = 0; i < top; ++i) {
    const uint64_t mask = int(i) < refined ? (uint64_t(1) << 0 | uint64_t(1) << 21) : 0;
    t.nodes.push_back(MakeNode(mask, next, false));
    next += uint32_t(std::popcount(mask));
  }
  uint32_t leaf = next;  // numNodes: leaves start after every explicit node
  for (int i = 0; i < refined; ++i) {
    const uint64_t leaves = uint64_t(1) << 0 | uint64_t(1) << 1 | uint64_t(1) << 63;
    t.nodes.push_back(MakeNode(leaves, leaf, true));
    leaf += 3;
    t.nodes.push_back(MakeNode(0, leaf, true));
  }
  t.numLeaves = leaf - t.numNodes();
  return t;
}

void Write(const std::string& dir, const std::string& name, const CellTree& tree, uint32_t comps, int keyframes,
           float scale) {
  CellPayload p;
  p.Allocate(tree.numData(), comps, keyframes);
  for (int k = 0; k < p.sunKeyframes; ++k) p.sunTimes[k] = 6.0f + 3.0f * float(k);
  const uint32_t n = tree.numData();
  for (int c = 0; c < kGiComponentCount; ++c) {
    if (!(comps >> c & 1) || c == 3) continue;
    for (int q = 0; q < GiComponentPlanes(c, p.sunKeyframes); ++q)
      for (uint32_t i = 0; i < n; ++i) p.Set(c, q, i, scale * float((i * 7 + uint32_t(q) * 3) % 17) / 16.0f);
  }
  for (size_t i = 0; i < p.probeVis.size(); ++i) p.probeVis[i] = uint8_t(i * 37);
  WriteCellFile(dir + "/" + name, LinearizeCell(tree, p));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  try {
    Write(dir, "empty-top-grid.gloamgi", SmallTree(ivec3(0), 0, 1, 0), 0, 0, 1.0f);
    Write(dir, "local-irr.gloamgi", SmallTree(ivec3(-1, 0, 2), 3, 2, 2), kGiLocalIrr, 0, 1.0f);
    Write(dir, "local-clearance.gloamgi", SmallTree(ivec3(5, -2, -7), 15, 1, 3), kGiLocalIrr | kGiClearance, 0, 2.0f);
    Write(dir, "sun-2-keyframes.gloamgi", SmallTree(ivec3(0, 1, 0), 0, 1, 1), kGiSunTransport, 2, 0.5f);
    Write(dir, "all-components.gloamgi", SmallTree(ivec3(3, 0, -1), 1, 1, 2), kGiAllComponents, 3, 1.0f);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
