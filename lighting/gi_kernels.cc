// The GI kernels in Highway, compiled for every target: relighting (twin of RelightCellScalar),
// the batch irradiance sampler (twin of SampleIrradiance, lanes = query points) and RenderGi's
// row (twin of GiRowScalar). simd/simd.h's rules: only exact lane operations, no MulAdd, the
// scalar operation order. Lanes a scalar branch would skip compute anyway and are blended out;
// branches on AllFalse/AllTrue only skip work whose lanes would be blended out, so the bits of a
// lane never depend on its neighbours. Likewise the sampler's broadcast-or-gather choices
// (uniform lanes, groups of lanes sharing a corner) change only where a lane's inputs are read
// from, never its operations.
//
// Lookup per lane: int32 lanes; a node is 4 words of GiFlatWorld::nodeQuads (mask bits 0..31,
// mask bits 32..63, offsetTerminal, brick). For child slot s, with sl = s & 31 and hi = s >= 32:
//   present = ((hi ? maskHi : maskLo) >> sl) & 1
//   rank    = hi ? popcount(maskLo) + popcount(maskHi & ((1 << sl) - 1)) : popcount(maskLo & ((1 << sl) - 1))
// (Highway's PopulationCount on u32 lanes: native on AVX3_DL, bit tricks elsewhere; exact.)
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "lighting/gi_kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "lighting/gi_irradiance.h"
#include "lighting/gi_pass_kernels.h"
#include "lighting/gi_relight.h"
#include "simd/pixel-inl.h"
#include "simd/tile-inl.h"

HWY_BEFORE_NAMESPACE();
namespace gloam::gi_detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using VU = hn::Vec<DU>;
using MF = hn::Mask<DF>;
using MI = hn::Mask<DI>;

HWY_INLINE MI GeI(VI a, VI b) { return hn::Not(hn::Lt(a, b)); }
HWY_INLINE MI ToI(MF m) { return hn::RebindMask(DI(), m); }
HWY_INLINE MF ToF(MI m) { return hn::RebindMask(DF(), m); }
// Scalar std::max(0.0f, x): (0 < x) ? x : 0.
HWY_INLINE VF PosOrZero(VF x) { return hn::IfThenElse(hn::Lt(hn::Zero(DF()), x), x, hn::Zero(DF())); }

// ---------------------------------------------------------------------------------------------
// Relighting

HWY_INLINE VF LoadHalf(const uint16_t* p) {
  const hn::Rebind<hwy::float16_t, DF> dh;
  return hn::PromoteTo(DF(), hn::LoadU(dh, reinterpret_cast<const hwy::float16_t*>(p)));
}

void RelightImpl(const CellView& cell, const GiLighting& lighting, float* out) {
  const DF d;
  const GiRelightSources src = RelightSources(cell, lighting.time);
  const size_t stride = src.stride;
  const uint16_t *local = src.local, *sun0 = src.sun0, *sun1 = src.sun1, *sky = src.sky;
  const GiSunKeys keys = src.keys;
  const VF w0 = hn::Set(d, keys.w0), w1 = hn::Set(d, keys.w1);
  for (int r = 0; r < 4; ++r)
    for (int ch = 0; ch < 3; ++ch) {
      const size_t p = size_t(3 * r + ch);
      const VF sunI = hn::Set(d, lighting.sunIlluminance[ch]);
      VF skyS[4];
      for (int c = 0; c < 4; ++c) skyS[c] = hn::Set(d, lighting.skySh[3 * c + ch]);
      float* o = out + p * stride;
      for (size_t i = 0; i < stride; i += hn::Lanes(d)) {
        VF acc = hn::Zero(d);
        bool any = false;
        if (local) {
          acc = LoadHalf(local + p * stride + i);
          any = true;
        }
        if (sun0) {
          const VF a = LoadHalf(sun0 + p * stride + i);
          const VF s = keys.single ? hn::Mul(a, sunI)
                                   : hn::Mul(hn::Add(hn::Mul(a, w0), hn::Mul(LoadHalf(sun1 + p * stride + i), w1)), sunI);
          acc = any ? hn::Add(acc, s) : s;
          any = true;
        }
        if (sky) {
          VF s = hn::Zero(d);
          for (int c = 0; c < 4; ++c) {
            const VF m = hn::Mul(LoadHalf(sky + size_t(3 * (4 * r + c) + ch) * stride + i), skyS[c]);
            s = c == 0 ? m : hn::Add(s, m);
          }
          acc = any ? hn::Add(acc, s) : s;
        }
        hn::StoreU(acc, d, o + i);
      }
    }
}

// ---------------------------------------------------------------------------------------------
// Sampler (bricks: gi_atlas.h)
//
// Per vector of query points: the home cell, Lookup's descent (node words from nodeQuads: one
// broadcast load when the lanes agree on the node, else gathers), the lattice, the weights, and
// the index of corner 0 in the level's brick (corner c at + bx + d by + d^2 bz, d = 6 or 18).
// The 8 x 12 corner values: lanes that share corner 0 form a group whose corners are read with
// broadcast loads, one group after the other until every lane has its values (at most one group
// per lane; on these machines 96 gathers cost as much as a dozen groups). Each lane's arithmetic
// is the same whichever group it is in.

template <int N>
struct Vals {
  VF v[N];
};

// Per-lane table[L] of a 3-entry level table (kGiLevelSize, kGiLevelInvSize).
HWY_INLINE VF PerLevel(VI L, const float* table) {
  const DF d;
  const DI di;
  return hn::IfThenElse(ToF(hn::Eq(L, hn::Zero(di))), hn::Set(d, table[0]),
                        hn::IfThenElse(ToF(hn::Eq(L, hn::Set(di, 1))), hn::Set(d, table[1]), hn::Set(d, table[2])));
}

// Whether the lanes of `active` (at least one) all hold the same v; *value = the smallest.
HWY_INLINE bool Uniform(VI v, MI active, int32_t* value) {
  const DI di;
  const int32_t mn = hn::GetLane(hn::MinOfLanes(di, hn::IfThenElse(active, v, hn::Set(di, INT32_MAX))));
  const int32_t mx = hn::GetLane(hn::MaxOfLanes(di, hn::IfThenElse(active, v, hn::Set(di, INT32_MIN))));
  *value = mn;
  return mn == mx;
}

// table[idx + j] for j < W, per lane: broadcasts when the active lanes agree, else gathers (idx
// must be a valid index in every lane).
template <int W>
HWY_INLINE void LoadRow(const int32_t* table, VI idx, MI active, VI* out) {
  const DI di;
  int32_t u;
  if (Uniform(idx, active, &u)) {
    for (int j = 0; j < W; ++j) out[j] = hn::Set(di, table[u + j]);
  } else {
    for (int j = 0; j < W; ++j) out[j] = hn::GatherIndex(di, table + j, idx);
  }
}

