// LSAO's gather in Highway, compiled for every target: lanes are the pixels x = r + 3 i of one
// row (r = 0, 1, 2), so all lanes of a vector gather the same slices and directions, and the
// per-direction constants are broadcasts. Each function is the twin of the one with the same
// name in lsao_scalar.h / lsao.cc (same operations, same order); lanes the scalar code skips
// compute anyway and are masked out where the scalar code would not add.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "screenspace/lsao_kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "core/bsdf.h"
#include "screenspace/lsao.h"
#include "screenspace/lsao_kernels.h"
#include "simd/math-inl.h"

HWY_BEFORE_NAMESPACE();
namespace gloam::lsao::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;

// Integer a >= b (Highway 1.0.3 has no integer Ge).
HWY_INLINE hn::Mask<DI> GeI(VI a, VI b) { return hn::Not(hn::Lt(a, b)); }

struct V3 {
  VF x, y, z;
};
HWY_INLINE VF Dot(V3 a, V3 b) { return hn::Add(hn::Add(hn::Mul(a.x, b.x), hn::Mul(a.y, b.y)), hn::Mul(a.z, b.z)); }
HWY_INLINE V3 Sub(V3 a, V3 b) { return {hn::Sub(a.x, b.x), hn::Sub(a.y, b.y), hn::Sub(a.z, b.z)}; }
HWY_INLINE V3 Scale(V3 a, VF s) { return {hn::Mul(a.x, s), hn::Mul(a.y, s), hn::Mul(a.z, s)}; }
HWY_INLINE V3 Cross(V3 a, V3 b) {
  return {hn::Sub(hn::Mul(a.y, b.z), hn::Mul(a.z, b.y)), hn::Sub(hn::Mul(a.z, b.x), hn::Mul(a.x, b.z)),
          hn::Sub(hn::Mul(a.x, b.y), hn::Mul(a.y, b.x))};
}
HWY_INLINE V3 Splat(DF d, Vec3f v) { return {hn::Set(d, v.x), hn::Set(d, v.y), hn::Set(d, v.z)}; }

HWY_INLINE VF Acos(DF d, VF x) { return gloam::HWY_NAMESPACE::Acos(d, x); }  // simd/math-inl.h

struct Side {
  V3 v, side, axis;
  VF len, cg, sg;
};

// MakeSide; `ok` where the scalar code would not give up.
HWY_INLINE Side MakeSide(DF d, V3 v, V3 t, V3 n, MF* ok) {
  V3 a = Cross(v, t);
  const VF a2 = Dot(a, a);
  const MF okA = hn::Gt(a2, hn::Set(d, 1e-20f));
  a = Scale(a, hn::Div(hn::Set(d, 1.0f), hn::Sqrt(hn::IfThenElse(okA, a2, hn::Set(d, 1.0f)))));
  const V3 u = Cross(a, v);
  const VF an = Dot(a, n);
  const V3 np = Sub(n, Scale(a, an));
  const VF l2 = Dot(np, np);
  const MF okL = hn::Gt(l2, hn::Set(d, 1e-12f));
  const VF len = hn::Sqrt(hn::IfThenElse(okL, l2, hn::Set(d, 1.0f)));
  *ok = hn::And(okA, okL);
  return Side{v, u, a, len, hn::Div(Dot(np, v), len), hn::Div(Dot(np, u), len)};
}

HWY_INLINE Side OtherSide(const Side& f) {
  const VF m1 = hn::Set(DF(), -1.0f);
  return Side{f.v, Scale(f.side, m1), Scale(f.axis, m1), f.len, f.cg, hn::Mul(f.sg, m1)};
}

HWY_INLINE VF SideVisibility(DF d, const Side& f, VF c) {
  c = hn::Min(hn::Max(c, hn::Neg(f.sg)), hn::Set(d, 1.0f));
  const VF h = Acos(d, c);
  const VF sh = hn::Sqrt(hn::Max(hn::Zero(d), hn::Sub(hn::Set(d, 1.0f), hn::Mul(c, c))));
  const VF cos2h = hn::Sub(hn::Mul(c, c), hn::Mul(sh, sh));
  const VF sin2h = hn::Mul(hn::Mul(hn::Set(d, 2.0f), c), sh);
  const VF cos2hg = hn::Add(hn::Mul(cos2h, f.cg), hn::Mul(sin2h, f.sg));
  const VF inner = hn::Add(f.cg, hn::Mul(hn::Mul(hn::Set(d, 2.0f), h), f.sg));
  return hn::Mul(f.len, hn::Mul(hn::Sub(inner, cos2hg), hn::Set(d, 0.25f)));
}

HWY_INLINE VF UnoccludedSlice(DF d, const Side& f) {
  return hn::Mul(f.len, hn::Add(f.cg, hn::Mul(Acos(d, f.cg), hn::Abs(f.sg))));
}

HWY_INLINE VF SliceWeight(DF d, V3 v, V3 t, V3 txy, float span) {
  const VF vt = Dot(v, t);
  const V3 tp = Sub(t, Scale(v, vt));
  const VF tp2 = Dot(tp, tp);
  const MF ok = hn::Gt(tp2, hn::Set(d, 1e-30f));
  const VF w = hn::Mul(hn::Div(hn::Mul(hn::Set(d, span), hn::Abs(Dot(txy, v))), hn::IfThenElse(ok, tp2, hn::Set(d, 1.0f))),
                       hn::Set(d, 0.318309886f));
  return hn::IfThenElseZero(ok, w);
}

// Lanes i = p[3 i]: the pixels x, x + 3, ... of a row by contiguous loads (3 N floats from p
// must be readable), for lanes that are every third pixel.
HWY_INLINE VF LoadEvery3(DF d, const float* p) {
  VF a, b, c;
  hn::LoadInterleaved3(d, p, a, b, c);
  return a;
}

// PointAt's arithmetic from the 4 depths around (fx, fy), lanes `inR` in range.
HWY_INLINE V3 PointFromDepths(DF d, const GatherContext& c, VF fx, VF fy, VF tx, VF ty, VF d00, VF d10, VF d01, VF d11,
                              MF inR, MF* ok) {
  const VF zero = hn::Zero(d);
  const MF all4 = hn::And(hn::And(hn::Gt(d00, zero), hn::Gt(d10, zero)), hn::And(hn::Gt(d01, zero), hn::Gt(d11, zero)));
  const VF top = hn::Add(d00, hn::Mul(tx, hn::Sub(d10, d00))), bottom = hn::Add(d01, hn::Mul(tx, hn::Sub(d11, d01)));
  const VF bil = hn::Add(top, hn::Mul(ty, hn::Sub(bottom, top)));
  const MF right = hn::Ge(tx, hn::Set(d, 0.5f)), down = hn::Ge(ty, hn::Set(d, 0.5f));
  const VF nearest = hn::IfThenElse(right, hn::IfThenElse(down, d11, d10), hn::IfThenElse(down, d01, d00));
  const VF depth = hn::IfThenElse(all4, bil, nearest);
  *ok = hn::And(inR, hn::And(hn::Or(all4, hn::Gt(nearest, zero)), hn::Le(depth, hn::Set(d, 1.0f))));
  const VF ndcX = hn::Sub(hn::Mul(hn::Add(fx, hn::Set(d, 0.5f)), hn::Set(d, 2.0f / float(c.width))), hn::Set(d, 1.0f));
  const VF ndcY = hn::Add(hn::Mul(hn::Add(fy, hn::Set(d, 0.5f)), hn::Set(d, -2.0f / float(c.height))), hn::Set(d, 1.0f));
  const float* m = c.viewFromClip;
  VF v[4];
  for (int r = 0; r < 4; ++r)
    v[r] = hn::Add(hn::Add(hn::Add(hn::Mul(hn::Set(d, m[r]), ndcX), hn::Mul(hn::Set(d, m[4 + r]), ndcY)),
                           hn::Mul(hn::Set(d, m[8 + r]), depth)),
                   hn::Set(d, m[12 + r]));
  const VF inv = hn::Div(hn::Set(d, 1.0f), v[3]);
  return V3{hn::Mul(v[0], inv), hn::Mul(v[1], inv), hn::Min(hn::Mul(v[2], inv), hn::Set(d, -1e-30f))};
}

