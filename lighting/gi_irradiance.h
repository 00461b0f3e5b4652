// Irradiance from the relit GI tree (technique.md §2.2, §2.3): the seamless interpolation of
// gi_lookup.h applied to the 12 relit values of each data point (gi_relight.h), then
//
//   E(n) = pi L00 Y00 + (2 pi / 3) (L1-1 Y1-1(n) + L10 Y10(n) + L11 Y11(n))
//
// with Y00 = 0.282095, Y1-1 = 0.488603 y, Y10 = 0.488603 z, Y11 = 0.488603 x. Per channel ch, in
// this order (float, no FMA): E = kGiE0 L[ch] + kGiE1 ((L[3 + ch] ny + L[6 + ch] nz) + L[9 + ch] nx),
// kGiE0 = pi 0.282095 and kGiE1 = (2 pi / 3) 0.488603 rounded once from double, and deringing:
// E = E > 0 ? E : 0.
//
// Two implementations that give the same bits:
// - SampleIrradiance: the scalar reference, through a CellResolver and a RelitResolver; it runs
//   gi_lookup.h's Sample code (lighting/gi_interp.h) on 12 values instead of the payload.
// - SampleIrradianceBatch / SampleShBatch: Highway (AVX3, AVX2, SSE4, scalar fallback), lanes
//   are query points, reading a GiFlatWorld (the atlas's flat tables). Per vector: the home cell
//   from a dense key table and Lookup's descent (child bit and popcount rank on the two 32-bit
//   halves of the child mask; when every lane is in the same L1 voxel of the same cell, the
//   descent to it runs once in scalar code), gi_lookup.h's "Level" rule (the finer level's 8
//   brick points checked for a data point), the lattice and weights, then the 8 corner values
//   from the level's stencil brick (gi_atlas.h "Bricks": every value a corner can take,
//   present, filled, deep-filled or clamped, precomputed at relight by the same rules), corner c
//   at a constant offset from corner 0. Lanes that share corner 0 read their corners (and, with
//   Clearance, the corners' clearances, which decide the weights) with broadcast loads, one group
//   after the other; from a vector's 9th group on, every lane's clearances are gathered once. With
//   Clearance, a corner's v_c is clamp(min over a of (side_a - dist_a / ramp)): the clamp is
//   monotonic, so clamping once after the minimum gives the bits of clamping each axis (and the
//   scalar's ((c / s + ramp) - dist) / ramp, since products by powers of two are exact).
//   No fill, no recursion, no allocation per query.
// Thread safety: read-only; call from any number of threads.
#pragma once
#include <cstddef>
#include <cstdint>

#include "lighting/gi_lookup.h"
#include "lighting/gi_relight.h"

