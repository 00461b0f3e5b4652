// gloam compare: see compare.h and kCompareUsage.
#include "apps/compare.h"

#include "apps/args.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/io.h"
#include "metrics/heatmap.h"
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
    "  --mask LAYER         count only pixels where this channel is > 0.5 (e.g. coverage); taken\n"
    "                       from REFERENCE, or from TEST when REFERENCE lacks it\n"
    "  --heatmap FILE.png   write |TEST - REFERENCE| (max over channels) through the inferno colour\n"
    "                       map, with a scale bar below; masked pixels dark grey, NaN/inf cyan\n"
    "  --heatmap-max V      error shown as the top colour (default: the max error)\n"
    "  --json FILE          write the metrics as JSON (PSNR null when the images are identical)\n"
    "\n"
    "Metrics over the counted pixels (selected by the mask, finite in both images; NaN/inf pixels\n"
    "are counted apart and excluded): RMSE, MAE, relMSE = mean((t-r)^2/(r^2+0.01)),\n"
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
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v) || !(v > 0))
    throw InputError(option, "'" + text + "' is not a positive finite number");
  return v;
}

void CreateParentDirs(const std::string& path) {
  const fs::path dir = fs::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty()) fs::create_directories(dir, ec);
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
  CreateParentDirs(path);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(path, "cannot write the JSON file");
    out << j;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(path, "cannot write the JSON file");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(path, "cannot write the JSON file");
  }
}

}  // namespace

int RunCompare(const std::vector<std::string>& args) {
  std::vector<std::string> files;
  std::string layer, maskLayer, heatmapPath, jsonPath;
  double heatmapMax = 0;
  bool layerGiven = false, maskGiven = false;
  for (cli::ArgCursor cursor(args); cursor.Next();) {
    const std::string& a = cursor.Arg();
    auto value = [&] { return cursor.Value(); };
    if (a == "--help" || a == "-h") {
      std::fputs(kCompareUsage, stdout);
      return 0;
    } else if (a == "--layer") {
      layer = value();
      layerGiven = true;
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
  const std::vector<std::string> testChannels = Resolve(test, layer), refChannels = Resolve(ref, layer);
  if (testChannels.empty()) throw InputError(testPath, "no layer '" + layer + "'; its layers: " + Join(Layers(test)));
  if (refChannels.empty()) throw InputError(refPath, "no layer '" + layer + "'; its layers: " + Join(Layers(ref)));
  if (testChannels != refChannels)
    throw InputError(testPath, "layer '" + layer + "' has channels " + Join(testChannels) + " but in " + refPath +
                                   " it has " + Join(refChannels));
  std::vector<const Plane<float>*> testPlanes, refPlanes;
  for (const std::string& c : testChannels) {
    testPlanes.push_back(test.Find(c));
    refPlanes.push_back(ref.Find(c));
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
  const ImageMetrics m = ComputeMetrics(testPlanes, refPlanes, maskPtr);

  // Outputs are written only once everything above has succeeded.
  double scale = heatmapMax > 0 ? heatmapMax : m.maxError;
  if (!(scale > 0) || !std::isfinite(scale)) scale = 1;
  if (!heatmapPath.empty()) {
    CreateParentDirs(heatmapPath);
    WriteHeatmapPng(heatmapPath, AbsErrorPlane(testPlanes, refPlanes), maskPtr, scale);
  }
  if (!jsonPath.empty()) WriteJson(jsonPath, testPath, refPath, layer, testChannels, maskLayer, m);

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
