// Highway twins of the shadow lookup of lighting/shadow.h (ShadowLookupScalar and its map
// coordinates): the same operations in the same order, one lane a receiver, for one map shared
// by the lanes (callers loop over the maps their lanes need). Used by the sun-visibility pass and
// the local lights of the shading pass. Include inside HWY_NAMESPACE code after hwy/highway.h;
// re-included once per target.
#if defined(GLOAM_LIGHTING_SHADOW_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef GLOAM_LIGHTING_SHADOW_INL_H_
#undef GLOAM_LIGHTING_SHADOW_INL_H_
#else
#define GLOAM_LIGHTING_SHADOW_INL_H_
#endif

#include <hwy/highway.h>

#include "lighting/shadow.h"

HWY_BEFORE_NAMESPACE();
namespace gloam::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

namespace shadow_lanes {
using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;

struct MapCoords {
  VF fx, fy, depth, w;
};

// shadow_detail::ToMap (orthographic views without the w row, the same bits).
HWY_INLINE MapCoords ToMap(const ShadowMapView& v, int res, const VF p[3]) {
  const DF d;
  const float* m = v.clipFromWorld;
  VF h[4];
  const int rows = v.orthographic ? 3 : 4;
  for (int r = 0; r < rows; ++r)
    h[r] = hn::Add(hn::Add(hn::Add(hn::Mul(hn::Set(d, m[r]), p[0]), hn::Mul(hn::Set(d, m[4 + r]), p[1])),
                           hn::Mul(hn::Set(d, m[8 + r]), p[2])),
                   hn::Set(d, m[12 + r]));
  const VF half = hn::Set(d, 0.5f * float(res)), centre = hn::Set(d, 0.5f * float(res) - 0.5f);
  if (v.orthographic)
    return {hn::Add(hn::Mul(h[0], half), centre), hn::Add(hn::Mul(h[1], hn::Neg(half)), centre), h[2], hn::Set(d, 1.0f)};
  const VF inv = hn::Div(hn::Set(d, 1.0f), h[3]);
  return {hn::Add(hn::Mul(hn::Mul(h[0], inv), half), centre), hn::Add(hn::Mul(hn::Mul(h[1], inv), hn::Neg(half)), centre),
          hn::Mul(h[2], inv), h[3]};
}
HWY_INLINE MF InsideGuard(const MapCoords& c, int res) {
  const DF d;
  const VF lo = hn::Set(d, float(kShadowGuard)), hi = hn::Set(d, float(res - 1 - kShadowGuard));
  return hn::And(hn::And(hn::Ge(c.fx, lo), hn::Le(c.fx, hi)), hn::And(hn::Ge(c.fy, lo), hn::Le(c.fy, hi)));
}

// Atlas texel (x, y) of map `map` for integer lanes, clamped to the map.
HWY_INLINE VF Texel(const ShadowAtlasView& a, int map, VI x, VI y) {
  const DF d;
  const DI di;
  const VI zero = hn::Zero(di), top = hn::Set(di, a.res - 1);
  x = hn::Min(hn::Max(x, zero), top);
  y = hn::Min(hn::Max(y, zero), top);
  const VI row = hn::Add(y, hn::Set(di, map * a.res));
  return hn::GatherIndex(d, a.depth, hn::Add(hn::Mul(row, hn::Set(di, a.stride)), x));
}
// 1 where the texel does not occlude (stored <= ref), else 0.
HWY_INLINE VF Lit(VF stored, VF ref) {
  const DF d;
  return hn::IfThenZeroElse(hn::Gt(stored, ref), hn::Set(d, 1.0f));
}
// A coordinate clamped to [-2, res + 1]; NaN (lanes the caller discards) becomes 0 first.
HWY_INLINE VF ClampCoord(VF x, int res) {
  const DF d;
  x = hn::IfThenElseZero(hn::Eq(x, x), x);
  return hn::Min(hn::Max(x, hn::Set(d, -2.0f)), hn::Set(d, float(res + 1)));
}

// shadow_detail::ReceiverPlane per lane.
HWY_INLINE void ReceiverPlane(const ShadowMapView& v, int res, const VF q[3], const VF n[3], VF t, const MapCoords& c, VF* gx,
                              VF* gy) {
  const DF d;
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  const MF yLow = hn::Lt(hn::Abs(n[1]), hn::Set(d, 0.9f));
  const VF a[3] = {hn::IfThenZeroElse(yLow, one), hn::IfThenElseZero(yLow, one), zero};
  const VF c1[3] = {hn::Sub(hn::Mul(n[1], a[2]), hn::Mul(n[2], a[1])), hn::Sub(hn::Mul(n[2], a[0]), hn::Mul(n[0], a[2])),
                    hn::Sub(hn::Mul(n[0], a[1]), hn::Mul(n[1], a[0]))};
  const VF inv = hn::Div(one, hn::Sqrt(hn::Add(hn::Add(hn::Mul(c1[0], c1[0]), hn::Mul(c1[1], c1[1])), hn::Mul(c1[2], c1[2]))));
  const VF t1[3] = {hn::Mul(c1[0], inv), hn::Mul(c1[1], inv), hn::Mul(c1[2], inv)};
  const VF t2[3] = {hn::Sub(hn::Mul(n[1], t1[2]), hn::Mul(n[2], t1[1])), hn::Sub(hn::Mul(n[2], t1[0]), hn::Mul(n[0], t1[2])),
                    hn::Sub(hn::Mul(n[0], t1[1]), hn::Mul(n[1], t1[0]))};
  VF p1[3], p2[3];
  for (int k = 0; k < 3; ++k) {
    p1[k] = hn::Add(q[k], hn::Mul(t1[k], t));
    p2[k] = hn::Add(q[k], hn::Mul(t2[k], t));
  }
  const MapCoords m1 = ToMap(v, res, p1), m2 = ToMap(v, res, p2);
  const VF du1 = hn::Sub(m1.fx, c.fx), dv1 = hn::Sub(m1.fy, c.fy), dz1 = hn::Sub(m1.depth, c.depth);
  const VF du2 = hn::Sub(m2.fx, c.fx), dv2 = hn::Sub(m2.fy, c.fy), dz2 = hn::Sub(m2.depth, c.depth);
  const VF det = hn::Sub(hn::Mul(du1, dv2), hn::Mul(du2, dv1));
  const MF ok = hn::Gt(hn::Abs(det), hn::Set(d, 1e-6f));
  const VF safe = hn::IfThenElse(ok, det, one);
  *gx = hn::IfThenElseZero(ok, hn::Div(hn::Sub(hn::Mul(dz1, dv2), hn::Mul(dz2, dv1)), safe));
  *gy = hn::IfThenElseZero(ok, hn::Div(hn::Sub(hn::Mul(du1, dz2), hn::Mul(du2, dz1)), safe));
}

// ShadowLookupScalar for every lane through map `map` (view `v`), given the lanes' receiver p,
// unit normal n and unit light direction l. `wideOut` (when given) gets the lanes whose
// penumbra filter was widened. Lanes outside `active` compute garbage safely (clamped
// addresses) and must be discarded by the caller; they never widen the filter.
HWY_INLINE VF ShadowLookup(const ShadowAtlasView& atlas, int map, const ShadowMapView& v, const ShadowFilter& f,
                           const VF p[3], const VF n[3], const VF l[3], MF active, MF* wideOut) {
  const DF d;
  const DI di;
  const int res = atlas.res;
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  // Only c0.w is needed (the texel's size at p): 1 for orthographic maps.
  const VF w0 = v.orthographic ? one : ToMap(v, res, p).w;
  const VF nl = hn::Add(hn::Add(hn::Mul(n[0], l[0]), hn::Mul(n[1], l[1])), hn::Mul(n[2], l[2]));
  const VF sinT = hn::Sqrt(hn::Max(zero, hn::Sub(one, hn::Mul(nl, nl))));
  const VF t = hn::Mul(hn::Set(d, v.texelScale), w0);
  const VF off = hn::Mul(hn::Mul(hn::Set(d, f.normalOffset), t), sinT);
  const VF q[3] = {hn::Add(p[0], hn::Mul(n[0], off)), hn::Add(p[1], hn::Mul(n[1], off)), hn::Add(p[2], hn::Mul(n[2], off))};
  const MapCoords c = ToMap(v, res, q);
  const VF biasD = v.orthographic ? hn::Mul(hn::Mul(hn::Set(d, f.constantBias), t), hn::Set(d, v.depthPerMetre))
                                  : hn::Mul(c.depth, hn::Set(d, f.constantBias * v.texelScale));
  const VF ref = hn::Add(c.depth, biasD);
  const VF fx = ClampCoord(c.fx, res), fy = ClampCoord(c.fy, res);
  const int taps = f.taps, m = taps + 1;
  const VF back = hn::Set(d, 0.5f * float(taps - 1));
  const VF ux = hn::Sub(fx, back), uy = hn::Sub(fy, back);
  const VF ux0 = hn::Floor(ux), uy0 = hn::Floor(uy);
  const VF ax = hn::Sub(ux, ux0), ay = hn::Sub(uy, uy0);
  const VI x0 = hn::ConvertTo(di, ux0), y0 = hn::ConvertTo(di, uy0);
  VF wx[4], wy[4];
  for (int k = 0; k < m; ++k) {
    wx[k] = k == 0 ? hn::Sub(one, ax) : k == taps ? ax : one;
    wy[k] = k == 0 ? hn::Sub(one, ay) : k == taps ? ay : one;
  }
  // The clamped columns and the rows' first texels, once (Texel's clamp and index).
  VI col[4], rowBase[4];
  {
    const VI lo = hn::Zero(di), hi = hn::Set(di, res - 1);
    for (int k = 0; k < m; ++k) {
      col[k] = hn::Min(hn::Max(hn::Add(x0, hn::Set(di, k)), lo), hi);
      const VI y = hn::Min(hn::Max(hn::Add(y0, hn::Set(di, k)), lo), hi);
      rowBase[k] = hn::Mul(hn::Add(y, hn::Set(di, map * res)), hn::Set(di, atlas.stride));
    }
  }
  VF rows = zero, blockSum = zero, blockCount = zero;
  for (int j = 0; j < m; ++j) {
    VF row = zero;
    for (int k = 0; k < m; ++k) {
      const VF s = hn::GatherIndex(d, atlas.depth, hn::Add(rowBase[j], col[k]));
      const MF occ = hn::Gt(s, ref);
      row = hn::Add(row, hn::Mul(wx[k], hn::IfThenZeroElse(occ, one)));
      blockSum = hn::Add(blockSum, hn::IfThenElseZero(occ, s));
      blockCount = hn::Add(blockCount, hn::IfThenElseZero(occ, one));
    }
    rows = hn::Add(rows, hn::Mul(wy[j], row));
  }
  VF vis = hn::Mul(rows, hn::Set(d, kTapNorm[taps]));
  MF wide = hn::FirstN(d, 0);
  if (f.penumbra && (v.orthographic || f.lightDiameter > 0.0f)) {
    const VF tanT = hn::Min(hn::Div(sinT, hn::Max(nl, hn::Set(d, 1e-4f))), hn::Set(d, 4.0f));
    VF searchSum = blockSum, searchCount = blockCount;
    // ShadowLookupScalar's receiver plane (perspective maps).
    VF gx = zero, gy = zero;
    if (!v.orthographic) ReceiverPlane(v, res, q, n, t, c, &gx, &gy);
    auto planeRef = [&](VI ix, VI iy) {
      return hn::Add(ref, hn::Add(hn::Mul(gx, hn::Sub(hn::ConvertTo(d, ix), fx)), hn::Mul(gy, hn::Sub(hn::ConvertTo(d, iy), fy))));
    };
    if (!v.orthographic) {
      // ShadowLookupScalar's blocker search at the widest filter's corner taps.
      const MF none = hn::And(active, hn::Eq(blockCount, zero));
      if (!hn::AllFalse(d, none)) {
        const VF spacingMax = hn::Set(d, f.maxPenumbraTexels * (1.0f / 3.0f));
        for (int k = 0; k < 4; ++k) {
          const VF cx = hn::Add(fx, hn::Mul(hn::Set(d, k & 1 ? 1.5f : -1.5f), spacingMax));
          const VF cy = hn::Add(fy, hn::Mul(hn::Set(d, k & 2 ? 1.5f : -1.5f), spacingMax));
          const VI ix = hn::ConvertTo(di, hn::Floor(hn::Add(cx, hn::Set(d, 0.5f))));
          const VI iy = hn::ConvertTo(di, hn::Floor(hn::Add(cy, hn::Set(d, 0.5f))));
          const VF s = Texel(atlas, map, ix, iy);
          const MF occ = hn::And(none, hn::Gt(s, planeRef(ix, iy)));
          searchSum = hn::Add(searchSum, hn::IfThenElseZero(occ, s));
          searchCount = hn::Add(searchCount, hn::IfThenElseZero(occ, one));
        }
      }
    }
    const MF hasBlocker = hn::And(active, hn::Gt(searchCount, zero));
    if (!hn::AllFalse(d, hasBlocker)) {
      const VF blocker = hn::Div(searchSum, hn::IfThenElse(hasBlocker, searchCount, one));
      const VF width =
          v.orthographic
              ? hn::Div(hn::Mul(hn::Div(hn::Sub(blocker, c.depth), hn::Set(d, v.depthPerMetre)), hn::Set(d, f.tanDiameter)), t)
              : hn::Mul(hn::Sub(blocker, c.depth), hn::Set(d, f.lightDiameter / (v.zNear * v.texelScale)));
      wide = hn::And(hasBlocker, hn::Gt(width, hn::Set(d, WidePenumbraTexels(taps))));
      if (!hn::AllFalse(d, wide)) {
        const VF w = hn::Min(width, hn::Set(d, f.maxPenumbraTexels));
        const VF spacing = hn::Mul(w, hn::Set(d, v.orthographic ? 1.0f / 3.0f : kRotatedTapSpacing));
        auto tapX = [&](int j, int k) {
          return hn::Add(fx, hn::Mul(hn::Set(d, v.orthographic ? float(k) - 1.5f : kRotatedTapX[4 * j + k]), spacing));
        };
        auto tapY = [&](int j, int k) {
          return hn::Add(fy, hn::Mul(hn::Set(d, v.orthographic ? float(j) - 1.5f : kRotatedTapY[4 * j + k]), spacing));
        };
        const VF extra = hn::Max(zero, hn::Sub(hn::Mul(hn::Add(hn::Mul(hn::Set(d, 0.5f), w), one), hn::Set(d, 1.41421356f)),
                                               hn::Set(d, f.normalOffset)));
        const VF ref2 = hn::Add(ref, hn::Mul(hn::Mul(hn::Mul(extra, tanT), t), hn::Set(d, v.depthPerMetre)));  // the sun's
        auto refAt = [&](VI ix, VI iy) { return v.orthographic ? ref2 : planeRef(ix, iy); };
        // The umbra test of ShadowLookupScalar: the whole filter occludes and so do the texels
        // nearest the wide filter's 4 corner taps.
        MF umbra = hn::Eq(blockCount, hn::Set(d, float(m * m)));
        for (int k = 0; k < 4 && !hn::AllFalse(d, hn::And(umbra, wide)); ++k) {
          const VF cx = tapX(k & 2 ? 3 : 0, k & 1 ? 3 : 0), cy = tapY(k & 2 ? 3 : 0, k & 1 ? 3 : 0);
          const VI ix = hn::ConvertTo(di, hn::Floor(hn::Add(cx, hn::Set(d, 0.5f))));
          const VI iy = hn::ConvertTo(di, hn::Floor(hn::Add(cy, hn::Set(d, 0.5f))));
          umbra = hn::And(umbra, hn::Gt(Texel(atlas, map, ix, iy), refAt(ix, iy)));
        }
        wide = hn::AndNot(umbra, wide);
        if (hn::AllFalse(d, wide)) {
          if (wideOut) *wideOut = wide;
          return vis;
        }
        VF sum = zero;
        for (int j = 0; j < 4; ++j)
          for (int k = 0; k < 4; ++k) {
            const VF tx = tapX(j, k), ty = tapY(j, k);
            const VF tx0 = hn::Floor(tx), ty0 = hn::Floor(ty);
            const VF a = hn::Sub(tx, tx0), b = hn::Sub(ty, ty0);
            const VI ix = hn::ConvertTo(di, tx0), iy = hn::ConvertTo(di, ty0);
            const VI ix1 = hn::Add(ix, hn::Set(di, 1)), iy1 = hn::Add(iy, hn::Set(di, 1));
            const VF l00 = Lit(Texel(atlas, map, ix, iy), refAt(ix, iy)), l10 = Lit(Texel(atlas, map, ix1, iy), refAt(ix1, iy));
            const VF l01 = Lit(Texel(atlas, map, ix, iy1), refAt(ix, iy1)), l11 = Lit(Texel(atlas, map, ix1, iy1), refAt(ix1, iy1));
            const VF ia = hn::Sub(one, a), ib = hn::Sub(one, b);
            sum = hn::Add(sum, hn::Add(hn::Mul(hn::Add(hn::Mul(ia, l00), hn::Mul(a, l10)), ib),
                                       hn::Mul(hn::Add(hn::Mul(ia, l01), hn::Mul(a, l11)), b)));
          }
        vis = hn::IfThenElse(wide, hn::Mul(sum, hn::Set(d, 1.0f / 16.0f)), vis);
      }
    }
  }
  if (wideOut) *wideOut = wide;
  return vis;
}

}  // namespace shadow_lanes
}  // namespace gloam::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // GLOAM_LIGHTING_SHADOW_INL_H_
