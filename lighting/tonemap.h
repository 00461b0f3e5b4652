// The display transform of the lit frame (the PNG; the EXR keeps linear, scene-referred HDR):
//   display = sRGB8(PbrNeutral(2^EV x rgb))
// - Exposure: 2^EV, EV from the user (`gloam render --exposure EV`) or automatic (AutoExposure):
//   the median luminance of the covered pixels (Y = 0.2126 R + 0.7152 G + 0.0722 B) goes to 0.18,
//   middle grey. The median comes from a histogram of their log2 luminance in 1/8-EV bins read
//   off the float's bits (exponent and the top 3 mantissa bits: exact, no log), over a fixed
//   grid of every 4th pixel of every 4th row (images of 64 pixels a side or more), so EV is a
//   multiple of 1/8 that depends on no thread count; pixels darker than 2^-40 are left out.
// - Khronos PBR Neutral (the glTF ecosystem's reference tone mapper, "PBR Neutral"
//   specification): linear below its compression start, so base colours lit by a white light of
//   illuminance pi reproduce as themselves up to a 0.04 offset near black, then a smooth shoulder
//   to 1 with a desaturation towards white of the part above it. Constants: start 0.8 - 0.04,
//   desaturation 0.15.
//     x = min(r, g, b); offset = x < 0.08 ? x - 6.25 x^2 : 0.04; c -= offset
//     peak = max(c); if peak < start: return c
//     d = 1 - start; newPeak = 1 - d^2 / (peak + d - start); c *= newPeak / peak
//     g = 1 - 1 / (desaturation (peak - newPeak) + 1); return c (1 - g) + newPeak g
//   Operation order as written, float, no FMA (the Highway kernel gives these bits). NaN inputs
//   count as 0 and +inf as the largest finite float.
// - sRGB8: core/color.h's LinearToSrgb (the nearest code, exact), through a 4096-entry table
//   indexed by floor(x 4096) and one comparison with the next code's midpoint (each 1/4096 of
//   [0, 1] holds at most one midpoint: the curve's steepest slope is 255 x 12.92 = 3295 codes per
//   unit), clamped to [0, 1] first (NaN: 0).
// Thread safety: pure functions; ToneMapToSrgb uses oneTBB.
#pragma once
#include <functional>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/plane.h"

namespace gloam {

constexpr float kMinExposureEv = -40.0f, kMaxExposureEv = 40.0f;
constexpr int kExposureStride = 4;

// PBR Neutral in place on linear RGB (above).
void PbrNeutralRgb(float rgb[3]);

// The automatic EV of linear RGB planes over the pixels where mask != 0 (all pixels when mask is
// null or covers none). 0 when every such pixel is black.
float AutoExposureEv(const Plane<float> rgb[3], const Plane<uint8_t>* mask);
// The median of value(x, y) over the same grid of pixels (where `mask` is set, when it is set
// anywhere), as log2 of its 1/8-EV bin's centre; values below 2^-40 and non-finite ones do not
// count; NaN when none does. AutoExposureEv takes its median with it.
double MedianLog2(int w, int h, const Plane<uint8_t>* mask, const std::function<float(int, int)>& value);
// 2^ev, exact for multiples of 1/8 (a table for the fraction), std::exp2 otherwise.
float ExposureScale(float ev);

// How a plane set is shown: tone-mapped radiance, or values already in [0, 1] (AO, albedo,
// normals remapped) shown as they are.
enum class DisplayMode { ToneMapped, Linear };
// rgb8: width x height x 3 bytes, rows top to bottom. `reference` runs the scalar twin.
void ToneMapToSrgb(const Plane<float> rgb[3], float scale, DisplayMode mode, std::vector<uint8_t>* rgb8,
                   bool reference = false);
// The scalar twin's sRGB code (the table path above), equal to LinearToSrgb for every float.
uint8_t SrgbCode(float linear);

}  // namespace gloam
