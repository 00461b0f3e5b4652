// Highway twins of core/pixel.h (same operations in the same order). Include inside
// HWY_NAMESPACE code after hwy/highway.h; re-included once per target.
#if defined(GLOAM_SIMD_PIXEL_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef GLOAM_SIMD_PIXEL_INL_H_
#undef GLOAM_SIMD_PIXEL_INL_H_
#else
#define GLOAM_SIMD_PIXEL_INL_H_
#endif

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace gloam::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// PixelNdcX / PixelNdcY of integer pixel coordinates given as floats.
template <class D, class V = hn::Vec<D>>
HWY_INLINE V PixelNdcXLanes(D d, V x, int width) {
  return hn::Sub(hn::Mul(hn::Add(x, hn::Set(d, 0.5f)), hn::Set(d, 2.0f / float(width))), hn::Set(d, 1.0f));
}
template <class D, class V = hn::Vec<D>>
HWY_INLINE V PixelNdcYLanes(D d, V y, int height) {
  return hn::Add(hn::Mul(hn::Add(y, hn::Set(d, 0.5f)), hn::Set(d, -2.0f / float(height))), hn::Set(d, 1.0f));
}
// PixelWorld: world point of (ndcX, ndcY, depth) through worldFromClip m (16 floats).
template <class D, class V = hn::Vec<D>>
HWY_INLINE void PixelWorldLanes(D d, const float* m, V ndcX, V ndcY, V depth, V out[3]) {
  V h[4];
  for (int k = 0; k < 4; ++k)
    h[k] = hn::Add(hn::Add(hn::Add(hn::Mul(hn::Set(d, m[k]), ndcX), hn::Mul(hn::Set(d, m[4 + k]), ndcY)),
                           hn::Mul(hn::Set(d, m[8 + k]), depth)),
                   hn::Set(d, m[12 + k]));
  const V inv = hn::Div(hn::Set(d, 1.0f), h[3]);
  for (int k = 0; k < 3; ++k) out[k] = hn::Mul(h[k], inv);
}

// TowardsViewer (core/pixel.h's ViewRule; pass the rule's fields).
template <class D, class V = hn::Vec<D>>
HWY_INLINE void TowardsViewerLanes(D d, bool perspective, const float* eye, const float* towards, const V p[3], V out[3]) {
  if (!perspective) {
    for (int k = 0; k < 3; ++k) out[k] = hn::Set(d, towards[k]);
    return;
  }
  V s[3];
  for (int k = 0; k < 3; ++k) s[k] = hn::Sub(hn::Set(d, eye[k]), p[k]);
  const V len2 = hn::Add(hn::Add(hn::Mul(s[0], s[0]), hn::Mul(s[1], s[1])), hn::Mul(s[2], s[2]));
  const V inv = hn::Div(hn::Set(d, 1.0f), hn::Sqrt(hn::Max(len2, hn::Set(d, 1e-20f))));
  for (int k = 0; k < 3; ++k) out[k] = hn::Mul(s[k], inv);
}

}  // namespace gloam::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // GLOAM_SIMD_PIXEL_INL_H_
