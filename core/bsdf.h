// The surface model every renderer in Gloam shares: glTF 2.0 metallic-roughness (the spec's
// appendix B). The frame's direct-light kernels (their scalar twins call these functions; the
// Highway code repeats the same operations in the same order, tests compare the bits), the
// split-sum DFG table (lighting/dfg.h) and the path-traced references (reference/bsdf.h) all
// evaluate it through this header, so the frame and its ground truth cannot drift apart.
//
// Conventions
// - Cosines between unit vectors: nl = n.l, nv = n.v, nh = n.h, vh = v.h with n the shading
//   normal, v towards the viewer, l towards the light, h = normalize(v + l).
// - alpha = roughness^2 (glTF's perceptual roughness, as the G-buffer stores it), clamped to at
//   least kMinAlpha so a mirror stays a (very sharp) lobe with finite density.
// - Specular: GGX distribution D, height-correlated Smith masking-shadowing G2, Schlick Fresnel F
//   with F0 = mix(0.04, baseColor, metallic). Diffuse: (1 - F) (1 - metallic) baseColor / pi.
//   Single scattering only: a rough metal loses some energy, as the real-time model does.
// - Operation order (float, no FMA; the SIMD twins follow it):
//     D(a2, c)      = a2 / ((pi d) d),  d = ((c c) (a2 - 1)) + 1
//     Lambda(a2, c) = 0.5 (sqrt(1 + (a2 (1 - c2)) / c2) - 1),  c2 = max(c c, 1e-12)
//     G2            = 1 / ((1 + Lambda(nv)) + Lambda(nl))
//     Fc            = m^4 m, m = clamp(1 - vh, 0, 1) (m2 = m m; (m2 m2) m)
//     F             = f0 + (1 - f0) Fc
//     f cos         = F ((D G2) / (4 nv)) + ((1 - F) diffuse) (nl (1 / pi))
// Thread safety: values only.
#pragma once
#include <algorithm>
#include <cmath>

#include "core/math.h"

namespace gloam::bsdf {

constexpr float kMinAlpha = 1e-3f;
constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 0.318309886183790671538f;

inline float AlphaFromRoughness(float roughness) {
  const float r = std::clamp(roughness, 0.0f, 1.0f);
  return std::max(r * r, kMinAlpha);
}
inline float GgxD(float alpha2, float cosH) {
  const float d = cosH * cosH * (alpha2 - 1.0f) + 1.0f;
  return alpha2 / (kPi * d * d);
}
// Smith's Lambda for GGX at a direction with cosine c to the normal.
inline float GgxLambda(float alpha2, float c) {
  const float c2 = std::max(c * c, 1e-12f);
  return 0.5f * (std::sqrt(1.0f + alpha2 * (1.0f - c2) / c2) - 1.0f);
}
inline float SchlickWeight(float cosVH) {
  const float m = std::clamp(1.0f - cosVH, 0.0f, 1.0f);
  const float m2 = m * m;
  return m2 * m2 * m;
}
inline float Luminance(vec3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

// The BSDF's parameters from the G-buffer's (or a hit's) material values.
struct MetallicRoughness {
  vec3 diffuse{0.0f};  // (1 - metallic) baseColor
  vec3 f0{0.04f};
  float alpha = 1, alpha2 = 1;
  static MetallicRoughness Make(vec3 baseColor, float roughness, float metallic) {
    MetallicRoughness m;
    metallic = std::clamp(metallic, 0.0f, 1.0f);
    m.diffuse = baseColor * (1.0f - metallic);
    m.f0 = glm::mix(vec3(0.04f), baseColor, metallic);
    m.alpha = AlphaFromRoughness(roughness);
    m.alpha2 = m.alpha * m.alpha;
    return m;
  }
};

// f(v, l) cos(l) for nl > 0 and nv > 0 (the caller tests both: below either horizon it is 0).
inline vec3 EvalCos(const MetallicRoughness& m, float nl, float nv, float nh, float vh) {
  const vec3 fresnel = m.f0 + (vec3(1.0f) - m.f0) * SchlickWeight(vh);
  const float d = GgxD(m.alpha2, nh);
  const float g2 = 1.0f / (1.0f + GgxLambda(m.alpha2, nv) + GgxLambda(m.alpha2, nl));
  const vec3 spec = fresnel * (d * g2 / (4.0f * nv));
  const vec3 diff = (vec3(1.0f) - fresnel) * m.diffuse * (nl * kInvPi);
  return spec + diff;
}

// The specular part of EvalCos alone: F ((D G2) / (4 nv)), the same operations (the frame's area
// lights take their diffuse part from the split-sum weights instead, lighting/shade.h).
inline vec3 EvalSpecCos(const MetallicRoughness& m, float nl, float nv, float nh, float vh) {
  const vec3 fresnel = m.f0 + (vec3(1.0f) - m.f0) * SchlickWeight(vh);
  const float d = GgxD(m.alpha2, nh);
  const float g2 = 1.0f / (1.0f + GgxLambda(m.alpha2, nv) + GgxLambda(m.alpha2, nl));
  return fresnel * (d * g2 / (4.0f * nv));
}

// A visible normal of the GGX lobe seen from wo (local frame, z = the normal, wo.z > 0), from
// (u1, u2) in [0, 1) (Heitz 2018). Library sin/cos: for the references and table builds only.
inline vec3 SampleGgxVisibleNormal(vec3 wo, float alpha, float u1, float u2) {
  const vec3 vh = glm::normalize(vec3(alpha * wo.x, alpha * wo.y, wo.z));
  const float lensq = vh.x * vh.x + vh.y * vh.y;
  const vec3 t1 = lensq > 0 ? vec3(-vh.y, vh.x, 0) / std::sqrt(lensq) : vec3(1, 0, 0);
  const vec3 t2 = glm::cross(vh, t1);
  const float r = std::sqrt(u1), phi = 2.0f * kPi * u2;
  const float p1 = r * std::cos(phi);
  float p2 = r * std::sin(phi);
  const float s = 0.5f * (1.0f + vh.z);
  p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * p2;
  const vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(vec3(alpha * nh.x, alpha * nh.y, std::max(1e-6f, nh.z)));
}

}  // namespace gloam::bsdf