// PointAt on lanes `active` (others read pixel 0 and report false).
HWY_INLINE V3 PointAt(DF d, const GatherContext& c, VF fx, VF fy, MF active, MF* ok) {
  const DI di;
  const MF inR = hn::And(active, hn::And(hn::And(hn::Ge(fx, hn::Zero(d)), hn::Ge(fy, hn::Zero(d))),
                                         hn::And(hn::Le(fx, hn::Set(d, float(c.width - 1))),
                                                 hn::Le(fy, hn::Set(d, float(c.height - 1))))));
  fx = hn::IfThenElseZero(inR, fx);
  fy = hn::IfThenElseZero(inR, fy);
  const VI x0 = hn::ConvertTo(di, fx), y0 = hn::ConvertTo(di, fy);
  const VI x1 = hn::Min(hn::Add(x0, hn::Set(di, 1)), hn::Set(di, c.width - 1));
  const VI y1 = hn::Min(hn::Add(y0, hn::Set(di, 1)), hn::Set(di, c.height - 1));
  const VF tx = hn::Sub(fx, hn::ConvertTo(d, x0)), ty = hn::Sub(fy, hn::ConvertTo(d, y0));
  const VI stride = hn::Set(di, c.stride);
  const VI r0 = hn::Mul(y0, stride), r1 = hn::Mul(y1, stride);
  const VF d00 = hn::GatherIndex(d, c.depth, hn::Add(r0, x0)), d10 = hn::GatherIndex(d, c.depth, hn::Add(r0, x1));
  const VF d01 = hn::GatherIndex(d, c.depth, hn::Add(r1, x0)), d11 = hn::GatherIndex(d, c.depth, hn::Add(r1, x1));
  return PointFromDepths(d, c, fx, fy, tx, ty, d00, d10, d01, d11, inR, ok);
}

// PointAt for lanes spaced 3 pixels apart in one row (fx = x - a, fy = y - b, the same a and b
// in every lane): when every lane's 4 pixels lie inside the image at the same offsets from its
// pixel, 4 contiguous loads replace the 4 gathers. Same values as PointAt on the lanes it
// reports; otherwise it is PointAt.
HWY_INLINE V3 PointAtEvery3(DF d, const GatherContext& c, VF fx, VF fy, MF active, MF* ok) {
  const DI di;
  const size_t N = hn::Lanes(d);
  const VF zero = hn::Zero(d);
  const MF inside = hn::And(hn::And(hn::Ge(fx, zero), hn::Ge(fy, zero)),
                            hn::And(hn::Lt(fx, hn::Set(d, float(c.width - 1))), hn::Lt(fy, hn::Set(d, float(c.height - 1)))));
  if (!hn::AllTrue(d, inside)) return PointAt(d, c, fx, fy, active, ok);
  const VI x0 = hn::ConvertTo(di, fx);
  const int first = hn::GetLane(x0), y0 = int(hn::GetLane(hn::ConvertTo(di, fy)));
  const VI expected = hn::Add(hn::Set(di, first), hn::Mul(hn::Iota(di, 0), hn::Set(di, 3)));
  if (!hn::AllTrue(di, hn::Eq(x0, expected)) || first + 3 * int(N) + 1 > c.width) return PointAt(d, c, fx, fy, active, ok);
  const float* row0 = c.depth + size_t(y0) * size_t(c.stride) + size_t(first);
  const float* row1 = row0 + c.stride;
  const VF tx = hn::Sub(fx, hn::ConvertTo(d, x0)), ty = hn::Sub(fy, hn::ConvertTo(d, hn::Set(di, y0)));
  return PointFromDepths(d, c, fx, fy, tx, ty, LoadEvery3(d, row0), LoadEvery3(d, row0 + 1), LoadEvery3(d, row1),
                         LoadEvery3(d, row1 + 1), active, ok);
}

// PixelPoint's twin.
HWY_INLINE V3 PixelPointV(DF d, const float* rx, const float* ry, VF ndcX, VF ndcY, VF z) {
  const VF ax = hn::Add(hn::Mul(ndcX, hn::Set(d, rx[0])), hn::Set(d, rx[1]));
  const VF bx = hn::Add(hn::Mul(ndcX, hn::Set(d, rx[2])), hn::Set(d, rx[3]));
  const VF ay = hn::Add(hn::Mul(ndcY, hn::Set(d, ry[0])), hn::Set(d, ry[1]));
  const VF by = hn::Add(hn::Mul(ndcY, hn::Set(d, ry[2])), hn::Set(d, ry[3]));
  return V3{hn::Add(hn::Mul(z, ax), bx), hn::Add(hn::Mul(z, ay), by), z};
}

// PixelAt on lanes `active` (others read pixel 0 and report false): the set-up's point at
// integer pixel (x, y).
HWY_INLINE V3 PixelAtV(DF d, const GatherContext& c, VI x, VI y, MF active, MF* ok) {
  const DI di;
  const hn::Mask<DI> in = hn::And(hn::RebindMask(di, active),
                                  hn::And(hn::And(GeI(x, hn::Zero(di)), GeI(y, hn::Zero(di))),
                                          hn::And(hn::Lt(x, hn::Set(di, c.width)), hn::Lt(y, hn::Set(di, c.height)))));
  const VI idx = hn::IfThenElseZero(in, hn::Add(hn::Mul(y, hn::Set(di, c.stride)), x));
  const VF z = hn::GatherIndex(d, c.posZ, idx);
  *ok = hn::And(hn::RebindMask(d, in), hn::Lt(z, hn::Zero(d)));
  const VF ndcX = hn::Sub(hn::Mul(hn::Add(hn::ConvertTo(d, x), hn::Set(d, 0.5f)), hn::Set(d, 2.0f / float(c.width))),
                          hn::Set(d, 1.0f));
  const VF ndcY = hn::Add(hn::Mul(hn::Add(hn::ConvertTo(d, y), hn::Set(d, 0.5f)), hn::Set(d, -2.0f / float(c.height))),
                          hn::Set(d, 1.0f));
  return PixelPointV(d, c.rayX, c.rayY, ndcX, ndcY, z);
}

struct Accum {
  VF cosMax, occlusion;
};

// AddCandidate's twin; returns the lanes where o is now the winner.
HWY_INLINE MF AddCandidate(DF d, const GatherContext& c, const Side& f, V3 p, V3 o, MF take, VF unocc, Accum* a) {
  const V3 w = Sub(o, p);
  const VF d2 = Dot(w, w);
  const MF okD = hn::And(take, hn::Gt(d2, hn::Set(d, 1e-20f)));
  const VF raw = hn::Div(Dot(w, f.v), hn::Sqrt(hn::IfThenElse(okD, d2, hn::Set(d, 1.0f))));
  const VF weight = hn::Div(hn::Set(d, 1.0f), hn::Add(hn::Set(d, 1.0f), hn::Mul(d2, hn::Set(d, c.invRadius2))));
  const VF low = hn::Neg(f.sg);
  if (c.falloffLerp) {
    const VF cl = hn::Add(low, hn::Mul(weight, hn::Sub(raw, low)));
    const MF wins = hn::And(okD, hn::Gt(cl, a->cosMax));
    a->cosMax = hn::IfThenElse(okD, hn::Max(a->cosMax, cl), a->cosMax);
    return wins;
  }
  const MF above = hn::And(okD, hn::Gt(raw, low));
  if (hn::AllFalse(d, above)) return above;  // below every lane's tangent: nothing to add
  const VF occ = hn::Mul(weight, hn::Sub(unocc, SideVisibility(d, f, raw)));
  const MF wins = hn::And(above, hn::Gt(occ, a->occlusion));
  a->occlusion = hn::IfThenElse(above, hn::Max(a->occlusion, occ), a->occlusion);
  return wins;
}

// The uint16 occluder entries at `index` (lanes `active`; others read entry 0).
HWY_INLINE VI GatherOccluder(const GatherContext& c, VI index, MF active) {
  const DI di;
  const VI offsets = hn::ShiftLeft<1>(hn::IfThenElseZero(hn::RebindMask(di, active), index));
  const VI raw = hn::GatherOffset(di, reinterpret_cast<const int32_t*>(c.occluders), offsets);
  return hn::And(raw, hn::Set(di, 0xFFFF));
}

// SamplePixel's twin: lanes' line starts (major0, minor0) and sample indices j.
HWY_INLINE void SamplePixelV(const GatherDirection& g, VI major0, VI minor0, VI j, VI* x, VI* y) {
  const DI di;
  const VI major = hn::Add(major0, hn::Mul(j, hn::Set(di, g.stepMajorI)));
  const VI minor = hn::Add(minor0, hn::Mul(j, hn::Set(di, g.stepMinorI)));
  *x = g.majorX ? major : minor;
  *y = g.majorX ? minor : major;
}

