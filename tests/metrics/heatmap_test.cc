// Heat maps: colours, layout, and the PNG as OpenImageIO reads it back.
#include "metrics/heatmap.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/error.h"
#include "metrics/metrics.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

constexpr Rgb8 kTop = kHeatmapColors[kHeatmapColorCount - 1];
constexpr Rgb8 kBottom = kHeatmapColors[0];

TEST(Heatmap, ColorMapEndsAndControlPoints) {
  EXPECT_EQ(HeatmapColor(0.0), kBottom);
  EXPECT_EQ(HeatmapColor(1.0), kTop);
  EXPECT_EQ(HeatmapColor(0.5), kHeatmapColors[5]);
  EXPECT_EQ(HeatmapColor(0.3), kHeatmapColors[3]);
  EXPECT_EQ(HeatmapColor(-1.0), kBottom);
  EXPECT_EQ(HeatmapColor(7.0), kTop);
  EXPECT_EQ(HeatmapColor(std::numeric_limits<double>::quiet_NaN()), kBottom);
  // Half way between two control points is their rounded mean.
  const Rgb8 a = kHeatmapColors[2], b = kHeatmapColors[3], mid = HeatmapColor(0.25);
  EXPECT_EQ(mid.r, (a.r + b.r + 1) / 2);
  EXPECT_EQ(mid.g, (a.g + b.g + 1) / 2);
  EXPECT_EQ(mid.b, (a.b + b.b + 1) / 2);
  // Luminance-like sum rises along the map (perceptual maps are monotone in lightness).
  for (int i = 1; i < kHeatmapColorCount; ++i) {
    const Rgb8 p = kHeatmapColors[i - 1], q = kHeatmapColors[i];
    EXPECT_LT(0.2126 * p.r + 0.7152 * p.g + 0.0722 * p.b, 0.2126 * q.r + 0.7152 * q.g + 0.0722 * q.b) << i;
  }
}

// A 40 x 30 error image: a ramp, the max at (7, 9), one NaN and a masked-out column.
struct Case {
  Plane<float> error{40, 30};
  Plane<uint8_t> mask{40, 30};
  Case() {
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x) {
        error.at(x, y) = 0.001f * float(x + y);
        mask.at(x, y) = x != 39;
      }
    error.at(0, 0) = 0.0f;
    error.at(7, 9) = 2.0f;
    error.at(20, 20) = std::numeric_limits<float>::quiet_NaN();
  }
};

TEST(Heatmap, LayoutAndPixelColours) {
  Case c;
  const RgbImage img = RenderHeatmap(c.error, &c.mask, 2.0);
  EXPECT_EQ(img.width, kHeatmapMinWidth);
  EXPECT_EQ(HeatmapBarHeight(img.width), 20);
  EXPECT_EQ(img.height, 30 + 20);
  EXPECT_EQ(img.at(7, 9), kTop);
  EXPECT_EQ(img.at(0, 0), kBottom);
  EXPECT_EQ(img.at(20, 20), kHeatmapNonFinite);
  EXPECT_EQ(img.at(39, 5), kHeatmapMasked);
  EXPECT_EQ(img.at(100, 10), kHeatmapBackground);  // right of the image
  // The strip: 2 px below the image, from x = 2 (t = 0) to x = width - 3 (t = 1).
  EXPECT_EQ(img.at(2, 30 + 2), kBottom);
  EXPECT_EQ(img.at(img.width - 3, 30 + 9), kTop);
  EXPECT_EQ(img.at(1, 30 + 2), kHeatmapBackground);
  // Tick marks below the strip, at both ends.
  EXPECT_EQ(img.at(2, 30 + 10), kHeatmapText);
  EXPECT_EQ(img.at(img.width - 3, 30 + 11), kHeatmapText);
  // Labels: "0" at the left end (its top row is 3 lit pixels), and text pixels at the right end.
  const int labelY = 30 + 13;
  EXPECT_EQ(img.at(2, labelY), kHeatmapText);
  EXPECT_EQ(img.at(4, labelY), kHeatmapText);
  int lit = 0;
  for (int y = labelY; y < labelY + 5; ++y)
    for (int x = img.width / 2; x < img.width; ++x) lit += img.at(x, y) == kHeatmapText;
  EXPECT_GT(lit, 10);
}

TEST(Heatmap, ScaleClampsAndDefaults) {
  Case c;
  // Errors above the scale are clamped to the top colour; a scale of 0 falls back to 1.
  const RgbImage clamped = RenderHeatmap(c.error, nullptr, 0.01);
  EXPECT_EQ(clamped.at(7, 9), kTop);
  EXPECT_EQ(clamped.at(39, 5), HeatmapColor(double(c.error.at(39, 5)) / 0.01));  // no mask
  const RgbImage unit = RenderHeatmap(c.error, nullptr, 0.0);
  EXPECT_EQ(unit.at(7, 9), kTop);
  EXPECT_EQ(unit.at(10, 10), HeatmapColor(double(0.001f * 20)));
}

TEST(Heatmap, WideImagesGetALargerBar) {
  Plane<float> e(900, 4);
  const RgbImage img = RenderHeatmap(e, nullptr, 1.0);
  EXPECT_EQ(HeatmapFontScale(900), 2);
  EXPECT_EQ(img.width, 900);
  EXPECT_EQ(img.height, 4 + 40);
}

TEST(Heatmap, BadInput) {
  Plane<float> e(4, 4);
  Plane<uint8_t> m(3, 4);
  EXPECT_THROW(RenderHeatmap(e, &m, 1.0), InputError);
  Plane<float> empty;
  EXPECT_THROW(RenderHeatmap(empty, nullptr, 1.0), InputError);
}

TEST(Heatmap, PngReadsBack) {
  const auto dir = test::ScratchDir("heatmap");
  const std::string path = (dir / "error.png").string();
  Case c;
  WriteHeatmapPng(path, c.error, &c.mask, 2.0);
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in) << OIIO::geterror();
  const OIIO::ImageSpec& spec = in->spec();
  EXPECT_EQ(in->format_name(), std::string("png"));
  ASSERT_EQ(spec.width, kHeatmapMinWidth);
  ASSERT_EQ(spec.height, 30 + HeatmapBarHeight(kHeatmapMinWidth));
  ASSERT_EQ(spec.nchannels, 3);
  std::vector<uint8_t> px(size_t(spec.width) * spec.height * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data())) << in->geterror();
  in->close();
  const RgbImage expected = RenderHeatmap(c.error, &c.mask, 2.0);
  EXPECT_EQ(px, expected.rgb);
  const size_t i = (size_t(9) * spec.width + 7) * 3;
  EXPECT_EQ((Rgb8{px[i], px[i + 1], px[i + 2]}), kTop);
}

}  // namespace
}  // namespace gloam
