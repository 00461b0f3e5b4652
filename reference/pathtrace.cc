// Path-traced references (pathtrace.h). Plain scalar code, like the AO reference: rows are
// independent tasks, every random number a hash of (pixel, sample, pass, dimension).
#include "reference/pathtrace.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "reference/bsdf.h"
#include "reference/sampling.h"
#include "reference/tracer.h"

namespace gloam {
using namespace refdetail;

const RgbLayer* PathReference::Find(const std::string& name) const {
  for (const RgbLayer& l : layers)
    if (l.name == name) return &l;
  return nullptr;
}

namespace {
constexpr uint64_t kPassIrradiance = 0x1ABE11EDull, kPassReflection = 0x2EF1EC7ull, kPassFull = 0x3F011ull;

// One irradiance sample at (p, ng, n): cosine-weighted BSDF sample and light samples.
void IrradianceSample(const Tracer& tr, vec3 p, vec3 ng, vec3 n, Rng& rng, Split* direct, Split* indirect,
                      uint64_t* rays) {
  const Frame f(n);
  const vec3 o = Offset(p, ng);
  const auto eval = [&](vec3 wi, float* pdf) {
    const float c = glm::dot(wi, n);
    if (!(c > 0) || !(glm::dot(wi, ng) > 0)) return *pdf = 0, vec3(0.0f);
    *pdf = c * kInvPi;
    return vec3(c);
  };
  tr.SampleLights(o, eval, rng, direct, rays);
  const float u1 = rng.Next(), u2 = rng.Next();
  const float r = std::sqrt(u1), phi = 2.0f * float(kPi) * u2;
  const vec3 wi = glm::normalize(f.ToWorld(vec3(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u1)))));
  if (!(glm::dot(wi, ng) > 0)) return;  // into the surface itself
  const float pdf = glm::dot(wi, n) * kInvPi;
  if (!(pdf > 0)) return;
  Split d2, i2;
  tr.Li(o, wi, pdf, 1, 1.0f, rng, &d2, &i2, rays);
  const vec3 weight{float(kPi)};
  *direct += d2.Scaled(weight);
  *indirect += i2.Scaled(weight);
}

// Per-pixel running sums of K RGB values per sample.
struct Moments {
  double sum[16][3] = {}, sum2[16][3] = {};
  void Add(int k, vec3 v) {
    for (int c = 0; c < 3; ++c) sum[k][c] += double(v[c]), sum2[k][c] += double(v[c]) * double(v[c]);
  }
  void Write(int k, int spp, RgbLayer& layer, int x, int y) const {
    for (int c = 0; c < 3; ++c) {
      const double mean = sum[k][c] / spp;
      const double var = spp > 1 ? std::max(0.0, (sum2[k][c] - sum[k][c] * mean) / (spp - 1)) : 0.0;
      layer.value[c].at(x, y) = float(mean);
      layer.stderr[c].at(x, y) = float(std::sqrt(var / spp));
    }
  }
};
}  // namespace

IrradianceComponents EstimateIrradiance(const EmbreeScene& scene, const LightSetup& lights, const PathDefinition& def,
                                        vec3 p, vec3 ng, vec3 n, int spp, uint64_t pointKey) {
  const Tracer tr(scene, lights, def);
  SetEmbreeFloatModes();
  Split direct, indirect;
  uint64_t rays = 0;
  for (int s = 0; s < spp; ++s) {
    Rng rng(pointKey, uint32_t(s), kPassIrradiance);
    IrradianceSample(tr, p, ng, n, rng, &direct, &indirect, &rays);
  }
  const float inv = 1.0f / float(spp);
  IrradianceComponents c;
  c.sunDirect = direct.sun * inv;
  c.sunIndirect = indirect.sun * inv;
  c.sky = (direct.sky + indirect.sky) * inv;
  c.localDirect = (direct.local + direct.area + direct.punctual) * inv;
  c.localIndirect = (indirect.local + indirect.area + indirect.punctual + direct.reflector + indirect.reflector) * inv;
  return c;
}

