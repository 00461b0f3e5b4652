#include "lighting/dfg.h"

#include <algorithm>
#include <cmath>

#include "core/bsdf.h"

namespace gloam {
namespace {

const DfgTable kTable = {
#include "lighting/dfg_table.inc"
};

// Hammersley point s of n: (s + 0.5) / n and the radical inverse of s in base 2.
void Hammersley(int s, int n, double* u1, double* u2) {
  uint32_t b = uint32_t(s);
  b = (b << 16) | (b >> 16);
  b = ((b & 0x55555555u) << 1) | ((b & 0xAAAAAAAAu) >> 1);
  b = ((b & 0x33333333u) << 2) | ((b & 0xCCCCCCCCu) >> 2);
  b = ((b & 0x0F0F0F0Fu) << 4) | ((b & 0xF0F0F0F0u) >> 4);
  b = ((b & 0x00FF00FFu) << 8) | ((b & 0xFF00FF00u) >> 8);
  *u1 = (double(s) + 0.5) / double(n);
  *u2 = double(b) * (1.0 / 4294967296.0);
}

float NvCoord(float x, int* i) {
  x = std::min(std::max(x * float(kDfgNv) - 0.5f, 0.0f), float(kDfgNv - 1));
  *i = std::min(int(std::floor(x)), kDfgNv - 2);
  return x - float(*i);
}
int RoughBin(float r) { return std::min(int(std::min(std::max(r, 0.0f), 1.0f) * float(kDfgRough)), kDfgRough - 1); }

}  // namespace

const DfgTable& Dfg() { return kTable; }

DfgTable BuildDfgTable(int samples) {
  DfgTable t{};
  for (int i = 0; i < kDfgNv; ++i) {
    const float nv = (float(i) + 0.5f) / float(kDfgNv);
    const vec3 wo(std::sqrt(1.0f - nv * nv), 0.0f, nv);
    for (int j = 0; j < kDfgRough; ++j) {
      const float r = (float(j) + 0.5f) / float(kDfgRough);
      const float alpha = bsdf::AlphaFromRoughness(r), alpha2 = alpha * alpha;
      const float g1 = 1.0f / (1.0f + bsdf::GgxLambda(alpha2, nv));
      double sa = 0, sb = 0;
      for (int s = 0; s < samples; ++s) {
        double u1, u2;
        Hammersley(s, samples, &u1, &u2);
        const vec3 h = bsdf::SampleGgxVisibleNormal(wo, alpha, float(u1), float(u2));
        const float vh = glm::dot(wo, h);
        const vec3 wi = 2.0f * vh * h - wo;
        if (!(wi.z > 0)) continue;
        const float g2 = 1.0f / (1.0f + bsdf::GgxLambda(alpha2, nv) + bsdf::GgxLambda(alpha2, wi.z));
        const double w = double(g2 / g1), fc = double(bsdf::SchlickWeight(std::max(0.0f, vh)));
        sa += w * (1.0 - fc);
        sb += w * fc;
      }
      t.a[i * kDfgRough + j] = float(sa / samples);
      t.b[i * kDfgRough + j] = float(sb / samples);
    }
    double sd = 0;
    for (int s = 0; s < samples; ++s) {
      double u1, u2;
      Hammersley(s, samples, &u1, &u2);
      const double rr = std::sqrt(u1), phi = 2.0 * 3.14159265358979323846 * u2;
      const vec3 wi(float(rr * std::cos(phi)), float(rr * std::sin(phi)), float(std::sqrt(std::max(0.0, 1.0 - u1))));
      const vec3 h = glm::normalize(wo + wi);
      sd += 1.0 - double(bsdf::SchlickWeight(std::max(0.0f, glm::dot(wo, h))));
    }
    t.fd[i] = float(sd / samples);
  }
  return t;
}

DfgTerms LookupDfg(const DfgTable& t, float nv, float roughness) {
  int i;
  const float a = NvCoord(nv, &i);
  const int k = i * kDfgRough + RoughBin(roughness);
  return {t.a[k] * (1.0f - a) + t.a[k + kDfgRough] * a, t.b[k] * (1.0f - a) + t.b[k + kDfgRough] * a,
          t.fd[i] * (1.0f - a) + t.fd[i + 1] * a};
}

}  // namespace gloam
