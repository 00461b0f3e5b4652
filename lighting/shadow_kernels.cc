// The sun-visibility pass in Highway (shadow_kernels.h): vectors of consecutive pixels of a row,
// the cascade picked per lane as SunRowScalar picks it, then shadow-inl.h's lookup once per
// cascade the vector's lanes use (one, but at a cascade's border).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "lighting/shadow_kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>

#include "lighting/shadow_kernels.h"
#include "lighting/shadow-inl.h"
#include "simd/pixel-inl.h"

HWY_BEFORE_NAMESPACE();
namespace gloam::shadow_detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
namespace sl = gloam::HWY_NAMESPACE::shadow_lanes;
using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;

// One vector of pixels (pixel x, y per lane; their coverage, depth and normal): the sun's
// visibility, SunRowScalar's per lane.
// FirstCascade per lane.
HWY_INLINE VI FirstCascadeLanes(const SunRowContext& c, VF depth) {
  const DF d;
  const DI di;
  const VF dist = c.projection == 0   ? hn::Div(hn::Set(d, c.zNear), depth)
                  : c.projection == 1 ? hn::Sub(hn::Set(d, c.zFar), hn::Mul(depth, hn::Set(d, c.zFar - c.zNear)))
                                      : hn::Zero(d);
  VI k = hn::Zero(di);
  for (int j = 1; j < c.cascades; ++j)
    k = hn::Add(k, hn::IfThenElseZero(hn::RebindMask(di, hn::Ge(dist, hn::Set(d, c.splits[j]))), hn::Set(di, 1)));
  return k;
}

HWY_INLINE VF SunVector(const SunRowContext& c, VI xi, VI yi, MF covered, VF depth, const VF n[3], long* lookups,
                        long* wideCount) {
  namespace px = gloam::HWY_NAMESPACE;
  const DF d;
  const VF l[3] = {hn::Set(d, c.toSun[0]), hn::Set(d, c.toSun[1]), hn::Set(d, c.toSun[2])};
  const VF nl = hn::Add(hn::Add(hn::Mul(n[0], l[0]), hn::Mul(n[1], l[1])), hn::Mul(n[2], l[2]));
  const MF active = hn::And(covered, hn::Gt(nl, hn::Zero(d)));
  if (hn::AllFalse(d, active)) return hn::Zero(d);
  *lookups += long(hn::CountTrue(d, active));
  VF p[3];
  px::PixelWorldLanes(d, c.worldFromClip, px::PixelNdcXLanes(d, hn::ConvertTo(d, xi), c.width),
                      px::PixelNdcYLanes(d, hn::ConvertTo(d, yi), c.height), depth, p);
  VF vis = hn::Set(d, 1.0f);
  MF remaining = active;
  const VI first = FirstCascadeLanes(c, depth);
  for (int k = 0; k < c.cascades && !hn::AllFalse(d, remaining); ++k) {
    const MF tries = hn::And(remaining, hn::RebindMask(d, hn::Lt(first, hn::Set(DI(), k + 1))));
    if (hn::AllFalse(d, tries)) continue;
    const sl::MapCoords mc = sl::ToMap(c.views[k], c.atlas.res, p);
    const MF sel = hn::And(tries, sl::InsideGuard(mc, c.atlas.res));
    if (hn::AllFalse(d, sel)) continue;
    MF wide;
    const VF v = sl::ShadowLookup(c.atlas, k, c.views[k], c.filter, p, n, l, sel, &wide);
    vis = hn::IfThenElse(sel, v, vis);
    *wideCount += long(hn::CountTrue(d, hn::And(wide, sel)));
    remaining = hn::AndNot(sel, remaining);
  }
  return hn::IfThenElseZero(active, vis);
}

long SunRowRun(const SunRowContext& c, int y, long* wideCount) {
  const DF d;
  const DI di;
  const hn::Rebind<uint8_t, DI> d8;
  const size_t N = hn::Lanes(d);
  const size_t row = size_t(y) * size_t(c.strideF);
  const uint8_t* cov = c.coverage + size_t(y) * size_t(c.strideB);
  long lookups = 0;
  for (int x = 0; x < c.width; x += int(N)) {  // rows are padded to whole vectors
    const VI xi = hn::Add(hn::Set(di, x), hn::Iota(di, 0));
    const MF covered = hn::RebindMask(
        d, hn::And(hn::Lt(xi, hn::Set(di, c.width)), hn::Not(hn::Eq(hn::PromoteTo(di, hn::LoadU(d8, cov + x)), hn::Zero(di)))));
    const VF n[3] = {hn::LoadU(d, c.normalX + row + x), hn::LoadU(d, c.normalY + row + x), hn::LoadU(d, c.normalZ + row + x)};
    hn::StoreU(SunVector(c, xi, hn::Set(di, y), covered, hn::LoadU(d, c.depth + row + x), n, &lookups, wideCount), d,
               c.out + row + x);
  }
  return lookups;
}