// A vector of receivers: the pixels xi of row `row` (lanes with xi >= width read pixel 0 and are
// not `valid`), their positions, normals and view directions (ViewDirection's twin).
struct Receivers {
  VI xc;
  V3 p, n, v;
  MF valid;
};
HWY_INLINE Receivers LoadReceivers(DF d, const GatherContext& c, size_t row, VI xi, int xEnd, bool every3 = false,
                                   int xFirst = 0) {
  const DI di;
  const VF one = hn::Set(d, 1.0f);
  Receivers r;
  const MF lane = hn::RebindMask(d, hn::Lt(xi, hn::Set(di, xEnd)));
  r.xc = hn::IfThenElseZero(hn::RebindMask(di, lane), xi);
  if (every3 && xFirst + 3 * int(hn::Lanes(d)) <= c.width) {
    // Lanes every third pixel inside the row: contiguous loads (lanes past xEnd are masked).
    const size_t at = row + size_t(xFirst);
    r.p = V3{LoadEvery3(d, c.posX + at), LoadEvery3(d, c.posY + at), LoadEvery3(d, c.posZ + at)};
    r.n = V3{LoadEvery3(d, c.nrmX + at), LoadEvery3(d, c.nrmY + at), LoadEvery3(d, c.nrmZ + at)};
  } else {
    const VI idx = hn::Add(hn::Set(di, int32_t(row)), r.xc);
    r.p = V3{hn::GatherIndex(d, c.posX, idx), hn::GatherIndex(d, c.posY, idx), hn::GatherIndex(d, c.posZ, idx)};
    r.n = V3{hn::GatherIndex(d, c.nrmX, idx), hn::GatherIndex(d, c.nrmY, idx), hn::GatherIndex(d, c.nrmZ, idx)};
  }
  r.valid = hn::And(lane, hn::Lt(r.p.z, hn::Zero(d)));
  if (c.perspective) {
    r.v = Scale(r.p, hn::Div(hn::Set(d, -1.0f), hn::Sqrt(hn::IfThenElse(r.valid, Dot(r.p, r.p), one))));
  } else {
    r.v = Splat(d, c.orthoView);
  }
  return r;
}

void GatherRowImpl(const GatherContext& c, int y, int x0, int x1) {
  const DF d;
  const DI di;
  const size_t N = hn::Lanes(d);
  const size_t row = size_t(y) * size_t(c.stride);
  const VF yf = hn::Set(d, float(y));
  const VI iota3 = hn::Mul(hn::Iota(di, 0), hn::Set(di, 3));
  HWY_ALIGN float outPartial[64], outOpen[64], outWeight[kWinnerSlots][64];
  HWY_ALIGN int32_t outWinner[kWinnerSlots][64];
  const V3 txy = Splat(d, c.txy);
  const VF one = hn::Set(d, 1.0f), zero = hn::Zero(d);
  for (int r = 0; r < 3 && x0 + r < x1; ++r) {
    int sliceList[90];
    const int gathered = Lsao::GatheredSlices(x0 + r, y, c.slices, c.interleave, sliceList);
    const int count = (x1 - x0 - r + 2) / 3;  // pixels x0 + r, x0 + r + 3, ... below x1
    for (int i0 = 0; i0 < count; i0 += int(N)) {
      const Receivers rc = LoadReceivers(d, c, row, hn::Add(hn::Set(di, x0 + r + 3 * i0), iota3), x1, true, x0 + r + 3 * i0);
      const VI xc = rc.xc;
      const V3 p = rc.p, n = rc.n, v = rc.v;
      const MF valid = rc.valid;
      const VF xf = hn::ConvertTo(d, xc);
      VF sum = zero, open = zero;
      const VI noneI = hn::Set(di, -1);
      VI winnerV[kWinnerSlots] = {noneI, noneI, noneI, noneI};
      VF winnerW[kWinnerSlots] = {zero, zero, zero, zero};
      // Two slices (4 sides) at a time, in stages, so that each stage's gathers are independent
      // of each other and overlap: line starts, then occluder entries, then candidate points,
      // then the arithmetic. (One side after the other waited on three dependent gathers.)
      for (int g0 = 0; g0 < gathered; g0 += 2) {
        const int pairCount = std::min(2, gathered - g0);
        const int sides = 2 * pairCount;
        Side f[4];
        MF okSide[4], c1[4], c3[4], okO[4][3];
        VF weight[2], unocc[4], t[4];
        VI lc[4], major0[4], minor0[4], j1[4], occ1[4], occ0[4];
        MF okLine[4];
        V3 o[4][3];
        for (int q = 0; q < pairCount; ++q) {
          const int k = sliceList[g0 + q];
          const V3 t0 = Splat(d, c.towards[2 * k]);
          weight[q] = SliceWeight(d, v, t0, txy, c.span[k]);
          MF ok;
          f[2 * q] = MakeSide(d, v, t0, n, &ok);
          okSide[2 * q] = okSide[2 * q + 1] = hn::And(ok, valid);
          f[2 * q + 1] = OtherSide(f[2 * q]);
          open = hn::IfThenElse(okSide[2 * q], hn::Add(open, hn::Mul(weight[q], UnoccludedSlice(d, f[2 * q]))), open);
        }
        for (int sd = 0; sd < sides; ++sd) {
          const GatherDirection& gd = c.dirs[2 * sliceList[g0 + sd / 2] + sd % 2];
          const VF major = gd.majorX ? xf : yf, minor = gd.majorX ? yf : xf;
          const VF lineF = hn::Div(hn::Sub(hn::Sub(minor, hn::Mul(hn::Set(d, gd.slope), major)), hn::Set(d, gd.interceptMin)),
                                   hn::Set(d, gd.spacing));
          const VI l = hn::ConvertTo(di, hn::Floor(hn::Add(lineF, hn::Set(d, 0.5f))));
          okLine[sd] = hn::And(okSide[sd], hn::RebindMask(d, hn::And(GeI(l, hn::Zero(di)), hn::Lt(l, hn::Set(di, gd.lines)))));
          lc[sd] = hn::IfThenElseZero(hn::RebindMask(di, okLine[sd]), l);
          const VI startAt = hn::ShiftLeft<1>(hn::Add(lc[sd], hn::Set(di, int32_t(gd.firstLine))));
          major0[sd] = hn::GatherIndex(di, c.lineStart, startAt);
          minor0[sd] = hn::GatherIndex(di, c.lineStart + 1, startAt);
        }
        MF in0[4];
        VI oIdx[4][3];
        const VI strideI = hn::Set(di, c.stride);
        for (int sd = 0; sd < sides; ++sd) {
          const GatherDirection& gd = c.dirs[2 * sliceList[g0 + sd / 2] + sd % 2];
          const VF major = gd.majorX ? xf : yf;
          t[sd] = hn::Div(hn::Sub(major, hn::ConvertTo(d, major0[sd])), hn::Set(d, gd.stepMajor));
          j1[sd] = hn::ConvertTo(di, hn::Ceil(t[sd]));
          const VI spl = hn::Set(di, gd.samplesPerLine);
          const VI base = hn::Add(hn::Set(di, int32_t(gd.offset)), lc[sd]);  // entry j at base + j lines
          const VI lines = hn::Set(di, gd.lines);
          const VI j0 = hn::Sub(j1[sd], hn::Set(di, 1));
          const MF in1 = hn::And(okLine[sd], hn::RebindMask(d, hn::And(GeI(j1[sd], hn::Zero(di)), hn::Lt(j1[sd], spl))));
          in0[sd] = hn::And(okLine[sd], hn::RebindMask(d, hn::And(GeI(j1[sd], hn::Set(di, 1)), hn::Lt(j0, spl))));
          occ1[sd] = GatherOccluder(c, hn::Add(base, hn::Mul(j1[sd], lines)), in1);
          occ0[sd] = GatherOccluder(c, hn::Add(base, hn::Mul(j0, lines)), in0[sd]);
          c1[sd] = in1;
        }
        for (int sd = 0; sd < sides; ++sd) {
          const GatherDirection& gd = c.dirs[2 * sliceList[g0 + sd / 2] + sd % 2];
          const VI spl = hn::Set(di, gd.samplesPerLine);
          const VI none = hn::Set(di, Lsao::kNoOccluder);
          const VF minAhead = hn::Set(d, gd.minAhead);
          VI ox, oy;
          // The occluder of the next sample (at least minAhead upstream).
          c1[sd] = hn::And(c1[sd], hn::And(hn::RebindMask(d, hn::Ne(occ1[sd], none)),
                                            hn::Ge(hn::Sub(t[sd], hn::ConvertTo(d, occ1[sd])), minAhead)));
          SamplePixelV(gd, major0[sd], minor0[sd], occ1[sd], &ox, &oy);
          o[sd][0] = PixelAtV(d, c, ox, oy, c1[sd], &okO[sd][0]);
          oIdx[sd][0] = hn::Add(hn::Mul(oy, strideI), ox);
          // The previous sample's occluder.
          const MF beyond = hn::RebindMask(d, GeI(j1[sd], spl));
          c3[sd] = hn::And(in0[sd], hn::And(hn::RebindMask(d, hn::Ne(occ0[sd], none)),
                                             hn::Or(beyond, hn::RebindMask(d, hn::Ne(occ0[sd], occ1[sd])))));
          SamplePixelV(gd, major0[sd], minor0[sd], occ0[sd], &ox, &oy);
          o[sd][1] = PixelAtV(d, c, ox, oy, c3[sd], &okO[sd][1]);
          oIdx[sd][1] = hn::Add(hn::Mul(oy, strideI), ox);
          // The near-field sample, off the pixel grid (bilinear depth; see GatherRowScalar); its
          // light is the nearest pixel's.
          okO[sd][2] = hn::FirstN(d, 0);
          oIdx[sd][2] = noneI;
          if (c.nearField > 0) {
            const VF nx = hn::Sub(xf, hn::Mul(hn::Set(d, c.nearField), hn::Set(d, gd.dirX)));
            const VF ny = hn::Sub(yf, hn::Mul(hn::Set(d, c.nearField), hn::Set(d, gd.dirY)));
            o[sd][2] = PointAtEvery3(d, c, nx, ny, okSide[sd], &okO[sd][2]);
            if (c.winner) {
              const VF half = hn::Set(d, 0.5f);
              const VI rx = hn::ConvertTo(di, hn::Floor(hn::Add(nx, half))), ry = hn::ConvertTo(di, hn::Floor(hn::Add(ny, half)));
              oIdx[sd][2] = hn::Add(hn::Mul(ry, strideI), rx);
            }
          } else {
            o[sd][2] = p;
          }
        }
        for (int sd = 0; sd < sides; ++sd) {
          unocc[sd] = c.falloffLerp ? zero : SideVisibility(d, f[sd], hn::Neg(f[sd].sg));
          Accum acc{hn::Neg(f[sd].sg), zero};
          VI best = noneI;
          for (int cand = 0; cand < 3; ++cand) {
            const MF wins = AddCandidate(d, c, f[sd], p, o[sd][cand], okO[sd][cand], unocc[sd], &acc);
            if (c.winner) best = hn::IfThenElse(hn::RebindMask(di, wins), oIdx[sd][cand], best);
          }
          const VF vis = c.falloffLerp ? SideVisibility(d, f[sd], acc.cosMax) : hn::Sub(unocc[sd], acc.occlusion);
          sum = hn::IfThenElse(okSide[sd], hn::Add(sum, hn::Mul(weight[sd / 2], vis)), sum);
          // OccludedPart's twin, kept where the scalar code keeps it (a winner on a valid side).
          if (c.winner && g0 + sd / 2 < 2) {
            const VF part =
                c.falloffLerp ? hn::Max(zero, hn::Sub(SideVisibility(d, f[sd], hn::Neg(f[sd].sg)), vis)) : acc.occlusion;
            const MF keep = hn::And(okSide[sd], hn::RebindMask(d, GeI(best, hn::Zero(di))));
            const int slot = 2 * (g0 + sd / 2) + sd % 2;
            winnerV[slot] = hn::IfThenElse(hn::RebindMask(di, keep), best, noneI);
            winnerW[slot] = hn::IfThenElseZero(keep, hn::Mul(weight[sd / 2], part));
          }
        }
      }
      hn::Store(hn::IfThenElse(valid, sum, one), d, outPartial);
      hn::Store(hn::IfThenElse(valid, open, one), d, outOpen);
      if (c.winner)
        for (int sl = 0; sl < kWinnerSlots; ++sl) {
          hn::Store(hn::IfThenElse(hn::RebindMask(di, valid), winnerV[sl], noneI), di, outWinner[sl]);
          hn::Store(hn::IfThenElseZero(valid, winnerW[sl]), d, outWeight[sl]);
        }
      for (size_t k = 0; k < N; ++k) {
        const int x = x0 + r + 3 * (i0 + int(k));
        if (x >= x1) break;
        c.partial[row + size_t(x)] = outPartial[k];
        c.unoccluded[row + size_t(x)] = outOpen[k];
        if (c.winner)
          for (int sl = 0; sl < kWinnerSlots; ++sl) {
            c.winner[(row + size_t(x)) * kWinnerSlots + size_t(sl)] = outWinner[sl][k];
            c.winnerWeight[(row + size_t(x)) * kWinnerSlots + size_t(sl)] = outWeight[sl][k];
          }
      }
    }
  }
}

