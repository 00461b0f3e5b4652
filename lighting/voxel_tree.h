// The sparse 64-ary GI voxel tree of one 128 m world cell (../shared/design/technique.md §2.1):
// the 12-byte node record, the popcount rank, the index spaces and the in-memory topology the
// builder (tree_build.h) produces and the file writer (gi_file.h) linearizes.
//
// Conventions
// - World space: right-handed, +Y up, metres (core/math.h). A world cell with key k (int3) is the
//   cube [128 k, 128 (k + 1)) m on every axis, X, Y and Z alike.
// - Levels: L0 = 8 m, L1 = 2 m, L2 = 0.5 m voxels; each level splits its parent into 4x4x4.
//   A lattice point (voxel) of level L has cell-local integer coordinates v (units of the level's
//   size s_L from the cell origin); its data point sits at the voxel centre origin + (v + 0.5) s_L.
//   World lattice coordinates are v + k * (128 / s_L), exact integers across cells.
// - Top grid (L0): dense, 16 x Gy x 16 voxels covering the full X and Z extent of the cell and the
//   8 m layers [layer0, layer0 + Gy) of Y (see tree_build.h for how Gy is chosen). Node index of
//   top-grid voxel t (relative to the grid's first voxel) is t.x + Gx (t.y + Gy t.z).
// - Child slot of the child (cx, cy, cz) in [0,3]^3 of a node: cx + 4 cy + 16 cz.
// - Index spaces (one data index space per cell): explicit nodes occupy [0, numNodes) in the
//   node array and in every payload plane; implicit L2 leaves occupy [numNodes, numNodes +
//   numLeaves) in the payload planes only. Every explicit node carries its own payload.
// - Terminal bit: set on every L1 node (its children, when any, are implicit leaves), never on
//   an L0 node (its children are L1 nodes). A present L1 node with mask 0 is a childless node.
// - Breadth-first layout, children contiguous in slot order: the top grid [0, G); then the L1
//   child blocks of the L0 nodes in top-grid order; then the leaf blocks of the L1 nodes in node
//   order. A node's offset is its child block's first index; a childless node's offset is where
//   its block would start (the running count), so offsets never decrease along the array. This
//   canonical form is what the validator (gi_file.h) checks.
// Thread safety: plain values; concurrent reads are safe.
#pragma once
#include <bit>
#include <cstdint>
#include <vector>

#include "core/math.h"

namespace gloam {

using glm::ivec3;

constexpr int kGiLevels = 3;                          // L0, L1, L2
constexpr float kGiCellSize = 128.0f;                 // metres
constexpr float kGiLevelSize[kGiLevels] = {8.0f, 2.0f, 0.5f};
constexpr float kGiLevelInvSize[kGiLevels] = {0.125f, 0.5f, 2.0f};  // powers of two: exact
constexpr int kGiCellVoxels[kGiLevels] = {16, 64, 256};           // voxels a cell is wide per level
constexpr uint32_t kGiDefaultBudget = 65536;                      // data points per cell [SEED]
constexpr uint32_t kGiMaxIndex = 0x7FFFFFFFu;                     // 31-bit child block offset

#pragma pack(push, 4)
// 96 bits, as the slides draw it: a 64-bit child mask and one word holding the 31-bit child block
// offset (bits 0..30) and the terminal flag (bit 31). Packed to 4-byte alignment so an array of
// nodes has no padding; read the fields by value.
struct VoxelNode {
  uint64_t childMask;       // bit s set <=> child slot s holds a data point
  uint32_t offsetTerminal;  // bits 0..30 child block offset, bit 31 terminal
};
#pragma pack(pop)
static_assert(sizeof(VoxelNode) == 12, "a node is 96 bits");
static_assert(alignof(VoxelNode) == 4);

constexpr int ChildSlot(int cx, int cy, int cz) { return cx + 4 * cy + 16 * cz; }
// Children in slots below s: the "set bits" of the slides.
constexpr uint32_t ChildRank(uint64_t childMask, int slot) {
  return uint32_t(std::popcount(childMask & ((uint64_t(1) << slot) - 1)));
}
constexpr uint32_t ChildOffset(const VoxelNode& n) { return n.offsetTerminal & kGiMaxIndex; }
constexpr bool IsTerminal(const VoxelNode& n) { return (n.offsetTerminal >> 31) != 0; }
constexpr bool HasChild(const VoxelNode& n, int slot) { return ((n.childMask >> slot) & 1) != 0; }
// Node index (non-terminal node) or leaf data index (terminal node) of the child in `slot`;
// meaningful only when HasChild(n, slot).
constexpr uint32_t ChildIndex(const VoxelNode& n, int slot) { return ChildOffset(n) + ChildRank(n.childMask, slot); }
constexpr VoxelNode MakeNode(uint64_t childMask, uint32_t offset, bool terminal) {
  return VoxelNode{childMask, (offset & kGiMaxIndex) | (terminal ? 0x80000000u : 0u)};
}

// The topology of one cell, as built (tree_build.h) and as stored (gi_file.h).
struct CellTree {
  ivec3 key{0};                 // world cell key
  int topLayer0 = 0;            // first 8 m layer (cell-local L0 y) of the top grid
  ivec3 topDims{16, 16, 16};    // Gx, Gy, Gz; Gx = Gz = 16
  std::vector<VoxelNode> nodes; // numNodes explicit nodes, layout above
  uint32_t numLeaves = 0;
  // How it was made (recorded in the file header).
  float delta1 = 0.25f, delta2 = 0.125f;
  uint32_t budget = kGiDefaultBudget;
  uint32_t droppedSubdivisions = 0;  // L1 voxels whose L2 refinement the budget removed
  bool budgetMet = true;             // false: even full coarsening left more points than budget

  uint32_t numNodes() const { return uint32_t(nodes.size()); }
  uint32_t numData() const { return numNodes() + numLeaves; }
  uint32_t topCount() const { return uint32_t(topDims.x * topDims.y * topDims.z); }
  vec3 origin() const { return vec3(key) * kGiCellSize; }
};

// Level and cell-local lattice coordinates of a data point.
struct DataPoint {
  int level;
  ivec3 v;
};
// Every data point of the tree, indexed by data index (walks the layout; O(numData)).
std::vector<DataPoint> ListDataPoints(const CellTree& tree);

// World-space centre of a data point of the cell with key `key` (float, exact for |v| < 2^22).
inline vec3 DataPointCentre(ivec3 key, const DataPoint& d) {
  const float s = kGiLevelSize[d.level];
  return vec3(key) * kGiCellSize + (vec3(d.v) + 0.5f) * s;
}

}  // namespace gloam