struct Quad {
  VU lo, hi, ot;
  VI brick;
};
HWY_INLINE Quad NodeQuad(const GiFlatWorld& w, VI node, MI active) {
  const DU du;
  VI q[4];
  LoadRow<4>(reinterpret_cast<const int32_t*>(w.nodeQuads), hn::ShiftLeft<2>(hn::IfThenElseZero(active, node)), active, q);
  return {hn::BitCast(du, q[0]), hn::BitCast(du, q[1]), hn::BitCast(du, q[2]), q[3]};
}
// Child slot s (0..63) of a node: whether it is present, and ChildIndex.
HWY_INLINE void Child(const Quad& n, VI s, MI* present, VI* index) {
  const DU du;
  const DI di;
  const VU su = hn::BitCast(du, s);
  const VU sl = hn::And(su, hn::Set(du, 31u));
  const hn::Mask<DU> hi = hn::Not(hn::Lt(su, hn::Set(du, 32u)));
  const VU word = hn::IfThenElse(hi, n.hi, n.lo);
  const VU bit = hn::And(hn::Shr(word, sl), hn::Set(du, 1u));
  const VU below = hn::Sub(hn::Shl(hn::Set(du, 1u), sl), hn::Set(du, 1u));
  const VU rank = hn::IfThenElse(hi, hn::Add(hn::PopulationCount(n.lo), hn::PopulationCount(hn::And(n.hi, below))),
                                 hn::PopulationCount(hn::And(n.lo, below)));
  *present = hn::RebindMask(di, hn::Eq(bit, hn::Set(du, 1u)));
  *index = hn::BitCast(di, hn::Add(hn::And(n.ot, hn::Set(du, kGiMaxIndex)), rank));
}
HWY_INLINE VI SlotIndex(VI cx, VI cy, VI cz) {
  return hn::Add(hn::Add(cx, hn::ShiftLeft<2>(cy)), hn::ShiftLeft<4>(cz));
}

// Slot of the cell containing each point (-1 where none is resident).
HWY_INLINE VI HomeSlot(const GiFlatWorld& w, VI kx, VI ky, VI kz) {
  const DI di;
  const VI rx = hn::Sub(kx, hn::Set(di, w.keyLo.x)), ry = hn::Sub(ky, hn::Set(di, w.keyLo.y)),
           rz = hn::Sub(kz, hn::Set(di, w.keyLo.z));
  const VI zero = hn::Zero(di);
  const MI in = hn::And(hn::And(hn::And(GeI(rx, zero), hn::Lt(rx, hn::Set(di, w.keyDims.x))),
                                hn::And(GeI(ry, zero), hn::Lt(ry, hn::Set(di, w.keyDims.y)))),
                        hn::And(GeI(rz, zero), hn::Lt(rz, hn::Set(di, w.keyDims.z))));
  VI t = hn::Add(rx, hn::Mul(hn::Set(di, w.keyDims.x), hn::Add(ry, hn::Mul(hn::Set(di, w.keyDims.y), rz))));
  t = hn::IfThenElseZero(in, t);
  VI slot;
  LoadRow<1>(w.slotOfKey, t, hn::MaskFromVec(hn::Set(di, -1)), &slot);
  return hn::IfThenElse(in, slot, hn::Set(di, -1));
}

// Where a vector of query points reads its corners.
struct Stencil {
  MI ok;          // the point has a home cell
  VF lx, ly, lz;  // home-local position (0 where !ok)
  VI level;
  VI ix, iy, iz;  // i0
  VF fx, fy, fz;
  VI corner0;     // brick point of corner 0 (a safe point where !ok)
  VI big;         // 1: an L0 brick (d = 18), 0: d = 6
};

// u = local (1 / s_L) - 0.5 per axis: i0 = floor(u) and f = u - i0 into st.
HWY_INLINE void LatticeCell(Stencil& st, VF inv) {
  const DF d;
  const DI di;
  const VF half = hn::Set(d, 0.5f);
  const VF u[3] = {hn::Sub(hn::Mul(st.lx, inv), half), hn::Sub(hn::Mul(st.ly, inv), half), hn::Sub(hn::Mul(st.lz, inv), half)};
  VI* i0[3] = {&st.ix, &st.iy, &st.iz};
  VF* f[3] = {&st.fx, &st.fy, &st.fz};
  for (int a = 0; a < 3; ++a) {
    const VF fl = hn::Floor(u[a]);
    *i0[a] = hn::ConvertTo(di, fl);
    *f[a] = hn::Sub(u[a], fl);
  }
}

// The lattice of level L at the home-local point (st.lx, ly, lz) and corner 0's brick point, for
// the voxel v of level L containing the point (any v at L0).
HWY_INLINE Stencil Lattice(Stencil st, VI level, VI brick, VI vx, VI vy, VI vz) {
  const DI di;
  st.level = level;
  LatticeCell(st, PerLevel(level, kGiLevelInvSize));
  // Brick origin: 4 (v >> 2) - 1 at L1 and L2, -1 at L0.
  const MI l0 = hn::Eq(level, hn::Zero(di));
  const VI notThree = hn::Set(di, ~3), minusOne = hn::Set(di, -1);
  const VI ox = hn::IfThenElse(l0, minusOne, hn::Sub(hn::And(vx, notThree), hn::Set(di, 1)));
  const VI oy = hn::IfThenElse(l0, minusOne, hn::Sub(hn::And(vy, notThree), hn::Set(di, 1)));
  const VI oz = hn::IfThenElse(l0, minusOne, hn::Sub(hn::And(vz, notThree), hn::Set(di, 1)));
  const VI dim = hn::IfThenElse(l0, hn::Set(di, kGiL0BrickDim), hn::Set(di, kGiBrickDim));
  st.big = hn::IfThenElseZero(l0, hn::Set(di, 1));
  const VI rel = hn::Add(hn::Sub(st.ix, ox),
                         hn::Mul(dim, hn::Add(hn::Sub(st.iy, oy), hn::Mul(dim, hn::Sub(st.iz, oz)))));
  st.corner0 = hn::IfThenElseZero(st.ok, hn::Add(brick, rel));
  return st;
}

// Lattice for lanes that all have a home cell and share the level, its brick and the brick's
// origin o (lattice points of the level): Lattice's values with scalar level constants (the
// integer sum regrouped: exact).
HWY_INLINE Stencil LatticeAt(Stencil st, int level, int32_t brick, ivec3 o) {
  const DF d;
  const DI di;
  st.level = hn::Set(di, level);
  LatticeCell(st, hn::Set(d, kGiLevelInvSize[level]));
  const int dim = level == 0 ? kGiL0BrickDim : kGiBrickDim;
  st.big = hn::Set(di, level == 0 ? 1 : 0);
  const VI vdim = hn::Set(di, dim);
  const VI rel = hn::Add(st.ix, hn::Mul(vdim, hn::Add(st.iy, hn::Mul(vdim, st.iz))));
  st.corner0 = hn::Add(rel, hn::Set(di, brick - (o.x + dim * (o.y + dim * o.z))));
  return st;
}

