// The GI kernels in Highway, compiled for every target: relighting (twin of RelightCellScalar),
// the batch irradiance sampler (twin of SampleIrradiance, lanes = query points) and RenderGi's
// row (twin of GiRowScalar). simd/simd.h's rules: only exact lane operations, no MulAdd, the
// scalar operation order. Lanes a scalar branch would skip compute anyway and are blended out;
// branches on AllFalse/AllTrue only skip work whose lanes would be blended out, so the bits of a
// lane never depend on its neighbours.
//
// Lookup per lane. Everything is int32 lanes; a node is 3 gathered words (mask bits 0..31, mask
// bits 32..63, offsetTerminal). For child slot s, with sl = s & 31 and hi = s >= 32:
//   present = ((hi ? maskHi : maskLo) >> sl) & 1
//   rank    = hi ? popcount(maskLo) + popcount(maskHi & ((1 << sl) - 1)) : popcount(maskLo & ((1 << sl) - 1))
// (Highway's PopulationCount on u32 lanes: native on AVX3_DL, bit tricks elsewhere; exact.)
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "lighting/gi_kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>

#include "lighting/gi_irradiance.h"
#include "lighting/gi_pass_kernels.h"
#include "lighting/gi_relight.h"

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
// Sampler

// A lane's home cell (the resident cell containing its point) and that cell's table entries.
struct Home {
  MI ok;
  VI kx, ky, kz, layer0, gy, nodeBase, relitBase, stride;
};

// A resolved lattice point: value index of relit plane 0 and the cell's plane stride.
struct Ref {
  MI ok;
  VI value, stride;
};

struct Ctx {
  const GiFlatWorld& w;
  Home h;
};

// Slot of cell keys (kx, ky, kz) from the dense table; -1 where absent.
HWY_INLINE VI SlotOf(const GiFlatWorld& w, VI kx, VI ky, VI kz) {
  const DI di;
  const VI rx = hn::Sub(kx, hn::Set(di, w.keyLo.x)), ry = hn::Sub(ky, hn::Set(di, w.keyLo.y)),
           rz = hn::Sub(kz, hn::Set(di, w.keyLo.z));
  const VI zero = hn::Zero(di);
  const MI in = hn::And(hn::And(hn::And(GeI(rx, zero), hn::Lt(rx, hn::Set(di, w.keyDims.x))),
                                hn::And(GeI(ry, zero), hn::Lt(ry, hn::Set(di, w.keyDims.y)))),
                        hn::And(GeI(rz, zero), hn::Lt(rz, hn::Set(di, w.keyDims.z))));
  VI t = hn::Add(rx, hn::Mul(hn::Set(di, w.keyDims.x), hn::Add(ry, hn::Mul(hn::Set(di, w.keyDims.y), rz))));
  t = hn::IfThenElseZero(in, t);
  return hn::IfThenElse(in, hn::GatherIndex(di, w.slotOfKey, t), hn::Set(di, -1));
}

