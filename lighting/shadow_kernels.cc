// The sun-visibility pass in Highway (shadow_kernels.h): vectors of consecutive pixels of a row,
// the cascade picked per lane as SunRowScalar picks it, then shadow-inl.h's lookup once per
// cascade the vector's lanes use (one, but at a cascade's border).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "lighting/shadow_kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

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

long SunRowImpl(const SunRowContext& c, int y, long* wideCount) {
  const DF d;
  const DI di;
  const hn::Rebind<uint8_t, DI> d8;
  const size_t N = hn::Lanes(d);
  const size_t row = size_t(y) * size_t(c.strideF);
  const uint8_t* cov = c.coverage + size_t(y) * size_t(c.strideB);
  const VF l[3] = {hn::Set(d, c.toSun[0]), hn::Set(d, c.toSun[1]), hn::Set(d, c.toSun[2])};
  const VF ndcY = gloam::HWY_NAMESPACE::PixelNdcYLanes(d, hn::Set(d, float(y)), c.height);
  long lookups = 0;
  for (int x = 0; x < c.width; x += int(N)) {  // rows are padded to whole vectors
    const VI xi = hn::Add(hn::Set(di, x), hn::Iota(di, 0));
    const MF covered = hn::RebindMask(
        d, hn::And(hn::Lt(xi, hn::Set(di, c.width)), hn::Not(hn::Eq(hn::PromoteTo(di, hn::LoadU(d8, cov + x)), hn::Zero(di)))));
    const VF n[3] = {hn::LoadU(d, c.normalX + row + x), hn::LoadU(d, c.normalY + row + x), hn::LoadU(d, c.normalZ + row + x)};
    const VF nl = hn::Add(hn::Add(hn::Mul(n[0], l[0]), hn::Mul(n[1], l[1])), hn::Mul(n[2], l[2]));
    const MF active = hn::And(covered, hn::Gt(nl, hn::Zero(d)));
    VF vis = hn::Zero(d);
    if (!hn::AllFalse(d, active)) {
      lookups += long(hn::CountTrue(d, active));
      VF p[3];
      gloam::HWY_NAMESPACE::PixelWorldLanes(d, c.worldFromClip,
                                            gloam::HWY_NAMESPACE::PixelNdcXLanes(d, hn::ConvertTo(d, xi), c.width), ndcY,
                                            hn::LoadU(d, c.depth + row + x), p);
      vis = hn::Set(d, 1.0f);
      MF remaining = active;
      for (int k = 0; k < c.cascades && !hn::AllFalse(d, remaining); ++k) {
        const sl::MapCoords mc = sl::ToMap(c.views[k], c.atlas.res, p);
        const MF sel = hn::And(remaining, sl::InsideGuard(mc, c.atlas.res));
        if (hn::AllFalse(d, sel)) continue;
        MF wide;
        const VF v = sl::ShadowLookup(c.atlas, k, c.views[k], c.filter, p, n, l, sel, &wide);
        vis = hn::IfThenElse(sel, v, vis);
        *wideCount += long(hn::CountTrue(d, hn::And(wide, sel)));
        remaining = hn::AndNot(sel, remaining);
      }
      vis = hn::IfThenElseZero(active, vis);
    }
    hn::StoreU(vis, d, c.out + row + x);
  }
  return lookups;
}

}  // namespace gloam::shadow_detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gloam::shadow_detail {
HWY_EXPORT(SunRowImpl);
long SunRow(const SunRowContext& c, int y, long* wide) { return HWY_DYNAMIC_DISPATCH(SunRowImpl)(c, y, wide); }
}  // namespace gloam::shadow_detail
#endif