// gi_lookup.h "Level": the lanes of `cand` one of whose 8 lattice points of level `finer` (its
// voxel coordinates v, its brick) exists: a brick point's id below numDataIds is a data point
// (fills come after; L1 and L2 points are never clamps).
HWY_INLINE MI FinerHasPoint(const GiFlatWorld& w, Stencil st, MI cand, VI finer, VI brick, VI vx, VI vy, VI vz) {
  const DI di;
  st.ok = cand;
  const Stencil f = Lattice(st, finer, brick, vx, vy, vz);  // corner0 = 0 (a safe point) off cand
  MI any = hn::MaskFromVec(hn::Zero(di));
  int32_t c0;
  const bool uniform = Uniform(f.corner0, cand, &c0);  // then broadcasts, else gathers
  for (int c = 0; c < 8; ++c) {
    const int off = (c & 1) + kGiBrickDim * (((c >> 1) & 1) + kGiBrickDim * (c >> 2));
    const VI id = uniform ? hn::Set(di, w.brickIds[c0 + off]) : hn::GatherIndex(di, w.brickIds, hn::Add(f.corner0, hn::Set(di, off)));
    any = hn::Or(any, hn::Lt(id, hn::Set(di, w.numDataIds)));
  }
  return hn::And(cand, any);
}

