#include "lighting/gi_relight.h"

#include "lighting/half.h"

namespace gloam {

GiSunKeys SunKeyframes(const CellView& cell, float time) {
  GiSunKeys k;
  const int n = cell.sunKeyframes();
  const float* t = cell.header().sunTimes;
  if (n <= 1 || !(time > t[0])) return k;
  if (time >= t[n - 1]) {
    k.k0 = k.k1 = n - 1;
    return k;
  }
  int j = 0;
  while (!(time < t[j + 1])) ++j;
  const float a = (time - t[j]) / (t[j + 1] - t[j]);
  k.k0 = j;
  k.k1 = j + 1;
  if (a == 0.0f) return k;
  k.w0 = 1.0f - a;
  k.w1 = a;
  k.single = false;
  return k;
}

GiRelightSources RelightSources(const CellView& cell, float time) {
  GiRelightSources s;
  s.stride = cell.planeStride();
  s.local = cell.ShPlane(0, 0);
  s.sky = cell.ShPlane(2, 0);
  s.keys = SunKeyframes(cell, time);
  if (const uint16_t* sun = cell.ShPlane(1, 0)) {
    s.sun0 = sun + size_t(12 * s.keys.k0) * s.stride;
    s.sun1 = sun + size_t(12 * s.keys.k1) * s.stride;
  }
  return s;
}

void RelightCellScalar(const CellView& cell, const GiLighting& lighting, float* out) {
  const GiRelightSources src = RelightSources(cell, lighting.time);
  const size_t stride = src.stride;
  const uint16_t *local = src.local, *sun0 = src.sun0, *sun1 = src.sun1, *sky = src.sky;
  const GiSunKeys keys = src.keys;
  for (int r = 0; r < 4; ++r)
    for (int ch = 0; ch < 3; ++ch) {
      const int p = 3 * r + ch;
      const float sunI = lighting.sunIlluminance[ch];
      float* o = out + size_t(p) * stride;
      for (size_t i = 0; i < stride; ++i) {
        float acc = 0;
        bool any = false;
        if (local) {
          acc = HalfToFloat(local[size_t(p) * stride + i]);
          any = true;
        }
        if (sun0) {
          const float a = HalfToFloat(sun0[size_t(p) * stride + i]);
          const float s = keys.single ? a * sunI
                                      : (a * keys.w0 + HalfToFloat(sun1[size_t(p) * stride + i]) * keys.w1) * sunI;
          acc = any ? acc + s : s;
          any = true;
        }
        if (sky) {
          float s = 0;
          for (int c = 0; c < 4; ++c) {
            const float m = HalfToFloat(sky[size_t(3 * (4 * r + c) + ch) * stride + i]) * lighting.skySh[3 * c + ch];
            s = c == 0 ? m : s + m;
          }
          acc = any ? acc + s : s;
        }
        o[i] = acc;
      }
    }
}

void ProjectSkyToSh(vec3 zenith, vec3 horizon, vec3 ground, float out[12]) {
  const double pi = 3.14159265358979323846;
  for (int ch = 0; ch < 3; ++ch) {
    const double z = zenith[ch], h = horizon[ch], g = ground[ch];
    out[0 + ch] = float(0.282095 * (2 * pi * h + pi * (z - h) + 2 * pi * g));
    out[3 + ch] = float(0.488603 * (pi * h + (2 * pi / 3) * (z - h) - pi * g));
    out[6 + ch] = 0.0f;
    out[9 + ch] = 0.0f;
  }
}

}  // namespace gloam
