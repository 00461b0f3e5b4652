// Topology build of one cell's GI voxel tree from static geometry (technique.md §2.1 "Build",
// §2.2 "partial dilation"). Payload values are baked elsewhere (the Embree baker); this fixes
// which data points exist and their indices (voxel_tree.h).
//
// Rules
// - Input: a world-space triangle soup (3 consecutive vertices a triangle, metres, +Y up) that
//   holds at least every triangle within 2.25 m of the cell (more is fine: the builder ignores
//   the rest). Overlap tests are exact separating-axis tests in double (TriangleOverlapsBox);
//   boxes are closed, so touching counts.
// - An L1 (2 m) voxel is *subdivided* when a triangle overlaps its box enlarged by delta1. Inside a
//   subdivided L1 voxel, an L2 (0.5 m) leaf is present when a triangle overlaps its box enlarged
//   by delta2 (a subdivided voxel may end up with no leaf: a triangle only grazed its margin).
// - Partial dilation: every subdivided L1 voxel's 26 L1 neighbours are present (childless when
//   not subdivided themselves), also across cell borders. The builder therefore evaluates the
//   subdivided test on the 2 m band outside the cell too and adds the in-cell one-ring of those
//   band voxels; the neighbour cell's builder does the same for this cell's border voxels.
// - Vertical extent of the top grid ("first level can have arbitrary dimensions"): the 8 m layers
//   holding a present L1 voxel, extended by `marginLayers` layers below and above, clamped to the
//   cell's 16 layers (a cell without present L1 voxel gets all 16). X and Z always cover the
//   cell (16 voxels). The extent is fixed before coarsening.
// - Budget: numNodes + numLeaves <= budget. When exceeded, subdivided in-cell L1 voxels lose their
//   L2 refinement one at a time, fewest leaves first (ties: lower cell-local L1 index
//   x + 64 (y + 64 z) first), until the count fits. A voxel that lost its refinement stays
//   present only if the one-ring of a remaining subdivided voxel (in the cell or in the band)
//   needs it, and its own one-ring requirement goes away, so the dilation invariant still holds.
//   Band voxels are never coarsened here (the neighbour cell decides for them; keeping their
//   ring is a superset of what it needs). Coarsening never adds points, so the neighbour's view
//   of this cell's subdivided voxels (computed uncoarsened) is a superset as well. If dropping
//   every refinement still exceeds the budget, the tree keeps that minimum and reports
//   budgetMet = false.
// - Determinism: the result is a function of the set of triangles (it is made of voxel sets, so
//   the triangle order does not matter) and is byte-identical for any thread count.
// Thread safety: BuildCellTree is reentrant; it runs on oneTBB with at most `threads` threads.
#pragma once
#include <cstdint>
#include <span>

#include "core/math.h"
#include "lighting/voxel_tree.h"

namespace gloam {

struct TreeBuildSettings {
  double delta1 = 0.25;   // L1 margin, metres
  double delta2 = 0.125;  // L2 margin, metres; at most delta1 (leaves are found from the L1 bins)
  uint32_t budget = kGiDefaultBudget;
  int marginLayers = 1;   // 8 m layers kept above and below the present L1 voxels
  int threads = 0;        // 0: oneTBB's default
};

struct TreeBuildStats {
  uint32_t trianglesUsed = 0;      // triangles overlapping the cell's enlarged band
  uint32_t subdividedL1 = 0;       // in-cell subdivided L1 voxels before coarsening
  uint32_t bandSubdividedL1 = 0;   // subdivided L1 voxels in the 2 m band outside the cell
  uint32_t presentL1 = 0;          // L1 nodes in the final tree
  uint32_t droppedSubdivisions = 0;
  uint32_t droppedLeaves = 0;
  uint32_t pointsBeforeBudget = 0; // numNodes + numLeaves before coarsening
  double milliseconds = 0;
};

// The tree of cell `key`. Throws InputError("triangle soup", ...) when the soup's size is not a
// multiple of 3 or a vertex is not finite; std::invalid_argument on bad settings.
CellTree BuildCellTree(std::span<const vec3> triangleSoup, ivec3 key, const TreeBuildSettings& settings = {},
                       TreeBuildStats* stats = nullptr);

// Exact closed triangle / axis-aligned box overlap (separating axis theorem, Akenine-Moeller's
// 13 axes), in double.
bool TriangleOverlapsBox(const dvec3& a, const dvec3& b, const dvec3& c, const dvec3& boxLo, const dvec3& boxHi);

}  // namespace gloam
