// Exact-by-construction math for kernels, identical on every target: each function is the SIMD
// twin of the one with the same name in simd/math_scalar.h (same operations, same order).
// Include inside HWY_NAMESPACE code after hwy/highway.h; re-included once per target.
#if defined(GLOAM_SIMD_MATH_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef GLOAM_SIMD_MATH_INL_H_
#undef GLOAM_SIMD_MATH_INL_H_
#else
#define GLOAM_SIMD_MATH_INL_H_
#endif

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace gloam::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// See scalar::Log2.
template <class D, class V = hn::Vec<D>>
HWY_INLINE V Log2(D d, V x) {
  const hn::RebindToSigned<D> di;
  const hn::RebindToUnsigned<D> du;
  const auto bits = hn::BitCast(du, x);
  const auto e = hn::Sub(hn::BitCast(di, hn::ShiftRight<23>(bits)), hn::Set(di, 127));
  const V exponent = hn::ConvertTo(d, e);
  const V m = hn::BitCast(d, hn::Or(hn::And(bits, hn::Set(du, 0x007FFFFFu)), hn::Set(du, 0x3F800000u)));
  const V one = hn::Set(d, 1.0f);
  const V s = hn::Div(hn::Sub(m, one), hn::Add(m, one));
  const V s2 = hn::Mul(s, s);
  V poly = hn::Mul(s2, hn::Set(d, 0.14285715f));
  poly = hn::Mul(s2, hn::Add(hn::Set(d, 0.2f), poly));
  poly = hn::Mul(s2, hn::Add(hn::Set(d, 0.33333333f), poly));
  const V series = hn::Mul(s, hn::Add(one, poly));
  return hn::Add(exponent, hn::Mul(series, hn::Set(d, 2.8853900817779268f)));
}

}  // namespace gloam::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // GLOAM_SIMD_MATH_INL_H_
