#include "lighting/gi_irradiance.h"

#include "lighting/gi_interp.h"

namespace gloam {

void EvalIrradiance(const float sh[12], vec3 n, float rgb[3]) {
  for (int ch = 0; ch < 3; ++ch) {
    const float e = kGiE0 * sh[ch] + kGiE1 * ((sh[3 + ch] * n.y + sh[6 + ch] * n.z) + sh[9 + ch] * n.x);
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
