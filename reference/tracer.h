// Internal to reference/: the path tracer shared by the path-traced references (pathtrace.h)
// and the GI bake's incident-radiance estimator (transport.h). Its light transport is described
// in pathtrace.h. Immutable after construction; any number of threads may trace with it.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "reference/bsdf.h"
#include "reference/pathtrace.h"
#include "reference/sampling.h"

namespace gloam::refdetail {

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
inline float Mis(double a, double b) {
  const double a2 = a * a, b2 = b * b;
  return a2 + b2 > 0 ? float(a2 / (a2 + b2)) : 0.0f;
}

// Offset along the geometric normal against self-intersection, scaled with the coordinates'
// float spacing (as the AO reference).
inline vec3 Offset(vec3 p, vec3 ng) {
  const float eps = 1e-4f * (1.0f + std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}));
  return p + ng * eps;
}

// Real spherical harmonics of band 0 and 1 (technique.md §2.3), in the order the GI payload
// stores its coefficients: Y00, Y1-1 (y), Y10 (z), Y11 (x).
inline float ShBasis(int k, vec3 w) {
  return k == 0 ? 0.282095f : k == 1 ? 0.488603f * w.y : k == 2 ? 0.488603f * w.z : 0.488603f * w.x;
}

// The unit direction w from `origin` to reflector light r, the distance and 1 / distance^2
// (in double, rounded once); false when origin is the light's position.
inline bool ReflectorDirection(vec3 origin, const ReflectorLight& r, vec3* w, double* dist, float* invDist2) {
  const dvec3 d = dvec3(r.position) - dvec3(origin);
  const double dist2 = glm::dot(d, d);
  *dist = std::sqrt(dist2);
  if (!(*dist > 0)) return false;
  *w = vec3(d / *dist);
  *invDist2 = float(1.0 / dist2);
  return true;
}

// The unit direction w from `origin` to punctual light l, and its irradiance factor at origin
// for a surface facing it: RangeWindow x SpotFalloff / distance^2 (scene/lights.h), the distance
// in `dist`; false when nothing arrives (outside the range or the cone, or at the light).
inline bool PunctualDirection(vec3 origin, const PunctualLight& l, const SpotConstants& spot, float invRange2, vec3* w,
                              double* dist, float* factor) {
  const dvec3 d = dvec3(l.position) - dvec3(origin);
  const double dist2 = glm::dot(d, d);
  *dist = std::sqrt(dist2);
  if (!(*dist > 0)) return false;
  *w = vec3(d / *dist);
  float f = float(1.0 / dist2) * RangeWindow(float(dist2), invRange2);
  if (l.type == PunctualType::Spot) f *= SpotFalloff(-glm::dot(*w, l.direction), spot);
  *factor = f;
  return f > 0;
}

struct Split {
  vec3 sun{0.0f}, sky{0.0f}, local{0.0f};  // local: the emissive surfaces but the area lights
  vec3 area{0.0f};       // the area lights (scene/lights.h IsAreaLight, with LightSetup::areaLights)
  vec3 punctual{0.0f};   // the punctual lights (also local light: the frame's direct, the volume's bounce)
  vec3 reflector{0.0f};  // the bake-only reflector lights (LightSetup::reflectors)
  // With sky transport (Tracer's skyBasis): the radiance each unit sky basis function ShBasis(k)
  // brings, instead of `sky`.
  vec3 skyBasis[4] = {vec3(0.0f), vec3(0.0f), vec3(0.0f), vec3(0.0f)};
  Split& operator+=(const Split& o) {
    sun += o.sun, sky += o.sky, local += o.local, area += o.area, punctual += o.punctual, reflector += o.reflector;
    for (int k = 0; k < 4; ++k) skyBasis[k] += o.skyBasis[k];
    return *this;
  }
  Split Scaled(vec3 w) const {
    Split r{sun * w, sky * w, local * w, area * w, punctual * w, reflector * w};
    for (int k = 0; k < 4; ++k) r.skyBasis[k] = skyBasis[k] * w;
    return r;
  }
  vec3 Sum() const { return sun + sky + local + area + punctual + reflector; }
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
  bool isAreaLight;  // an area light's triangle: its light goes to Split::area
};

