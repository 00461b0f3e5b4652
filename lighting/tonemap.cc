#include "lighting/tonemap.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <functional>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/color.h"
#include "core/trace.h"
#include "lighting/tonemap_kernels.h"

namespace gloam {

namespace {
constexpr float kStart = 0.8f - 0.04f, kDesaturation = 0.15f;
}  // namespace

void PbrNeutralRgb(float c[3]) {
  const float x = std::min(c[0], std::min(c[1], c[2]));
  const float offset = x < 0.08f ? x - 6.25f * x * x : 0.04f;
  for (int k = 0; k < 3; ++k) c[k] = c[k] - offset;
  const float peak = std::max(c[0], std::max(c[1], c[2]));
  if (peak < kStart) return;
  const float d = 1.0f - kStart;
  const float newPeak = 1.0f - d * d / (peak + d - kStart);
  const float s = newPeak / peak;
  for (int k = 0; k < 3; ++k) c[k] = c[k] * s;
  const float g = 1.0f - 1.0f / (kDesaturation * (peak - newPeak) + 1.0f);
  for (int k = 0; k < 3; ++k) c[k] = c[k] * (1.0f - g) + newPeak * g;
}

namespace tone_detail {

const SrgbTables& Tables() {
  static const SrgbTables t = [] {
    SrgbTables s{};
    for (int i = 0; i <= kSrgbTableSize; ++i) s.code[i] = LinearToSrgb(float(i) / float(kSrgbTableSize));
    // mid[c] = the smallest float whose code is c + 1: bisect on the float's bits.
    for (int c = 0; c < 255; ++c) {
      uint32_t lo, hi;
      float flo = 0.0f, fhi = 1.0f;
      std::memcpy(&lo, &flo, 4);
      std::memcpy(&hi, &fhi, 4);
      while (lo + 1 < hi) {  // code(lo) <= c < code(hi)
        const uint32_t m = lo + (hi - lo) / 2;
        float fm;
        std::memcpy(&fm, &m, 4);
        if (LinearToSrgb(fm) <= c) lo = m; else hi = m;
      }
      std::memcpy(&s.mid[c], &hi, 4);
    }
    s.mid[255] = std::numeric_limits<float>::infinity();
    for (int i = 0; i <= kSrgbTableSize; ++i) s.binMid[i] = s.mid[s.code[i]];
    return s;
  }();
  return t;
}

void ToneRowScalar(const ToneContext& c, int y) {
  const size_t row = size_t(y) * size_t(c.stride);
  uint8_t* out = c.out + size_t(y) * size_t(c.width) * 3;
  for (int x = 0; x < c.width; ++x) {
    float v[3] = {c.r[row + x] * c.scale, c.g[row + x] * c.scale, c.b[row + x] * c.scale};
    // NaN to 0 and +inf to the largest finite float first: min and max then agree on every target.
    for (float& q : v) q = q == q ? std::min(q, 3.4e38f) : 0.0f;
    if (c.toneMap) PbrNeutralRgb(v);
    for (int k = 0; k < 3; ++k) out[3 * x + k] = SrgbCode(v[k]);
  }
}

}  // namespace tone_detail

uint8_t SrgbCode(float linear) {
  const tone_detail::SrgbTables& t = tone_detail::Tables();
  float x = linear == linear ? std::min(std::max(linear, 0.0f), 1.0f) : 0.0f;
  const int i = std::min(int(x * float(tone_detail::kSrgbTableSize)), tone_detail::kSrgbTableSize - 1);
  const int c = t.code[i];
  return uint8_t(c + (x >= t.mid[c] ? 1 : 0));
}

double MedianLog2(int w, int h, const Plane<uint8_t>* mask, const std::function<float(int, int)>& value) {
  // Bins of 1/8 EV from 2^-40 to 2^40: index (exponent + 40) * 8 + top 3 mantissa bits.
  constexpr int kLo = -40, kHi = 40, kBins = (kHi - kLo) * 8;
  bool anyMasked = false;
  if (mask)
    for (int y = 0; y < h && !anyMasked; ++y)
      anyMasked = std::any_of(mask->row(y), mask->row(y) + w, [](uint8_t v) { return v != 0; });
  std::vector<uint64_t> hist(kBins, 0);
  uint64_t total = 0;
  // Every kExposureStride-th pixel of every kExposureStride-th row (a fixed grid: 57,600 of a
  // 1280x720 frame's pixels, plenty for a median; 16x cheaper than all of them). Small images
  // use every pixel.
  const int step = (w >= 64 && h >= 64) ? kExposureStride : 1;
  for (int y = step / 2; y < h; y += step)
    for (int x = step / 2; x < w; x += step) {
      if (anyMasked && !mask->at(x, y)) continue;
      const float v = value(x, y);
      if (!(v >= 0x1p-40f) || !std::isfinite(v)) continue;
      uint32_t bits;
      std::memcpy(&bits, &v, 4);
      const int e = int(bits >> 23) - 127;
      const int bin = std::min((std::min(e, kHi - 1) - kLo) * 8 + int((bits >> 20) & 7u), kBins - 1);
      ++hist[size_t(bin)];
      ++total;
    }
  if (total == 0) return std::nan("");
  uint64_t seen = 0;
  int median = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += hist[size_t(b)];
    if (2 * seen >= total) {
      median = b;
      break;
    }
  }
  // The bin's centre in log2: kLo + (median + 0.5) / 8 (the mantissa bits split an octave
  // linearly, close enough to log2 for a median).
  return kLo + (median + 0.5) / 8.0;
}

