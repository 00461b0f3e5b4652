// IEEE 754 binary16 ("half") <-> binary32 conversion, scalar, exact and portable (no F16C), for
// the GI payload planes (technique.md §2.3).
// - FloatToHalf rounds to nearest, ties to even; results of magnitude >= 65520 become infinity;
//   results below the smallest normal half (2^-14) become subnormal halves (units of 2^-24) or
//   signed zero; NaN stays NaN (quiet, the top 10 payload bits kept); the sign is always kept.
// - HalfToFloat is exact (every half is a float).
// Thread safety: pure functions.
#pragma once
#include <bit>
#include <cstdint>

namespace gloam {

constexpr float HalfToFloat(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000u) << 16;
  const uint32_t e = (h >> 10) & 0x1Fu;
  const uint32_t m = h & 0x3FFu;
  if (e == 0) {  // zero or subnormal: m * 2^-24, exact in float
    const float mag = float(m) * std::bit_cast<float>(0x33800000u);  // 2^-24
    return std::bit_cast<float>(std::bit_cast<uint32_t>(mag) | sign);
  }
  if (e == 31) return std::bit_cast<float>(sign | 0x7F800000u | (m << 13));  // inf, NaN
  return std::bit_cast<float>(sign | ((e + 112) << 23) | (m << 13));
}

constexpr uint16_t FloatToHalf(float f) {
  const uint32_t x = std::bit_cast<uint32_t>(f);
  const uint32_t sign = (x >> 16) & 0x8000u;
  const uint32_t a = x & 0x7FFFFFFFu;
  if (a > 0x7F800000u) return uint16_t(sign | 0x7E00u | ((a >> 13) & 0x3FFu));  // NaN -> quiet NaN
  if (a >= 0x477FF000u) return uint16_t(sign | 0x7C00u);  // >= 65520 (and inf): infinity
  if (a < 0x38800000u) {                                   // below 2^-14: subnormal half or zero
    if (a <= 0x33000000u) return uint16_t(sign);           // <= 2^-25 (a tie at 2^-25 goes to even 0)
    const uint32_t exp = a >> 23;                          // 102..112
    const uint32_t mant = (a & 0x7FFFFFu) | 0x800000u;     // value = mant * 2^(exp - 150)
    const uint32_t shift = 126 - exp;                      // half units: mant * 2^(exp - 126)
    uint32_t q = mant >> shift;
    const uint32_t rem = mant & ((1u << shift) - 1);
    const uint32_t halfway = 1u << (shift - 1);
    if (rem > halfway || (rem == halfway && (q & 1))) ++q;  // may carry into the smallest normal
    return uint16_t(sign | q);
  }
  uint32_t q = ((a >> 23) - 112) << 10 | ((a >> 13) & 0x3FFu);
  const uint32_t rem = a & 0x1FFFu;
  if (rem > 0x1000u || (rem == 0x1000u && (q & 1))) ++q;  // a carry moves to the next exponent
  return uint16_t(sign | q);
}

}  // namespace gloam
