// Scalar point lookup and seamless interpolation of the GI voxel tree (technique.md §2.1 "Point
// lookup", §2.2). This is the reference the SIMD lookup must match lane for lane: every loop has
// a fixed count and the float operations run in the order written below (no FMA: the project
// compiles with -ffp-contract=off).
//
// Conventions
// - Positions are world space (+Y up, metres, float). Inside Sample, positions are made relative
//   to the home cell's origin first (local = p - origin, one float subtraction per axis); lattice
//   math then multiplies by 1 / s_L, a power of two, so it is exact.
// - Lookup: the deepest voxel containing p that has a data point: the top-grid voxel (L0), its
//   L1 child when present, that child's L2 leaf when present ("empty leaf: stop at the parent").
// - Level (the smoother variant of technique.md §2.2): L = Lookup's level (L0 when p is in the
//   home cell but outside its top grid's layers), made one finer when Lookup stopped at an L0 or
//   L1 voxel that has children and one of the 8 lattice points of level L + 1 around p
//   (floor(local / s_{L+1} - 0.5) + bits) exists. So the level switches where a lattice cell of
//   the finer level has no point left, not at the face of a present voxel, and the finer cell's
//   missing corners are filled from level L (below): the switch moves from a voxel face, where
//   half of the finer values are present, to where none is.
// - Sample(p, n): at level L, u = local / s_L - 0.5, i0 = floor(u), f = u - i0. Corner c (bit 0: x, bit 1:
//   y, bit 2: z) is lattice point i0 + bits(c) with data point x_c = (i0 + bits + 0.5) s_L and
//   trilinear weight t_c = (tx * ty) * tz, t_axis = bit ? f : 1 - f.
//   Geometry weight, when a normal is given, in voxels of level L (g is the cosine, so the scale
//   drops out; voxel units share f with the trilinear weights): d = (x_c - local) / s_L per axis
//   taken as bit ? 1 - f : -f, len = sqrt((dx dx + dy dy) + dz dz), g_c = len < kGiGeometryNear ?
//   1 : max(0, ((nx dx + ny dy) + nz dz) / len)  (QB's max(0, cos theta)); without a normal
//   (volumetrics, particles), g_c = 1. Clearance (below) gives v_c in [1/4096, 1] (1 without
//   it). w_c = (t_c g_c) v_c, W = their sum over c in order; when the sum of the t_c g_c (in the
//   same loop) is below 1e-4, QB's fallback: w_c = t_c v_c and W their sum. Normalised weights
//   w_c (1 / W) multiply the corner values, summed over c in order 0..7 from 0.
// - Clearance (our addition to QB's geometry weights, against leaking through walls thinner than
//   a voxel): a corner whose value comes from a data point of a cell with the Clearance component
//   (the point itself, or the point an L0 clamp takes) has its 6 distances to the first surface
//   along the axes (gi_file.h). Per axis a, in voxels of L: the point lies at dist = bit ? 1 - f
//   : f from the corner, on its + side for bit 0 and its - side for bit 1; c = the clearance
//   towards that side times 1 / s_L, and v_a = clamp(((c + r) - dist) * (1 / r), v_min, 1) with
//   the ramp r = kGiClearanceRamp (1/16 of a voxel) and the floor v_min = kGiClearanceFloor
//   (1/4096); v_c = the smallest v_a (clamps and minimum as `x < v_min ? v_min : x`, `x > 1 ?
//   1 : x`, `b < a ? b : a`). A corner is fully visible up
//   to its first surface and fades out within r beyond it, so a surface between the data
//   point and p's projection on an axis hides it, and weights stay continuous where an oblique
//   surface crosses that distance. A hidden corner keeps 1/4096 of its weight, so where every
//   corner is hidden the weights are QB's, and Clearance adds no fallback of its own. Filled
//   corners and cells without Clearance have v_c = 1. A fill applies the same test to its own
//   corners from its lattice point x_c (its f in the lattice of L - 1; gi_detail::FillWeights):
//   when some have v_j < 1 and the t_j v_j sum to W >= 1e-4, its weights are t_j v_j / W (else
//   the plain t_j). The test is exact for walls at right angles to an axis and conservative for
//   others (it can hide a corner that an object beside the axis does not hide).
// - A corner's value: its payload when the lattice point exists; else, at L >= 1, the
//   trilinear interpolation (same u, f, t formulas, the fill weights above, sum over j in
//   order) of level L - 1 at x_c;
//   at L0 (or inside an L0 fill), a missing point is clamped to the nearest point of the home
//   cell's top grid. Partial dilation guarantees that the L - 1 points of a fill exist whenever
//   every cell involved is resident, so the fill never recurses; only across a non-resident
//   neighbour (or with a single-cell resolver near a cell border) can an L1 point of an L2 fill
//   be missing, and it is then filled from L0 in turn (GiSampleDebug::deepFills counts these):
//   the depth is bounded by 2.
// - Cross-cell: lattice points are resolved through a CellResolver in world lattice coordinates
//   (exact integers). A point in a cell that is not resident counts as missing. All resident
//   cells must share the component mask and K_tod of the home cell (values of components a
//   neighbour lacks read as 0).
// - Payload values are binary16 planes converted to float exactly (half.h).
// Thread safety: Lookup and Sample only read; resolvers are immutable after construction.
#pragma once
#include <cstdint>
#include <vector>