class Tracer {
 public:
  // skyBasis: escaping paths bring the 4 sky SH basis functions (Split::skyBasis) instead of
  // lights.sky's radiance: the sky transport of the GI bake.
  Tracer(const EmbreeScene& scene, const LightSetup& lights, const PathDefinition& def, bool skyBasis = false)
      : scene_(scene), lights_(lights), def_(def), skyBasis_(skyBasis) {
    const Scene& s = scene.scene();
    if (lights.sun) {
      cosSunMax_ = std::cos(0.5 * double(lights.sun->angularDiameterRadians));
      sunSolidAngle_ = 2.0 * kPi * (1.0 - cosSunMax_);
      sunFrame_ = Frame(lights.sun->directionToSun);
    }
    for (const PunctualLight& l : lights.punctual) {
      spot_.push_back(MakeSpotConstants(l));
      invRange2_.push_back(InvRange2(l));
    }
    firstEmitter_.assign(s.instances.size(), -1);
    hitOnly_.assign(s.instances.size(), 0);
    areaLight_.assign(s.instances.size(), 0);
    if (lights.emission && lights.areaLights)
      for (uint32_t i = 0; i < s.instances.size(); ++i) areaLight_[i] = IsAreaLight(s, i) ? 1 : 0;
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
        e.isAreaLight = areaLight_[i] != 0;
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
  bool HasSky() const { return lights_.sky.has_value() || skyBasis_; }
  bool HasLocal() const {
    return !emitters_.empty() || std::count(hitOnly_.begin(), hitOnly_.end(), 1) > 0 || !lights_.reflectors.empty() ||
           !lights_.punctual.empty();
  }

  // Radiance escaping to the sky and the sun along dir, the sun MIS-weighted against its own
  // sampling (pdfPrev: the density the direction was drawn with; 0: no light sampling competed).
  void Escape(vec3 dir, float pdfPrev, Split* direct) const {
    if (skyBasis_) {
      for (int k = 0; k < 4; ++k) direct->skyBasis[k] += vec3(ShBasis(k, dir));
    } else if (lights_.sky) {
      direct->sky += lights_.sky->Radiance(dir);
    }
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
    // Every reflector light, with a shadow ray each (delta lights: no MIS, no random numbers).
    for (const ReflectorLight& r : lights_.reflectors) {
      vec3 w;
      double dist;
      float inv;
      if (!ReflectorDirection(origin, r, &w, &dist, &inv)) continue;
      float pdf;
      const vec3 fcos = eval(w, &pdf);
      if (!(fcos.x > 0 || fcos.y > 0 || fcos.z > 0)) continue;
      ++*rays;
      if (!scene_.Unoccluded(origin, w, 0.0f, float(dist * (1.0 - 1e-4)))) continue;
      out->reflector += r.intensity * fcos * inv;
      if (tinted) tinted->reflector += r.intensity * (fcos * tint(w)) * inv;
    }
    // Every punctual light (scene/lights.h), one shadow ray each: delta lights, like the
    // reflector lights, but local light (their direct light is the frame's, their bounce the
    // GI volume's LocalIrr).
    for (size_t i = 0; i < lights_.punctual.size(); ++i) {
      const PunctualLight& l = lights_.punctual[i];
      vec3 w;
      double dist;
      float factor;
      if (!PunctualDirection(origin, l, spot_[i], invRange2_[i], &w, &dist, &factor)) continue;
      float pdf;
      const vec3 fcos = eval(w, &pdf);
      if (!(fcos.x > 0 || fcos.y > 0 || fcos.z > 0)) continue;
      ++*rays;
      if (!scene_.Unoccluded(origin, w, 0.0f, float(dist * (1.0 - 1e-4)))) continue;
      out->punctual += l.intensity * fcos * factor;
      if (tinted) tinted->punctual += l.intensity * (fcos * tint(w)) * factor;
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
    vec3& sink = e.isAreaLight ? out->area : out->local;
    sink += e.radiance * fcos * float(1.0 / pl) * mis;
    if (tinted) (e.isAreaLight ? tinted->area : tinted->local) += e.radiance * (fcos * tint(w)) * float(1.0 / pl) * mis;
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
    (areaLight_[h.instance] ? direct->area : direct->local) += Emitted(h, s, origin, pdfPrev);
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
  bool skyBasis_ = false;
  double cosSunMax_ = 1, sunSolidAngle_ = 0;
  Frame sunFrame_{vec3(0, 1, 0)};
  std::vector<Emitter> emitters_;
  std::vector<double> cdf_, prob_;
  std::vector<SpotConstants> spot_;  // per punctual light
  std::vector<float> invRange2_;
  std::vector<int64_t> firstEmitter_;  // per instance: its first triangle in emitters_, or -1
  std::vector<uint8_t> hitOnly_;       // per instance: emissive, found by hits only
  std::vector<uint8_t> areaLight_;     // per instance: an area light (Split::area)
};

}  // namespace gloam::refdetail
