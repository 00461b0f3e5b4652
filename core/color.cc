#include "core/color.h"

#include <cmath>

namespace gloam {
namespace {
struct Tables {
  float toLinear[256];
  float mid[255];  // mid[i]: boundary between code i and i + 1, in linear
  Tables() {
    double lin[256];
    for (int c = 0; c < 256; ++c) {
      const double s = c / 255.0;
      lin[c] = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
      toLinear[c] = float(lin[c]);
    }
    for (int i = 0; i < 255; ++i) {
      // Boundary in sRGB space at (i + 0.5) / 255, taken back to linear.
      const double s = (i + 0.5) / 255.0;
      mid[i] = float(s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4));
    }
  }
};
const Tables& Get() {
  static const Tables t;
  return t;
}
}  // namespace

const float* SrgbToLinearTable() { return Get().toLinear; }

uint8_t LinearToSrgb(float linear) {
  if (!(linear > 0.0f)) return 0;
  const float* mid = Get().mid;
  int lo = 0, hi = 255;  // answer in [lo, hi]
  while (lo < hi) {
    const int m = (lo + hi) / 2;
    if (linear < mid[m]) hi = m; else lo = m + 1;
  }
  return uint8_t(lo);
}

}  // namespace gloam
