#include "lighting/gi_irradiance.h"

#include <algorithm>

#include "lighting/gi_interp.h"

namespace gloam {

void EvalIrradiance(const float sh[12], vec3 n, float rgb[3]) {
  for (int ch = 0; ch < 3; ++ch) {
    const float e = kGiE0 * sh[ch] + kGiE1 * ((sh[3 + ch] * n.y + sh[6 + ch] * n.z) + sh[9 + ch] * n.x);
    rgb[ch] = e > 0.0f ? e : 0.0f;
  }
}

void EvalSpecularRadiance(const float sh[12], vec3 n, vec3 v, float roughness, float rgb[3]) {
  const float nv = (n.x * v.x + n.y * v.y) + n.z * v.z;
  const float two = 2.0f * nv;
  const vec3 r(n.x * two - v.x, n.y * two - v.y, n.z * two - v.z);
  const float rc = std::min(std::max(roughness, 0.0f), 1.0f);
  const float alpha = std::max(rc * rc, 1e-3f);
  const float g = kGiY1 * (1.0f - (alpha * alpha) * 0.5f);
  for (int ch = 0; ch < 3; ++ch) {
    const float e = kGiY0 * sh[ch] + g * ((sh[3 + ch] * r.y + sh[6 + ch] * r.z) + sh[9 + ch] * r.x);
    rgb[ch] = e > 0.0f ? e : 0.0f;
  }
}

GiIrradiance SampleIrradiance(const CellResolver& resolver, const RelitResolver& relit, vec3 p, const vec3* normal,
                              GiSampleDebug* debug) {
  GiIrradiance out;
  const CellView* home = resolver.Home(p);
  if (!home) return out;
  auto fetch = [&relit](const GiPointRef& ref, float* v) {
    const GiRelitCell c = relit.Relit(*ref.cell);
    for (int k = 0; k < 12; ++k) v[k] = c.planes[size_t(k) * c.planeStride + uint32_t(ref.index)];
  };
  out.level = gi_detail::Interpolate<12>(resolver, *home, p, normal, fetch, out.sh, debug);
  if (normal) EvalIrradiance(out.sh, *normal, out.rgb);
  return out;
}

}  // namespace gloam