// Twin of Lookup(home, p) then max(level, 0) made finer by gi_lookup.h "Level", plus the brick.
// When every lane is in the same L1 voxel of the same cell (the usual case for coherent points),
// the descent down to that voxel runs once in scalar code; only the L2 slot differs per lane.
HWY_INLINE Stencil Locate(const GiFlatWorld& w, VF px, VF py, VF pz) {
  const DF d;
  const DI di;
  Stencil st;
  const VF invCell = hn::Set(d, 1.0f / kGiCellSize);
  const VF fkx = hn::Floor(hn::Mul(px, invCell)), fky = hn::Floor(hn::Mul(py, invCell)), fkz = hn::Floor(hn::Mul(pz, invCell));
  const VI kx = hn::ConvertTo(di, fkx), ky = hn::ConvertTo(di, fky), kz = hn::ConvertTo(di, fkz);
  const VF cell = hn::Set(d, kGiCellSize);
  // CellLocal's clamp: the home cell comes from floor(p / 128), so the subtraction's rounding
  // is the only way out of [0, 128) (p.y = -1e-6 gives 128 in cell y = -1).
  const VF maxLocal = hn::Set(d, kGiMaxCellLocal), zeroF = hn::Zero(d);
  auto local = [&](VF p, VF fk) { return hn::Min(hn::Max(hn::Sub(p, hn::Mul(fk, cell)), zeroF), maxLocal); };
  const VF rawX = local(px, fkx), rawY = local(py, fky), rawZ = local(pz, fkz);
  const VF inv1 = hn::Set(d, kGiLevelInvSize[1]), inv2 = hn::Set(d, kGiLevelInvSize[2]);
  const VI three = hn::Set(di, 3);
  VI level, brick, vx, vy, vz;
  {
    const VI ux = hn::ConvertTo(di, hn::Floor(hn::Mul(rawX, inv1))), uy = hn::ConvertTo(di, hn::Floor(hn::Mul(rawY, inv1))),
             uz = hn::ConvertTo(di, hn::Floor(hn::Mul(rawZ, inv1)));
    const int32_t k0x = hn::GetLane(kx), k0y = hn::GetLane(ky), k0z = hn::GetLane(kz);
    const int32_t u0x = hn::GetLane(ux), u0y = hn::GetLane(uy), u0z = hn::GetLane(uz);
    const MI same = hn::And(hn::And(hn::And(hn::Eq(kx, hn::Set(di, k0x)), hn::Eq(ky, hn::Set(di, k0y))),
                                    hn::And(hn::Eq(kz, hn::Set(di, k0z)), hn::Eq(ux, hn::Set(di, u0x)))),
                            hn::And(hn::Eq(uy, hn::Set(di, u0y)), hn::Eq(uz, hn::Set(di, u0z))));
    if (hn::AllTrue(di, same)) {
      const ivec3 r = ivec3(k0x, k0y, k0z) - w.keyLo;
      int32_t slot = -1;
      if (r.x >= 0 && r.y >= 0 && r.z >= 0 && r.x < w.keyDims.x && r.y < w.keyDims.y && r.z < w.keyDims.z)
        slot = w.slotOfKey[r.x + w.keyDims.x * (r.y + w.keyDims.y * r.z)];
      const bool ok = slot >= 0;
      st.ok = ok ? hn::MaskFromVec(hn::Set(di, -1)) : hn::MaskFromVec(hn::Zero(di));
      const int32_t* e = w.cellEntry + (ok ? slot : 0) * kGiCellEntryWords;  // layer0, Gy, nodeBase, L0 brick
      st.lx = ok ? rawX : hn::Zero(d);
      st.ly = ok ? rawY : hn::Zero(d);
      st.lz = ok ? rawZ : hn::Zero(d);
      level = hn::Zero(di);
      brick = hn::Set(di, e[3]);
      vx = hn::Zero(di), vy = hn::Zero(di), vz = hn::Zero(di);
      const bool inTop = ok && u0x >= 0 && u0x < 64 && u0z >= 0 && u0z < 64 && u0y >= 4 * e[0] && u0y < 4 * (e[0] + e[1]);
      if (inTop) {
        const int32_t top = (u0x >> 2) + 16 * (((u0y >> 2) - e[0]) + e[1] * (u0z >> 2));
        const uint32_t* q0 = w.nodeQuads + size_t(e[2] + top) * 4;
        const VoxelNode n0 = MakeNode(uint64_t(q0[0]) | (uint64_t(q0[1]) << 32), q0[2] & kGiMaxIndex, false);
        const int s1 = ChildSlot(u0x & 3, u0y & 3, u0z & 3);
        if (HasChild(n0, s1)) {
          const uint32_t* q1 = w.nodeQuads + size_t(e[2] + int32_t(ChildIndex(n0, s1))) * 4;
          const DU du;
          const Quad qv{hn::Set(du, q1[0]), hn::Set(du, q1[1]), hn::Set(du, q1[2]), hn::Set(di, int32_t(q1[3]))};
          const VI v2x = hn::ConvertTo(di, hn::Floor(hn::Mul(rawX, inv2))), v2y = hn::ConvertTo(di, hn::Floor(hn::Mul(rawY, inv2))),
                   v2z = hn::ConvertTo(di, hn::Floor(hn::Mul(rawZ, inv2)));
          MI present2;
          VI leaf;
          Child(qv, SlotIndex(hn::And(v2x, three), hn::And(v2y, three), hn::And(v2z, three)), &present2, &leaf);
          level = hn::IfThenElse(present2, hn::Set(di, 2), hn::Set(di, 1));
          brick = hn::IfThenElse(present2, qv.brick, hn::Set(di, int32_t(q0[3])));
          vx = hn::IfThenElse(present2, v2x, ux);
          vy = hn::IfThenElse(present2, v2y, uy);
          vz = hn::IfThenElse(present2, v2z, uz);
          // Usual: every lane in a leaf (brick origin 4 (v2 >> 2) - 1 = 4 u0 - 1).
          if (hn::AllTrue(di, present2)) return LatticeAt(st, 2, int32_t(q1[3]), 4 * ivec3(u0x, u0y, u0z) - 1);
          if ((q1[0] | q1[1]) != 0) {  // an L1 node with leaves
            const MI up = FinerHasPoint(w, st, hn::Not(present2), hn::Set(di, 2), qv.brick, v2x, v2y, v2z);
            level = hn::IfThenElse(up, hn::Set(di, 2), level);
            brick = hn::IfThenElse(up, qv.brick, brick);
            vx = hn::IfThenElse(up, v2x, vx);
            vy = hn::IfThenElse(up, v2y, vy);
            vz = hn::IfThenElse(up, v2z, vz);
          }
        } else if (n0.childMask != 0) {  // an empty L1 slot of a top node with children
          const VI b1 = hn::Set(di, int32_t(q0[3]));
          const MI up = FinerHasPoint(w, st, st.ok, hn::Set(di, 1), b1, ux, uy, uz);
          if (hn::AllFalse(di, up)) return LatticeAt(st, 0, e[3], ivec3(-1));
          level = hn::IfThenElseZero(up, hn::Set(di, 1));
          brick = hn::IfThenElse(up, b1, brick);
          vx = hn::IfThenElse(up, ux, vx);
          vy = hn::IfThenElse(up, uy, vy);
          vz = hn::IfThenElse(up, uz, vz);
        } else {
          return LatticeAt(st, 0, e[3], ivec3(-1));
        }
      } else if (ok) {
        return LatticeAt(st, 0, e[3], ivec3(-1));
      }
      return Lattice(st, level, brick, vx, vy, vz);
    }
  }
  const VI slot = HomeSlot(w, kx, ky, kz);
  st.ok = GeI(slot, hn::Zero(di));
  VI e[kGiCellEntryWords];  // layer0, Gy, nodeBase, L0 brick
  LoadRow<kGiCellEntryWords>(w.cellEntry, hn::Mul(hn::IfThenElseZero(st.ok, slot), hn::Set(di, kGiCellEntryWords)), st.ok, e);
  const MF okF = ToF(st.ok);
  st.lx = hn::IfThenElseZero(okF, rawX);
  st.ly = hn::IfThenElseZero(okF, rawY);
  st.lz = hn::IfThenElseZero(okF, rawZ);
  const VF lx = st.lx, ly = st.ly, lz = st.lz;
  // Descent.
  const VF zero = hn::Zero(d);
  const VF y0 = hn::Mul(hn::ConvertTo(d, e[0]), hn::Set(d, kGiLevelSize[0]));
  const VF y1 = hn::Add(y0, hn::Mul(hn::ConvertTo(d, e[1]), hn::Set(d, kGiLevelSize[0])));
  const MF inTop = hn::And(hn::And(hn::And(hn::Ge(lx, zero), hn::Lt(lx, cell)), hn::And(hn::Ge(lz, zero), hn::Lt(lz, cell))),
                           hn::And(hn::Ge(ly, y0), hn::Lt(ly, y1)));
  const MI going0 = hn::And(st.ok, ToI(inTop));
  const MF g0F = ToF(going0);
  const VF sx = hn::IfThenElseZero(g0F, lx), sy = hn::IfThenElse(g0F, ly, y0), sz = hn::IfThenElseZero(g0F, lz);
  const VI v1x = hn::ConvertTo(di, hn::Floor(hn::Mul(sx, inv1))), v1y = hn::ConvertTo(di, hn::Floor(hn::Mul(sy, inv1))),
           v1z = hn::ConvertTo(di, hn::Floor(hn::Mul(sz, inv1)));
  const VI v2x = hn::ConvertTo(di, hn::Floor(hn::Mul(sx, inv2))), v2y = hn::ConvertTo(di, hn::Floor(hn::Mul(sy, inv2))),
           v2z = hn::ConvertTo(di, hn::Floor(hn::Mul(sz, inv2)));
  // Top voxel = v1 >> 2 (floor(x / 8) = floor(floor(x / 2) / 4) for x >= 0).
  const VI top = hn::Add(hn::ShiftRight<2>(v1x),
                         hn::ShiftLeft<4>(hn::Add(hn::Sub(hn::ShiftRight<2>(v1y), e[0]), hn::Mul(e[1], hn::ShiftRight<2>(v1z)))));
  const Quad q0 = NodeQuad(w, hn::Add(e[2], top), going0);
  MI present1;
  VI n1;
  Child(q0, SlotIndex(hn::And(v1x, three), hn::And(v1y, three), hn::And(v1z, three)), &present1, &n1);
  const MI going1 = hn::And(going0, present1);
  level = hn::IfThenElse(going1, hn::Set(di, 1), hn::Zero(di));
  brick = hn::IfThenElse(going1, q0.brick, e[3]);
  vx = v1x, vy = v1y, vz = v1z;
  // Lanes that may go one level finer (gi_lookup.h "Level"): stopped at a top node with
  // children, or at an L1 node with leaves.
  const VI zeroI = hn::Zero(di);
  const MI cand0 = hn::And(hn::AndNot(present1, going0), hn::Not(hn::Eq(q0.brick, zeroI)));
  MI cand1 = hn::MaskFromVec(zeroI);
  VI brick2 = zeroI;
  if (!hn::AllFalse(di, going1)) {
    const Quad q1 = NodeQuad(w, hn::Add(e[2], n1), going1);
    MI present2;
    VI leaf;
    Child(q1, SlotIndex(hn::And(v2x, three), hn::And(v2y, three), hn::And(v2z, three)), &present2, &leaf);
    const MI going2 = hn::And(going1, present2);  // L1 nodes are terminal: L2 is the last level
    level = hn::IfThenElse(going2, hn::Set(di, 2), level);
    brick = hn::IfThenElse(going2, q1.brick, brick);
    vx = hn::IfThenElse(going2, v2x, vx);
    vy = hn::IfThenElse(going2, v2y, vy);
    vz = hn::IfThenElse(going2, v2z, vz);
    cand1 = hn::And(hn::AndNot(present2, going1), hn::Not(hn::Eq(q1.brick, zeroI)));
    brick2 = q1.brick;
  }
  const MI cand = hn::Or(cand0, cand1);
  if (!hn::AllFalse(di, cand)) {
    const VI finer = hn::IfThenElse(cand1, hn::Set(di, 2), hn::Set(di, 1));
    const VI fb = hn::IfThenElse(cand1, brick2, q0.brick);
    const VI fx = hn::IfThenElse(cand1, v2x, v1x), fy = hn::IfThenElse(cand1, v2y, v1y), fz = hn::IfThenElse(cand1, v2z, v1z);
    const MI up = FinerHasPoint(w, st, cand, finer, fb, fx, fy, fz);
    level = hn::IfThenElse(up, finer, level);
    brick = hn::IfThenElse(up, fb, brick);
    vx = hn::IfThenElse(up, fx, vx);
    vy = hn::IfThenElse(up, fy, vy);
    vz = hn::IfThenElse(up, fz, vz);
  }
  return Lattice(st, level, brick, vx, vy, vz);
}

// Bit c set: some lane's weight of corner c is not 0.
HWY_INLINE uint32_t LiveCorners(const VF* wgt) {
  const DF d;
  uint32_t live = 0;
  for (int c = 0; c < 8; ++c) live |= hn::AllTrue(d, hn::Eq(wgt[c], hn::Zero(d))) ? 0u : 1u << c;
  return live;
}