#include "lighting/gi_file.h"

namespace gloam {

struct GiLookup {
  int level = -1;      // 0, 1, 2; -1 when p is outside the cell's top grid
  int32_t index = -1;  // data index of that voxel
};
GiLookup Lookup(const CellView& cell, vec3 p);

// p relative to the cell's origin. For a p inside the cell (CellKeyOf(p) == its key) the float
// subtraction can round up to the cell's size (p.y = -1e-6 in cell y = -1 gives 128.0): such
// coordinates are clamped to [0, kGiMaxCellLocal], the largest float below 128, so the point
// stays in its cell's last voxel.
constexpr float kGiMaxCellLocal = 127.99999237f;  // nextafter(128, 0)
vec3 CellLocal(const CellView& cell, vec3 p);

struct GiPointRef {
  const CellView* cell = nullptr;
  int32_t index = -1;  // -1: missing (no such point, or its cell is not resident)
};

// Geometry weights and Clearance work in voxels of the level (lattice units). The clearance
// ramp: 1/16 of a voxel, and its inverse (powers of two: exact).
constexpr float kGiClearanceRamp = 0.0625f;
constexpr float kGiClearanceInvRamp = 16.0f;
// A corner closer than this (in voxels) to the point has geometry weight 1.
constexpr float kGiGeometryNear = 1e-4f;
constexpr float kGiClearanceFloor = 0.000244140625f;  // 1/4096
// The 6 clearances of an existing point (gi_file.h's order), false when its cell has none.
bool PointClearance(const GiPointRef& ref, float out[6]);

// Resolves world lattice points to resident cells (the world atlas implements it later).
class CellResolver {
 public:
  virtual ~CellResolver() = default;
  // The resident cell whose 128 m cube contains p, or nullptr.
  virtual const CellView* Home(vec3 p) const = 0;
  // Lattice point w (world lattice coordinates of `level`: the voxel with centre (w + 0.5) s_L).
  virtual GiPointRef Find(int level, ivec3 w) const = 0;
};

// One resident cell: every point outside it is missing.
class SingleCellResolver final : public CellResolver {
 public:
  explicit SingleCellResolver(const CellView& cell) : cell_(cell) {}
  const CellView* Home(vec3 p) const override;
  GiPointRef Find(int level, ivec3 w) const override;

 private:
  const CellView& cell_;
};

// A few resident cells, searched linearly (tests and tools; the atlas replaces it). Throws
// std::invalid_argument when two cells share a key or disagree on components or K_tod.
class CellListResolver final : public CellResolver {
 public:
  explicit CellListResolver(std::vector<const CellView*> cells);
  const CellView* Home(vec3 p) const override;
  GiPointRef Find(int level, ivec3 w) const override;
  const CellView* CellAt(ivec3 key) const;

 private:
  std::vector<const CellView*> cells_;
};

// The cell key containing world point p, and the key of world lattice point w at `level`.
ivec3 CellKeyOf(vec3 p);
ivec3 CellKeyOfLattice(int level, ivec3 w);
// A resolver's Find from its key lookup: cellAt(key) returns the resident cell or nullptr.
template <class CellAtFn>
GiPointRef FindThrough(const CellAtFn& cellAt, int level, ivec3 w) {
  const ivec3 key = CellKeyOfLattice(level, w);
  const CellView* c = cellAt(key);
  if (!c) return {};
  const int32_t i = c->Find(level, w - key * kGiCellVoxels[level]);
  return i >= 0 ? GiPointRef{c, i} : GiPointRef{};
}

struct GiSample {
  int level = -1;  // lattice level used; -1 when p is in no resident cell (all values 0)
  uint32_t components = 0;
  int sunKeyframes = 0;
  float localIrr[12] = {};                          // plane order of gi_file.h
  float sunTransport[12 * kGiMaxSunKeyframes] = {};  // first 12 K_tod used
  float skyTransport[48] = {};
};
constexpr int kGiSampleValues = 12 + 12 * kGiMaxSunKeyframes + 48;

struct GiSampleDebug {
  vec3 corner[8] = {};     // x_c, world space
  float trilinear[8] = {}; // t_c
  float weight[8] = {};    // normalised weights used
  bool present[8] = {};    // the corner's lattice point exists
  int fills = 0;           // corners filled from level L - 1
  int deepFills = 0;       // L1 points of a fill that were missing themselves (0 when resident)
  int clamps = 0;          // L0 points clamped to the home top grid
  float visibility[8] = {};  // v_c (1 without Clearance)
  bool fallback = false;   // the t_c g_c sum < 1e-4: weights t_c v_c
};

// `normal` (unit length) or nullptr for points in the air.
GiSample Sample(const CellResolver& resolver, vec3 p, const vec3* normal, GiSampleDebug* debug = nullptr);

}  // namespace gloam
