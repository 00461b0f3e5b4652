// The display transform in Highway (tonemap_kernels.h): ToneRowScalar's operations per lane.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "lighting/tonemap_kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "lighting/tonemap_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace gloam::tone_detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;

HWY_INLINE void PbrNeutral(VF c[3]) {
  const DF d;
  const VF one = hn::Set(d, 1.0f), start = hn::Set(d, 0.8f - 0.04f);
  const VF x = hn::Min(c[0], hn::Min(c[1], c[2]));
  const VF offset = hn::IfThenElse(hn::Lt(x, hn::Set(d, 0.08f)), hn::Sub(x, hn::Mul(hn::Mul(hn::Set(d, 6.25f), x), x)),
                                   hn::Set(d, 0.04f));
  for (int k = 0; k < 3; ++k) c[k] = hn::Sub(c[k], offset);
  const VF peak = hn::Max(c[0], hn::Max(c[1], c[2]));
  const auto compress = hn::Not(hn::Lt(peak, start));
  if (hn::AllFalse(d, compress)) return;
  const float dd = 1.0f - (0.8f - 0.04f);
  const VF newPeak = hn::Sub(one, hn::Div(hn::Set(d, dd * dd), hn::Sub(hn::Add(peak, hn::Set(d, dd)), start)));
  const VF s = hn::Div(newPeak, peak);
  const VF g = hn::Sub(one, hn::Div(one, hn::Add(hn::Mul(hn::Set(d, 0.15f), hn::Sub(peak, newPeak)), one)));
  for (int k = 0; k < 3; ++k) {
    const VF scaled = hn::Mul(c[k], s);
    c[k] = hn::IfThenElse(compress, hn::Add(hn::Mul(scaled, hn::Sub(one, g)), hn::Mul(newPeak, g)), c[k]);
  }
}

HWY_INLINE VI Code(VF x, const SrgbTables& t) {
  const DF d;
  const DI di;
  x = hn::IfThenElseZero(hn::Eq(x, x), x);
  x = hn::Min(hn::Max(x, hn::Zero(d)), hn::Set(d, 1.0f));
  const VI i = hn::Min(hn::ConvertTo(di, hn::Mul(x, hn::Set(d, float(kSrgbTableSize)))), hn::Set(di, kSrgbTableSize - 1));
  const VI c = hn::GatherIndex(di, t.code, i);
  const VF mid = hn::GatherIndex(d, t.binMid, i);
  return hn::Add(c, hn::IfThenElseZero(hn::RebindMask(di, hn::Ge(x, mid)), hn::Set(di, 1)));
}

void ToneRowImpl(const ToneContext& c, int y) {
  const DF d;
  const size_t N = hn::Lanes(d);
  const SrgbTables& t = Tables();
  const size_t row = size_t(y) * size_t(c.stride);
  uint8_t* out = c.out + size_t(y) * size_t(c.width) * 3;
  const VF scale = hn::Set(d, c.scale);
  const hn::Rebind<uint8_t, DI> d8;
  HWY_ALIGN int32_t codes[3][64];  // >= any target's lanes
  for (int x = 0; x < c.width; x += int(N)) {  // rows are padded to whole vectors
    VF v[3] = {hn::Mul(hn::LoadU(d, c.r + row + x), scale), hn::Mul(hn::LoadU(d, c.g + row + x), scale),
               hn::Mul(hn::LoadU(d, c.b + row + x), scale)};
    for (VF& q : v) q = hn::Min(hn::IfThenElseZero(hn::Eq(q, q), q), hn::Set(d, 3.4e38f));
    if (c.toneMap) PbrNeutral(v);
    const VI r = Code(v[0], t), g = Code(v[1], t), b = Code(v[2], t);
    if (x + int(N) <= c.width) {  // whole vectors interleave in registers; the tail byte by byte
      hn::StoreInterleaved3(hn::DemoteTo(d8, r), hn::DemoteTo(d8, g), hn::DemoteTo(d8, b), d8, out + 3 * x);
      continue;
    }
    hn::Store(r, DI(), codes[0]);
    hn::Store(g, DI(), codes[1]);
    hn::Store(b, DI(), codes[2]);
    for (int j = 0; j < c.width - x; ++j)
      for (int k = 0; k < 3; ++k) out[3 * (x + j) + k] = uint8_t(codes[k][j]);
  }
}

}  // namespace gloam::tone_detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gloam::tone_detail {
HWY_EXPORT(ToneRowImpl);
void ToneRow(const ToneContext& c, int y) { HWY_DYNAMIC_DISPATCH(ToneRowImpl)(c, y); }
}  // namespace gloam::tone_detail
#endif