HWY_INLINE void SweepScore(DF d, V3 q, V3 vq, V3 o, float bias, float invRadius2, VF* cosv, VF* score) {
  const V3 w = Sub(o, q);
  const VF d2 = Dot(w, w);
  const MF ok = hn::Gt(d2, hn::Set(d, 1e-20f));
  const VF c = hn::Div(Dot(w, vq), hn::Sqrt(hn::IfThenElse(ok, d2, hn::Set(d, 1.0f))));
  const VF e = hn::Max(hn::Zero(d), hn::Add(c, hn::Set(d, bias)));
  const VF f = hn::Div(hn::Set(d, 1.0f), hn::Add(hn::Set(d, 1.0f), hn::Mul(d2, hn::Set(d, invRadius2))));
  *cosv = hn::IfThenElse(ok, c, hn::Set(d, -1.0f));
  *score = hn::IfThenElseZero(ok, hn::Mul(hn::Mul(e, e), f));
}

// A gang of lines in lock step, one lane per line; each lane's ring stack lives in
// stack[entry * N + lane]. Lanes are lines, not samples: a line's samples depend on each other
// through the stack (each receiver pops what the next one sees), so they cannot run side by
// side; lines are independent. (The "lines or samples" choice has one answer here.)
void SweepLinesImpl(const GatherContext& c, int di, int l0, int l1) {
  const DF d;
  const DI di32;
  const int N = int(hn::Lanes(d));
  const GatherDirection& g = c.dirs[di];
  const int kStack = c.stackSize;  // a power of two, at most 64; N is at most 16 lanes
  HWY_ALIGN float sx[65 * 16], sy[65 * 16], sz[65 * 16];  // the last row takes lanes without a point
  HWY_ALIGN int32_t sIdx[65 * 16];
  const hn::Rebind<uint16_t, DI> d16;
  constexpr int kPrefetchAhead = 4;
  const VI lane = hn::Iota(di32, 0);
  const VI kS = hn::Set(di32, kStack), one = hn::Set(di32, 1), zeroI = hn::Zero(di32);
  const VF eps = hn::Set(d, 1e-3f);
  for (int lb = l0; lb < l1; lb += N) {
    const VI lineI = hn::Add(hn::Set(di32, lb), lane);
    const MF live = hn::RebindMask(d, hn::Lt(lineI, hn::Set(di32, l1)));
    const VI lineC = hn::IfThenElse(hn::RebindMask(di32, live), lineI, hn::Set(di32, lb));
    const VI startAt = hn::ShiftLeft<1>(hn::Add(lineC, hn::Set(di32, int32_t(g.firstLine))));
    const VI major0 = hn::GatherIndex(di32, c.lineStart, startAt);
    const VI minor0 = hn::GatherIndex(di32, c.lineStart + 1, startAt);
    VI count = zeroI, top = zeroI;
    for (int j = 0; j < g.samplesPerLine; ++j) {
      VI px, py;
      {
        // The samples a few steps ahead: a gang's lanes lie on up to 16 rows and move a step a
        // sample, so the hardware's prefetchers miss them.
        SamplePixelV(g, major0, minor0, hn::Set(di32, j + kPrefetchAhead), &px, &py);
        HWY_ALIGN int32_t ahead[16];
        const VI clampedX = hn::Min(hn::Max(px, zeroI), hn::Set(di32, c.width - 1));
        const VI clampedY = hn::Min(hn::Max(py, zeroI), hn::Set(di32, c.height - 1));
        hn::Store(hn::Add(hn::Mul(clampedY, hn::Set(di32, c.stride)), clampedX), di32, ahead);
        for (int k = 0; k < N; ++k) __builtin_prefetch(c.posZ + ahead[k]);
      }
      SamplePixelV(g, major0, minor0, hn::Set(di32, j), &px, &py);
      MF ok;
      const V3 q = PixelAtV(d, c, px, py, live, &ok);
      V3 vq;
      if (c.perspective) {
        vq = Scale(q, hn::Div(hn::Set(d, -1.0f), hn::Sqrt(hn::IfThenElse(ok, Dot(q, q), hn::Set(d, 1.0f)))));
      } else {
        vq = Splat(d, c.orthoView);
      }
      hn::Mask<DI> popping = hn::And(hn::RebindMask(di32, ok), hn::Gt(count, one));
      // After a pop the new top is the old second, whose score is known: one score per pop.
      VF cosTop = hn::Zero(d), scoreTop = hn::Zero(d);
      if (!hn::AllFalse(di32, popping)) {
        const VI ti = hn::Add(hn::Mul(top, hn::Set(di32, N)), lane);
        const V3 pt{hn::GatherIndex(d, sx, ti), hn::GatherIndex(d, sy, ti), hn::GatherIndex(d, sz, ti)};
        SweepScore(d, q, vq, pt, c.bias, c.invRadius2, &cosTop, &scoreTop);
      }
      for (int pops = 0; pops < kStack - 1 && !hn::AllFalse(di32, popping); ++pops) {
        const VI second = hn::And(hn::Add(top, hn::Set(di32, kStack - 1)), hn::Set(di32, kStack - 1));
        const VI si = hn::Add(hn::Mul(second, hn::Set(di32, N)), lane);
        const V3 ps{hn::GatherIndex(d, sx, si), hn::GatherIndex(d, sy, si), hn::GatherIndex(d, sz, si)};
        VF cosSecond, scoreSecond;
        SweepScore(d, q, vq, ps, c.bias, c.invRadius2, &cosSecond, &scoreSecond);
        const MF worse = hn::And(hn::Le(cosTop, hn::Add(cosSecond, eps)), hn::Le(scoreTop, hn::Add(scoreSecond, eps)));
        popping = hn::And(popping, hn::RebindMask(di32, worse));
        top = hn::IfThenElse(popping, second, top);
        count = hn::IfThenElse(popping, hn::Sub(count, one), count);
        cosTop = cosSecond;
        scoreTop = scoreSecond;
        popping = hn::And(popping, hn::Gt(count, one));
      }
      const hn::Mask<DI> okI = hn::RebindMask(di32, ok);
      const hn::Mask<DI> has = hn::And(okI, hn::Gt(count, zeroI));
      const VI topIdx = hn::GatherIndex(di32, sIdx, hn::Add(hn::Mul(top, hn::Set(di32, N)), lane));
      // This sample's occluder for lines lb.. (entry j of line l at offset + j lines + l: the
      // gang's entries are adjacent).
      const auto occ16 = hn::DemoteTo(d16, hn::IfThenElse(has, topIdx, hn::Set(di32, Lsao::kNoOccluder)));
      uint16_t* out = c.occluderOut + g.offset + size_t(j) * size_t(g.lines) + size_t(lb);
      if (lb + N <= l1) {
        hn::StoreU(occ16, d16, out);
      } else {
        hn::BlendedStore(occ16, hn::FirstN(d16, size_t(l1 - lb)), d16, out);
      }
      // Push: the next entry of the ring when the stack is not empty; lanes without a point
      // write to the spare row kStack.
      const VI next = hn::And(hn::Add(top, one), hn::Set(di32, kStack - 1));
      top = hn::IfThenElse(has, next, top);
      const VI slot = hn::Add(hn::Mul(hn::IfThenElse(okI, top, kS), hn::Set(di32, N)), lane);
      hn::ScatterIndex(q.x, d, sx, slot);
      hn::ScatterIndex(q.y, d, sy, slot);
      hn::ScatterIndex(q.z, d, sz, slot);
      hn::ScatterIndex(hn::Set(di32, j), di32, sIdx, slot);
      count = hn::IfThenElse(okI, hn::Min(hn::Add(count, one), kS), count);
    }
  }
}