// BoundsRowsScalar's: the pixels' cascades as SunVector picks them, their texels' box per cascade.
void BoundsRowsImpl(const SunRowContext& c, int y0, int y1, TexelRect* rects) {
  namespace px = gloam::HWY_NAMESPACE;
  const DF d;
  const DI di;
  const hn::Rebind<uint8_t, DI> d8;
  const size_t N = hn::Lanes(d);
  const VF l[3] = {hn::Set(d, c.toSun[0]), hn::Set(d, c.toSun[1]), hn::Set(d, c.toSun[2])};
  const VI big = hn::Set(di, 1 << 30), small = hn::Set(di, -(1 << 30));
  VI lo[kMaxSunCascades][2], hi[kMaxSunCascades][2];
  for (int k = 0; k < c.cascades; ++k) lo[k][0] = lo[k][1] = big, hi[k][0] = hi[k][1] = small;
  for (int y = y0; y < y1; ++y) {
    const size_t row = size_t(y) * size_t(c.strideF);
    const uint8_t* cov = c.coverage + size_t(y) * size_t(c.strideB);
    const VF ndcY = px::PixelNdcYLanes(d, hn::Set(d, float(y)), c.height);
    for (int x = 0; x < c.width; x += int(N)) {
      const VI xi = hn::Add(hn::Set(di, x), hn::Iota(di, 0));
      const MF covered = hn::RebindMask(
          d, hn::And(hn::Lt(xi, hn::Set(di, c.width)), hn::Not(hn::Eq(hn::PromoteTo(di, hn::LoadU(d8, cov + x)), hn::Zero(di)))));
      const VF n[3] = {hn::LoadU(d, c.normalX + row + x), hn::LoadU(d, c.normalY + row + x), hn::LoadU(d, c.normalZ + row + x)};
      const VF nl = hn::Add(hn::Add(hn::Mul(n[0], l[0]), hn::Mul(n[1], l[1])), hn::Mul(n[2], l[2]));
      MF remaining = hn::And(covered, hn::Gt(nl, hn::Zero(d)));
      if (hn::AllFalse(d, remaining)) continue;
      VF p[3];
      const VF depth = hn::LoadU(d, c.depth + row + x);
      px::PixelWorldLanes(d, c.worldFromClip, px::PixelNdcXLanes(d, hn::ConvertTo(d, xi), c.width), ndcY, depth, p);
      const VI first = FirstCascadeLanes(c, depth);
      for (int k = 0; k < c.cascades && !hn::AllFalse(d, remaining); ++k) {
        const MF tries = hn::And(remaining, hn::RebindMask(d, hn::Lt(first, hn::Set(di, k + 1))));
        if (hn::AllFalse(d, tries)) continue;
        const sl::MapCoords mc = sl::ToMap(c.views[k], c.atlas.res, p);
        const MF sel = hn::And(tries, sl::InsideGuard(mc, c.atlas.res));
        if (hn::AllFalse(d, sel)) continue;
        const auto si = hn::RebindMask(di, sel);
        const VI tx = hn::ConvertTo(di, hn::Floor(mc.fx)), ty = hn::ConvertTo(di, hn::Floor(mc.fy));
        lo[k][0] = hn::Min(lo[k][0], hn::IfThenElse(si, tx, big));
        hi[k][0] = hn::Max(hi[k][0], hn::IfThenElse(si, tx, small));
        lo[k][1] = hn::Min(lo[k][1], hn::IfThenElse(si, ty, big));
        hi[k][1] = hn::Max(hi[k][1], hn::IfThenElse(si, ty, small));
        remaining = hn::AndNot(sel, remaining);
      }
    }
  }
  for (int k = 0; k < c.cascades; ++k) {
    TexelRect& r = rects[k];
    r.x0 = std::min(r.x0, int(hn::GetLane(hn::MinOfLanes(di, lo[k][0]))));
    r.y0 = std::min(r.y0, int(hn::GetLane(hn::MinOfLanes(di, lo[k][1]))));
    r.x1 = std::max(r.x1, int(hn::GetLane(hn::MaxOfLanes(di, hi[k][0]))));
    r.y1 = std::max(r.y1, int(hn::GetLane(hn::MaxOfLanes(di, hi[k][1]))));
  }
}

// Rows [y0, y1), one row after the other. (4 x 4 pixel tiles, as the GI pass uses, measured no
// faster here: 5.5-6.1 ms against 5.5-6.1 ms on the room at 1024 texels, pcf 3.)
long SunBandImpl(const SunRowContext& c, int y0, int y1, long* wideCount) {
  long lookups = 0;
  for (int y = y0; y < y1; ++y) lookups += SunRowRun(c, y, wideCount);
  return lookups;
}

}  // namespace gloam::shadow_detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gloam::shadow_detail {
HWY_EXPORT(SunBandImpl);
HWY_EXPORT(BoundsRowsImpl);
void BoundsRows(const SunRowContext& c, int y0, int y1, TexelRect* rects) { HWY_DYNAMIC_DISPATCH(BoundsRowsImpl)(c, y0, y1, rects); }
long SunBand(const SunRowContext& c, int y0, int y1, long* wide) { return HWY_DYNAMIC_DISPATCH(SunBandImpl)(c, y0, y1, wide); }
}  // namespace gloam::shadow_detail
#endif
