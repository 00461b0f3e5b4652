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

// See scalar::Acos.
template <class D, class V = hn::Vec<D>>
HWY_INLINE V Acos(D d, V x) {
  x = hn::Min(hn::Max(x, hn::Set(d, -1.0f)), hn::Set(d, 1.0f));
  const V a = hn::Abs(x);
  V p = hn::Set(d, -0.0012624911f);
  p = hn::Add(hn::Mul(p, a), hn::Set(d, 0.0066700901f));
  p = hn::Add(hn::Mul(p, a), hn::Set(d, -0.0170881256f));
  p = hn::Add(hn::Mul(p, a), hn::Set(d, 0.0308918810f));
  p = hn::Add(hn::Mul(p, a), hn::Set(d, -0.0501743046f));
  p = hn::Add(hn::Mul(p, a), hn::Set(d, 0.0889789874f));
  p = hn::Add(hn::Mul(p, a), hn::Set(d, -0.2145988016f));
  p = hn::Add(hn::Mul(p, a), hn::Set(d, 1.5707963050f));
  const V r = hn::Mul(hn::Sqrt(hn::Sub(hn::Set(d, 1.0f), a)), p);
  return hn::IfThenElse(hn::Lt(x, hn::Zero(d)), hn::Sub(hn::Set(d, 3.14159265358979f), r), r);
}

// See scalar::UnitAngle.
template <class D, class V = hn::Vec<D>>
HWY_INLINE V UnitAngle(D d, V dot, V chord2) {
  const V x = hn::Mul(hn::Set(d, 0.5f), hn::Sqrt(chord2));
  const V x2 = hn::Mul(x, x);
  V p = hn::Add(hn::Set(d, 0.044642857f), hn::Mul(x2, hn::Set(d, 0.030381944f)));
  p = hn::Add(hn::Set(d, 0.075f), hn::Mul(x2, p));
  p = hn::Add(hn::Set(d, 0.16666667f), hn::Mul(x2, p));
  const V series = hn::Mul(x, hn::Add(hn::Set(d, 1.0f), hn::Mul(x2, p)));
  return hn::IfThenElse(hn::Gt(dot, hn::Set(d, 0.9f)), hn::Mul(hn::Set(d, 2.0f), series), Acos(d, dot));
}

// See scalar::EncodeRgbe (lanes of float colours to lanes of uint32).
template <class D, class V = hn::Vec<D>>
HWY_INLINE hn::Vec<hn::RebindToUnsigned<D>> EncodeRgbe(D d, V r, V g, V b) {
  const hn::RebindToUnsigned<D> du;
  const hn::RebindToSigned<D> di;
  const V zero = hn::Zero(d);
  r = hn::IfThenElseZero(hn::Gt(r, zero), r);
  g = hn::IfThenElseZero(hn::Gt(g, zero), g);
  b = hn::IfThenElseZero(hn::Gt(b, zero), b);
  const V rg = hn::IfThenElse(hn::Gt(r, g), r, g);
  const V m = hn::IfThenElse(hn::Gt(rg, b), rg, b);
  const auto ok = hn::Ge(m, hn::Set(d, 7.88860905e-31f));
  const auto e = hn::Sub(hn::BitCast(di, hn::And(hn::ShiftRight<23>(hn::BitCast(du, m)), hn::Set(du, 255u))), hn::Set(di, 126));
  const auto eOk = hn::IfThenElseZero(hn::RebindMask(di, ok), e);
  const V scale = hn::BitCast(d, hn::ShiftLeft<23>(hn::Sub(hn::Set(di, 135), eOk)));
  auto q = [&](V c) {
    const V v = hn::Floor(hn::Add(hn::Mul(c, scale), hn::Set(d, 0.5f)));
    return hn::BitCast(du, hn::ConvertTo(di, hn::Min(v, hn::Set(d, 255.0f))));
  };
  const auto packed = hn::Or(hn::Or(q(r), hn::ShiftLeft<8>(q(g))),
                             hn::Or(hn::ShiftLeft<16>(q(b)), hn::ShiftLeft<24>(hn::BitCast(du, hn::Add(eOk, hn::Set(di, 128))))));
  return hn::IfThenElseZero(hn::RebindMask(du, ok), packed);
}

// See scalar::DecodeRgbe.
template <class D, class VU>
HWY_INLINE void DecodeRgbe(D d, VU v, hn::Vec<D>* rgb) {
  const hn::RebindToUnsigned<D> du;
  const auto x = hn::ShiftRight<24>(v);
  const auto some = hn::Ne(x, hn::Zero(du));
  const hn::Vec<D> scale = hn::BitCast(d, hn::ShiftLeft<23>(hn::Sub(hn::IfThenElse(some, x, hn::Set(du, 9u)), hn::Set(du, 9u))));
  const hn::RebindToSigned<D> di;
  const auto byte = hn::Set(du, 255u);
  const hn::Vec<hn::RebindToUnsigned<D>> m[3] = {hn::And(v, byte), hn::And(hn::ShiftRight<8>(v), byte),
                                                 hn::And(hn::ShiftRight<16>(v), byte)};
  for (int k = 0; k < 3; ++k)
    rgb[k] = hn::IfThenElseZero(hn::RebindMask(d, some), hn::Mul(hn::ConvertTo(d, hn::BitCast(di, m[k])), scale));
}

}  // namespace gloam::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // GLOAM_SIMD_MATH_INL_H_
