// gloam compare (RunCompare) on EXRs the tests write: the table, the heat map and JSON files, and
// each bad input.
#include "apps/compare.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <limits>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/io.h"
#include "lighting/tonemap.h"
#include "metrics/heatmap.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

struct Layer {
  std::string name;
  Plane<float> plane;
};

// Writes an EXR whose channel `name` holds f(x, y).
template <typename F>
void AddLayer(std::vector<Layer>* layers, const std::string& name, int w, int h, F f) {
  Layer l{name, Plane<float>(w, h)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) l.plane.at(x, y) = f(x, y);
  layers->push_back(std::move(l));
}
void Write(const std::string& path, const std::vector<Layer>& layers) {
  std::vector<ExrLayer> ex;
  for (const Layer& l : layers) ex.push_back({l.name, &l.plane});
  WriteExr(path, ex);
}

// Runs RunCompare; returns its stdout.
std::string RunCapture(const std::vector<std::string>& args) {
  testing::internal::CaptureStdout();
  int rc = -1;
  try {
    rc = RunCompare(args);
  } catch (...) {
    testing::internal::GetCapturedStdout();
    throw;
  }
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 0);
  return out;
}

// The InputError message of RunCompare(args), or "" (and a failure) when it does not throw.
std::string ErrorOf(const std::vector<std::string>& args) {
  try {
    RunCapture(args);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

bool Has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class CompareCommand : public testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest runs the fixture's tests in parallel processes.
    dir_ = test::ScratchDir(std::string("compare-") + testing::UnitTest::GetInstance()->current_test_info()->name());
    test_ = (dir_ / "test.exr").string();
    ref_ = (dir_ / "ref.exr").string();
    // 8 x 6: albedo.R/G/B, depth, coverage (the last column uncovered). The test's albedo is the
    // reference's + 1/4 on covered pixels, and + 4 (a large error) on the uncovered column.
    std::vector<Layer> t, r;
    auto refAlbedo = [](int x, int y) { return float(x + 8 * y) / 64.0f; };
    for (const char* c : {"albedo.R", "albedo.G", "albedo.B"}) {
      AddLayer(&r, c, kW, kH, refAlbedo);
      AddLayer(&t, c, kW, kH, [&](int x, int y) { return refAlbedo(x, y) + (x == kW - 1 ? 4.0f : 0.25f); });
    }
    for (auto* v : {&t, &r}) {
      AddLayer(v, "depth", kW, kH, [](int x, int y) { return 0.5f; });
      AddLayer(v, "coverage", kW, kH, [](int x, int y) { return x == kW - 1 ? 0.0f : 1.0f; });
    }
    Write(test_, t);
    Write(ref_, r);
  }
  static constexpr int kW = 8, kH = 6;
  fs::path dir_;
  std::string test_, ref_;
};

// A reference's per-channel standard errors are a sub-layer (albedo.stderr.R, ... as gloam
// reference writes them): --layer albedo means albedo's own channels, not the sub-layer's.
TEST_F(CompareCommand, ALayerDoesNotTakeItsSubLayers) {
  std::vector<Layer> r;
  auto refAlbedo = [](int x, int y) { return float(x + 8 * y) / 64.0f; };
  for (const char* c : {"albedo.R", "albedo.G", "albedo.B"}) AddLayer(&r, c, kW, kH, refAlbedo);
  for (const char* c : {"albedo.stderr.R", "albedo.stderr.G", "albedo.stderr.B"})
    AddLayer(&r, c, kW, kH, [](int, int) { return 0.01f; });
  AddLayer(&r, "coverage", kW, kH, [](int x, int) { return x == kW - 1 ? 0.0f : 1.0f; });
  const std::string withErrors = (dir_ / "ref-stderr.exr").string();
  Write(withErrors, r);
  const std::string out = RunCapture({test_, withErrors, "--layer", "albedo", "--mask", "coverage"});
  EXPECT_TRUE(Has(out, "RMSE        0.25\n")) << out;
  EXPECT_TRUE(Has(out, "layer       albedo (albedo.B, albedo.G, albedo.R), 8x6")) << out;
}

