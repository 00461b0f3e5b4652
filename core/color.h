// sRGB <-> linear conversion, exact and identical on every machine: decoding is a 256-entry table
// built once from the IEC 61966-2-1 formula in double precision; encoding picks the nearest code
// by comparing against the table's midpoints (no pow at run time, no rounding differences).
#pragma once
#include <cstdint>

namespace gloam {

// kSrgbToLinear[c] = linear value of sRGB code c, as float.
const float* SrgbToLinearTable();
inline float SrgbToLinear(uint8_t c) { return SrgbToLinearTable()[c]; }
// Nearest sRGB code of a linear value (clamped to [0, 1]; NaN gives 0).
uint8_t LinearToSrgb(float linear);

}  // namespace gloam