// a[k] = sum over c of wgt[c] * value k of corner c, lane-uniform corners of a brick with Dim
// points per axis, corner 0's id at ids[0]; summed from the first live corner's product (see
// SampleVector's end), over the corners of `live` only. A corner whose weight is 0 in every
// lane (on a flat surface, the 4 behind its plane) adds only zeros in the scalar reference (the
// values are finite): adding a zero leaves a sum that is not 0 as it is and changes at most the
// sign of a zero sum, which the + 0 at the end makes +0, as the reference's sum from +0 is.
template <int Dim>
HWY_INLINE void GroupSum(const int32_t* ids, const float* values, const VF* wgt, uint32_t live, VF* a) {
  const DF d;
  if (live == 0) {
    for (int k = 0; k < 12; ++k) a[k] = hn::Zero(d);
    return;
  }
  const int first = __builtin_ctz(live);
  auto valuesOf = [&](int c) { return values + size_t(ids[(c & 1) + Dim * (((c >> 1) & 1) + Dim * (c >> 2))]) * 12; };
  const float* v0 = valuesOf(first);
  for (int k = 0; k < 12; ++k) a[k] = hn::Mul(wgt[first], hn::Set(d, v0[k]));
#pragma GCC unroll 8
  for (int c = 1; c < 8; ++c) {
    if (c <= first || !((live >> c) & 1)) continue;
    const float* v = valuesOf(c);
    for (int k = 0; k < 12; ++k) a[k] = hn::Add(a[k], hn::Mul(wgt[c], hn::Set(d, v[k])));
  }
}

// Interpolate's final weights from t_c, g_c and (when given) v_c: w_c = (t g) v, QB's
// fallback (decided by the t g sum alone) to t v, then w_c (1 / W). Without v it is the same as
// v = 1 (x * 1 = x exactly).
HWY_INLINE void FinalWeights(const VF* t, const VF* g, const VF* v, VF* wgt) {
  const DF d;
  VF sumG = hn::Zero(d), sum = hn::Zero(d);
  for (int k = 0; k < 8; ++k) {
    const VF tg = hn::Mul(t[k], g[k]);
    wgt[k] = v ? hn::Mul(tg, v[k]) : tg;
    if (v) sumG = hn::Add(sumG, tg);
    sum = hn::Add(sum, wgt[k]);
  }
  if (!v) sumG = sum;
  const MF fallback = hn::Lt(sumG, hn::Set(d, 1e-4f));
  if (!hn::AllFalse(d, fallback)) {
    VF tsum = hn::Zero(d);
    for (int k = 0; k < 8; ++k) {
      const VF fw = v ? hn::Mul(t[k], v[k]) : t[k];
      wgt[k] = hn::IfThenElse(fallback, fw, wgt[k]);
      tsum = hn::Add(tsum, fw);
    }
    sum = hn::IfThenElse(fallback, tsum, sum);
  }
  const VF inv = hn::Div(hn::Set(d, 1.0f), sum);
  for (int k = 0; k < 8; ++k) wgt[k] = hn::Mul(wgt[k], inv);
}

// The per-axis numbers of a vector's lattice cell, in voxels of its level (gi_lookup.h):
// q[a][bit] = the trilinear factor (bit ? f : 1 - f). The point lies q[a][1 - bit] from the
// corner with that bit, on the corner's + side for bit 0 and its - side for bit 1.
struct CellAxes {
  VF q[3][2];
};

// The corners whose v_c can change FinalWeights' result: every corner when some lane falls back
// (w = t v); else those whose t g is not 0 in some lane (w = (t g) v = 0 for any v > 0). The t g
// and their sum as FinalWeights computes them.
HWY_INLINE uint32_t VisibilityNeeded(const VF* t, const VF* g) {
  const DF d;
  VF sumG = hn::Zero(d);
  uint32_t needed = 0;
  for (int k = 0; k < 8; ++k) {
    const VF tg = hn::Mul(t[k], g[k]);
    sumG = hn::Add(sumG, tg);
    needed |= hn::AllTrue(d, hn::Eq(tg, hn::Zero(d))) ? 0u : 1u << k;
  }
  return hn::AllFalse(d, hn::Lt(sumG, hn::Set(d, 1e-4f))) ? needed : 0xFFu;
}

// ClearanceVisibility of one corner from its three sides (GiFlatWorld::brickClearance) and the
// point's distances on those axes in ramps (dist16 = dist / ramp): clamp(min over a of (side_a -
// dist16_a)) (gi_irradiance.h: the same bits as the scalar's clamp per axis). The minimum is
// written as -max(dist16 - side) so that the sides can be broadcast operands.
HWY_INLINE VF CornerVisibility(VF sx, VF sy, VF sz, VF dx16, VF dy16, VF dz16) {
  const DF d;
  const VF m = hn::Max(hn::Max(hn::Sub(dx16, sx), hn::Sub(dy16, sy)), hn::Sub(dz16, sz));
  VF v = hn::Neg(m);
  const VF one = hn::Set(d, 1.0f), floor = hn::Set(d, kGiClearanceFloor);
  v = hn::IfThenElse(hn::Lt(v, floor), floor, v);
  return hn::IfThenElse(hn::Gt(v, one), one, v);
}

// dist16[a][bit]: the point's distance from the corners with that bit on axis a, in ramps
// (q[a][1 - bit] / ramp: exact).
struct CornerDists {
  VF dist16[3][2];
};
HWY_INLINE CornerDists Dists(const CellAxes& ax) {
  const DF d;
  CornerDists r;
  const VF scale = hn::Set(d, kGiClearanceInvRamp);
  for (int a = 0; a < 3; ++a)
    for (int bit = 0; bit < 2; ++bit) r.dist16[a][bit] = hn::Mul(ax.q[a][1 - bit], scale);
  return r;
}

// v_c of the 8 corners of a brick with Dim points per axis, corner 0's id at ids[0], for lanes
// that share them. Corner c sees the point on its + side along axis a when its bit a is 0.
// Corners outside `needed` get v = 1 (callers pass the corners whose v can matter: any v > 0
// gives the same weights to a corner whose t g is 0 in every lane, when no lane falls back).
template <int Dim>
HWY_INLINE void Visibility(const int32_t* ids, const float* sides, const CornerDists& cd, uint32_t needed, VF* v) {
  const DF d;
#pragma GCC unroll 8
  for (int c = 0; c < 8; ++c) {
    if (!((needed >> c) & 1)) {
      v[c] = hn::Set(d, 1.0f);
      continue;
    }
    const float* s = sides + size_t(ids[(c & 1) + Dim * (((c >> 1) & 1) + Dim * (c >> 2))]) * 6;
    const int bx = c & 1, by = (c >> 1) & 1, bz = c >> 2;
    v[c] = CornerVisibility(hn::Set(d, s[1 - bx]), hn::Set(d, s[3 - by]), hn::Set(d, s[5 - bz]), cd.dist16[0][bx],
                            cd.dist16[1][by], cd.dist16[2][bz]);
  }
}