// Lanes are consecutive pixels of a row; every lane marches `steps` samples a side (a lane
// whose march left the screen stops taking samples, as the scalar loop breaks).
void HorizonRowImpl(const HorizonContext& hc, int y) {
  const GatherContext& c = *hc.gc;
  const DF d;
  const DI di;
  const int N = int(hn::Lanes(d));
  const size_t row = size_t(y) * size_t(c.stride);
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  const VF yf = hn::Set(d, float(y));
  const V3 txy = Splat(d, c.txy);
  const VI iota = hn::Iota(di, 0);
  const VF wMax = hn::Set(d, float(c.width - 1)), hMax = hn::Set(d, float(c.height - 1));
  HWY_ALIGN float out[64];
  for (int x0 = 0; x0 < c.width; x0 += N) {
    const Receivers rc = LoadReceivers(d, c, row, hn::Add(hn::Set(di, x0), iota), c.width);
    const VI xc = rc.xc;
    const V3 p = rc.p, n = rc.n, v = rc.v;
    const MF valid = rc.valid;
    const VF projected = hn::Div(hn::Set(d, hc.radiusPx), c.perspective ? hn::IfThenElse(valid, hn::Neg(p.z), one) : one);
    const VF spacing = hn::Div(hn::Mul(hn::Set(d, 4.0f), projected), hn::Set(d, float(hc.steps)));
    const VF first = hn::Mul(hn::Set(d, 0.5f), spacing);
    const VF xf = hn::ConvertTo(d, xc);
    VF sum = zero, open = zero;
    for (int dIdx = 0; dIdx < 2 * hc.slices; ++dIdx) {
      const int k = dIdx / 2;
      const V3 t0 = Splat(d, hc.towards[2 * k]);
      const VF weight = SliceWeight(d, v, t0, txy, hc.span);
      MF okSide;
      const Side front = MakeSide(d, v, t0, n, &okSide);
      okSide = hn::And(okSide, valid);
      const Side f = dIdx % 2 ? OtherSide(front) : front;
      if (dIdx % 2 == 0)
        open = hn::IfThenElse(okSide, hn::Add(open, hn::Mul(weight, UnoccludedSlice(d, front))), open);
      const VF unocc = c.falloffLerp ? zero : SideVisibility(d, f, hn::Neg(f.sg));
      Accum acc{hn::Neg(f.sg), zero};
      const VF dx = hn::Set(d, hc.dirX[dIdx]), dy = hn::Set(d, hc.dirY[dIdx]);
      MF alive = okSide;
      for (int i = 0; i < hc.steps && !hn::AllFalse(d, alive); ++i) {
        const VF t = hn::Add(first, hn::Mul(hn::Set(d, float(i)), spacing));
        const VF ox = hn::Sub(xf, hn::Mul(t, dx)), oy = hn::Sub(yf, hn::Mul(t, dy));
        const MF in = hn::And(hn::And(hn::Ge(ox, zero), hn::Ge(oy, zero)), hn::And(hn::Le(ox, wMax), hn::Le(oy, hMax)));
        alive = hn::And(alive, in);
        MF okO;
        const V3 o = PointAt(d, c, ox, oy, alive, &okO);
        AddCandidate(d, c, f, p, o, okO, unocc, &acc);
      }
      const VF vis = c.falloffLerp ? SideVisibility(d, f, acc.cosMax) : hn::Sub(unocc, acc.occlusion);
      sum = hn::IfThenElse(okSide, hn::Add(sum, hn::Mul(weight, vis)), sum);
    }
    const MF pos = hn::Gt(open, zero);
    VF value = hn::IfThenElse(pos, hn::Div(sum, hn::IfThenElse(pos, open, one)), one);
    value = hn::Min(hn::Max(value, hn::Set(d, 0.03f)), one);
    hn::Store(hn::IfThenElse(valid, value, one), d, out);
    for (int kk = 0; kk < N && x0 + kk < c.width; ++kk) hc.ao[row + size_t(x0 + kk)] = out[kk];
  }
}

void SetupRowImpl(const SetupContext& c, int y) {
  const DF d;
  const DI di;
  const hn::Rebind<uint8_t, DI> d8;
  const int N = int(hn::Lanes(d));
  const size_t row = size_t(y) * size_t(c.strideF), rowB = size_t(y) * size_t(c.strideB);
  const float* m = c.viewFromClip;
  const float* rot = c.viewFromWorld;
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  const VF ndcY = hn::Set(d, (float(y) + 0.5f) * (-2.0f / float(c.height)) + 1.0f);
  const VI iota = hn::Iota(di, 0);
  int x = 0;
  for (; x + N <= c.width; x += N) {
    const size_t i = row + size_t(x);
    const VF depth = hn::LoadU(d, c.depth + i);
    const VI cov = hn::PromoteTo(di, hn::LoadU(d8, c.coverage + rowB + size_t(x)));
    const MF valid = hn::And(hn::RebindMask(d, hn::Ne(cov, hn::Zero(di))),
                             hn::And(hn::Gt(depth, zero), hn::Le(depth, one)));
    hn::StoreU(hn::IfThenElseZero(valid, depth), d, c.validDepth + i);
    const VF xf = hn::ConvertTo(d, hn::Add(hn::Set(di, x), iota));
    const VF ndcX = hn::Sub(hn::Mul(hn::Add(xf, hn::Set(d, 0.5f)), hn::Set(d, 2.0f / float(c.width))), one);
    VF v[4];
    for (int r = 2; r < 4; ++r)
      v[r] = hn::Add(hn::Add(hn::Add(hn::Mul(hn::Set(d, m[r]), ndcX), hn::Mul(hn::Set(d, m[4 + r]), ndcY)),
                             hn::Mul(hn::Set(d, m[8 + r]), depth)),
                     hn::Set(d, m[12 + r]));
    const VF inv = hn::Div(one, hn::IfThenElse(valid, v[3], one));
    const V3 p = PixelPointV(d, c.rayX, c.rayY, ndcX, ndcY, hn::Min(hn::Mul(v[2], inv), hn::Set(d, -1e-30f)));
    hn::StoreU(hn::IfThenElseZero(valid, p.x), d, c.posX + i);
    hn::StoreU(hn::IfThenElseZero(valid, p.y), d, c.posY + i);
    hn::StoreU(hn::IfThenElse(valid, p.z, one), d, c.posZ + i);
    const VF nx = hn::LoadU(d, c.normalX + i), ny = hn::LoadU(d, c.normalY + i), nz = hn::LoadU(d, c.normalZ + i);
    VF n[3];
    for (int r = 0; r < 3; ++r)
      n[r] = hn::Add(hn::Add(hn::Mul(hn::Set(d, rot[r]), nx), hn::Mul(hn::Set(d, rot[3 + r]), ny)),
                     hn::Mul(hn::Set(d, rot[6 + r]), nz));
    const VF l2 = hn::Add(hn::Add(hn::Mul(n[0], n[0]), hn::Mul(n[1], n[1])), hn::Mul(n[2], n[2]));
    const MF okN = hn::Gt(l2, hn::Set(d, 1e-12f));
    const VF il = hn::IfThenElseZero(okN, hn::Div(one, hn::Sqrt(hn::IfThenElse(okN, l2, one))));
    hn::StoreU(hn::IfThenElseZero(valid, hn::Mul(n[0], il)), d, c.nrmX + i);
    hn::StoreU(hn::IfThenElseZero(valid, hn::Mul(n[1], il)), d, c.nrmY + i);
    hn::StoreU(hn::IfThenElseZero(valid, hn::IfThenElse(okN, hn::Mul(n[2], il), one)), d, c.nrmZ + i);
  }
  for (; x < c.width; ++x) SetupPixel(c, x, y);
}