void RenderPathReference(const EmbreeScene& scene, const FrameContext& frame, const LightSetup& lights,
                         const PathDefinition& def, PathPass pass, int spp, PathReference* out,
                         const std::function<void(double)>& progress) {
  const Tracer tr(scene, lights, def);
  const int w = frame.width, h = frame.height;
  out->width = w;
  out->height = h;
  out->spp = spp;
  out->layers.clear();
  out->coverage.Allocate(w, h);
  // The layers, in a fixed order; irradiance only for the lights the setup has.
  enum Slot { kSunDirect, kSunIndirect, kSky, kLocalDirect, kLocalIndirect, kTotal, kFrameDirect, kFrameIndirect, kCount };
  int slotLayer[kCount];
  std::fill(slotLayer, slotLayer + kCount, -1);
  auto addLayer = [&](const char* name) {
    out->layers.push_back(RgbLayer{});
    RgbLayer& l = out->layers.back();
    l.name = name;
    for (int c = 0; c < 3; ++c) l.value[c].Allocate(w, h), l.stderr[c].Allocate(w, h);
    return int(out->layers.size() - 1);
  };
  if (pass == PathPass::Irradiance) {
    if (tr.HasSun()) slotLayer[kSunDirect] = addLayer("sun_direct"), slotLayer[kSunIndirect] = addLayer("sun_indirect");
    if (tr.HasSky()) slotLayer[kSky] = addLayer("sky");
    if (tr.HasLocal()) slotLayer[kLocalDirect] = addLayer("local_direct"), slotLayer[kLocalIndirect] = addLayer("local_indirect");
    slotLayer[kTotal] = addLayer("irradiance");
    // The split of the lit frame (frame/frame.h): what it computes as direct light (the sun seen
    // from the point, the punctual lights) and what the GI volume and AO bring (the rest).
    slotLayer[kFrameDirect] = addLayer("frame_direct");
    slotLayer[kFrameIndirect] = addLayer("frame_indirect");
  } else if (pass == PathPass::Reflection) {
    addLayer("reflection");
    addLayer("specular");
  } else {
    addLayer("color");
  }
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  std::atomic<uint64_t> totalRays{0};
  ForEachRow(h, [&](int y) {
    uint64_t rays = 0;
    for (int x = 0; x < w; ++x) {
      const uint64_t key = uint64_t(y) * uint64_t(w) + uint64_t(x);
      vec3 o, dir;
      PixelRay(frame, worldFromClip, x, y, &o, &dir);
      ++rays;
      const EmbreeScene::Hit hit = scene.IntersectPrimary(o, dir);
      out->coverage.at(x, y) = hit.hit ? 1 : 0;
      Moments m;
      if (!hit.hit) {
        // Nothing to shade: irradiance and reflection are 0; the full frame shows the sky.
        if (pass == PathPass::Full)
          for (int s = 0; s < spp; ++s) {
            Split d;
            tr.Escape(dir, 0.0f, &d);
            m.Add(0, d.Sum());
          }
        for (size_t k = 0; k < out->layers.size(); ++k) m.Write(int(k), spp, out->layers[k], x, y);
        continue;
      }
      const vec3 n = hit.shadingNormal, ng = hit.geometricNormal;
      if (pass == PathPass::Irradiance) {
        for (int s = 0; s < spp; ++s) {
          Rng rng(key, uint32_t(s), kPassIrradiance);
          Split d, i;
          IrradianceSample(tr, hit.position, ng, n, rng, &d, &i, &rays);
          const vec3 all = d.Sum() + i.Sum(), frameDirect = d.sun + d.punctual + d.area;
          const vec3 comp[kCount] = {d.sun, i.sun, d.sky + i.sky, d.local + d.area + d.punctual,
                                     i.local + i.area + i.punctual + d.reflector + i.reflector, all, frameDirect,
                                     all - frameDirect};
          for (int k = 0; k < kCount; ++k)
            if (slotLayer[k] >= 0) m.Add(slotLayer[k], comp[k]);
        }
        for (size_t k = 0; k < out->layers.size(); ++k) m.Write(int(k), spp, out->layers[k], x, y);
        continue;
      }
      const EmbreeScene::Surface surf = scene.Shade(hit);
      const Frame f(n);
      const vec3 wo = f.ToLocal(-dir);
      const vec3 origin = Offset(hit.position, ng);
      if (pass == PathPass::Full) {
        const Bsdf bsdf = Bsdf::Make(surf.baseColor, surf.roughness, surf.metallic, def.lambert, std::max(wo.z, 1e-4f));
        const vec3 emitted = tr.Emitted(hit, surf, o, 0.0f);  // seen by the camera: no MIS
        const auto eval = [&](vec3 wi, float* pdf) {
          if (!(glm::dot(wi, ng) > 0) || !(wo.z > 0)) return *pdf = 0, vec3(0.0f);
          return bsdf.Eval(wo, f.ToLocal(wi), pdf);
        };
        for (int s = 0; s < spp; ++s) {
          Rng rng(key, uint32_t(s), kPassFull);
          Split d;
          tr.SampleLights(origin, eval, rng, &d, &rays);
          const float u0 = rng.Next(), u1 = rng.Next(), u2 = rng.Next();
          vec3 wiLocal;
          vec3 radiance = emitted + d.Sum();
          if (wo.z > 0 && bsdf.Sample(wo, u0, u1, u2, &wiLocal)) {
            const vec3 wi = glm::normalize(f.ToWorld(wiLocal));
            float pdf;
            const vec3 fcos = eval(wi, &pdf);
            if (pdf > 0) {
              const vec3 weight = fcos / pdf;
              Split d2, i2;
              tr.Li(origin, wi, pdf, 1, std::max({weight.x, weight.y, weight.z}), rng, &d2, &i2, &rays);
              radiance += weight * (d2.Sum() + i2.Sum());
            }
          }
          m.Add(0, radiance);
        }
        m.Write(0, spp, out->layers[0], x, y);
        continue;
      }
      // Reflection: the F = 1 lobe for R (ratio estimator), Schlick's F for the specular layer.
      const GgxLobe lobe(surf.roughness);
      const vec3 f0 = glm::mix(vec3(0.04f), surf.baseColor, std::clamp(surf.metallic, 0.0f, 1.0f));
      auto fresnel = [&](vec3 wiLocal) {
        const vec3 hv = glm::normalize(wo + wiLocal);
        return f0 + (vec3(1.0f) - f0) * SchlickWeight(std::max(0.0f, glm::dot(wo, hv)));
      };
      const auto eval = [&](vec3 wi, float* pdf) {
        if (!(glm::dot(wi, ng) > 0) || !(wo.z > 0)) return *pdf = 0, vec3(0.0f);
        return vec3(lobe.Eval(wo, f.ToLocal(wi), pdf));
      };
      double sumN[3] = {}, sumN2[3] = {}, sumNA[3] = {}, sumA = 0, sumA2 = 0;
      for (int s = 0; s < spp; ++s) {
        Rng rng(key, uint32_t(s), kPassReflection);
        vec3 numer(0.0f), spec(0.0f);
        float a = 0;
        if (wo.z > 0) {
          // The same light samples, traced once, for both variants: F = 1 and Schlick's F.
          Split l1, lf;
          tr.SampleLights(origin, eval, rng, &l1, &rays, &lf, [&](vec3 wi) { return fresnel(f.ToLocal(wi)); });
          numer = l1.Sum();
          spec = lf.Sum();
          const vec3 hv = SampleGgxVisibleNormal(wo, lobe.alpha, rng.Next(), rng.Next());
          const vec3 wiLocal = 2.0f * glm::dot(wo, hv) * hv - wo;
          if (wiLocal.z > 0) {
            const vec3 wi = glm::normalize(f.ToWorld(wiLocal));
            float pdf;
            const float fcos = eval(wi, &pdf).x;
            if (pdf > 0) {
              a = fcos / pdf;
              Split d2, i2;
              tr.Li(origin, wi, pdf, 1, a, rng, &d2, &i2, &rays);
              const vec3 lin = d2.Sum() + i2.Sum();
              numer += a * lin;
              spec += a * fresnel(f.ToLocal(wi)) * lin;
            }
          }
        }
        for (int c = 0; c < 3; ++c) {
          sumN[c] += numer[c], sumN2[c] += double(numer[c]) * numer[c], sumNA[c] += double(numer[c]) * a;
        }
        sumA += a, sumA2 += double(a) * a;
        m.Add(1, spec);
      }
      m.Write(1, spp, out->layers[1], x, y);
      RgbLayer& refl = out->layers[0];
      for (int c = 0; c < 3; ++c) {
        // R = mean(N) / mean(A); its delta-method variance: Var(N - R A) / (n mean(A)^2).
        const double r = sumA > 0 ? sumN[c] / sumA : 0.0;
        const double meanA = sumA / spp;
        const double ss = sumN2[c] - 2 * r * sumNA[c] + r * r * sumA2;
        const double var = spp > 1 && meanA > 0 ? std::max(0.0, ss / (spp - 1)) / (spp * meanA * meanA) : 0.0;
        refl.value[c].at(x, y) = float(r);
        refl.stderr[c].at(x, y) = float(std::sqrt(var));
      }
    }
    totalRays.fetch_add(rays, std::memory_order_relaxed);
  }, progress);
  out->rays = totalRays.load();
}

}  // namespace gloam