// Visibility for lanes of different stencils: every lane's 8 corner ids and its sides by
// gathers (the same values and operations as Visibility).
HWY_INLINE void GatherVisibility(const GiFlatWorld& w, const Stencil& st, const CornerDists& cd, VF* v) {
  const DF d;
  const DI di;
  const MI big = hn::Eq(st.big, hn::Set(di, 1));
  const VI dim = hn::IfThenElse(big, hn::Set(di, kGiL0BrickDim), hn::Set(di, kGiBrickDim));
  const VI dim2 = hn::Mul(dim, dim);
  for (int c = 0; c < 8; ++c) {
    VI off = hn::Set(di, c & 1);
    if ((c >> 1) & 1) off = hn::Add(off, dim);
    if (c >> 2) off = hn::Add(off, dim2);
    const VI id = hn::GatherIndex(di, w.brickIds, hn::Add(st.corner0, off));
    const VI base = hn::Mul(id, hn::Set(di, 6));
    const int bx = c & 1, by = (c >> 1) & 1, bz = c >> 2;
    auto side = [&](int k) { return hn::GatherIndex(d, w.brickClearance, hn::Add(base, hn::Set(di, k))); };
    v[c] = CornerVisibility(side(1 - bx), side(3 - by), side(5 - bz), cd.dist16[0][bx], cd.dist16[1][by], cd.dist16[2][bz]);
  }
}

// One vector of query points: the interpolated 12 values (twin of gi_detail::Interpolate).
// `normal` false: no geometry weights. Lanes without a home cell give 0.
HWY_INLINE void SampleVector(const GiFlatWorld& w, VF px, VF py, VF pz, bool normal, VF nx, VF ny, VF nz, Vals<12>& acc,
                             MI* homeOk) {
  const DF d;
  const DI di;
  const Stencil st = Locate(w, px, py, pz);
  *homeOk = st.ok;
  const MF okF = ToF(st.ok);
  const bool clear = w.brickClearance != nullptr;
  const VF one = hn::Set(d, 1.0f);
  CellAxes ax;
  const VF f[3] = {st.fx, st.fy, st.fz};
  for (int a = 0; a < 3; ++a) ax.q[a][0] = hn::Sub(one, f[a]), ax.q[a][1] = f[a];
  VF t[8], g[8], wgt[8];
  {
    VF txy[4];
    for (int k = 0; k < 4; ++k) txy[k] = hn::Mul(ax.q[0][k & 1], ax.q[1][k >> 1]);
    for (int k = 0; k < 8; ++k) t[k] = hn::Mul(txy[k & 3], ax.q[2][k >> 2]);
  }
  if (normal) {
    // d = (x_c - local) / s_L per axis: -f for bit 0, 1 - f for bit 1; its square and its
    // product with the normal are shared by the corners with that bit.
    const VF n[3] = {nx, ny, nz};
    VF sq[3][2], nd[3][2];
    for (int a = 0; a < 3; ++a) {
      const VF dd[2] = {hn::Neg(f[a]), ax.q[a][0]};
      for (int bit = 0; bit < 2; ++bit) sq[a][bit] = hn::Mul(dd[bit], dd[bit]), nd[a][bit] = hn::Mul(n[a], dd[bit]);
    }
    const VF nearLen = hn::Set(d, kGiGeometryNear);
#pragma GCC unroll 4
    for (int k = 0; k < 4; ++k) {
      const int bx = k & 1, by = k >> 1;
      const VF sxy = hn::Add(sq[0][bx], sq[1][by]), dxy = hn::Add(nd[0][bx], nd[1][by]);
      for (int bz = 0; bz < 2; ++bz) {
        const VF len = hn::Sqrt(hn::Add(sxy, sq[2][bz]));
        const MF far = hn::Ge(len, nearLen);
        const VF dot = hn::Add(dxy, nd[2][bz]);
        g[k + 4 * bz] = hn::IfThenElse(far, PosOrZero(hn::Div(dot, hn::IfThenElse(far, len, one))), one);
      }
    }
  } else {
    for (int k = 0; k < 8; ++k) g[k] = one;
  }
  const float* values = w.brickValues;
  // Groups of lanes sharing corner 0: key = 2 corner0 + big.
  const VI key = hn::Add(hn::Add(st.corner0, st.corner0), st.big);
  const int32_t key0 = hn::GetLane(key);
  if (hn::AllTrue(di, hn::And(st.ok, hn::Eq(key, hn::Set(di, key0))))) {
    // The usual case: every lane in one group (one brick, so one level).
    const int32_t* ids = w.brickIds + (key0 >> 1);
    VF v[8];
    if (clear) {
      const uint32_t needed = VisibilityNeeded(t, g);
      if (key0 & 1)
        Visibility<kGiL0BrickDim>(ids, w.brickClearance, Dists(ax), needed, v);
      else
        Visibility<kGiBrickDim>(ids, w.brickClearance, Dists(ax), needed, v);
    }
    FinalWeights(t, g, clear ? v : nullptr, wgt);
    const uint32_t live = LiveCorners(wgt);
    if (key0 & 1)
      GroupSum<kGiL0BrickDim>(ids, values, wgt, live, acc.v);
    else
      GroupSum<kGiBrickDim>(ids, values, wgt, live, acc.v);
    // See the end of the general case.
    for (int k = 0; k < 12; ++k) acc.v[k] = hn::Add(acc.v[k], hn::Zero(d));
    return;
  }
  if (!clear) FinalWeights(t, g, nullptr, wgt);
  for (int k = 0; k < 12; ++k) acc.v[k] = hn::Zero(d);
  MI remaining = st.ok;
  bool perGroup = clear;
  const uint32_t needed = clear ? VisibilityNeeded(t, g) : 0u;
  // With Clearance the weights depend on the corners' clearances, which a group's ids give: the
  // first kGatherFrom groups read them by broadcasts; from the next one on, every lane's are
  // gathered once (the same values; the gathers cost about as much as 8 groups' broadcasts).
  constexpr int kGatherFrom = 8;
  for (int grp = 0; !hn::AllFalse(di, remaining); ++grp) {
    const int32_t lead = hn::GetLane(hn::MinOfLanes(di, hn::IfThenElse(remaining, key, hn::Set(di, INT32_MAX))));
    const MI m = hn::And(remaining, hn::Eq(key, hn::Set(di, lead)));
    const int32_t* ids = w.brickIds + (lead >> 1);
    if (perGroup && grp == kGatherFrom) {
      VF v[8];
      GatherVisibility(w, st, Dists(ax), v);
      FinalWeights(t, g, v, wgt);
      perGroup = false;
    }
    if (perGroup) {
      VF v[8];
      if (lead & 1)
        Visibility<kGiL0BrickDim>(ids, w.brickClearance, Dists(ax), needed, v);
      else
        Visibility<kGiBrickDim>(ids, w.brickClearance, Dists(ax), needed, v);
      FinalWeights(t, g, v, wgt);
    }
    VF a[12];
    const uint32_t live = LiveCorners(wgt);  // over every lane: a superset of the group's
    if (lead & 1)
      GroupSum<kGiL0BrickDim>(ids, values, wgt, live, a);
    else
      GroupSum<kGiBrickDim>(ids, values, wgt, live, a);
    if (hn::AllTrue(di, hn::Or(m, hn::Not(remaining))) && grp == 0) {
      for (int k = 0; k < 12; ++k) acc.v[k] = a[k];
    } else {
      const MF mf = ToF(m);
      for (int k = 0; k < 12; ++k) acc.v[k] = hn::IfThenElse(mf, a[k], acc.v[k]);
    }
    remaining = hn::AndNot(m, remaining);
  }
  // The reference sums from 0: ((0 + p0) + p1) + ... Summing from p0 differs only when p0 is
  // -0 and every later partial sum stays a zero (then -0 instead of +0); adding +0 once at the
  // end turns that -0 into +0 and leaves every other value as it is.
  for (int k = 0; k < 12; ++k) acc.v[k] = hn::IfThenElseZero(okF, hn::Add(acc.v[k], hn::Zero(d)));
}
// Twin of EvalIrradiance for channel ch.
HWY_INLINE VF Irradiance(const Vals<12>& sh, int ch, VF nx, VF ny, VF nz) {
  const DF d;
  const VF e = hn::Add(hn::Mul(hn::Set(d, kGiE0), sh.v[ch]),
                       hn::Mul(hn::Set(d, kGiE1), hn::Add(hn::Add(hn::Mul(sh.v[3 + ch], ny), hn::Mul(sh.v[6 + ch], nz)),
                                                         hn::Mul(sh.v[9 + ch], nx))));
  return PosOrZero(e);
}

