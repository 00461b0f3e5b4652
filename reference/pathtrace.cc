// Path-traced references (pathtrace.h). Plain scalar code, like the AO reference: rows are
// independent tasks, every random number a hash of (pixel, sample, pass, dimension).
#include "reference/pathtrace.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "reference/bsdf.h"
#include "reference/sampling.h"

namespace gloam {
using namespace refdetail;

LightSetup LightSetup::FromScene(const Scene& scene) {
  LightSetup l;
  l.sun = scene.sun;
  l.sky = scene.sky;
  return l;
}

const RgbLayer* PathReference::Find(const std::string& name) const {
  for (const RgbLayer& l : layers)
    if (l.name == name) return &l;
  return nullptr;
}

namespace {
constexpr uint64_t kPassIrradiance = 0x1ABE11EDull, kPassReflection = 0x2EF1EC7ull, kPassFull = 0x3F011ull;

// Uniform floats in [0, 1) (24 bits, exact) for dimension 1, 2, ... of one (pixel, sample, pass).
struct Rng {
  uint64_t base;
  uint64_t dim = 0;
  Rng(uint64_t key, uint32_t sample, uint64_t pass)
      : base(Mix64(Mix64(key * 0x9E3779B97F4A7C15ull + pass) ^ (uint64_t(sample) * 0xD1B54A32D192ED03ull))) {}
  float Next() { return float(Mix64(base + (++dim) * 0x9E3779B97F4A7C15ull) >> 40) * (1.0f / 16777216.0f); }
};

struct Frame {
  vec3 t, b, n;
  explicit Frame(vec3 normal) : n(normal) { Basis(normal, &t, &b); }
  vec3 ToLocal(vec3 v) const { return vec3(glm::dot(v, t), glm::dot(v, b), glm::dot(v, n)); }
  vec3 ToWorld(vec3 v) const { return t * v.x + b * v.y + n * v.z; }
};

// The power heuristic's weight of a strategy with density a against one with density b.
float Mis(double a, double b) {
  const double a2 = a * a, b2 = b * b;
  return a2 + b2 > 0 ? float(a2 / (a2 + b2)) : 0.0f;
}

// Offset along the geometric normal against self-intersection, scaled with the coordinates'
// float spacing (as the AO reference).
vec3 Offset(vec3 p, vec3 ng) {
  const float eps = 1e-4f * (1.0f + std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}));
  return p + ng * eps;
}

struct Split {
  vec3 sun{0.0f}, sky{0.0f}, local{0.0f};
  Split& operator+=(const Split& o) {
    sun += o.sun, sky += o.sky, local += o.local;
    return *this;
  }
  Split Scaled(vec3 w) const { return Split{sun * w, sky * w, local * w}; }
  vec3 Sum() const { return sun + sky + local; }
};

// Vertex evaluators are callables vec3(vec3 wiWorld, float* pdf): f cos and the BSDF's pdf (solid
// angle) of a world direction, zero below the geometric surface. Templates, not std::function:
// a std::function per vertex allocated, and the allocator's page faults serialised the threads.

struct Emitter {
  dvec3 p0, e1, e2;
  vec3 normal;  // unit, the front side (counter-clockwise)
  double area;
  vec3 radiance;
  bool twoSided;
};

class Tracer {
 public:
  Tracer(const EmbreeScene& scene, const LightSetup& lights, const PathDefinition& def)
      : scene_(scene), lights_(lights), def_(def) {
    const Scene& s = scene.scene();
    if (lights.sun) {
      cosSunMax_ = std::cos(0.5 * double(lights.sun->angularDiameterRadians));
      sunSolidAngle_ = 2.0 * kPi * (1.0 - cosSunMax_);
      sunFrame_ = Frame(lights.sun->directionToSun);
    }
    firstEmitter_.assign(s.instances.size(), -1);
    hitOnly_.assign(s.instances.size(), 0);
    if (!lights.emission) return;
    double total = 0;
    for (size_t i = 0; i < s.instances.size(); ++i) {
      const Instance& in = s.instances[i];
      const Mesh& mesh = s.meshes[in.mesh];
      const Material& m = s.materials[mesh.material];
      if (!(m.emissive.x > 0 || m.emissive.y > 0 || m.emissive.z > 0)) continue;
      if (IsCutOutEverywhere(s, mesh)) continue;
      if (m.alphaMode == AlphaMode::Mask && SamplesBaseColorTexture(s, mesh)) {
        hitOnly_[i] = 1;  // where the surface exists is known only at hits
        continue;
      }
      firstEmitter_[i] = int64_t(emitters_.size());
      for (uint32_t k = 0; k < mesh.triangleCount(); ++k) {
        dvec3 p[3];
        for (int c = 0; c < 3; ++c) {
          const uint32_t v = mesh.indices[3 * k + c];
          p[c] = dvec3(in.worldFromObject * glm::dvec4(mesh.px[v], mesh.py[v], mesh.pz[v], 1.0));
        }
        Emitter e;
        e.p0 = p[0];
        e.e1 = p[1] - p[0];
        e.e2 = p[2] - p[0];
        const dvec3 c = glm::cross(e.e1, e.e2);
        const double len = glm::length(c);
        e.area = 0.5 * len;
        e.normal = len > 0 ? vec3(c / len) : vec3(0, 0, 1);
        e.radiance = m.emissive;
        e.twoSided = m.doubleSided;
        emitters_.push_back(e);
        total += e.area * double(Bsdf::Luminance(m.emissive)) * (e.twoSided ? 2 : 1);
        cdf_.push_back(total);
      }
    }
    prob_.resize(emitters_.size());
    for (size_t k = 0; k < emitters_.size(); ++k) prob_[k] = (cdf_[k] - (k ? cdf_[k - 1] : 0.0)) / total;
    for (double& c : cdf_) c /= total;
  }