struct NodeWords {
  VU lo, hi, ot;
};
HWY_INLINE NodeWords GatherNode(const GiFlatWorld& w, VI node) {
  const DU du;
  const VI i3 = hn::Add(hn::Add(node, node), node);
  const DI di;
  return {hn::GatherIndex(du, w.nodeWords, i3), hn::GatherIndex(du, w.nodeWords, hn::Add(i3, hn::Set(di, 1))),
          hn::GatherIndex(du, w.nodeWords, hn::Add(i3, hn::Set(di, 2)))};
}
// Child slot s (0..63) of a node: whether it is present, and ChildIndex.
HWY_INLINE void Child(const NodeWords& n, VI s, MI* present, VI* index) {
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
HWY_INLINE MI Terminal(const NodeWords& n) {
  const DU du;
  return hn::RebindMask(DI(), hn::Eq(hn::ShiftRight<31>(n.ot), hn::Set(du, 1u)));
}
HWY_INLINE VI SlotIndex(VI cx, VI cy, VI cz) {
  return hn::Add(hn::Add(cx, hn::ShiftLeft<2>(cy)), hn::ShiftLeft<4>(cz));
}

// The twin of resolver.Find(L, v + homeKey n_L) followed by CellView::Find: home-local lattice
// point v of level L (per lane), lanes `active`.
HWY_INLINE Ref FindPoint(const Ctx& c, VI L, VI vx, VI vy, VI vz, MI active) {
  const DI di;
  const DU du;
  const Home& h = c.h;
  const VI twoL = hn::Add(L, L);
  const VI shiftKey = hn::Add(hn::Set(di, 4), twoL);  // n_L = 16 << 2L
  const VU shiftKeyU = hn::BitCast(du, shiftKey);
  auto world = [&](VI v, VI k) { return hn::Add(v, hn::BitCast(di, hn::Shl(hn::BitCast(du, k), shiftKeyU))); };
  const VI wx = world(vx, h.kx), wy = world(vy, h.ky), wz = world(vz, h.kz);
  const VI kx = hn::Shr(wx, shiftKey), ky = hn::Shr(wy, shiftKey), kz = hn::Shr(wz, shiftKey);
  const VI nMask = hn::Sub(hn::BitCast(di, hn::Shl(hn::Set(du, 16u), hn::BitCast(du, twoL))), hn::Set(di, 1));
  const VI lx = hn::And(wx, nMask), ly = hn::And(wy, nMask), lz = hn::And(wz, nMask);

  MI ok = active;
  VI layer0 = h.layer0, gy = h.gy, nodeBase = h.nodeBase, relitBase = h.relitBase, stride = h.stride;
  const MI same = hn::And(hn::And(hn::Eq(kx, h.kx), hn::Eq(ky, h.ky)), hn::Eq(kz, h.kz));
  const MI other = hn::AndNot(same, active);
  if (!hn::AllFalse(di, other)) {
    const VI slot = SlotOf(c.w, kx, ky, kz);
    const MI absent = hn::Lt(slot, hn::Zero(di));
    ok = hn::AndNot(hn::And(other, absent), ok);
    const VI safe = hn::IfThenElseZero(hn::AndNot(absent, other), slot);
    layer0 = hn::IfThenElse(other, hn::GatherIndex(di, c.w.topLayer0, safe), layer0);
    gy = hn::IfThenElse(other, hn::GatherIndex(di, c.w.topDimsY, safe), gy);
    nodeBase = hn::IfThenElse(other, hn::GatherIndex(di, c.w.nodeBase, safe), nodeBase);
    relitBase = hn::IfThenElse(other, hn::GatherIndex(di, c.w.relitBase, safe), relitBase);
    stride = hn::IfThenElse(other, hn::GatherIndex(di, c.w.planeStride, safe), stride);
  }
  // Top grid: t = (l >> 2L) - (0, layer0, 0), 0 <= t.y < Gy (x and z are in [0, 16) already).
  const VI tx = hn::Shr(lx, twoL), ty = hn::Sub(hn::Shr(ly, twoL), layer0), tz = hn::Shr(lz, twoL);
  ok = hn::And(ok, hn::And(GeI(ty, hn::Zero(di)), hn::Lt(ty, gy)));
  VI index = hn::Add(tx, hn::ShiftLeft<4>(hn::Add(ty, hn::Mul(gy, tz))));
  for (int depth = 1; depth < kGiLevels; ++depth) {
    const VI dv = hn::Set(di, depth);
    const MI act = hn::And(ok, GeI(L, dv));
    if (hn::AllFalse(di, act)) break;
    const VI sh = hn::IfThenElseZero(act, hn::Sub(twoL, hn::Add(dv, dv)));
    const VI three = hn::Set(di, 3);
    const VI s = SlotIndex(hn::And(hn::Shr(lx, sh), three), hn::And(hn::Shr(ly, sh), three),
                           hn::And(hn::Shr(lz, sh), three));
    const NodeWords n = GatherNode(c.w, hn::IfThenElseZero(act, hn::Add(nodeBase, index)));
    MI present;
    VI child;
    Child(n, s, &present, &child);
    // Missing: slot empty, or a terminal node above the level wanted.
    const MI fail = hn::Or(hn::Not(present), hn::And(Terminal(n), hn::Lt(dv, L)));
    ok = hn::AndNot(hn::And(act, fail), ok);
    index = hn::IfThenElse(act, child, index);
  }
  return {ok, hn::IfThenElseZero(ok, hn::Add(relitBase, index)), stride};
}

template <int N>
struct Vals {
  VF v[N];
};

template <int N>
HWY_INLINE void Fetch(const GiFlatWorld& w, VI value, VI stride, Vals<N>& out) {
  const DF d;
  VI i = value;
  for (int k = 0; k < N; ++k) {
    out.v[k] = hn::GatherIndex(d, w.relit, i);
    i = hn::Add(i, stride);
  }
}
template <int N>
HWY_INLINE void Blend(MI m, const Vals<N>& a, Vals<N>& out) {
  const MF mf = ToF(m);
  for (int k = 0; k < N; ++k) out.v[k] = hn::IfThenElse(mf, a.v[k], out.v[k]);
}

// Per-lane table[L] of a 3-entry level table (kGiLevelSize, kGiLevelInvSize).
HWY_INLINE VF PerLevel(VI L, const float* table) {
  const DF d;
  const DI di;
  return hn::IfThenElse(ToF(hn::Eq(L, hn::Zero(di))), hn::Set(d, table[0]),
                        hn::IfThenElse(ToF(hn::Eq(L, hn::Set(di, 1))), hn::Set(d, table[1]), hn::Set(d, table[2])));
}

template <int N, int Depth>
void FillPlain(const Ctx& c, VI L, VF x, VF y, VF z, MI active, Vals<N>& out);

// Twin of Interpolator::PointValue: the value of home-local lattice point v of level L with
// home-local centre (x, y, z). Depth counts the fills around it (0 for a query's corner); a fill
// lowers L by one and L <= 2, so at Depth 2 only L0 points remain and they clamp: the fill code
// is never instantiated there.
template <int N, int Depth>
HWY_INLINE void PointValue(const Ctx& c, VI L, VI vx, VI vy, VI vz, VF x, VF y, VF z, MI active, Vals<N>& out) {
  const DI di;
  const Ref r = FindPoint(c, L, vx, vy, vz, active);
  Fetch<N>(c.w, r.value, r.stride, out);
  const MI missing = hn::AndNot(r.ok, active);
  if (hn::AllFalse(di, missing)) return;
  const MI atL0 = hn::Eq(L, hn::Zero(di));
  const MI clamp = hn::And(missing, atL0);
  if (!hn::AllFalse(di, clamp)) {
    // Nearest point of the home top grid: (clamp(vx, 0, 15), clamp(vy, layer0, layer0 + Gy - 1), ...).
    const Home& h = c.h;
    const VI zero = hn::Zero(di), fifteen = hn::Set(di, 15);
    const VI cx = hn::Min(hn::Max(vx, zero), fifteen), cz = hn::Min(hn::Max(vz, zero), fifteen);
    const VI cy = hn::Min(hn::Max(vy, h.layer0), hn::Sub(hn::Add(h.layer0, h.gy), hn::Set(di, 1)));
    const VI index = hn::Add(cx, hn::ShiftLeft<4>(hn::Add(hn::Sub(cy, h.layer0), hn::Mul(h.gy, cz))));
    Vals<N> v;
    Fetch<N>(c.w, hn::IfThenElseZero(clamp, hn::Add(h.relitBase, index)), h.stride, v);
    Blend<N>(clamp, v, out);
  }
  if constexpr (Depth < 2) {
    const MI fill = hn::AndNot(atL0, missing);
    if (!hn::AllFalse(di, fill)) {
      Vals<N> v;
      FillPlain<N, Depth + 1>(c, hn::Sub(L, hn::Set(di, 1)), x, y, z, fill, v);
      Blend<N>(fill, v, out);
    }
  }
}

// Twin of Interpolator::FillPlain: plain trilinear interpolation of level L at home-local (x, y, z).
template <int N, int Depth>
void FillPlain(const Ctx& c, VI L, VF x, VF y, VF z, MI active, Vals<N>& out) {
  const DF d;
  const DI di;
  const VF s = PerLevel(L, kGiLevelSize), inv = PerLevel(L, kGiLevelInvSize), half = hn::Set(d, 0.5f), one = hn::Set(d, 1.0f);
  const VF ux = hn::Sub(hn::Mul(x, inv), half), uy = hn::Sub(hn::Mul(y, inv), half), uz = hn::Sub(hn::Mul(z, inv), half);
  const VF flx = hn::Floor(ux), fly = hn::Floor(uy), flz = hn::Floor(uz);
  const VI ix = hn::ConvertTo(di, flx), iy = hn::ConvertTo(di, fly), iz = hn::ConvertTo(di, flz);
  const VF fx = hn::Sub(ux, flx), fy = hn::Sub(uy, fly), fz = hn::Sub(uz, flz);
  for (int k = 0; k < N; ++k) out.v[k] = hn::Zero(d);
  Vals<N> val;
  for (int j = 0; j < 8; ++j) {
    const int bx = j & 1, by = (j >> 1) & 1, bz = j >> 2;
    const VF tx = bx ? fx : hn::Sub(one, fx), ty = by ? fy : hn::Sub(one, fy), tz = bz ? fz : hn::Sub(one, fz);
    const VF t = hn::Mul(hn::Mul(tx, ty), tz);
    const VI vx = hn::Add(ix, hn::Set(di, bx)), vy = hn::Add(iy, hn::Set(di, by)), vz = hn::Add(iz, hn::Set(di, bz));
    PointValue<N, Depth>(c, L, vx, vy, vz, hn::Mul(hn::Add(hn::ConvertTo(d, vx), half), s),
                         hn::Mul(hn::Add(hn::ConvertTo(d, vy), half), s), hn::Mul(hn::Add(hn::ConvertTo(d, vz), half), s),
                         active, val);
    for (int k = 0; k < N; ++k) out.v[k] = hn::Add(out.v[k], hn::Mul(t, val.v[k]));
  }
}

// The home cell of points p and its table entries (lanes without one: ok false, entries of slot 0).
HWY_INLINE Home HomeOf(const GiFlatWorld& w, VF px, VF py, VF pz) {
  const DF d;
  const DI di;
  const VF inv = hn::Set(d, 1.0f / kGiCellSize);
  Home h;
  h.kx = hn::ConvertTo(di, hn::Floor(hn::Mul(px, inv)));
  h.ky = hn::ConvertTo(di, hn::Floor(hn::Mul(py, inv)));
  h.kz = hn::ConvertTo(di, hn::Floor(hn::Mul(pz, inv)));
  const VI slot = SlotOf(w, h.kx, h.ky, h.kz);
  h.ok = GeI(slot, hn::Zero(di));
  const VI safe = hn::IfThenElseZero(h.ok, slot);
  h.layer0 = hn::GatherIndex(di, w.topLayer0, safe);
  h.gy = hn::GatherIndex(di, w.topDimsY, safe);
  h.nodeBase = hn::GatherIndex(di, w.nodeBase, safe);
  h.relitBase = hn::GatherIndex(di, w.relitBase, safe);
  h.stride = hn::GatherIndex(di, w.planeStride, safe);
  return h;
}

// Twin of Lookup(home, p) (then max(level, 0)): local point l.
HWY_INLINE VI LookupLevel(const Ctx& c, VF lx, VF ly, VF lz) {
  const DF d;
  const DI di;
  const Home& h = c.h;
  const VF zero = hn::Zero(d), cell = hn::Set(d, kGiCellSize);
  const VF y0 = hn::Mul(hn::ConvertTo(d, h.layer0), hn::Set(d, kGiLevelSize[0]));
  const VF y1 = hn::Add(y0, hn::Mul(hn::ConvertTo(d, h.gy), hn::Set(d, kGiLevelSize[0])));
  const MF inTop = hn::And(hn::And(hn::And(hn::Ge(lx, zero), hn::Lt(lx, cell)), hn::And(hn::Ge(lz, zero), hn::Lt(lz, cell))),
                           hn::And(hn::Ge(ly, y0), hn::Lt(ly, y1)));
  MI going = hn::And(h.ok, ToI(inTop));
  // Lanes outside the top grid compute on a safe point and stay at L0.
  const VF sx = hn::IfThenElseZero(ToF(going), lx), sy = hn::IfThenElse(ToF(going), ly, y0),
           sz = hn::IfThenElseZero(ToF(going), lz);
  const VF inv0 = hn::Set(d, kGiLevelInvSize[0]);
  const VI gx = hn::ConvertTo(di, hn::Floor(hn::Mul(sx, inv0)));
  const VI gyv = hn::Sub(hn::ConvertTo(di, hn::Floor(hn::Mul(sy, inv0))), h.layer0);
  const VI gz = hn::ConvertTo(di, hn::Floor(hn::Mul(sz, inv0)));
  VI index = hn::Add(gx, hn::ShiftLeft<4>(hn::Add(gyv, hn::Mul(h.gy, gz))));
  VI level = hn::Zero(di);
  const VI three = hn::Set(di, 3);
  for (int lv = 1; lv < kGiLevels; ++lv) {
    if (hn::AllFalse(di, going)) break;
    const VF inv = hn::Set(d, kGiLevelInvSize[lv]);
    const VI s = SlotIndex(hn::And(hn::ConvertTo(di, hn::Floor(hn::Mul(sx, inv))), three),
                           hn::And(hn::ConvertTo(di, hn::Floor(hn::Mul(sy, inv))), three),
                           hn::And(hn::ConvertTo(di, hn::Floor(hn::Mul(sz, inv))), three));
    const NodeWords n = GatherNode(c.w, hn::IfThenElseZero(going, hn::Add(h.nodeBase, index)));
    MI present;
    VI child;
    Child(n, s, &present, &child);
    going = hn::And(going, present);
    level = hn::IfThenElse(going, hn::Set(di, lv), level);
    index = hn::IfThenElse(going, child, index);
    going = hn::AndNot(Terminal(n), going);
  }
  return level;
}

// One vector of query points: the interpolated N values (twin of gi_detail::Interpolate).
// `normal` false: no geometry weights. Lanes without a home cell give 0.
template <int N>
HWY_INLINE void SampleVector(const GiFlatWorld& w, VF px, VF py, VF pz, bool normal, VF nx, VF ny, VF nz, Vals<N>& acc,
                             MI* homeOk) {
  const DF d;
  const DI di;
  Ctx c{w, HomeOf(w, px, py, pz)};
  *homeOk = c.h.ok;
  const MF okF = ToF(c.h.ok);
  const VF cell = hn::Set(d, kGiCellSize);
  // CellLocal's clamp: the home cell comes from floor(p / 128), so the subtraction's rounding
  // is the only way out of [0, 128).
  const VF maxLocal = hn::Set(d, kGiMaxCellLocal), zeroF = hn::Zero(d);
  auto localOf = [&](VF pc, VI k) {
    return hn::IfThenElseZero(okF, hn::Min(hn::Max(hn::Sub(pc, hn::Mul(hn::ConvertTo(d, k), cell)), zeroF), maxLocal));
  };
  const VF lx = localOf(px, c.h.kx), ly = localOf(py, c.h.ky), lz = localOf(pz, c.h.kz);
  const VI L = LookupLevel(c, lx, ly, lz);
  const VF s = PerLevel(L, kGiLevelSize), inv = PerLevel(L, kGiLevelInvSize), half = hn::Set(d, 0.5f), one = hn::Set(d, 1.0f);
  const VF ux = hn::Sub(hn::Mul(lx, inv), half), uy = hn::Sub(hn::Mul(ly, inv), half), uz = hn::Sub(hn::Mul(lz, inv), half);
  const VF flx = hn::Floor(ux), fly = hn::Floor(uy), flz = hn::Floor(uz);
  const VI ix = hn::ConvertTo(di, flx), iy = hn::ConvertTo(di, fly), iz = hn::ConvertTo(di, flz);
  const VF fx = hn::Sub(ux, flx), fy = hn::Sub(uy, fly), fz = hn::Sub(uz, flz);
  VF t[8], wgt[8];
  for (int k = 0; k < 8; ++k) {
    const int bx = k & 1, by = (k >> 1) & 1, bz = k >> 2;
    const VF tx = bx ? fx : hn::Sub(one, fx), ty = by ? fy : hn::Sub(one, fy), tz = bz ? fz : hn::Sub(one, fz);
    t[k] = hn::Mul(hn::Mul(tx, ty), tz);
    VF g = one;
    if (normal) {
      const VF dx = hn::Sub(hn::Mul(hn::Add(hn::ConvertTo(d, hn::Add(ix, hn::Set(di, bx))), half), s), lx);
      const VF dy = hn::Sub(hn::Mul(hn::Add(hn::ConvertTo(d, hn::Add(iy, hn::Set(di, by))), half), s), ly);
      const VF dz = hn::Sub(hn::Mul(hn::Add(hn::ConvertTo(d, hn::Add(iz, hn::Set(di, bz))), half), s), lz);
      const VF len = hn::Sqrt(hn::Add(hn::Add(hn::Mul(dx, dx), hn::Mul(dy, dy)), hn::Mul(dz, dz)));
      const MF far = hn::Ge(len, hn::Set(d, 1e-4f));
      const VF dot = hn::Add(hn::Add(hn::Mul(nx, dx), hn::Mul(ny, dy)), hn::Mul(nz, dz));
      g = hn::IfThenElse(far, PosOrZero(hn::Div(dot, hn::IfThenElse(far, len, one))), one);
    }
    wgt[k] = hn::Mul(t[k], g);
  }
  VF sum = hn::Zero(d);
  for (int k = 0; k < 8; ++k) sum = hn::Add(sum, wgt[k]);
  const MF fallback = hn::Lt(sum, hn::Set(d, 1e-4f));
  if (!hn::AllFalse(d, fallback)) {
    VF tsum = hn::Zero(d);
    for (int k = 0; k < 8; ++k) {
      wgt[k] = hn::IfThenElse(fallback, t[k], wgt[k]);
      tsum = hn::Add(tsum, t[k]);
    }
    sum = hn::IfThenElse(fallback, tsum, sum);
  }
  for (int k = 0; k < 8; ++k) wgt[k] = hn::Div(wgt[k], sum);
  for (int k = 0; k < N; ++k) acc.v[k] = hn::Zero(d);
  Vals<N> val;
  for (int k = 0; k < 8; ++k) {
    const int bx = k & 1, by = (k >> 1) & 1, bz = k >> 2;
    const VI vx = hn::Add(ix, hn::Set(di, bx)), vy = hn::Add(iy, hn::Set(di, by)), vz = hn::Add(iz, hn::Set(di, bz));
    PointValue<N, 0>(c, L, vx, vy, vz, hn::Mul(hn::Add(hn::ConvertTo(d, vx), half), s),
                     hn::Mul(hn::Add(hn::ConvertTo(d, vy), half), s), hn::Mul(hn::Add(hn::ConvertTo(d, vz), half), s),
                     c.h.ok, val);
    for (int j = 0; j < N; ++j) acc.v[j] = hn::Add(acc.v[j], hn::Mul(wgt[k], val.v[j]));
  }
  for (int k = 0; k < N; ++k) acc.v[k] = hn::IfThenElseZero(okF, acc.v[k]);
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
HWY_INLINE VF LoadPart(const float* p, size_t n, float fill) {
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
    const VF x = LoadPart(px + i, m, 0), y = LoadPart(py + i, m, 0), z = LoadPart(pz + i, m, 0);
    const VF a = LoadPart(nx + i, m, 0), b = LoadPart(ny + i, m, 1), c = LoadPart(nz + i, m, 0);
    Vals<12> sh;
    MI ok;
    SampleVector<12>(w, x, y, z, true, a, b, c, sh, &ok);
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
    const VF x = LoadPart(px + i, m, 0), y = LoadPart(py + i, m, 0), z = LoadPart(pz + i, m, 0);
    Vals<12> sh;
    MI ok;
    SampleVector<12>(w, x, y, z, false, zero, zero, zero, sh, &ok);
    for (int k = 0; k < 12; ++k) StorePart(sh.v[k], out[k] + i, m);
  }
}

// ---------------------------------------------------------------------------------------------
// RenderGi's row: world points of covered pixels (PixelWorld's twin), compacted, sampled, and
// scattered back; uncovered pixels get 0.

void GiRowImpl(const GiRowContext& c, int y) {
  const DF d;
  const DI di;
  const size_t N = hn::Lanes(d);
  constexpr int kChunk = 256;
  HWY_ALIGN float qx[kChunk + 64], qy[kChunk + 64], qz[kChunk + 64], qnx[kChunk + 64], qny[kChunk + 64],
      qnz[kChunk + 64], er[kChunk + 64], eg[kChunk + 64], eb[kChunk + 64];
  HWY_ALIGN int32_t qpix[kChunk + 64];
  const size_t row = size_t(y) * size_t(c.strideF);
  const float* depth = c.depth + row;
  const float* nxr = c.normalX + row;
  const float* nyr = c.normalY + row;
  const float* nzr = c.normalZ + row;
  const uint8_t* cov = c.coverage + size_t(y) * size_t(c.strideB);
  float* outs[3] = {c.outR + row, c.outG + row, c.outB + row};
  const float* m = c.worldFromClip;
  const VF ndcY = hn::Set(d, PixelNdcY(y, c.height));
  const VF half = hn::Set(d, 0.5f), sx = hn::Set(d, 2.0f / float(c.width)), one = hn::Set(d, 1.0f);
  const hn::Rebind<uint8_t, DI> d8;
  for (int x0 = 0; x0 < c.width; x0 += kChunk) {
    const int x1 = std::min(c.width, x0 + kChunk);
    size_t count = 0;
    for (int x = x0; x < x1; x += int(N)) {
      const VI xi = hn::Add(hn::Set(di, x), hn::Iota(di, 0));
      const MI covered = hn::And(hn::Lt(xi, hn::Set(di, x1)),
                                 hn::Not(hn::Eq(hn::PromoteTo(di, hn::LoadU(d8, cov + x)), hn::Zero(di))));
      for (int k = 0; k < 3; ++k) hn::StoreU(hn::Zero(d), d, outs[k] + x);  // the row is padded to whole vectors
      if (hn::AllFalse(di, covered)) continue;
      const VF ndcX = hn::Sub(hn::Mul(hn::Add(hn::ConvertTo(d, xi), half), sx), one);
      const VF dep = hn::LoadU(d, depth + x);
      VF h[4];
      for (int r = 0; r < 4; ++r)
        h[r] = hn::Add(hn::Add(hn::Add(hn::Mul(hn::Set(d, m[r]), ndcX), hn::Mul(hn::Set(d, m[4 + r]), ndcY)),
                               hn::Mul(hn::Set(d, m[8 + r]), dep)),
                       hn::Set(d, m[12 + r]));
      const VF inv = hn::Div(one, h[3]);
      const MF cf = ToF(covered);
      hn::CompressStore(hn::Mul(h[0], inv), cf, d, qx + count);
      hn::CompressStore(hn::Mul(h[1], inv), cf, d, qy + count);
      hn::CompressStore(hn::Mul(h[2], inv), cf, d, qz + count);
      hn::CompressStore(hn::LoadU(d, nxr + x), cf, d, qnx + count);
      hn::CompressStore(hn::LoadU(d, nyr + x), cf, d, qny + count);
      hn::CompressStore(hn::LoadU(d, nzr + x), cf, d, qnz + count);
      count += hn::CompressStore(xi, covered, di, qpix + count);
    }
    if (count == 0) continue;
    SampleIrradianceBatchImpl(*c.world, count, qx, qy, qz, qnx, qny, qnz, er, eg, eb);
    for (size_t i = 0; i < count; ++i) {
      outs[0][qpix[i]] = er[i];
      outs[1][qpix[i]] = eg[i];
      outs[2][qpix[i]] = eb[i];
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
HWY_EXPORT(GiRowImpl);
void GiRow(const GiRowContext& c, int y) { HWY_DYNAMIC_DISPATCH(GiRowImpl)(c, y); }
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
