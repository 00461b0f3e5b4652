// Image metrics; the definitions are in metrics.h. Scalar double arithmetic with sums in a fixed
// order (per row, row partials added in row order), so every machine gives the same numbers.
#include "metrics/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"

namespace gloam {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kSsimWindow = 8;
constexpr int kSsimStride = 4;

std::string SizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

void CheckInputs(const std::vector<const Plane<float>*>& test, const std::vector<const Plane<float>*>& ref,
                 const Plane<uint8_t>* mask) {
  if (test.empty() || ref.empty()) throw InputError(test.empty() ? "test" : "reference", "no channels to compare");
  if (test.size() != ref.size())
    throw InputError("test", "has " + std::to_string(test.size()) + " channels but the reference has " +
                                 std::to_string(ref.size()));
  for (const auto* p : test) GLOAM_CHECK(p != nullptr);
  for (const auto* p : ref) GLOAM_CHECK(p != nullptr);
  const int w = ref[0]->width(), h = ref[0]->height();
  for (const auto* p : ref)
    if (p->width() != w || p->height() != h)
      throw InputError("reference", "channels of different sizes: " + SizeText(w, h) + " and " +
                                        SizeText(p->width(), p->height()));
  for (const auto* p : test)
    if (p->width() != w || p->height() != h)
      throw InputError("test", "is " + SizeText(p->width(), p->height()) + " but the reference is " + SizeText(w, h));
  if (w <= 0 || h <= 0) throw InputError("reference", "empty image");
  if (mask && (mask->width() != w || mask->height() != h))
    throw InputError("mask", "is " + SizeText(mask->width(), mask->height()) + " but the images are " + SizeText(w, h));
}

// Counted pixels: 1 where selected and finite in every channel of both images.
Plane<uint8_t> CountedPixels(const std::vector<const Plane<float>*>& test, const std::vector<const Plane<float>*>& ref,
                             const Plane<uint8_t>* mask, ImageMetrics* m) {
  const int w = ref[0]->width(), h = ref[0]->height();
  Plane<uint8_t> counted(w, h);
  uint64_t selected = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (mask && !mask->at(x, y)) {
        ++m->maskedOut;
        continue;
      }
      ++selected;
      bool finite = true;
      for (size_t c = 0; c < ref.size(); ++c)
        finite = finite && std::isfinite(test[c]->at(x, y)) && std::isfinite(ref[c]->at(x, y));
      if (finite) {
        counted.at(x, y) = 1;
        ++m->pixels;
      } else {
        ++m->nonFinite;
      }
    }
  if (selected == 0) throw InputError("mask", "selects no pixels");
  return counted;
}

// Window origins along one axis of `size` pixels for windows of `win` pixels (see metrics.h).
std::vector<int> WindowOrigins(int size, int win) {
  std::vector<int> o;
  for (int p = 0; p + win <= size; p += kSsimStride) o.push_back(p);
  if (o.empty() || o.back() + win < size) o.push_back(size - win);
  return o;
}

// Mean SSIM of one channel over the used windows; *windows receives their count.
double ChannelSsim(const Plane<float>& test, const Plane<float>& ref, const Plane<uint8_t>& counted, double peak,
                   uint64_t* windows) {
  const int w = ref.width(), h = ref.height();
  const int ww = std::min(kSsimWindow, w), wh = std::min(kSsimWindow, h);
  const double c1 = (0.01 * peak) * (0.01 * peak), c2 = (0.03 * peak) * (0.03 * peak);
  const std::vector<int> xs = WindowOrigins(w, ww), ys = WindowOrigins(h, wh);
  double total = 0;
  uint64_t used = 0;
  for (int y0 : ys) {
    double rowSum = 0;
    for (int x0 : xs) {
      int n = 0;
      double sx = 0, sy = 0;
      for (int y = y0; y < y0 + wh; ++y)
        for (int x = x0; x < x0 + ww; ++x)
          if (counted.at(x, y)) {
            ++n;
            sx += test.at(x, y);
            sy += ref.at(x, y);
          }
      if (2 * n < ww * wh || n == 0) continue;
      const double mx = sx / n, my = sy / n;
      double vx = 0, vy = 0, cxy = 0;
      for (int y = y0; y < y0 + wh; ++y)
        for (int x = x0; x < x0 + ww; ++x)
          if (counted.at(x, y)) {
            const double dx = test.at(x, y) - mx, dy = ref.at(x, y) - my;
            vx += dx * dx;
            vy += dy * dy;
            cxy += dx * dy;
          }
      vx /= n;
      vy /= n;
      cxy /= n;
      const double num = (2 * mx * my + c1) * (2 * cxy + c2);
      const double den = (mx * mx + my * my + c1) * (vx + vy + c2);
      rowSum += den == 0 ? 1.0 : num / den;
      ++used;
    }
    total += rowSum;
  }
  *windows = used;
  return used ? total / double(used) : kNaN;
}

}  // namespace

