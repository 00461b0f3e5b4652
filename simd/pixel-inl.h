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

}  // namespace gloam::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // GLOAM_SIMD_PIXEL_INL_H_
