// The reference's surface model: glTF 2.0 metallic-roughness (the spec's appendix B), evaluated
// and importance-sampled for path tracing.
//
// Conventions: those of core/bsdf.h, whose evaluation this uses (the frame's kernels evaluate the
// same functions). Directions are unit vectors pointing away from the surface: wo towards the
// viewer (or the previous vertex), wi towards the light. Local frame: z = shading normal.
// - Sampling: the specular lobe by its visible normals (Heitz 2018), the diffuse lobe by the
//   cosine, chosen with probability pSpec; the pdf is that of the mixture (one-sample MIS), so
//   Eval's pdf and Sample's agree for every direction.
// - Lambert mode (the furnace tests): f = baseColor / pi, nothing else.
// Thread safety: values only.
#pragma once
#include <algorithm>
#include <cmath>

#include "core/bsdf.h"
#include "core/math.h"

namespace gloam::refdetail {

using bsdf::GgxD;
using bsdf::GgxLambda;
using bsdf::kInvPi;
using bsdf::kMinAlpha;
using bsdf::SampleGgxVisibleNormal;
using bsdf::SchlickWeight;

struct Bsdf {
  vec3 diffuse{0.0f};  // (1 - metallic) baseColor, or baseColor in Lambert mode
  vec3 f0{0.04f};
  float alpha = 1, alpha2 = 1;
  float pSpec = 0;     // probability of sampling the specular lobe
  bsdf::MetallicRoughness mr;  // the shared model's parameters (core/bsdf.h)
  bool specular = true;

  static Bsdf Make(vec3 baseColor, float roughness, float metallic, bool lambert, float cosO) {
    Bsdf b;
    if (lambert) {
      b.diffuse = baseColor;
      b.specular = false;
      return b;
    }
    b.mr = bsdf::MetallicRoughness::Make(baseColor, roughness, metallic);
    b.diffuse = b.mr.diffuse;
    b.f0 = b.mr.f0;
    b.alpha = b.mr.alpha;
    b.alpha2 = b.mr.alpha2;
    // Lobe choice by the lobes' rough weights seen from wo: Fresnel at normal view angle.
    const float w = SchlickWeight(cosO);
    const float fs = Luminance(b.f0 + (vec3(1.0f) - b.f0) * w);
    const float fd = Luminance(b.diffuse) * (1.0f - fs);
    b.pSpec = fd > 0 ? std::clamp(fs / (fs + fd), 0.1f, 0.9f) : 1.0f;
    return b;
  }
  static float Luminance(vec3 c) { return bsdf::Luminance(c); }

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
    const float d = GgxD(alpha2, h.z);
    const float g1 = 1.0f / (1.0f + GgxLambda(alpha2, wo.z));
    *pdf = pSpec * (g1 * d / (4.0f * wo.z)) + (1.0f - pSpec) * wi.z * kInvPi;
    return bsdf::EvalCos(mr, wi.z, wo.z, h.z, cosVH);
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
