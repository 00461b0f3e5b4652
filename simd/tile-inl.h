// Vectors of 4 x R pixel tiles (R = lanes / 4) for the kernels whose lanes gather from a second
// image (the GI bricks, shadow maps): screen neighbours in 2D share more of what they fetch than
// a run of one row. On AVX3 a vector is a 4 x 4 tile, on AVX2 4 x 2; other targets have no tile
// layout (kHaveTiles false) and walk rows. Lane 4 r + j is pixel (x + j, y + r).
// Include inside HWY_NAMESPACE code after hwy/highway.h; re-included once per target.
#if defined(GLOAM_SIMD_TILE_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef GLOAM_SIMD_TILE_INL_H_
#undef GLOAM_SIMD_TILE_INL_H_
#else
#define GLOAM_SIMD_TILE_INL_H_
#endif

#include <hwy/highway.h>

#include <cstdint>
#include <cstring>

HWY_BEFORE_NAMESPACE();
namespace gloam::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL || HWY_TARGET == HWY_AVX2
constexpr bool kHaveTiles = true;
constexpr int kTileRows = HWY_TARGET == HWY_AVX2 ? 2 : 4;  // 4 columns x kTileRows rows = lanes
// Rows r of 4 floats at p + r * stride, as one vector (lane 4 r + j = p[r stride + j]).
HWY_INLINE hn::Vec<hn::ScalableTag<float>> LoadTile(const float* p, size_t stride) {
  using DF = hn::ScalableTag<float>;
  const hn::Full128<float> d4;
#if HWY_TARGET == HWY_AVX2
  return hn::Combine(DF(), hn::LoadU(d4, p + stride), hn::LoadU(d4, p));
#else
  const hn::Full256<float> d8;
  return hn::Combine(DF(), hn::Combine(d8, hn::LoadU(d4, p + 3 * stride), hn::LoadU(d4, p + 2 * stride)),
                     hn::Combine(d8, hn::LoadU(d4, p + stride), hn::LoadU(d4, p)));
#endif
}
HWY_INLINE void StoreTile(hn::Vec<hn::ScalableTag<float>> v, float* p, size_t stride) {
  const hn::Full128<float> d4;
#if HWY_TARGET == HWY_AVX2
  hn::StoreU(hn::LowerHalf(d4, v), d4, p);
  hn::StoreU(hn::UpperHalf(d4, v), d4, p + stride);
#else
  const hn::Full256<float> d8;
  const auto lo = hn::LowerHalf(d8, v), hi = hn::UpperHalf(d8, v);
  hn::StoreU(hn::LowerHalf(d4, lo), d4, p);
  hn::StoreU(hn::UpperHalf(d4, lo), d4, p + stride);
  hn::StoreU(hn::LowerHalf(d4, hi), d4, p + 2 * stride);
  hn::StoreU(hn::UpperHalf(d4, hi), d4, p + 3 * stride);
#endif
}
// Bit j of the result: byte j of the 4 at p is not 0 (the high bit of each nonzero byte, then
// the 4 high bits moved to bits 28..31 by one product whose other terms stay below bit 28).
HWY_INLINE uint32_t NonZeroBytes4(const uint8_t* p) {
  uint32_t w;
  std::memcpy(&w, p, 4);
  const uint32_t high = (((w & 0x7F7F7F7Fu) + 0x7F7F7F7Fu) | w) & 0x80808080u;
  return ((high >> 7) * 0x10204080u) >> 28;
}
// The tile's coverage (bytes != 0 of kTileRows rows of 4 at p, rows `stride` apart) as a mask,
// and the lanes whose x is below width.
HWY_INLINE hn::Mask<hn::RebindToSigned<hn::ScalableTag<float>>> TileCoverage(const uint8_t* p, size_t stride, int x,
                                                                             int width) {
  using DI = hn::RebindToSigned<hn::ScalableTag<float>>;
  const DI di;
  uint64_t bits = 0;
  for (int r = 0; r < kTileRows; ++r) bits |= uint64_t(NonZeroBytes4(p + size_t(r) * stride)) << (4 * r);
  uint8_t maskBytes[8];
  std::memcpy(maskBytes, &bits, 8);
  const auto xi = hn::Add(hn::Set(di, x), hn::And(hn::Iota(di, 0), hn::Set(di, 3)));
  return hn::And(hn::Lt(xi, hn::Set(di, width)), hn::LoadMaskBits(di, maskBytes));
}
#else
constexpr bool kHaveTiles = false;
constexpr int kTileRows = 1;
#endif

}  // namespace gloam::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // GLOAM_SIMD_TILE_INL_H_