TEST_F(CompareCommand, PrintsTheTableAndWritesTheFiles) {
  const std::string png = (dir_ / "maps" / "err.png").string(), json = (dir_ / "m.json").string();
  const std::string out =
      RunCapture({test_, ref_, "--layer", "albedo", "--mask", "coverage", "--heatmap", png, "--json", json});
  // Under the mask every sample is off by exactly 1/4.
  EXPECT_TRUE(Has(out, "RMSE        0.25\n")) << out;
  EXPECT_TRUE(Has(out, "MAE         0.25\n")) << out;
  EXPECT_TRUE(Has(out, "max error   0.25 at x 0, y 0 (albedo.B)")) << out;
  EXPECT_TRUE(Has(out, "layer       albedo (albedo.B, albedo.G, albedo.R), 8x6")) << out;
  EXPECT_TRUE(Has(out, "mask        coverage of " + ref_ + ": 42 of 48 pixels")) << out;
  EXPECT_TRUE(Has(out, "pixels      42 counted, 0 non-finite")) << out;
  EXPECT_TRUE(Has(out, "PSNR")) << out;
  EXPECT_TRUE(Has(out, "SSIM")) << out;

  auto in = OIIO::ImageInput::open(png);
  ASSERT_TRUE(in) << OIIO::geterror();
  EXPECT_EQ(in->spec().width, kHeatmapMinWidth);
  EXPECT_EQ(in->spec().height, kH + HeatmapBarHeight(kHeatmapMinWidth));
  std::vector<uint8_t> px(size_t(in->spec().width) * in->spec().height * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
  in->close();
  auto at = [&](int x, int y) {
    const size_t i = (size_t(y) * kHeatmapMinWidth + x) * 3;
    return Rgb8{px[i], px[i + 1], px[i + 2]};
  };
  EXPECT_EQ(at(0, 0), kHeatmapColors[kHeatmapColorCount - 1]);  // every covered pixel is the max
  EXPECT_EQ(at(kW - 1, 2), kHeatmapMasked);

  std::ifstream j(json);
  std::stringstream ss;
  ss << j.rdbuf();
  const std::string text = ss.str();
  EXPECT_TRUE(Has(text, "\"rmse\": 0.25,")) << text;
  EXPECT_TRUE(Has(text, "\"pixels\": 42,")) << text;
  EXPECT_TRUE(Has(text, "\"mask\": \"coverage\",")) << text;
  EXPECT_TRUE(Has(text, "\"max_error_channel\": \"albedo.B\"")) << text;

  // Without the mask the uncovered column's error of 4 dominates.
  const std::string all = RunCapture({test_, ref_, "--layer", "albedo.G"});
  EXPECT_TRUE(Has(all, "max error   4 at x 7, y 0 (albedo.G)")) << all;
}

TEST_F(CompareCommand, IdenticalImagesAndTheDefaultLayer) {
  const std::string a = (dir_ / "a.exr").string(), b = (dir_ / "b.exr").string();
  std::vector<Layer> la, lb;
  AddLayer(&la, "ao", 4, 4, [](int x, int y) { return 0.25f * x; });
  AddLayer(&lb, "ao", 4, 4, [](int x, int y) { return 0.25f * x; });
  AddLayer(&lb, "ao_stderr", 4, 4, [](int x, int y) { return 0.0f; });
  Write(a, la);
  Write(b, lb);
  const std::string json = (dir_ / "same.json").string();
  const std::string out = RunCapture({a, b, "--json", json});  // "ao" is the only common layer
  EXPECT_TRUE(Has(out, "layer       ao (ao), 4x4")) << out;
  EXPECT_TRUE(Has(out, "RMSE        0\n")) << out;
  EXPECT_TRUE(Has(out, "PSNR        inf dB, identical")) << out;
  EXPECT_TRUE(Has(out, "SSIM        1 (")) << out;
  std::ifstream j(json);
  std::stringstream ss;
  ss << j.rdbuf();
  EXPECT_TRUE(Has(ss.str(), "\"psnr\": null,")) << ss.str();
  EXPECT_TRUE(Has(ss.str(), "\"ssim\": 1,")) << ss.str();
}

TEST_F(CompareCommand, AmbiguousLayerListsTheCommonLayers) {
  const std::string e = ErrorOf({test_, ref_});
  EXPECT_TRUE(Has(e, "--layer")) << e;
  EXPECT_TRUE(Has(e, "albedo, depth, coverage") || Has(e, "albedo, coverage, depth")) << e;
  // The mask layer is not a candidate: depth and albedo still are.
  EXPECT_TRUE(Has(ErrorOf({test_, ref_, "--mask", "coverage"}), "albedo, depth")) << e;
}

TEST_F(CompareCommand, MismatchedSizesNameBothFilesAndSizes) {
  const std::string small = (dir_ / "small.exr").string(), png = (dir_ / "never.png").string();
  std::vector<Layer> l;
  AddLayer(&l, "depth", 4, 3, [](int x, int y) { return 0.5f; });
  Write(small, l);
  const std::string e = ErrorOf({small, ref_, "--layer", "depth", "--heatmap", png});
  EXPECT_TRUE(Has(e, small) && Has(e, ref_)) << e;
  EXPECT_TRUE(Has(e, "4x3") && Has(e, "8x6")) << e;
  EXPECT_FALSE(fs::exists(png));  // nothing is written on error
}

TEST_F(CompareCommand, MissingLayerNamesTheAvailableLayers) {
  const std::string e = ErrorOf({test_, ref_, "--layer", "normal"});
  EXPECT_TRUE(Has(e, test_)) << e;
  EXPECT_TRUE(Has(e, "no layer 'normal'")) << e;
  EXPECT_TRUE(Has(e, "albedo") && Has(e, "coverage") && Has(e, "depth")) << e;

  // Present in the test only: the error names the reference.
  const std::string onlyTest = (dir_ / "extra.exr").string();
  std::vector<Layer> l;
  AddLayer(&l, "depth", kW, kH, [](int x, int y) { return 0.5f; });
  AddLayer(&l, "roughness", kW, kH, [](int x, int y) { return 0.5f; });
  Write(onlyTest, l);
  const std::string r = ErrorOf({onlyTest, ref_, "--layer", "roughness"});
  EXPECT_TRUE(Has(r, ref_ + ": no layer 'roughness'")) << r;

  const std::string m = ErrorOf({test_, ref_, "--layer", "depth", "--mask", "geometry"});
  EXPECT_TRUE(Has(m, "--mask") && Has(m, "no channel 'geometry'") && Has(m, "coverage")) << m;
  const std::string g = ErrorOf({test_, ref_, "--layer", "depth", "--mask", "albedo"});
  EXPECT_TRUE(Has(g, "one channel")) << g;
}

TEST_F(CompareCommand, OtherBadInput) {
  EXPECT_TRUE(Has(ErrorOf({test_, (dir_ / "none.exr").string()}), "none.exr: file not found"));
  EXPECT_TRUE(Has(ErrorOf({test_, ref_, "--bogus"}), "--bogus: unknown option"));
  EXPECT_TRUE(Has(ErrorOf({test_}), "needs two EXR files"));
  EXPECT_TRUE(Has(ErrorOf({test_, ref_, ref_}), "only two images"));
  EXPECT_TRUE(Has(ErrorOf({test_, ref_, "--layer"}), "--layer: needs a value"));
  EXPECT_TRUE(Has(ErrorOf({test_, ref_, "--layer", "depth", "--heatmap-max", "0"}), "--heatmap-max"));
  EXPECT_TRUE(Has(ErrorOf({test_, ref_, "--layer", "depth", "--heatmap-max", "1x"}), "--heatmap-max"));

  // A mask that selects nothing.
  const std::string a = (dir_ / "nomask.exr").string();
  std::vector<Layer> l;
  AddLayer(&l, "depth", kW, kH, [](int x, int y) { return 0.5f; });
  AddLayer(&l, "coverage", kW, kH, [](int x, int y) { return 0.0f; });
  Write(a, l);
  const std::string e = ErrorOf({a, a, "--layer", "depth", "--mask", "coverage"});
  EXPECT_TRUE(Has(e, "--mask") && Has(e, "selects no pixels")) << e;

  const std::string help = RunCapture({"--help"});
  EXPECT_TRUE(Has(help, "usage: gloam compare")) << help;
}

// A test image a third NaN is not "identical" to its reference on the rest: the comparison fails,
// naming the image and the count, and writes nothing; --ignore-non-finite measures the rest;
// NaNs where the mask leaves pixels out do not matter.
TEST_F(CompareCommand, NonFinitePixelsFailTheComparison) {
  const std::string nan = (dir_ / "nan.exr").string(), good = (dir_ / "good.exr").string();
  std::vector<Layer> ln, lg;
  const float qnan = std::numeric_limits<float>::quiet_NaN();
  AddLayer(&ln, "ao", 6, 6, [&](int x, int) { return x < 2 ? qnan : 0.5f; });
  AddLayer(&ln, "coverage", 6, 6, [](int x, int) { return x < 2 ? 0.0f : 1.0f; });
  AddLayer(&lg, "ao", 6, 6, [](int, int) { return 0.5f; });
  AddLayer(&lg, "coverage", 6, 6, [](int x, int) { return x < 2 ? 0.0f : 1.0f; });
  Write(nan, ln);
  Write(good, lg);
  const std::string json = (dir_ / "nan.json").string();
  const std::string e = ErrorOf({nan, good, "--layer", "ao", "--json", json});
  EXPECT_TRUE(Has(e, "nan.exr") && Has(e, "12 compared pixels") && Has(e, "NaN or infinite")) << e;
  EXPECT_FALSE(fs::exists(json));
  const std::string rest = RunCapture({nan, good, "--layer", "ao", "--ignore-non-finite"});
  EXPECT_TRUE(Has(rest, "24 counted, 12 non-finite")) << rest;
  const std::string masked = RunCapture({nan, good, "--layer", "ao", "--mask", "coverage"});
  EXPECT_TRUE(Has(masked, "RMSE        0\n")) << masked;
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {

// The lit frame against a path-traced one: another layer name (--ref-layer), both scaled by an
// exposure, both tone-mapped as displayed, and the side-by-side picture; visibilities wrong by
// more than 0.5 counted.
TEST_F(CompareCommand, FrameAgainstReferenceOptions) {
  std::vector<Layer> t, r;
  for (const char* c : {"R", "G", "B"}) {
    AddLayer(&t, std::string("final.") + c, kW, kH, [](int x, int) { return 0.01f * float(x); });
    AddLayer(&r, std::string("color.") + c, kW, kH, [](int x, int) { return 0.01f * float(x) + 0.005f; });
  }
  AddLayer(&t, "sun_visibility", kW, kH, [](int x, int) { return x < 2 ? 1.0f : 0.0f; });
  AddLayer(&r, "sun_visibility", kW, kH, [](int, int) { return 0.0f; });
  const std::string a = (dir_ / "frame.exr").string(), b = (dir_ / "path.exr").string();
  Write(a, t);
  Write(b, r);
  EXPECT_TRUE(Has(RunCapture({a, b, "--layer", "final", "--ref-layer", "color"}), "RMSE        0.005\n"));
  // 2^3 = 8 times the values: RMSE 0.04.
  EXPECT_TRUE(Has(RunCapture({a, b, "--layer", "final", "--ref-layer", "color", "--exposure", "3"}), "RMSE        0.04\n"));
  const std::string sbs = (dir_ / "sbs.png").string();
  const std::string shown = RunCapture({a, b, "--layer", "final", "--ref-layer", "color", "--tonemap", "4", "--side-by-side", sbs});
  EXPECT_TRUE(Has(shown, "SSIM")) << shown;
  const Png8 png = ReadPng(sbs);
  EXPECT_EQ(png.width, 2 * kW);
  EXPECT_EQ(png.height, kH);
  // Pixel 5 of the test, tone-mapped: 0.05 x 16 = 0.8 through PBR Neutral, as sRGB.
  float v[3] = {0.8f, 0.8f, 0.8f};
  PbrNeutralRgb(v);
  EXPECT_EQ(png.pixels[5 * 3], SrgbCode(v[0]));
  // 2 of 8 columns wrong by 1.
  EXPECT_TRUE(Has(RunCapture({a, b, "--layer", "sun_visibility"}), "error > 0.5 0.25 of the pixels")) << RunCapture({a, b, "--layer", "sun_visibility"});
  EXPECT_TRUE(Has(ErrorOf({a, b, "--layer", "final", "--ref-layer", "sun_visibility"}), "has channels"));
  EXPECT_TRUE(Has(ErrorOf({a, b, "--layer", "sun_visibility", "--tonemap", "0"}), "3 channels"));
  EXPECT_TRUE(Has(ErrorOf({a, b, "--layer", "final", "--ref-layer", "color", "--side-by-side", sbs}), "--tonemap"));
  EXPECT_TRUE(Has(ErrorOf({a, b, "--layer", "final", "--tonemap", "99"}), "--tonemap"));
}

}  // namespace
}  // namespace gloam