// Loads n <= Lanes values of p (the rest `fill`).
HWY_INLINE VF LoadPart(const float* p, size_t n) {
  const float fill = p[n - 1];  // the last point again: a tail lane falls in the same groups
  const DF d;
  if (n == hn::Lanes(d)) return hn::LoadU(d, p);
  HWY_ALIGN float buf[64];  // >= any target's lanes
  for (size_t i = 0; i < hn::Lanes(d); ++i) buf[i] = i < n ? p[i] : fill;
  return hn::Load(d, buf);
}
HWY_INLINE void StorePart(VF v, float* p, size_t n) {
  const DF d;
  if (n == hn::Lanes(d)) return hn::StoreU(v, d, p);
  HWY_ALIGN float buf[64];  // >= any target's lanes
  hn::Store(v, d, buf);
  for (size_t i = 0; i < n; ++i) p[i] = buf[i];
}

void SampleIrradianceBatchImpl(const GiFlatWorld& w, size_t n, const float* px, const float* py, const float* pz,
                               const float* nx, const float* ny, const float* nz, float* outR, float* outG,
                               float* outB) {
  const DF d;
  const size_t N = hn::Lanes(d);
  float* out[3] = {outR, outG, outB};
  for (size_t i = 0; i < n; i += N) {
    const size_t m = std::min(N, n - i);
    const VF x = LoadPart(px + i, m), y = LoadPart(py + i, m), z = LoadPart(pz + i, m);
    const VF a = LoadPart(nx + i, m), b = LoadPart(ny + i, m), c = LoadPart(nz + i, m);
    Vals<12> sh;
    MI ok;
    SampleVector(w, x, y, z, true, a, b, c, sh, &ok);
    for (int ch = 0; ch < 3; ++ch) StorePart(hn::IfThenElseZero(ToF(ok), Irradiance(sh, ch, a, b, c)), out[ch] + i, m);
  }
}

void SampleShBatchImpl(const GiFlatWorld& w, size_t n, const float* px, const float* py, const float* pz,
                       float* const out[12]) {
  const DF d;
  const size_t N = hn::Lanes(d);
  const VF zero = hn::Zero(d);
  for (size_t i = 0; i < n; i += N) {
    const size_t m = std::min(N, n - i);
    const VF x = LoadPart(px + i, m), y = LoadPart(py + i, m), z = LoadPart(pz + i, m);
    Vals<12> sh;
    MI ok;
    SampleVector(w, x, y, z, false, zero, zero, zero, sh, &ok);
    for (int k = 0; k < 12; ++k) StorePart(sh.v[k], out[k] + i, m);
  }
}

// ---------------------------------------------------------------------------------------------
// RenderGi: vectors of neighbouring pixels, world points computed as PixelWorld does and
// sampled in place. On 16- and 8-lane targets a vector is a 4 x 4 or 4 x 2 pixel tile of a band
// of 4 rows (screen neighbours share more stencils than a run of one row); elsewhere, and for a
// band's rows left over, a run of consecutive pixels of one row. Uncovered lanes of a vector
// that has covered ones take the first covered lane's point and normal (so they join its groups)
// and are written as 0, like wholly uncovered vectors. Each lane's operations are the same in
// every layout.

// Twin of EvalSpecularRadiance for every channel.
HWY_INLINE void SpecularRadiance(const Vals<12>& sh, const VF* n, const VF* v, VF rough, VF out[3]) {
  const DF d;
  const VF nv = hn::Add(hn::Add(hn::Mul(n[0], v[0]), hn::Mul(n[1], v[1])), hn::Mul(n[2], v[2]));
  const VF two = hn::Mul(hn::Set(d, 2.0f), nv);
  const VF r[3] = {hn::Sub(hn::Mul(n[0], two), v[0]), hn::Sub(hn::Mul(n[1], two), v[1]), hn::Sub(hn::Mul(n[2], two), v[2])};
  const VF rc = hn::Min(hn::Max(rough, hn::Zero(d)), hn::Set(d, 1.0f));
  const VF alpha = hn::Max(hn::Mul(rc, rc), hn::Set(d, 1e-3f));
  const VF g = hn::Mul(hn::Set(d, kGiY1), hn::Sub(hn::Set(d, 1.0f), hn::Mul(hn::Mul(alpha, alpha), hn::Set(d, 0.5f))));
  for (int ch = 0; ch < 3; ++ch)
    out[ch] = PosOrZero(hn::Add(hn::Mul(hn::Set(d, kGiY0), sh.v[ch]),
                                hn::Mul(g, hn::Add(hn::Add(hn::Mul(sh.v[3 + ch], r[1]), hn::Mul(sh.v[6 + ch], r[2])),
                                                   hn::Mul(sh.v[9 + ch], r[0])))));
}

// Samples one vector of pixels (x, y per lane) and returns E RGB, 0 where not covered; with
// c.specR also the specular radiance into spec (rough: the lanes' roughness).
HWY_INLINE void ShadePixels(const GiRowContext& c, VI xi, VI yi, MI covered, VF dep, VF* p3, VF out[3], VF rough,
                            VF spec[3]) {
  const DF d;
  const DI di;
  const float* m = c.worldFromClip;
  for (int k = 0; k < 3; ++k) spec[k] = hn::Zero(d);
  if (hn::AllFalse(di, covered)) {
    for (int k = 0; k < 3; ++k) out[k] = hn::Zero(d);
    return;
  }
  const VF ndcX = gloam::HWY_NAMESPACE::PixelNdcXLanes(d, hn::ConvertTo(d, xi), c.width);
  const VF ndcY = gloam::HWY_NAMESPACE::PixelNdcYLanes(d, hn::ConvertTo(d, yi), c.height);
  VF world[3];
  gloam::HWY_NAMESPACE::PixelWorldLanes(d, m, ndcX, ndcY, dep, world);
  VF p[6] = {world[0], world[1], world[2], p3[0], p3[1], p3[2]};
  const MF cf = ToF(covered);
  if (!hn::AllTrue(di, covered)) {
    const size_t first = size_t(hn::FindFirstTrue(di, covered));
    for (int k = 0; k < 6; ++k) p[k] = hn::IfThenElse(cf, p[k], hn::Set(d, hn::ExtractLane(p[k], first)));
  }
  Vals<12> sh;
  MI ok;
  SampleVector(*c.world, p[0], p[1], p[2], true, p[3], p[4], p[5], sh, &ok);
  const MF keep = hn::And(cf, ToF(ok));
  for (int ch = 0; ch < 3; ++ch) out[ch] = hn::IfThenElseZero(keep, Irradiance(sh, ch, p[3], p[4], p[5]));
  if (c.specR) {
    VF v[3];
    gloam::HWY_NAMESPACE::TowardsViewerLanes(d, c.view.perspective, c.view.eye, c.view.towards, world, v);
    const VF nrm[3] = {p[3], p[4], p[5]};
    SpecularRadiance(sh, nrm, v, rough, spec);
    for (int k = 0; k < 3; ++k) spec[k] = hn::IfThenElseZero(keep, spec[k]);
  }
}