// FilterTap's twin (lsao_scalar.h) on lanes: the tap at plane index j of centre p (normal n).
// `take`: the lanes it counts on; returns its weight there.
HWY_INLINE VF FilterTapV(DF d, const float* const pos[3], const float* const nrm[3], size_t j, V3 p, V3 n, VF tau,
                         bool centre, MF* take) {
  const VF zero = hn::Zero(d);
  const V3 q{hn::LoadU(d, pos[0] + j), hn::LoadU(d, pos[1] + j), hn::LoadU(d, pos[2] + j)};
  *take = hn::Lt(q.z, zero);
  if (!centre) *take = hn::And(*take, hn::Lt(hn::Abs(Dot(n, Sub(q, p))), tau));
  const V3 nq{hn::LoadU(d, nrm[0] + j), hn::LoadU(d, nrm[1] + j), hn::LoadU(d, nrm[2] + j)};
  const VF cn = hn::Max(zero, Dot(n, nq));
  const VF c2 = hn::Mul(cn, cn);
  return centre ? hn::Set(d, 1.0f) : hn::Mul(c2, c2);
}

void FilterRowImpl(const GatherContext& c, int y) {
  const DF d;
  const int N = int(hn::Lanes(d));
  const size_t row = size_t(y) * size_t(c.stride);
  c.ao[row] = FilterPixel(c, 0, y);
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  int x = 1;
  // Interior vectors: x - 1 >= 0 and x + N <= width - 1, so every neighbour load is in the row.
  for (; x + N + 1 <= c.width; x += N) {
    const size_t i = row + size_t(x);
    const V3 p{hn::LoadU(d, c.posX + i), hn::LoadU(d, c.posY + i), hn::LoadU(d, c.posZ + i)};
    const MF valid = hn::Lt(p.z, zero);
    const VF U = hn::LoadU(d, c.unoccluded + i), P = hn::LoadU(d, c.partial + i);
    VF value = hn::IfThenElse(hn::Gt(U, zero), hn::Div(P, hn::IfThenElse(hn::Gt(U, zero), U, one)), one);
    if (c.filter) {
      const V3 n{hn::LoadU(d, c.nrmX + i), hn::LoadU(d, c.nrmY + i), hn::LoadU(d, c.nrmZ + i)};
      const VF tau = hn::Mul(hn::Set(d, 0.02f), hn::Neg(p.z));
      const float* const planePos[3] = {c.posX, c.posY, c.posZ};
      const float* const planeNrm[3] = {c.nrmX, c.nrmY, c.nrmZ};
      VF sumU = zero, sumV = zero;
      for (int dy = -1; dy <= 1; ++dy) {
        if (y + dy < 0 || y + dy >= c.height) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const size_t j = size_t(int64_t(i) + int64_t(dy) * c.stride + dx);
          MF take;
          const VF wgt = FilterTapV(d, planePos, planeNrm, j, p, n, tau, dx == 0 && dy == 0, &take);
          sumU = hn::IfThenElse(take, hn::Add(sumU, hn::Mul(wgt, hn::LoadU(d, c.unoccluded + j))), sumU);
          sumV = hn::IfThenElse(take, hn::Add(sumV, hn::Mul(wgt, hn::LoadU(d, c.partial + j))), sumV);
        }
      }
      const MF pos = hn::Gt(sumU, zero);
      value = hn::IfThenElse(pos, hn::Div(sumV, hn::IfThenElse(pos, sumU, one)), one);
    }
    value = hn::Min(hn::Max(value, hn::Set(d, 0.03f)), one);
    hn::StoreU(hn::IfThenElse(valid, value, one), d, c.ao + i);
  }
  for (; x < c.width; ++x) c.ao[row + size_t(x)] = FilterPixel(c, x, y);
}

// Lanes are consecutive pixels; a pixel's 4 slots are adjacent (LoadInterleaved4).
void DiffuseRawRowImpl(const DiffuseContext& c, int y) {
  const DF d;
  const DI di;
  const int N = int(hn::Lanes(d));
  const size_t row = size_t(y) * size_t(c.stride);
  const VI iota = hn::Iota(di, 0);
  for (int x = 0; x < c.width; x += N) {  // rows are padded to whole vectors
    const size_t i = row + size_t(x);
    const hn::Mask<DI> lane = hn::Lt(hn::Add(hn::Set(di, x), iota), hn::Set(di, c.width));
    VI win[kWinnerSlots];
    VF wgt[kWinnerSlots];
    hn::LoadInterleaved4(di, c.winner + i * kWinnerSlots, win[0], win[1], win[2], win[3]);
    hn::LoadInterleaved4(d, c.winnerWeight + i * kWinnerSlots, wgt[0], wgt[1], wgt[2], wgt[3]);
    VF sum[3] = {hn::Zero(d), hn::Zero(d), hn::Zero(d)};
    for (int s = 0; s < kWinnerSlots; ++s) {
      const hn::Mask<DI> has = hn::And(lane, GeI(win[s], hn::Zero(di)));
      if (hn::AllFalse(di, has)) continue;
      const VI at = hn::IfThenElseZero(has, win[s]);
      const MF hasF = hn::RebindMask(d, has);
      if (c.facing) {
        const V3 p{hn::LoadU(d, c.posX + i), hn::LoadU(d, c.posY + i), hn::LoadU(d, c.posZ + i)};
        const V3 o{hn::GatherIndex(d, c.posX, at), hn::GatherIndex(d, c.posY, at), hn::GatherIndex(d, c.posZ, at)};
        const V3 no{hn::GatherIndex(d, c.nrmX, at), hn::GatherIndex(d, c.nrmY, at), hn::GatherIndex(d, c.nrmZ, at)};
        const V3 w = Sub(o, p);
        const VF cosO = hn::Div(hn::Neg(Dot(w, no)), hn::Sqrt(hn::Max(Dot(w, w), hn::Set(d, 1e-20f))));
        wgt[s] = hn::Mul(wgt[s], hn::Max(hn::Zero(d), cosO));
      }
      VF rgb[3];
      gloam::HWY_NAMESPACE::DecodeRgbe(d, hn::BitCast(hn::RebindToUnsigned<DI>(), hn::GatherIndex(di, reinterpret_cast<const int32_t*>(c.lit), at)), rgb);
      if (c.maxLit > 0.0f) {
        const VF m = hn::Max(hn::Max(rgb[0], rgb[1]), rgb[2]);
        const VF cap = hn::Set(d, c.maxLit);
        const VF sc = hn::IfThenElse(hn::Gt(m, cap), hn::Div(cap, m), hn::Set(d, 1.0f));
        for (int k = 0; k < 3; ++k) rgb[k] = hn::Mul(rgb[k], sc);
      }
      for (int k = 0; k < 3; ++k) sum[k] = hn::IfThenElse(hasF, hn::Add(sum[k], hn::Mul(wgt[s], rgb[k])), sum[k]);
    }
    for (int k = 0; k < 3; ++k) hn::Store(sum[k], d, c.raw[k] + i);
  }
}