  bool HasSun() const { return lights_.sun.has_value(); }
  bool HasSky() const { return lights_.sky.has_value(); }
  bool HasLocal() const { return !emitters_.empty() || std::count(hitOnly_.begin(), hitOnly_.end(), 1) > 0; }

  // Radiance escaping to the sky and the sun along dir, the sun MIS-weighted against its own
  // sampling (pdfPrev: the density the direction was drawn with; 0: no light sampling competed).
  void Escape(vec3 dir, float pdfPrev, Split* direct) const {
    if (lights_.sky) direct->sky += lights_.sky->Radiance(dir);
    if (lights_.sun && double(glm::dot(dir, lights_.sun->directionToSun)) >= cosSunMax_)
      direct->sun += lights_.sun->radiance * (pdfPrev > 0 ? Mis(pdfPrev, 1.0 / sunSolidAngle_) : 1.0f);
  }

  // Emission of a hit seen from `from`, MIS-weighted (pdfPrev as for Escape).
  vec3 Emitted(const EmbreeScene::Hit& h, const EmbreeScene::Surface& s, vec3 from, float pdfPrev) const {
    if (!lights_.emission || !(s.emissive.x > 0 || s.emissive.y > 0 || s.emissive.z > 0)) return vec3(0.0f);
    if (h.backFace && !s.doubleSided) return vec3(0.0f);
    const int64_t first = firstEmitter_[h.instance];
    if (first < 0 || pdfPrev <= 0) return s.emissive;  // not light-sampled: the hit is the only way
    const Emitter& e = emitters_[size_t(first + h.primitive)];
    const dvec3 d = dvec3(h.position) - dvec3(from);
    const double dist2 = glm::dot(d, d);
    const double cosL = std::abs(double(glm::dot(h.geometricNormal, vec3(glm::normalize(d)))));
    if (!(cosL > 0) || !(e.area > 0)) return s.emissive;
    const double pl = prob_[size_t(first + h.primitive)] * dist2 / (e.area * cosL);
    return s.emissive * Mis(pdfPrev, pl);
  }

  // Next-event estimation of the sun and of the emissive triangles from a vertex at `origin`
  // (already offset); eval gives f cos and the BSDF pdf of a direction. When `tinted` is given,
  // the same light samples (same rays) also add f cos x tint(w) into it: a second BSDF variant
  // with the first one's sampling pdf (the reflection pass's Fresnel-weighted lobe).
  struct NoTint {
    vec3 operator()(vec3) const { return vec3(1.0f); }
  };
  template <typename Eval, typename Tint = NoTint>
  void SampleLights(vec3 origin, const Eval& eval, Rng& rng, Split* out, uint64_t* rays, Split* tinted = nullptr,
                    const Tint& tint = Tint()) const {
    if (lights_.sun) {
      const double cosT = 1.0 - double(rng.Next()) * (1.0 - cosSunMax_);
      const double sinT = std::sqrt(std::max(0.0, 1.0 - cosT * cosT)), phi = 2 * kPi * double(rng.Next());
      const vec3 w = glm::normalize(sunFrame_.ToWorld(vec3(float(sinT * std::cos(phi)), float(sinT * std::sin(phi)), float(cosT))));
      float pdf;
      const vec3 fcos = eval(w, &pdf);
      if (fcos.x > 0 || fcos.y > 0 || fcos.z > 0) {
        ++*rays;
        if (scene_.Unoccluded(origin, w, 0.0f, std::numeric_limits<float>::infinity())) {
          const float mis = Mis(1.0 / sunSolidAngle_, pdf);
          out->sun += lights_.sun->radiance * fcos * float(sunSolidAngle_) * mis;
          if (tinted) tinted->sun += lights_.sun->radiance * (fcos * tint(w)) * float(sunSolidAngle_) * mis;
        }
      }
    } else {
      rng.Next(), rng.Next();  // keep the dimensions of the other draws where they are
    }
    if (emitters_.empty()) return;
    const float u = rng.Next(), u1 = rng.Next(), u2 = rng.Next();
    const size_t k = std::min(size_t(std::upper_bound(cdf_.begin(), cdf_.end(), double(u)) - cdf_.begin()), emitters_.size() - 1);
    const Emitter& e = emitters_[k];
    const double su = std::sqrt(double(u1));
    const dvec3 q = e.p0 + e.e1 * (su * (1.0 - double(u2))) + e.e2 * (su * double(u2));
    const dvec3 d = q - dvec3(origin);
    const double dist2 = glm::dot(d, d), dist = std::sqrt(dist2);
    if (!(dist > 0)) return;
    const vec3 w = vec3(d / dist);
    double cosL = -double(glm::dot(e.normal, w));
    if (!e.twoSided && cosL <= 0) return;
    cosL = std::abs(cosL);
    if (!(cosL > 1e-9) || !(e.area > 0)) return;
    float pdf;
    const vec3 fcos = eval(w, &pdf);
    if (!(fcos.x > 0 || fcos.y > 0 || fcos.z > 0)) return;
    ++*rays;
    if (!scene_.Unoccluded(origin, w, 0.0f, float(dist * (1.0 - 1e-4)))) return;
    const double pl = prob_[k] * dist2 / (e.area * cosL);
    const float mis = Mis(pl, pdf);
    out->local += e.radiance * fcos * float(1.0 / pl) * mis;
    if (tinted) tinted->local += e.radiance * (fcos * tint(w)) * float(1.0 / pl) * mis;
  }

