#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "core/color.h"
#include "core/error.h"
#include "io/io.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

struct Png : Png8 {
  uint8_t at(int x, int y, int c) const { return pixels[(size_t(y) * width + x) * channels + c]; }
};

Png ReadPngBack(const std::string& path) {
  Png png;
  static_cast<Png8&>(png) = ReadPng(path);
  return png;
}

// The hand-made 4 x 3 G-buffer. Covered pixels (1) and sky (0):
//   1 1 1 0
//   1 1 0 1
//   0 1 1 1
// Sky pixels hold non-zero depth, normal and albedo: previews must still show them black, and the
// sky depths must not widen the depth range.
constexpr int kW = 4, kH = 3;
constexpr uint8_t kCoverage[kH][kW] = {{1, 1, 1, 0}, {1, 1, 0, 1}, {0, 1, 1, 1}};
// Covered depths span 0.25..0.75 (dyadic, so the normalisation is exact); sky has 0.9, 0, 0.1.
constexpr float kDepth[kH][kW] = {{0.75f, 0.5f, 0.375f, 0.9f}, {0.25f, 0.625f, 0.0f, 0.5f}, {0.1f, 0.75f, 0.25f, 0.375f}};
// (d - 0.25) / 0.5 * 255, to nearest; near (0.75) is white.
constexpr uint8_t kDepthPng[kH][kW] = {{255, 128, 64, 0}, {0, 191, 0, 128}, {0, 255, 0, 64}};

struct NormalCase {
  float n[3];
  uint8_t png[3];
};
// n * 0.5 + 0.5 to 0..255, nearest: 0 -> 128, 1 -> 255, -1 -> 0, 0.5 -> 191, -0.5 -> 64,
// 0.70710677 -> 218.
const NormalCase kNormals[4] = {{{0, 0, 1}, {128, 128, 255}},
                                {{-1, 0, 0}, {0, 128, 128}},
                                {{0.5f, -0.5f, 0.70710677f}, {191, 64, 218}},
                                {{0, 1, 0}, {128, 255, 128}}};

// Linear albedo values and their sRGB codes: 0.5 -> 188; SrgbToLinear(128) -> 128 (the table's own
// value maps back to its code); 0.002 (linear segment, 12.92 * 0.002 * 255 = 6.59) -> 7;
// out of range and NaN clamp.
std::vector<float> AlbedoValues() { return {0.0f, 1.0f, 0.5f, SrgbToLinear(128), 0.002f, 2.0f, -1.0f, NAN}; }
const uint8_t kAlbedoCodes[8] = {0, 255, 188, 128, 7, 255, 0, 0};

GBuffer MakeHandMade() {
  GBuffer g;
  g.Allocate(kW, kH);
  g.Clear();
  const std::vector<float> albedo = AlbedoValues();
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const int i = y * kW + x;
      g.coverage.at(x, y) = kCoverage[y][x];
      g.depth.at(x, y) = kDepth[y][x];
      const NormalCase& n = kNormals[i % 4];
      g.normalX.at(x, y) = n.n[0];
      g.normalY.at(x, y) = n.n[1];
      g.normalZ.at(x, y) = n.n[2];
      g.albedoR.at(x, y) = albedo[i % 8];
      g.albedoG.at(x, y) = albedo[(i + 3) % 8];
      g.albedoB.at(x, y) = albedo[(i + 5) % 8];
    }
  return g;
}

TEST(Png, DepthPreview) {
  const fs::path dir = test::ScratchDir("png_depth");
  const std::string path = (dir / "depth.png").string();
  WriteDepthPng(path, MakeHandMade());
  const Png png = ReadPngBack(path);
  ASSERT_EQ(png.width, kW);
  ASSERT_EQ(png.height, kH);
  ASSERT_EQ(png.channels, 1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) EXPECT_EQ(int(png.at(x, y, 0)), int(kDepthPng[y][x])) << x << "," << y;
}

TEST(Png, DepthPreviewOfOneDepthIsWhite) {
  GBuffer g = MakeHandMade();
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (kCoverage[y][x]) g.depth.at(x, y) = 0.3f;
  const std::string path = (test::ScratchDir("png_depth_flat") / "d.png").string();
  WriteDepthPng(path, g);
  const Png png = ReadPngBack(path);
  ASSERT_EQ(png.channels, 1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) EXPECT_EQ(int(png.at(x, y, 0)), kCoverage[y][x] ? 255 : 0);
}

TEST(Png, NormalPreview) {
  const std::string path = (test::ScratchDir("png_normal") / "normal.png").string();
  WriteNormalPng(path, MakeHandMade());
  const Png png = ReadPngBack(path);
  ASSERT_EQ(png.width, kW);
  ASSERT_EQ(png.height, kH);
  ASSERT_EQ(png.channels, 3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      for (int c = 0; c < 3; ++c) {
        const int expected = kCoverage[y][x] ? kNormals[(y * kW + x) % 4].png[c] : 0;
        EXPECT_EQ(int(png.at(x, y, c)), expected) << x << "," << y << " channel " << c;
      }
}

TEST(Png, AlbedoPreview) {
  const std::string path = (test::ScratchDir("png_albedo") / "albedo.png").string();
  WriteAlbedoPng(path, MakeHandMade());
  const Png png = ReadPngBack(path);
  ASSERT_EQ(png.width, kW);
  ASSERT_EQ(png.height, kH);
  ASSERT_EQ(png.channels, 3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const int i = y * kW + x;
      const int offsets[3] = {0, 3, 5};
      for (int c = 0; c < 3; ++c) {
        const int expected = kCoverage[y][x] ? kAlbedoCodes[(i + offsets[c]) % 8] : 0;
        EXPECT_EQ(int(png.at(x, y, c)), expected) << x << "," << y << " channel " << c;
      }
    }
}

TEST(Png, RgbaBytesAreWrittenAsGiven) {
  // Straight alpha: colour under alpha 0 or 128 must not be altered (no premultiplication).
  const std::string path = (test::ScratchDir("png_rgba") / "rgba.png").string();
  const std::vector<uint8_t> px = {10, 20, 30, 0, 200, 100, 50, 128, 1, 2, 3, 255};
  WritePng(path, 3, 1, 4, px.data());
  const Png png = ReadPngBack(path);
  ASSERT_EQ(png.channels, 4);
  EXPECT_EQ(png.pixels, px);
}

TEST(Png, ErrorsNameThePathAndLeaveNoFile) {
  const fs::path dir = test::ScratchDir("png_errors");
  const std::string path = (dir / "missing" / "depth.png").string();
  try {
    WriteDepthPng(path, MakeHandMade());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
  }
  const uint8_t px[3] = {1, 2, 3};
  const std::string bad = (dir / "bad.png").string();
  EXPECT_THROW(WritePng(bad, 1, 1, 5, px), InputError);
  EXPECT_THROW(WritePng(bad, 0, 1, 3, px), InputError);
  fs::create_directories(dir / "folder.png" / "x");  // rename over a non-empty folder fails
  EXPECT_THROW(WritePng((dir / "folder.png").string(), 1, 1, 3, px), InputError);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"folder.png"});
}

}  // namespace
}  // namespace gloam