// DiffuseFilterPixel's twin on interior vectors: x - step >= 0 and x + N - 1 + step <= width - 1,
// so every tap's load lies in its row.
void DiffuseFilterRowImpl(const DiffuseContext& c, int y, bool second) {
  const DF d;
  const int N = int(hn::Lanes(d));
  const size_t row = size_t(y) * size_t(c.stride);
  const int step = second ? 3 : 1;
  const int reach = c.filter ? 1 : 0;
  const float* in[4] = {second ? c.sum[0] : c.raw[0], second ? c.sum[1] : c.raw[1], second ? c.sum[2] : c.raw[2],
                        second ? c.sum[3] : c.unoccluded};
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f), pi = hn::Set(d, bsdf::kPi);
  const float* const pos[3] = {c.posX, c.posY, c.posZ};
  const float* const nrm[3] = {c.nrmX, c.nrmY, c.nrmZ};
  int x = 0;
  for (; x < std::min(step, c.width); ++x) DiffuseFilterPixel(c, x, y, second);
  for (; x + N - 1 + step <= c.width - 1; x += N) {
    const size_t i = row + size_t(x);
    const V3 p{hn::LoadU(d, c.posX + i), hn::LoadU(d, c.posY + i), hn::LoadU(d, c.posZ + i)};
    const MF valid = hn::Lt(p.z, zero);
    const V3 n{hn::LoadU(d, c.nrmX + i), hn::LoadU(d, c.nrmY + i), hn::LoadU(d, c.nrmZ + i)};
    const VF tau = hn::Mul(hn::Mul(hn::Set(d, 0.02f), hn::Neg(p.z)), hn::Set(d, float(step)));
    VF acc[4] = {zero, zero, zero, zero};
    for (int dy = -reach; dy <= reach; ++dy) {
      const int qy = y + dy * step;
      if (qy < 0 || qy >= c.height) continue;
      for (int dx = -reach; dx <= reach; ++dx) {
        const size_t j = size_t(int64_t(i) + int64_t(dy * step) * c.stride + dx * step);
        MF take;
        const VF wgt = FilterTapV(d, pos, nrm, j, p, n, tau, dx == 0 && dy == 0, &take);
        take = hn::And(valid, take);
        for (int k = 0; k < 4; ++k)
          acc[k] = hn::IfThenElse(take, hn::Add(acc[k], hn::Mul(wgt, hn::LoadU(d, in[k] + j))), acc[k]);
      }
    }
    if (!second) {
      for (int k = 0; k < 4; ++k) hn::StoreU(acc[k], d, c.sum[k] + i);
    } else {
      const MF pos = hn::Gt(acc[3], zero);
      const VF safe = hn::IfThenElse(pos, acc[3], one);
      for (int k = 0; k < 3; ++k) hn::StoreU(hn::IfThenElseZero(pos, hn::Mul(pi, hn::Div(acc[k], safe))), d, c.out[k] + i);
    }
  }
  for (; x < c.width; ++x) DiffuseFilterPixel(c, x, y, second);
}

// UpsamplePixel's twin: lanes are consecutive full-resolution pixels x .. x + N - 1 of row y (x
// even). Lane i's left neighbour is half pixel x / 2 - 1 + ceil(i / 2), its right one the next:
// inside the image, one load of N half pixels from x / 2 - 1 and a lane permute give either tap
// row (the first and last vectors of a row take the gathers).
void UpsampleRowImpl(const UpsampleContext& c, int y) {
  const DF d;
  const DI di;
  const int N = int(hn::Lanes(d));
  const size_t row = size_t(y) * size_t(c.stride);
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  const float fy = float(y) * 0.5f - 0.25f;
  const float y0f = std::floor(fy), ty = fy - y0f;
  const int y0 = int(y0f);
  const int qy[2] = {std::min(std::max(y0, 0), c.halfHeight - 1), std::min(std::max(y0 + 1, 0), c.halfHeight - 1)};
  const VI iota = hn::Iota(di, 0);
  HWY_ALIGN int32_t left[64], right[64];
  for (int i = 0; i < N; ++i) left[i] = (i + 1) / 2, right[i] = std::min((i + 1) / 2 + 1, N - 1);
  const auto pickLeft = hn::SetTableIndices(d, left), pickRight = hn::SetTableIndices(d, right);
  const float* halfPlanes[7] = {c.hPosX, c.hPosY, c.hPosZ, c.hNrmX, c.hNrmY, c.hNrmZ, nullptr};
  for (int x = 0; x < c.width; x += N) {  // rows are padded to whole vectors
    const size_t i = row + size_t(x);
    const VI xi = hn::Add(hn::Set(di, x), iota);
    const MF lane = hn::RebindMask(d, hn::Lt(xi, hn::Set(di, c.width)));
    const V3 p{hn::LoadU(d, c.posX + i), hn::LoadU(d, c.posY + i), hn::LoadU(d, c.posZ + i)};
    const MF valid = hn::And(lane, hn::Lt(p.z, zero));
    const V3 n{hn::LoadU(d, c.nrmX + i), hn::LoadU(d, c.nrmY + i), hn::LoadU(d, c.nrmZ + i)};
    const VF fx = hn::Sub(hn::Mul(hn::ConvertTo(d, xi), hn::Set(d, 0.5f)), hn::Set(d, 0.25f));
    const VF x0f = hn::Floor(fx), tx = hn::Sub(fx, x0f);
    const VI x0 = hn::ConvertTo(di, x0f);
    const VF tau = hn::Mul(hn::Set(d, 0.04f), hn::Neg(p.z));
    // Interior: x / 2 - 1 >= 0 and x / 2 - 1 + N - 1 <= halfWidth - 1 (and every lane in the row).
    const int base = x / 2 - 1;
    const bool permute = N >= 4 && base >= 0 && base + N <= c.halfWidth && x + N <= c.width;  // x even
    VF sumW = zero, sum[3] = {zero, zero, zero}, bestDist = hn::Set(d, 3.4e38f);
    VI best = hn::Set(di, -1);
    for (int k = 0; k < 4; ++k) {
      const VI qx = hn::Min(hn::Max(hn::Add(x0, hn::Set(di, k & 1)), hn::Zero(di)), hn::Set(di, c.halfWidth - 1));
      const VI j = hn::IfThenElseZero(hn::RebindMask(di, valid), hn::Add(hn::Set(di, qy[k >> 1] * c.strideHalf), qx));
      VF tap[6 + 3];
      if (permute) {
        const size_t at = size_t(qy[k >> 1]) * size_t(c.strideHalf) + size_t(base);
        for (int t = 0; t < 6 + c.channels; ++t) {
          const float* plane = t < 6 ? halfPlanes[t] : c.in[t - 6];
          tap[t] = hn::TableLookupLanes(hn::LoadU(d, plane + at), (k & 1) ? pickRight : pickLeft);
        }
      } else {
        for (int t = 0; t < 6 + c.channels; ++t) tap[t] = hn::GatherIndex(d, t < 6 ? halfPlanes[t] : c.in[t - 6], j);
      }
      const V3 q{tap[0], tap[1], tap[2]};
      const MF has = hn::And(valid, hn::Lt(q.z, zero));
      const VF dist = hn::Abs(Dot(n, Sub(q, p)));
      const MF closer = hn::And(has, hn::Lt(dist, bestDist));
      bestDist = hn::IfThenElse(closer, dist, bestDist);
      best = hn::IfThenElse(hn::RebindMask(di, closer), j, best);
      const V3 nq{tap[3], tap[4], tap[5]};
      const MF take = hn::And(has, hn::Lt(dist, tau));
      const VF cn = hn::Max(zero, Dot(n, nq));
      const VF c2 = hn::Mul(cn, cn);
      const VF bx = (k & 1) ? tx : hn::Sub(one, tx);
      const VF b = hn::Mul(bx, hn::Set(d, (k >> 1) ? ty : 1.0f - ty));
      const VF wgt = hn::Mul(b, hn::Mul(c2, c2));
      sumW = hn::IfThenElse(take, hn::Add(sumW, wgt), sumW);
      for (int ch = 0; ch < c.channels; ++ch)
        sum[ch] = hn::IfThenElse(take, hn::Add(sum[ch], hn::Mul(wgt, tap[6 + ch])), sum[ch]);
    }
    const MF pos = hn::Gt(sumW, zero);
    const MF hasBest = hn::RebindMask(d, GeI(best, hn::Zero(di)));
    const VI bestIdx = hn::IfThenElseZero(hn::RebindMask(di, hasBest), best);
    const bool anyFallback = !hn::AllTrue(d, hn::Or(pos, hn::Not(valid)));
    for (int ch = 0; ch < c.channels; ++ch) {
      const VF ratio = hn::Div(sum[ch], hn::IfThenElse(pos, sumW, one));
      const VF nearest = anyFallback ? hn::IfThenElse(hasBest, hn::GatherIndex(d, c.in[ch], bestIdx), hn::Set(d, c.fallback))
                                     : hn::Set(d, c.fallback);
      const VF v = hn::IfThenElse(valid, hn::IfThenElse(pos, ratio, nearest), hn::Set(d, c.fallback));
      hn::StoreU(v, d, c.out[ch] + i);
    }
  }
}

