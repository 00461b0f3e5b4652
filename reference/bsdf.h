// The reference's surface model: glTF 2.0 metallic-roughness (the spec's appendix B), evaluated
// and importance-sampled for path tracing.
//
// Conventions
// - Directions are unit vectors pointing away from the surface: wo towards the viewer (or the
//   previous vertex), wi towards the light. Local frame: z = shading normal.
// - alpha = roughness^2 (glTF's perceptual roughness, as the G-buffer stores it), clamped to at
//   least kMinAlpha so a mirror stays a (very sharp) lobe with finite density.
// - Specular: GGX distribution D, height-correlated Smith masking-shadowing G2, Schlick Fresnel
//   F with F0 = mix(0.04, baseColor, metallic). Diffuse: (1 - F) (1 - metallic) baseColor / pi.
//   Single scattering only: a rough metal loses some energy, as the real-time model does.
// - Sampling: the specular lobe by its visible normals (Heitz 2018), the diffuse lobe by the
//   cosine, chosen with probability pSpec; the pdf is that of the mixture (one-sample MIS), so
//   Eval's pdf and Sample's agree for every direction.
// - Lambert mode (the furnace tests): f = baseColor / pi, nothing else.
// Thread safety: values only.
#pragma once
#include <algorithm>
#include <cmath>

#include "core/math.h"

namespace gloam::refdetail {

constexpr float kMinAlpha = 1e-3f;
constexpr float kInvPi = 0.318309886183790671538f;

inline float GgxD(float alpha2, float cosH) {
  const float d = cosH * cosH * (alpha2 - 1.0f) + 1.0f;
  return alpha2 / (3.14159265358979323846f * d * d);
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

// A visible normal of the GGX lobe seen from wo (local frame, wo.z > 0), from (u1, u2) in [0, 1).
inline vec3 SampleGgxVisibleNormal(vec3 wo, float alpha, float u1, float u2) {
  const vec3 vh = glm::normalize(vec3(alpha * wo.x, alpha * wo.y, wo.z));
  const float lensq = vh.x * vh.x + vh.y * vh.y;
  const vec3 t1 = lensq > 0 ? vec3(-vh.y, vh.x, 0) / std::sqrt(lensq) : vec3(1, 0, 0);
  const vec3 t2 = glm::cross(vh, t1);
  const float r = std::sqrt(u1), phi = 2.0f * 3.14159265358979323846f * u2;
  const float p1 = r * std::cos(phi);
  float p2 = r * std::sin(phi);
  const float s = 0.5f * (1.0f + vh.z);
  p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * p2;
  const vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(vec3(alpha * nh.x, alpha * nh.y, std::max(1e-6f, nh.z)));
}

struct Bsdf {
  vec3 diffuse{0.0f};  // (1 - metallic) baseColor, or baseColor in Lambert mode
  vec3 f0{0.04f};
  float alpha = 1, alpha2 = 1;
  float pSpec = 0;     // probability of sampling the specular lobe
  bool specular = true;

  static Bsdf Make(vec3 baseColor, float roughness, float metallic, bool lambert, float cosO) {
    Bsdf b;
    if (lambert) {
      b.diffuse = baseColor;
      b.specular = false;
      return b;
    }
    metallic = std::clamp(metallic, 0.0f, 1.0f);
    b.diffuse = baseColor * (1.0f - metallic);
    b.f0 = glm::mix(vec3(0.04f), baseColor, metallic);
    const float r = std::clamp(roughness, 0.0f, 1.0f);
    b.alpha = std::max(r * r, kMinAlpha);
    b.alpha2 = b.alpha * b.alpha;
    // Lobe choice by the lobes' rough weights seen from wo: Fresnel at normal view angle.
    const float w = SchlickWeight(cosO);
    const float fs = Luminance(b.f0 + (vec3(1.0f) - b.f0) * w);
    const float fd = Luminance(b.diffuse) * (1.0f - fs);
    b.pSpec = fd > 0 ? std::clamp(fs / (fs + fd), 0.1f, 0.9f) : 1.0f;
    return b;
  }
  static float Luminance(vec3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

  // f(wo, wi) cos(wi), and the sampling pdf of wi (solid angle). Zero below the horizon.
  vec3 Eval(vec3 wo, vec3 wi, float* pdf) const {
    *pdf = 0;
    if (wi.z <= 0 || wo.z <= 0) return vec3(0.0f);
    if (!specular) {
      *pdf = wi.z * kInvPi;
      return diffuse * (wi.z * kInvPi);
    }
    const vec3 h = glm::normalize(wo + wi);
    const float cosVH = std::max(0.0f, glm::dot(wo, h));
    const vec3 fresnel = f0 + (vec3(1.0f) - f0) * SchlickWeight(cosVH);
    const float d = GgxD(alpha2, h.z);
    const float lo = GgxLambda(alpha2, wo.z), li = GgxLambda(alpha2, wi.z);
    const float g2 = 1.0f / (1.0f + lo + li), g1 = 1.0f / (1.0f + lo);
    const vec3 spec = fresnel * (d * g2 / (4.0f * wo.z));                     // f cos
    const vec3 diff = (vec3(1.0f) - fresnel) * diffuse * (wi.z * kInvPi);
    *pdf = pSpec * (g1 * d / (4.0f * wo.z)) + (1.0f - pSpec) * wi.z * kInvPi;
    return spec + diff;
  }

  // Draws wi from (u0, u1, u2); returns false when the sample is lost (below the horizon).
  bool Sample(vec3 wo, float u0, float u1, float u2, vec3* wi) const {
    if (wo.z <= 0) return false;
    if (specular && u0 < pSpec) {
      const vec3 h = SampleGgxVisibleNormal(wo, alpha, u1, u2);
      *wi = 2.0f * glm::dot(wo, h) * h - wo;
    } else {
      const float r = std::sqrt(u1), phi = 2.0f * 3.14159265358979323846f * u2;
      *wi = vec3(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u1)));
    }
    return wi->z > 0;
  }
};

// The specular lobe alone with F = 1 (what the reflection reference averages radiance over):
// f cos = D G2 / (4 cos_o) and the visible-normal pdf G1 D / (4 cos_o); the sample weight
// (f cos / pdf) is G2 / G1.
struct GgxLobe {
  float alpha = 1, alpha2 = 1;
  explicit GgxLobe(float roughness) {
    const float r = std::clamp(roughness, 0.0f, 1.0f);
    alpha = std::max(r * r, kMinAlpha);
    alpha2 = alpha * alpha;
  }
  float Eval(vec3 wo, vec3 wi, float* pdf) const {
    *pdf = 0;
    if (wi.z <= 0 || wo.z <= 0) return 0;
    const vec3 h = glm::normalize(wo + wi);
    const float d = GgxD(alpha2, h.z);
    const float lo = GgxLambda(alpha2, wo.z), li = GgxLambda(alpha2, wi.z);
    *pdf = d / ((1.0f + lo) * 4.0f * wo.z);
    return d / ((1.0f + lo + li) * 4.0f * wo.z);
  }
};

}  // namespace gloam::refdetail