ImageMetrics ComputeMetrics(const Plane<float>& test, const Plane<float>& reference, const Plane<uint8_t>* mask) {
  return ComputeMetrics(std::vector<const Plane<float>*>{&test}, std::vector<const Plane<float>*>{&reference}, mask);
}

ImageMetrics ComputeMetrics(const std::vector<const Plane<float>*>& test,
                            const std::vector<const Plane<float>*>& ref, const Plane<uint8_t>* mask) {
  CheckInputs(test, ref, mask);
  ImageMetrics m;
  m.channels = int(ref.size());
  m.width = ref[0]->width();
  m.height = ref[0]->height();
  const Plane<uint8_t> counted = CountedPixels(test, ref, mask, &m);
  if (m.pixels == 0) {
    m.rmse = m.mae = m.relMse = m.psnr = m.ssim = m.maxError = m.mse = m.peak = m.fractionOverHalf = kNaN;
    return m;
  }

  double sumSq = 0, sumAbs = 0, sumRel = 0, peak = -std::numeric_limits<double>::infinity();
  double maxErr = -1;
  uint64_t overHalf = 0;
  for (int y = 0; y < m.height; ++y) {
    double rowSq = 0, rowAbs = 0, rowRel = 0;
    for (int x = 0; x < m.width; ++x) {
      if (!counted.at(x, y)) continue;
      bool wrong = false;
      for (int c = 0; c < m.channels; ++c) {
        const double r = ref[c]->at(x, y);
        const double d = double(test[c]->at(x, y)) - r;
        const double ad = std::fabs(d);
        rowSq += d * d;
        rowAbs += ad;
        rowRel += d * d / (r * r + 0.01);
        peak = std::max(peak, r);
        if (ad > maxErr) {
          maxErr = ad;
          m.maxErrorX = x;
          m.maxErrorY = y;
          m.maxErrorChannel = c;
        }
        wrong = wrong || ad > 0.5;
      }
      overHalf += wrong;
    }
    sumSq += rowSq;
    sumAbs += rowAbs;
    sumRel += rowRel;
  }
  const double n = double(m.pixels) * m.channels;
  m.mse = sumSq / n;
  m.rmse = std::sqrt(m.mse);
  m.mae = sumAbs / n;
  m.relMse = sumRel / n;
  m.maxError = maxErr;
  m.fractionOverHalf = double(overHalf) / double(m.pixels);
  m.peak = peak > 0 ? peak : 1.0;
  m.psnr = m.mse == 0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(m.peak * m.peak / m.mse);

  double ssimSum = 0;
  bool anyWindow = false;
  for (int c = 0; c < m.channels; ++c) {
    uint64_t windows = 0;
    const double s = ChannelSsim(*test[c], *ref[c], counted, m.peak, &windows);
    m.ssimWindows = windows;
    anyWindow = windows > 0;
    ssimSum += s;
  }
  m.ssim = anyWindow ? ssimSum / m.channels : kNaN;
  return m;
}

Plane<uint8_t> MaskFromPlane(const Plane<float>& plane) {
  Plane<uint8_t> mask(plane.width(), plane.height());
  for (int y = 0; y < plane.height(); ++y)
    for (int x = 0; x < plane.width(); ++x) mask.at(x, y) = plane.at(x, y) > 0.5f ? 1 : 0;
  return mask;
}

uint64_t CountSelected(const Plane<uint8_t>& mask) {
  uint64_t n = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) n += mask.at(x, y) != 0;
  return n;
}

Plane<float> AbsErrorPlane(const std::vector<const Plane<float>*>& test,
                           const std::vector<const Plane<float>*>& ref) {
  CheckInputs(test, ref, nullptr);
  const int w = ref[0]->width(), h = ref[0]->height();
  Plane<float> err(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float e = 0;
      for (size_t c = 0; c < ref.size(); ++c) {
        const float t = test[c]->at(x, y), r = ref[c]->at(x, y);
        if (!std::isfinite(t) || !std::isfinite(r)) {
          e = std::numeric_limits<float>::quiet_NaN();
          break;
        }
        // Computed in double like ComputeMetrics' |d| and rounded once, so the largest value here
        // is maxError rounded to float (clamped: the difference of two finite floats may exceed
        // the float range).
        const double ad = std::fabs(double(t) - double(r));
        e = std::max(e, float(std::min(ad, double(std::numeric_limits<float>::max()))));
      }
      err.at(x, y) = e;
    }
  return err;
}

std::string FormatMetric(double v, int precision) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

}  // namespace gloam