long GiRowRun(const GiRowContext& c, int y) {
  const DF d;
  const DI di;
  const size_t N = hn::Lanes(d);
  const hn::Rebind<uint8_t, DI> d8;
  const size_t row = size_t(y) * size_t(c.strideF);
  const uint8_t* cov = c.coverage + size_t(y) * size_t(c.strideB);
  long count = 0;
  for (int x = 0; x < c.width; x += int(N)) {  // the rows are padded to whole vectors
    const VI xi = hn::Add(hn::Set(di, x), hn::Iota(di, 0));
    const MI covered = hn::And(hn::Lt(xi, hn::Set(di, c.width)),
                               hn::Not(hn::Eq(hn::PromoteTo(di, hn::LoadU(d8, cov + x)), hn::Zero(di))));
    count += long(hn::CountTrue(di, covered));
    VF nrm[3] = {hn::LoadU(d, c.normalX + row + x), hn::LoadU(d, c.normalY + row + x), hn::LoadU(d, c.normalZ + row + x)};
    VF e[3], sp[3];
    const VF rough = c.specR ? hn::LoadU(d, c.roughness + row + x) : hn::Zero(d);
    ShadePixels(c, xi, hn::Set(di, y), covered, hn::LoadU(d, c.depth + row + x), nrm, e, rough, sp);
    hn::StoreU(e[0], d, c.outR + row + x);
    hn::StoreU(e[1], d, c.outG + row + x);
    hn::StoreU(e[2], d, c.outB + row + x);
    if (c.specR) {
      hn::StoreU(sp[0], d, c.specR + row + x);
      hn::StoreU(sp[1], d, c.specG + row + x);
      hn::StoreU(sp[2], d, c.specB + row + x);
    }
  }
  return count;
}

long GiBandImpl(const GiRowContext& c, int y0, int y1) {
  long count = 0;
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL || HWY_TARGET == HWY_AVX2
  namespace tl = gloam::HWY_NAMESPACE;
  const DF d;
  const DI di;
  const size_t sf = size_t(c.strideF);
  const VI iota = hn::Iota(di, 0), col = hn::And(iota, hn::Set(di, 3)), rowOf = hn::ShiftRight<2>(iota);
  for (; y0 + tl::kTileRows <= y1; y0 += tl::kTileRows) {
    const size_t row = size_t(y0) * sf;
    for (int x = 0; x < c.width; x += 4) {  // rows are padded to whole vectors (of >= 4 floats)
      const VI xi = hn::Add(hn::Set(di, x), col);
      const MI covered = tl::TileCoverage(c.coverage + size_t(y0) * size_t(c.strideB) + x, size_t(c.strideB), x, c.width);
      count += long(hn::CountTrue(di, covered));
      const size_t at = row + size_t(x);
      VF nrm[3] = {tl::LoadTile(c.normalX + at, sf), tl::LoadTile(c.normalY + at, sf), tl::LoadTile(c.normalZ + at, sf)};
      VF e[3], sp[3];
      const VF rough = c.specR ? tl::LoadTile(c.roughness + at, sf) : hn::Zero(d);
      ShadePixels(c, xi, hn::Add(hn::Set(di, y0), rowOf), covered, tl::LoadTile(c.depth + at, sf), nrm, e, rough, sp);
      tl::StoreTile(e[0], c.outR + at, sf);
      tl::StoreTile(e[1], c.outG + at, sf);
      tl::StoreTile(e[2], c.outB + at, sf);
      if (c.specR) {
        tl::StoreTile(sp[0], c.specR + at, sf);
        tl::StoreTile(sp[1], c.specG + at, sf);
        tl::StoreTile(sp[2], c.specB + at, sf);
      }
    }
  }
#endif
  for (int y = y0; y < y1; ++y) count += GiRowRun(c, y);
  return count;
}

// The fills of GiAtlas (EvalFills): the 12 values of a fill in one or more vectors (lanes = k).
void EvalFillsImpl(const float* t, const int32_t* src, size_t count, const float* values, float* out) {
  const DF d;
  const size_t N = hn::Lanes(d);
  for (size_t f = 0; f < count; ++f) {
    for (size_t k0 = 0; k0 < 12; k0 += N) {
      const size_t m = std::min(N, 12 - k0);
      const MF part = hn::FirstN(d, m);
      VF acc = hn::Zero(d);
      for (int j = 0; j < 8; ++j) {
        const float* v = values + size_t(src[8 * f + size_t(j)]) * 12 + k0;
        acc = hn::Add(acc, hn::Mul(hn::Set(d, t[8 * f + size_t(j)]), hn::MaskedLoad(part, d, v)));
      }
      hn::BlendedStore(acc, part, d, out + 12 * f + k0);
    }
  }
}

}  // namespace gloam::gi_detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gloam {
namespace gi_detail {
HWY_EXPORT(RelightImpl);
HWY_EXPORT(SampleIrradianceBatchImpl);
HWY_EXPORT(SampleShBatchImpl);
HWY_EXPORT(GiBandImpl);
HWY_EXPORT(EvalFillsImpl);
void EvalFills(const float* t, const int32_t* src, size_t count, const float* values, float* out) {
  HWY_DYNAMIC_DISPATCH(EvalFillsImpl)(t, src, count, values, out);
}
long GiBand(const GiRowContext& c, int y0, int y1) { return HWY_DYNAMIC_DISPATCH(GiBandImpl)(c, y0, y1); }
}  // namespace gi_detail

void RelightCell(const CellView& cell, const GiLighting& lighting, float* out) {
  HWY_DYNAMIC_DISPATCH(gi_detail::RelightImpl)(cell, lighting, out);
}
void SampleIrradianceBatch(const GiFlatWorld& world, size_t n, const float* px, const float* py, const float* pz,
                           const float* nx, const float* ny, const float* nz, float* outR, float* outG, float* outB) {
  HWY_DYNAMIC_DISPATCH(gi_detail::SampleIrradianceBatchImpl)(world, n, px, py, pz, nx, ny, nz, outR, outG, outB);
}
void SampleShBatch(const GiFlatWorld& world, size_t n, const float* px, const float* py, const float* pz,
                   float* const out[12]) {
  HWY_DYNAMIC_DISPATCH(gi_detail::SampleShBatchImpl)(world, n, px, py, pz, out);
}
}  // namespace gloam
#endif
