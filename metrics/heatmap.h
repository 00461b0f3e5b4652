// Error heat maps a person can look at: |test - reference| per pixel through a perceptual colour
// map, with a colour scale bar and tick labels below the image.
//
// Colour map: matplotlib's "inferno" sampled at t = 0, 0.1, ..., 1 (kHeatmapColors, 11 control
// points), interpolated linearly between neighbours in 8-bit sRGB and rounded to nearest. t =
// error / scaleMax clamped to [0, 1]: 0 is near black, the scale's maximum is light yellow (the
// last control point exactly).
// Special pixels: outside the mask dark grey (kHeatmapMasked); NaN or inf error (some channel of
// either image not finite) cyan (kHeatmapNonFinite), which the colour map never produces.
//
// Layout: the output is RGB8, width = max(image width, kHeatmapMinWidth), height = image height +
// HeatmapBarHeight(width). The image is at the top left; any extra width on its right, and the bar
// area, are kHeatmapBackground. The bar (in units of s = HeatmapFontScale(width) pixels): 2 gap,
// 8 colour strip (t = 0 at its left end, 1 at its right end), 2 tick marks, 1 gap, 5 labels, 2 gap.
// Five ticks at 0, 1/4, 1/2, 3/4 and 1 of scaleMax are labelled printf("%.3g"), drawn with a
// built-in 3 x 5 bitmap font (0-9 . e - +) scaled by s. The end labels are aligned to the strip's
// ends; labels are placed in the order max, 0, 1/2, 1/4, 3/4, and one that would come within 2 s
// of a placed label is left out.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/plane.h"

namespace gloam {

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8&) const = default;
};

constexpr int kHeatmapColorCount = 11;
// matplotlib's inferno at t = 0, 0.1, ..., 1 (#000004 #160b39 #420a68 #6a176e #932667 #bc3754
// #dd513a #f37819 #fca50a #f6d746 #fcffa4).
inline constexpr Rgb8 kHeatmapColors[kHeatmapColorCount] = {
    {0, 0, 4},     {22, 11, 57},   {66, 10, 104},  {106, 23, 110}, {147, 38, 103}, {188, 55, 84},
    {221, 81, 58}, {243, 120, 25}, {252, 165, 10}, {246, 215, 70}, {252, 255, 164},
};
constexpr Rgb8 kHeatmapMasked{64, 64, 64};
constexpr Rgb8 kHeatmapNonFinite{0, 255, 255};
constexpr Rgb8 kHeatmapBackground{24, 24, 24};
constexpr Rgb8 kHeatmapText{235, 235, 235};
constexpr int kHeatmapMinWidth = 160;

// The colour map at t (clamped to [0, 1]; NaN gives t = 0).
Rgb8 HeatmapColor(double t);
// s = clamp(width / 320, 1, 4) (integer division), and the bar's height, 20 s.
int HeatmapFontScale(int width);
int HeatmapBarHeight(int width);

struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // interleaved, row-major, width * height * 3
  Rgb8 at(int x, int y) const {
    const size_t i = (size_t(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// error: per-pixel error (AbsErrorPlane). mask: nullptr = every pixel. scaleMax: the error shown
// as the top colour; when it is not > 0 and finite (e.g. 0 for identical images), 1 is used.
// Throws InputError("mask", ...) if the mask's size differs from the error's, or the error plane
// is empty.
RgbImage RenderHeatmap(const Plane<float>& error, const Plane<uint8_t>* mask, double scaleMax);
// RenderHeatmap written as a PNG through WritePng (atomically; InputError naming path on failure).
void WriteHeatmapPng(const std::string& path, const Plane<float>& error, const Plane<uint8_t>* mask,
                     double scaleMax);

}  // namespace gloam