namespace gloam {

constexpr float kGiE0 = float(3.14159265358979323846 * 0.282095);
constexpr float kGiE1 = float(2.0 * 3.14159265358979323846 / 3.0 * 0.488603);

// Relit planes of one cell: plane p (gi_relight.h order) at planes + p * planeStride.
struct GiRelitCell {
  const float* planes = nullptr;
  uint32_t planeStride = 0;
};
// Maps a resident cell (as a CellResolver returns it) to its relit planes.
class RelitResolver {
 public:
  virtual ~RelitResolver() = default;
  virtual GiRelitCell Relit(const CellView& cell) const = 0;
};

// E(n) of 12 SH values, per channel, deringed (above).
void EvalIrradiance(const float sh[12], vec3 n, float rgb[3]);

// The radiance towards the reflection direction R = 2 (n.v) n - v (unit n towards the viewer v)
// seen through the GGX lobe of perceptual roughness r, for the compose's indirect specular until
// probes and SSR take over (shade.h): the L1 radiance SH with band 1 scaled by the lobe's zonal
// factor g1 = 1 - alpha^2 / 2 (the lobe as its Phong equivalent, exponent s = 2 / alpha^2 - 2,
// whose band-1 factor is (s + 1) / (s + 2)), alpha = max(clamp(r, 0, 1)^2, 1e-3). Per channel,
// in this order (float, no FMA), deringed like E:
//   nv = (n.x v.x + n.y v.y) + n.z v.z, R_k = n_k (2 nv) - v_k,
//   L = kGiY0 L[ch] + (kGiY1 g1) ((L[3 + ch] R.y + L[6 + ch] R.z) + L[9 + ch] R.x)
constexpr float kGiY0 = 0.282095f, kGiY1 = 0.488603f;
void EvalSpecularRadiance(const float sh[12], vec3 n, vec3 v, float roughness, float rgb[3]);

struct GiIrradiance {
  int level = -1;      // lattice level used; -1 when p is in no resident cell (all 0)
  float sh[12] = {};   // interpolated relit SH (with the normal's geometry weights when given)
  float rgb[3] = {};   // E(n) with a normal; 0 without
};
// `normal` unit length, or nullptr for points in the air.
GiIrradiance SampleIrradiance(const CellResolver& resolver, const RelitResolver& relit, vec3 p, const vec3* normal,
                              GiSampleDebug* debug = nullptr);

// The flat tables the SIMD sampler gathers from; GiAtlas builds them (gi_atlas.h). Cells are
// numbered by slot 0..cells-1. All indices are int32.
struct GiFlatWorld {
  ivec3 keyLo{0}, keyDims{0};        // dense key table over keys [keyLo, keyLo + keyDims)
  const int32_t* slotOfKey = nullptr;  // (k - keyLo).x + keyDims.x ((k - keyLo).y + keyDims.y (k - keyLo).z): slot or -1
                                       // (the brick sampler reads nodeQuads below instead)
  // Per slot:
  const int32_t* nodeBase = nullptr;    // first node of the cell in nodeQuads (node units)
  const int32_t* topLayer0 = nullptr;   // the cell's first 8 m layer
  const int32_t* topDimsY = nullptr;    // Gy (Gx = Gz = 16, as the validator requires)
  const int32_t* relitBase = nullptr;   // the cell's relit plane 0 in `relit` (floats)
  const int32_t* planeStride = nullptr; // the cell's planeStride
  const float* relit = nullptr;
  // Stencil bricks (gi_atlas.h "Bricks"), what SampleIrradianceBatch / SampleShBatch read:
  const uint32_t* nodeQuads = nullptr;  // every node, 4 words: mask lo, mask hi, offsetTerminal, brick
  const int32_t* cellEntry = nullptr;   // per slot, kGiCellEntryWords words: layer0, Gy, nodeBase, L0 brick
  const int32_t* brickIds = nullptr;    // per brick point: its value id
  const float* brickValues = nullptr;   // 12 floats (relit plane order) per value id
  // 6 floats per value id, its point's sides: the clearance c (gi_file.h order) of the point's
  // level L as (c (1 / s_L) + kGiClearanceRamp) kGiClearanceInvRamp, so that gi_lookup.h's fade
  // of an axis is side - dist / ramp (both products by powers of two, exact); +inf for fills and
  // points of cells without Clearance; null when no resident cell has Clearance (no test, no
  // cost).
  const float* brickClearance = nullptr;
  int32_t numDataIds = 0;  // ids below it are data points, the rest fills
};
constexpr int kGiCellEntryWords = 4;
// Brick shapes: an L1 or L2 brick is 6 x 6 x 6 points, the L0 brick of a cell 18 x 18 x 18; point
// (a, b, c) of a brick with d points per axis is brick + a + d (b + d c).
constexpr int kGiBrickDim = 6, kGiL0BrickDim = 18;
constexpr int kGiBrickPoints = kGiBrickDim * kGiBrickDim * kGiBrickDim;
constexpr int kGiL0BrickPoints = kGiL0BrickDim * kGiL0BrickDim * kGiL0BrickDim;

// n query points (x, y, z arrays, world space) with unit normals: E RGB into outR/G/B. Any n.
void SampleIrradianceBatch(const GiFlatWorld& world, size_t n, const float* px, const float* py, const float* pz,
                           const float* nx, const float* ny, const float* nz, float* outR, float* outG, float* outB);
// The same without normals (points in the air): the 12 interpolated SH values into out[p][i].
void SampleShBatch(const GiFlatWorld& world, size_t n, const float* px, const float* py, const float* pz,
                   float* const out[12]);

}  // namespace gloam