// DownsamplePixel's twin: lanes are half pixels X .. X + N - 1; each full row's pixel pairs
// split into even and odd lanes (LoadInterleaved2); the row's last vector is the scalar's.
void DownsampleRowImpl(const DownsampleContext& c, int Y) {
  const DF d;
  const DI di;
  const int N = int(hn::Lanes(d));
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  HWY_ALIGN int32_t cov[4][64];
  HWY_ALIGN int32_t covOut[64];
  int X = 0;
  for (; X + N <= c.halfWidth; X += N) {
    VF dk[4], n[4][3];
    MF valid[4];
    for (int r = 0; r < 2; ++r) {
      const size_t at = size_t(2 * Y + r) * size_t(c.stride) + size_t(2 * X);
      hn::LoadInterleaved2(d, c.depth + at, dk[2 * r], dk[2 * r + 1]);
      hn::LoadInterleaved2(d, c.nx + at, n[2 * r][0], n[2 * r + 1][0]);
      hn::LoadInterleaved2(d, c.ny + at, n[2 * r][1], n[2 * r + 1][1]);
      hn::LoadInterleaved2(d, c.nz + at, n[2 * r][2], n[2 * r + 1][2]);
      const uint8_t* cb = c.coverage + size_t(2 * Y + r) * size_t(c.strideB) + size_t(2 * X);
      for (int i = 0; i < N; ++i) cov[2 * r][i] = cb[2 * i], cov[2 * r + 1][i] = cb[2 * i + 1];
    }
    VF best = zero;
    VI nearest = hn::Set(di, -1);
    for (int k = 0; k < 4; ++k) {
      valid[k] = hn::And(hn::RebindMask(d, hn::Ne(hn::Load(di, cov[k]), hn::Zero(di))),
                         hn::And(hn::Gt(dk[k], zero), hn::Le(dk[k], one)));
      const MF none = hn::RebindMask(d, hn::Lt(nearest, hn::Zero(di)));
      const MF take = hn::And(valid[k], hn::Or(none, hn::Gt(dk[k], best)));
      best = hn::IfThenElse(take, dk[k], best);
      nearest = hn::IfThenElse(hn::RebindMask(di, take), hn::Set(di, k), nearest);
    }
    const MF any = hn::RebindMask(d, GeI(nearest, hn::Zero(di)));
    VF depth = zero, nx = zero, ny = zero, nz = zero;
    for (int k = 0; k < 4; ++k) {
      const MF is = hn::RebindMask(d, hn::Eq(nearest, hn::Set(di, k)));
      depth = hn::IfThenElse(is, dk[k], depth);
      nx = hn::IfThenElse(is, n[k][0], nx), ny = hn::IfThenElse(is, n[k][1], ny), nz = hn::IfThenElse(is, n[k][2], nz);
    }
    const VF skew = hn::Abs(hn::Sub(hn::Add(dk[0], dk[3]), hn::Add(dk[1], dk[2])));
    const MF plane = hn::And(hn::And(hn::And(valid[0], valid[1]), hn::And(valid[2], valid[3])),
                             hn::Le(skew, hn::Mul(hn::Set(d, 1e-4f), depth)));
    const VF mean = hn::Mul(hn::Add(hn::Add(dk[0], dk[1]), hn::Add(dk[2], dk[3])), hn::Set(d, 0.25f));
    VF sn[3];
    for (int a = 0; a < 3; ++a) sn[a] = hn::Add(hn::Add(n[0][a], n[1][a]), hn::Add(n[2][a], n[3][a]));
    const VF l2 = hn::Add(hn::Add(hn::Mul(sn[0], sn[0]), hn::Mul(sn[1], sn[1])), hn::Mul(sn[2], sn[2]));
    const MF okN = hn::And(plane, hn::Gt(l2, hn::Set(d, 1e-12f)));
    const VF il = hn::Div(one, hn::Sqrt(hn::IfThenElse(okN, l2, one)));
    depth = hn::IfThenElse(plane, mean, depth);
    nx = hn::IfThenElse(okN, hn::Mul(sn[0], il), nx);
    ny = hn::IfThenElse(okN, hn::Mul(sn[1], il), ny);
    nz = hn::IfThenElse(okN, hn::Mul(sn[2], il), nz);
    const size_t o = size_t(Y) * size_t(c.strideHalf) + size_t(X);
    hn::StoreU(hn::IfThenElseZero(any, depth), d, c.outDepth + o);
    hn::StoreU(hn::IfThenElseZero(any, nx), d, c.outNx + o);
    hn::StoreU(hn::IfThenElseZero(any, ny), d, c.outNy + o);
    hn::StoreU(hn::IfThenElseZero(any, nz), d, c.outNz + o);
    hn::Store(hn::IfThenElseZero(hn::RebindMask(di, any), hn::Set(di, 1)), di, covOut);
    uint8_t* cbOut = c.outCoverage + size_t(Y) * size_t(c.strideHalfB) + size_t(X);
    for (int i = 0; i < N; ++i) cbOut[i] = uint8_t(covOut[i]);
  }
  for (; X < c.halfWidth; ++X) DownsamplePixel(c, X, Y);
}

// DownsampleLit's twin: lanes are half pixels.
void DownsampleLitRowImpl(const uint32_t* r0, const uint32_t* r1, uint32_t* out, int halfWidth) {
  const DF d;
  const hn::RebindToUnsigned<DF> du;
  const int N = int(hn::Lanes(d));
  int X = 0;
  for (; X + N <= halfWidth; X += N) {
    hn::Vec<decltype(du)> v[4];
    hn::LoadInterleaved2(du, r0 + 2 * X, v[0], v[1]);
    hn::LoadInterleaved2(du, r1 + 2 * X, v[2], v[3]);
    VF sum[3] = {hn::Zero(d), hn::Zero(d), hn::Zero(d)};
    for (int k = 0; k < 4; ++k) {
      VF rgb[3];
      gloam::HWY_NAMESPACE::DecodeRgbe(d, v[k], rgb);
      for (int ch = 0; ch < 3; ++ch) sum[ch] = hn::Add(sum[ch], rgb[ch]);
    }
    const VF q = hn::Set(d, 0.25f);
    hn::StoreU(gloam::HWY_NAMESPACE::EncodeRgbe(d, hn::Mul(sum[0], q), hn::Mul(sum[1], q), hn::Mul(sum[2], q)), du, out + X);
  }
  for (; X < halfWidth; ++X) out[X] = DownsampleLit(r0, r1, X);
}

}  // namespace gloam::lsao::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gloam::lsao {
HWY_EXPORT(GatherRowImpl);
HWY_EXPORT(SweepLinesImpl);
void SweepLines(const GatherContext& c, int di, int l0, int l1) { HWY_DYNAMIC_DISPATCH(SweepLinesImpl)(c, di, l0, l1); }
HWY_EXPORT(FilterRowImpl);
HWY_EXPORT(SetupRowImpl);
HWY_EXPORT(HorizonRowImpl);
void HorizonRow(const HorizonContext& c, int y) { HWY_DYNAMIC_DISPATCH(HorizonRowImpl)(c, y); }
void SetupRow(const SetupContext& c, int y) { HWY_DYNAMIC_DISPATCH(SetupRowImpl)(c, y); }
void GatherRow(const GatherContext& c, int y, int x0, int x1) { HWY_DYNAMIC_DISPATCH(GatherRowImpl)(c, y, x0, x1); }
void FilterRow(const GatherContext& c, int y) { HWY_DYNAMIC_DISPATCH(FilterRowImpl)(c, y); }
HWY_EXPORT(DiffuseRawRowImpl);
HWY_EXPORT(UpsampleRowImpl);
HWY_EXPORT(DownsampleRowImpl);
HWY_EXPORT(DownsampleLitRowImpl);
void DownsampleRow(const DownsampleContext& c, int Y) { HWY_DYNAMIC_DISPATCH(DownsampleRowImpl)(c, Y); }
void DownsampleLitRow(const uint32_t* r0, const uint32_t* r1, uint32_t* out, int halfWidth) {
  HWY_DYNAMIC_DISPATCH(DownsampleLitRowImpl)(r0, r1, out, halfWidth);
}
void UpsampleRow(const UpsampleContext& c, int y) { HWY_DYNAMIC_DISPATCH(UpsampleRowImpl)(c, y); }
HWY_EXPORT(DiffuseFilterRowImpl);
void DiffuseRawRow(const DiffuseContext& c, int y) { HWY_DYNAMIC_DISPATCH(DiffuseRawRowImpl)(c, y); }
void DiffuseFilterRow(const DiffuseContext& c, int y, bool second) { HWY_DYNAMIC_DISPATCH(DiffuseFilterRowImpl)(c, y, second); }
}  // namespace gloam::lsao
#endif