float AutoExposureEv(const Plane<float> rgb[3], const Plane<uint8_t>* mask) {
  const double centre = MedianLog2(rgb[0].width(), rgb[0].height(), mask, [&](int x, int y) {
    return 0.2126f * rgb[0].at(x, y) + 0.7152f * rgb[1].at(x, y) + 0.0722f * rgb[2].at(x, y);
  });
  if (std::isnan(centre)) return 0.0f;
  // EV moves the median to log2(0.18) in 1/8 steps.
  const double ev = std::round((std::log2(0.18) - centre) * 8.0) / 8.0;
  return float(std::clamp(ev, double(kMinExposureEv), double(kMaxExposureEv)));
}

float ExposureScale(float ev) {
  const float eighths = ev * 8.0f;
  if (eighths == std::floor(eighths) && std::fabs(eighths) < 1e6f) {
    static const double kFrac[8] = {1.0,
                                    1.0905077326652577,
                                    1.189207115002721,
                                    1.2968395546510096,
                                    1.4142135623730951,
                                    1.5422108254079407,
                                    1.681792830507429,
                                    1.8340080864093424};
    const int k = int(eighths);
    const int whole = (k >= 0 ? k : k - 7) / 8;  // floor(k / 8)
    return float(std::ldexp(kFrac[k - whole * 8], whole));
  }
  return float(std::exp2(double(ev)));
}

void ToneMapToSrgb(const Plane<float> rgb[3], float scale, DisplayMode mode, std::vector<uint8_t>* rgb8, bool reference) {
  const int w = rgb[0].width(), h = rgb[0].height();
  rgb8->resize(size_t(w) * size_t(h) * 3);
  tone_detail::ToneContext c;
  c.width = w;
  c.stride = rgb[0].rowStride();
  c.r = rgb[0].data();
  c.g = rgb[1].data();
  c.b = rgb[2].data();
  c.scale = scale;
  c.toneMap = mode == DisplayMode::ToneMapped;
  c.out = rgb8->data();
  tone_detail::Tables();  // built once, before the workers read it
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& range) {
    TraceTask task("tonemap.rows");
    for (int y = range.begin(); y < range.end(); ++y)
      reference ? tone_detail::ToneRowScalar(c, y) : tone_detail::ToneRow(c, y);
  });
}

}  // namespace gloam
