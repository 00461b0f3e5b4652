// Error heat maps with a colour scale bar; the layout and colours are specified in heatmap.h.
#include "metrics/heatmap.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "io/io.h"

namespace gloam {

namespace {

// 3 x 5 glyphs, one row per entry, bit 2 = left column.
struct Glyph {
  char c;
  uint8_t rows[5];
};
constexpr Glyph kFont[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'e', {2, 5, 7, 4, 3}},
    {'-', {0, 0, 7, 0, 0}}, {'+', {0, 2, 7, 2, 0}},
};
constexpr int kGlyphW = 3, kGlyphH = 5, kGlyphAdvance = 4;

const Glyph* FindGlyph(char c) {
  for (const Glyph& g : kFont)
    if (g.c == c) return &g;
  return nullptr;
}

uint8_t Lerp(uint8_t a, uint8_t b, double f) {
  const double v = double(a) + (double(b) - double(a)) * f;
  return uint8_t(std::clamp(v + 0.5, 0.0, 255.0));  // v >= 0: truncation of v + 0.5 rounds to nearest
}

struct Canvas {
  RgbImage* img;
  void Set(int x, int y, Rgb8 c) {
    if (x < 0 || y < 0 || x >= img->width || y >= img->height) return;
    const size_t i = (size_t(y) * img->width + x) * 3;
    img->rgb[i] = c.r;
    img->rgb[i + 1] = c.g;
    img->rgb[i + 2] = c.b;
  }
  void Fill(int x0, int y0, int w, int h, Rgb8 c) {
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x) Set(x, y, c);
  }
  void Text(int x0, int y0, int s, const std::string& text, Rgb8 c) {
    for (size_t k = 0; k < text.size(); ++k) {
      const Glyph* g = FindGlyph(text[k]);
      if (!g) continue;
      for (int gy = 0; gy < kGlyphH; ++gy)
        for (int gx = 0; gx < kGlyphW; ++gx)
          if (g->rows[gy] & (4 >> gx)) Fill(x0 + (int(k) * kGlyphAdvance + gx) * s, y0 + gy * s, s, s, c);
    }
  }
};

int TextWidth(const std::string& text, int s) {
  return text.empty() ? 0 : (int(text.size()) * kGlyphAdvance - 1) * s;
}

}  // namespace

Rgb8 HeatmapColor(double t) {
  if (!(t > 0)) t = 0;
  if (t > 1) t = 1;
  const double p = t * (kHeatmapColorCount - 1);
  const int i = std::min(int(p), kHeatmapColorCount - 2);
  const double f = p - i;
  const Rgb8 a = kHeatmapColors[i], b = kHeatmapColors[i + 1];
  return {Lerp(a.r, b.r, f), Lerp(a.g, b.g, f), Lerp(a.b, b.b, f)};
}

int HeatmapFontScale(int width) { return std::clamp(width / 320, 1, 4); }
int HeatmapBarHeight(int width) { return 20 * HeatmapFontScale(width); }

RgbImage RenderHeatmap(const Plane<float>& error, const Plane<uint8_t>* mask, double scaleMax) {
  const int w = error.width(), h = error.height();
  if (w <= 0 || h <= 0) throw InputError("heat map", "empty error image");
  if (mask && (mask->width() != w || mask->height() != h))
    throw InputError("mask", "is " + std::to_string(mask->width()) + "x" + std::to_string(mask->height()) +
                                 " but the error image is " + std::to_string(w) + "x" + std::to_string(h));
  if (!(scaleMax > 0) || !std::isfinite(scaleMax)) scaleMax = 1;

  RgbImage img;
  img.width = std::max(w, kHeatmapMinWidth);
  img.height = h + HeatmapBarHeight(img.width);
  img.rgb.resize(size_t(img.width) * img.height * 3);
  Canvas canvas{&img};
  canvas.Fill(0, 0, img.width, img.height, kHeatmapBackground);

  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float e = error.at(x, y);
      Rgb8 c;
      if (mask && !mask->at(x, y)) c = kHeatmapMasked;
      else if (!std::isfinite(e)) c = kHeatmapNonFinite;
      else c = HeatmapColor(double(e) / scaleMax);
      canvas.Set(x, y, c);
    }

  // The bar, in units of s: 2 gap, 8 strip, 2 ticks, 1 gap, 5 labels, 2 gap.
  const int s = HeatmapFontScale(img.width);
  const int x0 = 2 * s, x1 = img.width - 1 - 2 * s;  // strip columns x0..x1 (t = 0 .. 1)
  const int stripY = h + 2 * s, tickY = stripY + 8 * s, labelY = tickY + 3 * s;
  for (int x = x0; x <= x1; ++x) canvas.Fill(x, stripY, 1, 8 * s, HeatmapColor(double(x - x0) / double(x1 - x0)));
  // Labels: both ends first (the maximum wins if even they collide), then the middle ones that fit.
  struct Label {
    std::string text;
    int x = 0, width = 0;
    bool kept = false;
  };
  Label labels[5];
  for (int k = 0; k <= 4; ++k) {
    const int tx = x0 + (k * (x1 - x0) + 2) / 4;
    canvas.Fill(tx - (s - 1) / 2, tickY, s, 2 * s, kHeatmapText);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", scaleMax * k / 4.0);
    labels[k].text = buf;
    labels[k].width = TextWidth(labels[k].text, s);
    labels[k].x = k == 0 ? x0 : k == 4 ? x1 + 1 - labels[k].width : tx - labels[k].width / 2;
  }
  auto fits = [&](const Label& l) {
    if (l.x < 0 || l.x + l.width > img.width) return false;
    for (const Label& o : labels)
      if (o.kept && l.x < o.x + o.width + 2 * s && o.x < l.x + l.width + 2 * s) return false;
    return true;
  };
  for (int k : {4, 0, 2, 1, 3}) labels[k].kept = fits(labels[k]);
  for (const Label& l : labels)
    if (l.kept) canvas.Text(l.x, labelY, s, l.text, kHeatmapText);
  return img;
}

void WriteHeatmapPng(const std::string& path, const Plane<float>& error, const Plane<uint8_t>* mask,
                     double scaleMax) {
  const RgbImage img = RenderHeatmap(error, mask, scaleMax);
  WritePng(path, img.width, img.height, 3, img.rgb.data());
}

}  // namespace gloam
