// gloam compare: see compare.h and kCompareUsage.
#include "apps/compare.h"

#include "apps/args.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/output_file.h"
#include "io/io.h"
#include "metrics/heatmap.h"
#include "lighting/tonemap.h"
#include "metrics/metrics.h"

namespace gloam {

const char* const kCompareUsage =
    "usage: gloam compare TEST.exr REFERENCE.exr [options]\n"
    "\n"
    "Measures the error of one layer of TEST against the same layer of REFERENCE (same size).\n"
    "\n"
    "options:\n"
    "  --layer NAME         a channel (depth, albedo.R) or a layer of channels (albedo = albedo.*,\n"
    "                       averaged over its channels); required unless the files share exactly\n"
    "                       one layer (the --mask layer aside)\n"
    "  --ref-layer NAME     the reference's layer, when its name differs (e.g. --layer final\n"
    "                       --ref-layer color: gloam render's frame against gloam reference's)\n"
    "  --tonemap EV         compare both as displayed: 2^EV exposure, PBR Neutral, sRGB codes / 255\n"
    "                       (RGB layers; e.g. the EV gloam render printed)\n"
    "  --exposure EV        scale both by 2^EV first (linear; relMSE's 0.01 at the display's scale)\n"
    "  --side-by-side FILE.png   with --tonemap: TEST and REFERENCE as displayed, side by side\n"
    "  --mask LAYER         count only pixels where this channel is > 0.5 (e.g. coverage); taken\n"
    "                       from REFERENCE, or from TEST when REFERENCE lacks it\n"
    "  --heatmap FILE.png   write |TEST - REFERENCE| (max over channels) through the inferno colour\n"
    "                       map, with a scale bar below; masked pixels dark grey, NaN/inf cyan\n"
    "  --heatmap-max V      error shown as the top colour (default: the max error)\n"
    "  --json FILE          write the metrics as JSON (PSNR null when the images are identical)\n"
    "\n"
    "  --ignore-non-finite  measure the finite pixels when some are NaN or inf (by default the\n"
    "                       comparison fails: exit 2, naming the image and the count)\n"
    "\n"
    "Metrics over the counted pixels (selected by the mask; with --ignore-non-finite, NaN/inf\n"
    "pixels are counted apart and excluded): RMSE, MAE, relMSE = mean((t-r)^2/(r^2+0.01)),\n"
    "PSNR = 10 log10(peak^2/MSE) with peak = max of REFERENCE (1 if <= 0; inf when identical),\n"
    "SSIM (8x8 windows, stride 4, C1 = (0.01 peak)^2, C2 = (0.03 peak)^2) and the max error with\n"
    "its pixel.\n";

namespace {

namespace fs = std::filesystem;

std::string LayerOf(const std::string& channel) {
  const size_t dot = channel.rfind('.');
  return dot == std::string::npos ? channel : channel.substr(0, dot);
}

// Layer names of an image (a channel without a dot is its own layer), in file order, unique.
std::vector<std::string> Layers(const ExrImage& img) {
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (const std::string& n : img.names)
    if (seen.insert(LayerOf(n)).second) out.push_back(LayerOf(n));
  return out;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? "(none)" : s;
}

// The channels NAME stands for in img: itself, or every NAME.X channel (X without a dot: the
// channels of layer NAME itself, not of a sub-layer such as NAME.stderr.X); empty when neither
// exists.
std::vector<std::string> Resolve(const ExrImage& img, const std::string& name) {
  if (img.Find(name)) return {name};
  std::vector<std::string> out;
  for (const std::string& n : img.names)
    if (n.size() > name.size() + 1 && n.compare(0, name.size(), name) == 0 && n[name.size()] == '.' &&
        n.find('.', name.size() + 1) == std::string::npos)
      out.push_back(n);
  return out;
}

std::string SizeText(const ExrImage& img) { return std::to_string(img.width) + "x" + std::to_string(img.height); }

double ParsePositive(const std::string& option, const std::string& text) {
  double v = 0;
  if (!cli::ParseDecimal(text, &v) || !(v > 0))
    throw InputError(option, "'" + text + "' is not a positive finite number");
  return v;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += std::string("\\") + c;
    else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else out += c;
  }
  return out + "\"";
}

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void WriteJson(const std::string& path, const std::string& testPath, const std::string& refPath,
               const std::string& layer, const std::vector<std::string>& channels, const std::string& maskLayer,
               const ImageMetrics& m) {
  std::string j = "{\n";
  auto field = [&](const std::string& key, const std::string& value, bool last = false) {
    j += "  " + JsonString(key) + ": " + value + (last ? "\n" : ",\n");
  };
  std::string chans = "[";
  for (size_t i = 0; i < channels.size(); ++i) chans += (i ? ", " : "") + JsonString(channels[i]);
  chans += "]";
  field("test", JsonString(testPath));
  field("reference", JsonString(refPath));
  field("layer", JsonString(layer));
  field("channels", chans);
  field("mask", maskLayer.empty() ? "null" : JsonString(maskLayer));
  field("width", std::to_string(m.width));
  field("height", std::to_string(m.height));
  field("pixels", std::to_string(m.pixels));
  field("non_finite", std::to_string(m.nonFinite));
  field("masked_out", std::to_string(m.maskedOut));
  field("rmse", JsonNumber(m.rmse));
  field("mae", JsonNumber(m.mae));
  field("rel_mse", JsonNumber(m.relMse));
  field("mse", JsonNumber(m.mse));
  field("psnr", JsonNumber(m.psnr));
  field("peak", JsonNumber(m.peak));
  field("ssim", JsonNumber(m.ssim));
  field("ssim_windows", std::to_string(m.ssimWindows));
  field("max_error", JsonNumber(m.maxError));
  field("fraction_over_0.5", JsonNumber(m.fractionOverHalf));
  field("max_error_x", std::to_string(m.maxErrorX));
  field("max_error_y", std::to_string(m.maxErrorY));
  field("max_error_channel", m.maxErrorChannel >= 0 ? JsonString(channels[m.maxErrorChannel]) : "null", true);
  j += "}\n";
  WriteTextFile(path, j);
}

}  // namespace