  // Radiance arriving at `origin` from `dir`: `direct` is what this ray meets itself (sky, sun,
  // an emitter), `indirect` what is gathered at and beyond the surface it hits. depth: the number
  // of surface vertices the hit would add between the shading point and a light; beta: the path's
  // throughput so far (largest channel), for Russian roulette.
  void Li(vec3 origin, vec3 dir, float pdfPrev, int depth, float beta, Rng& rng, Split* direct, Split* indirect,
          uint64_t* rays) const {
    ++*rays;
    const EmbreeScene::Hit h = scene_.Intersect(origin, dir, 0.0f, std::numeric_limits<float>::infinity());
    if (!h.hit) {
      Escape(dir, pdfPrev, direct);
      return;
    }
    const EmbreeScene::Surface s = scene_.Shade(h);
    direct->local += Emitted(h, s, origin, pdfPrev);
    if (depth > def_.maxBounces) return;
    const Frame f(h.shadingNormal);
    const vec3 wo = f.ToLocal(-dir);
    if (!(wo.z > 0)) return;  // an interpolated normal facing away: no reflection from this side
    const Bsdf bsdf = Bsdf::Make(s.baseColor, s.roughness, s.metallic, def_.lambert, wo.z);
    const vec3 ng = h.geometricNormal;
    const vec3 o = Offset(h.position, ng);
    const auto eval = [&](vec3 wi, float* pdf) {
      if (!(glm::dot(wi, ng) > 0)) return *pdf = 0, vec3(0.0f);
      return bsdf.Eval(wo, f.ToLocal(wi), pdf);
    };
    SampleLights(o, eval, rng, indirect, rays);
    const float u0 = rng.Next(), u1 = rng.Next(), u2 = rng.Next();
    vec3 wiLocal;
    if (!bsdf.Sample(wo, u0, u1, u2, &wiLocal)) return;
    const vec3 wi = glm::normalize(f.ToWorld(wiLocal));
    float pdf;
    const vec3 fcos = eval(wi, &pdf);
    if (!(pdf > 0)) return;
    vec3 weight = fcos / pdf;
    float b = beta * std::max({weight.x, weight.y, weight.z});
    if (depth >= def_.rouletteAfter) {
      const float q = std::min(0.95f, b);
      if (!(rng.Next() < q)) return;
      weight /= q;
      b /= q;
    }
    Split d2, i2;
    Li(o, wi, pdf, depth + 1, b, rng, &d2, &i2, rays);
    d2 += i2;
    *indirect += d2.Scaled(weight);
  }

  const EmbreeScene& scene() const { return scene_; }

 private:
  const EmbreeScene& scene_;
  LightSetup lights_;
  PathDefinition def_;
  double cosSunMax_ = 1, sunSolidAngle_ = 0;
  Frame sunFrame_{vec3(0, 1, 0)};
  std::vector<Emitter> emitters_;
  std::vector<double> cdf_, prob_;
  std::vector<int64_t> firstEmitter_;  // per instance: its first triangle in emitters_, or -1
  std::vector<uint8_t> hitOnly_;       // per instance: emissive, found by hits only
};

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
  c.localDirect = direct.local * inv;
  c.localIndirect = indirect.local * inv;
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
  enum Slot { kSunDirect, kSunIndirect, kSky, kLocalDirect, kLocalIndirect, kTotal, kCount };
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
          const vec3 comp[kCount] = {d.sun, i.sun, d.sky + i.sky, d.local, i.local, d.Sum() + i.Sum()};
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