int RunCompare(const std::vector<std::string>& args) {
  std::vector<std::string> files;
  std::string layer, refLayer, maskLayer, heatmapPath, jsonPath;
  double heatmapMax = 0;
  bool layerGiven = false, maskGiven = false, ignoreNonFinite = false;
  std::optional<double> toneMapEv, exposureEv;
  std::string sideBySide;
  for (cli::ArgCursor cursor(args); cursor.Next();) {
    const std::string& a = cursor.Arg();
    auto value = [&] { return cursor.Value(); };
    if (a == "--help" || a == "-h") {
      std::fputs(kCompareUsage, stdout);
      return 0;
    } else if (a == "--layer") {
      layer = value();
      layerGiven = true;
    } else if (a == "--ref-layer") {
      refLayer = value();
      if (refLayer.empty()) throw InputError(a, "empty layer name");
    } else if (a == "--tonemap") {
      const std::string v = value();
      double ev = 0;
      if (!cli::ParseDecimal(v, &ev) || !(ev >= kMinExposureEv && ev <= kMaxExposureEv))
        throw InputError(a, "expected an exposure from -40 to 40 EV, got '" + v + "'");
      toneMapEv = ev;
    } else if (a == "--exposure") {
      const std::string v = value();
      double ev = 0;
      if (!cli::ParseDecimal(v, &ev) || !(ev >= kMinExposureEv && ev <= kMaxExposureEv))
        throw InputError(a, "expected an exposure from -40 to 40 EV, got '" + v + "'");
      exposureEv = ev;
    } else if (a == "--ignore-non-finite") {
      ignoreNonFinite = true;
    } else if (a == "--side-by-side") {
      sideBySide = value();
    } else if (a == "--mask") {
      maskLayer = value();
      maskGiven = true;
    } else if (a == "--heatmap") heatmapPath = value();
    else if (a == "--heatmap-max") heatmapMax = ParsePositive(a, value());
    else if (a == "--json") jsonPath = value();
    else if (!a.empty() && a[0] == '-') throw InputError(a, "unknown option (see gloam compare --help)");
    else if (files.size() < 2) files.push_back(a);
    else throw InputError(a, "only two images may be given (TEST.exr REFERENCE.exr)");
  }
  if (files.size() < 2) throw InputError("compare", "needs two EXR files: TEST.exr REFERENCE.exr (see gloam compare --help)");
  const std::string& testPath = files[0];
  const std::string& refPath = files[1];
  if (layerGiven && layer.empty()) throw InputError("--layer", "empty layer name");
  if (maskGiven && maskLayer.empty()) throw InputError("--mask", "empty channel name");

  OutputSet outputs;  // core/output_file.h: checked before reading, written together at the end
  outputs.AddInput(testPath);
  outputs.AddInput(refPath);
  if (!heatmapPath.empty()) outputs.Plan(heatmapPath, "--heatmap");
  if (!jsonPath.empty()) outputs.Plan(jsonPath, "--json");
  if (!sideBySide.empty()) outputs.Plan(sideBySide, "--side-by-side");
  const ExrImage test = ReadExr(testPath);
  const ExrImage ref = ReadExr(refPath);
  if (test.width != ref.width || test.height != ref.height)
    throw InputError(testPath, "is " + SizeText(test) + " but the reference " + refPath + " is " + SizeText(ref));

  // The layer: given, or the only one the files share (the mask's aside).
  if (layer.empty()) {
    std::set<std::string> refLayers;
    for (const std::string& l : Layers(ref)) refLayers.insert(l);
    std::vector<std::string> common;
    for (const std::string& l : Layers(test))
      if (refLayers.count(l) && l != maskLayer) common.push_back(l);
    if (common.size() != 1)
      throw InputError("--layer", common.empty() ? "required: " + testPath + " and " + refPath +
                                                       " have no layer in common (" + testPath + ": " +
                                                       Join(Layers(test)) + "; " + refPath + ": " +
                                                       Join(Layers(ref)) + ")"
                                                 : "required: " + testPath + " and " + refPath +
                                                       " have several layers in common: " + Join(common));
    layer = common[0];
  }
  if (refLayer.empty()) refLayer = layer;
  const std::vector<std::string> testChannels = Resolve(test, layer), refChannels = Resolve(ref, refLayer);
  if (testChannels.empty()) throw InputError(testPath, "no layer '" + layer + "'; its layers: " + Join(Layers(test)));
  if (refChannels.empty()) throw InputError(refPath, "no layer '" + refLayer + "'; its layers: " + Join(Layers(ref)));
  // The same channels: equal names after the layer's own name (final.R against color.R).
  auto suffixes = [](const std::vector<std::string>& channels, const std::string& l) {
    std::vector<std::string> v;
    for (const std::string& c : channels) v.push_back(c.size() > l.size() ? c.substr(l.size()) : "");
    return v;
  };
  if (suffixes(testChannels, layer) != suffixes(refChannels, refLayer))
    throw InputError(testPath, "layer '" + layer + "' has channels " + Join(testChannels) + " but in " + refPath + " '" +
                                   refLayer + "' has " + Join(refChannels));
  std::vector<const Plane<float>*> testPlanes, refPlanes;
  for (size_t i = 0; i < testChannels.size(); ++i) {
    testPlanes.push_back(test.Find(testChannels[i]));
    refPlanes.push_back(ref.Find(refChannels[i]));
  }
  const std::vector<const Plane<float>*> testRead = testPlanes, refRead = refPlanes;  // before scaling or tone mapping
  // --exposure: both images scaled by 2^EV (relMSE's 0.01 then acts at the display's scale).
  Plane<float> scaled[2][4];
  if (exposureEv && !toneMapEv) {
    if (testPlanes.size() > 4) throw InputError("--exposure", "needs a layer of at most 4 channels");
    const float k = ExposureScale(float(*exposureEv));
    for (int img = 0; img < 2; ++img) {
      std::vector<const Plane<float>*>& src = img == 0 ? testPlanes : refPlanes;
      for (size_t c = 0; c < src.size(); ++c) {
        scaled[img][c].Allocate(test.width, test.height);
        for (int y = 0; y < test.height; ++y)
          for (int x = 0; x < test.width; ++x) scaled[img][c].at(x, y) = src[c]->at(x, y) * k;
        src[c] = &scaled[img][c];
      }
    }
  }
  // --tonemap: both images as the display shows them (exposure, PBR Neutral, sRGB code / 255).
  Plane<float> shown[2][3];
  if (!sideBySide.empty() && !toneMapEv) throw InputError("--side-by-side", "needs --tonemap EV");
  if (toneMapEv) {
    if (testPlanes.size() != 3) throw InputError("--tonemap", "needs a layer of 3 channels (R, G, B)");
    // EXR keeps channels sorted by name (B, G, R): put them in R, G, B order for the tone mapper.
    int order[3] = {0, 1, 2};
    for (int c = 0; c < 3; ++c) {
      const std::string& n = testChannels[size_t(c)];
      const char last = n.empty() ? ' ' : n.back();
      order[last == 'R' ? 0 : last == 'G' ? 1 : last == 'B' ? 2 : c] = c;
    }
    for (int img = 0; img < 2; ++img) {
      std::vector<const Plane<float>*>& src = img == 0 ? testPlanes : refPlanes;
      const std::vector<const Plane<float>*> copy = src;
      for (int c = 0; c < 3; ++c) src[size_t(c)] = copy[size_t(order[c])];
    }
    const float scale = ExposureScale(float(*toneMapEv));
    for (int img = 0; img < 2; ++img) {
      std::vector<const Plane<float>*>& src = img == 0 ? testPlanes : refPlanes;
      for (int c = 0; c < 3; ++c) shown[img][c].Allocate(test.width, test.height);
      for (int y = 0; y < test.height; ++y)
        for (int x = 0; x < test.width; ++x) {
          float v[3] = {src[0]->at(x, y) * scale, src[1]->at(x, y) * scale, src[2]->at(x, y) * scale};
          for (float& q : v) q = q == q ? std::min(q, 3.4e38f) : 0.0f;
          PbrNeutralRgb(v);
          for (int c = 0; c < 3; ++c) shown[img][c].at(x, y) = float(SrgbCode(v[c])) / 255.0f;
        }
      for (int c = 0; c < 3; ++c) src[size_t(c)] = &shown[img][c];
    }
  }

  // The mask: a single channel, from the reference if it has it, else from the test.
  Plane<uint8_t> mask;
  std::string maskSource;
  if (!maskLayer.empty()) {
    const ExrImage* src = ref.Find(maskLayer) ? &ref : test.Find(maskLayer) ? &test : nullptr;
    if (!src) {
      std::vector<std::string> group = Resolve(ref, maskLayer);
      if (group.empty()) group = Resolve(test, maskLayer);
      if (!group.empty())
        throw InputError("--mask", "'" + maskLayer + "' is a layer of several channels (" + Join(group) +
                                       "); the mask must be one channel");
      throw InputError("--mask", "no channel '" + maskLayer + "' in " + refPath + " (" + Join(ref.names) + ") or " +
                                     testPath + " (" + Join(test.names) + ")");
    }
    maskSource = src == &ref ? refPath : testPath;
    mask = MaskFromPlane(*src->Find(maskLayer));
    if (CountSelected(mask) == 0)
      throw InputError("--mask", "channel '" + maskLayer + "' of " + maskSource + " selects no pixels (none > 0.5)");
  }
  const Plane<uint8_t>* maskPtr = maskLayer.empty() ? nullptr : &mask;
  // Non-finite pixels in the compared region fail the comparison (a test image that is a third
  // NaN must not score "identical" on the rest), unless --ignore-non-finite.
  if (!ignoreNonFinite)
    for (int img = 0; img < 2; ++img) {
      uint64_t bad = 0;
      for (int y = 0; y < test.height; ++y)
        for (int x = 0; x < test.width; ++x) {
          if (maskPtr && !maskPtr->at(x, y)) continue;
          bool finite = true;
          for (const Plane<float>* p : img == 0 ? testRead : refRead) finite = finite && std::isfinite(p->at(x, y));
          bad += finite ? 0 : 1;
        }
      if (bad)
        throw InputError(img == 0 ? testPath : refPath,
                         std::to_string(bad) + " compared pixels of '" + (img == 0 ? layer : refLayer) +
                             "' are NaN or infinite: no metric is meaningful (--ignore-non-finite leaves them out)");
    }
  const ImageMetrics m = ComputeMetrics(testPlanes, refPlanes, maskPtr);

  // Outputs are written only once everything above has succeeded.
  double scale = heatmapMax > 0 ? heatmapMax : m.maxError;
  if (!(scale > 0) || !std::isfinite(scale)) scale = 1;
  if (!heatmapPath.empty()) {
    outputs.Write(heatmapPath, [&](const std::string& p) { WriteHeatmapPng(p, AbsErrorPlane(testPlanes, refPlanes), maskPtr, scale); });
  }
  if (!jsonPath.empty())
    outputs.Write(jsonPath, [&](const std::string& p) { WriteJson(p, testPath, refPath, layer, testChannels, maskLayer, m); });
  if (!sideBySide.empty()) {
    const int w = test.width, h = test.height;
    std::vector<uint8_t> rgb(size_t(2 * w) * size_t(h) * 3);
    for (int img = 0; img < 2; ++img)
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int c = 0; c < 3; ++c)
            rgb[(size_t(y) * size_t(2 * w) + size_t(img * w + x)) * 3 + size_t(c)] =
                uint8_t(std::lround(shown[img][c].at(x, y) * 255.0f));
    outputs.Write(sideBySide, [&](const std::string& p) { WritePng(p, 2 * w, h, 3, rgb.data()); });
  }
  outputs.Commit();

  const uint64_t total = uint64_t(m.width) * uint64_t(m.height);
  std::printf("%-11s %s\n", "test", testPath.c_str());
  std::printf("%-11s %s\n", "reference", refPath.c_str());
  std::printf("%-11s %s (%s), %dx%d\n", "layer", layer.c_str(), Join(testChannels).c_str(), m.width, m.height);
  if (maskPtr)
    std::printf("%-11s %s of %s: %llu of %llu pixels\n", "mask", maskLayer.c_str(), maskSource.c_str(),
                (unsigned long long)(m.pixels + m.nonFinite), (unsigned long long)total);
  std::printf("%-11s %llu counted, %llu non-finite (excluded)\n\n", "pixels", (unsigned long long)m.pixels,
              (unsigned long long)m.nonFinite);
  std::printf("%-11s %s\n", "metric", "value");
  std::printf("%-11s %s\n", "RMSE", FormatMetric(m.rmse).c_str());
  std::printf("%-11s %s\n", "MAE", FormatMetric(m.mae).c_str());
  std::printf("%-11s %s\n", "relMSE", FormatMetric(m.relMse).c_str());
  std::printf("%-11s %s dB%s (peak %s)\n", "PSNR", FormatMetric(m.psnr).c_str(),
              std::isinf(m.psnr) ? ", identical" : "", FormatMetric(m.peak).c_str());
  std::printf("%-11s %s (%llu windows)\n", "SSIM", FormatMetric(m.ssim).c_str(), (unsigned long long)m.ssimWindows);
  if (m.maxErrorChannel >= 0)
    std::printf("%-11s %s at x %d, y %d (%s)\n", "max error", FormatMetric(m.maxError).c_str(), m.maxErrorX,
                m.maxErrorY, testChannels[m.maxErrorChannel].c_str());
  else
    std::printf("%-11s %s\n", "max error", FormatMetric(m.maxError).c_str());
  std::printf("%-11s %s of the pixels\n", "error > 0.5", FormatMetric(m.fractionOverHalf).c_str());
  if (!heatmapPath.empty())
    std::printf("%-11s %s (scale 0 .. %s)\n", "heat map", heatmapPath.c_str(), FormatMetric(scale, 4).c_str());
  if (!jsonPath.empty()) std::printf("%-11s %s\n", "json", jsonPath.c_str());
  std::fflush(stdout);
  return 0;
}

}  // namespace gloam
