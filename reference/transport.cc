// Incident radiance for the GI bake (transport.h), on the references' path tracer (tracer.h).
#include "reference/transport.h"

#include <algorithm>

#include "reference/tracer.h"

namespace gloam {
using namespace refdetail;

namespace {
constexpr uint64_t kPassBake = 0x6B4BE11ull;

LightSetup UnitLights(const LightSetup& lights) {
  LightSetup l = lights;
  if (l.sun) {
    const double cosMax = std::cos(0.5 * double(l.sun->angularDiameterRadians));
    const double solidAngle = 2.0 * kPi * (1.0 - cosMax);
    l.sun->radiance = vec3(float(1.0 / solidAngle));
  }
  l.sky.reset();
  return l;
}
}  // namespace

float GiShBasis(int k, vec3 w) { return ShBasis(k, w); }

IncidentTracer::IncidentTracer(const EmbreeScene& scene, const LightSetup& lights, const PathDefinition& def)
    : scene_(scene),
      tracer_(std::make_unique<Tracer>(scene, UnitLights(lights), def, lights.sky.has_value())),
      reflectors_(lights.reflectors),
      hasSun_(lights.sun.has_value()),
      hasSky_(lights.sky.has_value()) {}

IncidentTracer::~IncidentTracer() = default;

bool IncidentTracer::HasLocal() const { return tracer_->HasLocal(); }

void IncidentTracer::PrepareThread() { SetEmbreeFloatModes(); }

IncidentSample IncidentTracer::Trace(vec3 x, vec3 w, uint64_t key, uint32_t sample, uint64_t* rays) const {
  Rng rng(key, sample, kPassBake);
  Split direct, indirect;
  // pdfPrev 0: nothing competes with the hit at x (no light sampling in the air), so direct
  // emission and the sun's disc count in full; the first hit is surface vertex 1.
  tracer_->Li(x, w, 0.0f, 1, 1.0f, rng, &direct, &indirect, rays);
  IncidentSample s;
  s.sunIndirect = indirect.sun;
  s.localDirect = direct.local;
  s.areaDirect = direct.area;
  s.localIndirect = indirect.local + indirect.area + indirect.punctual;
  s.reflectorIndirect = indirect.reflector;
  for (int k = 0; k < 4; ++k) s.skyBasis[k] = direct.skyBasis[k] + indirect.skyBasis[k];
  return s;
}

int IncidentTracer::FirstHitSide(vec3 x, vec3 w) const {
  const EmbreeScene::Hit h = scene_.Intersect(x, w, 0.0f, std::numeric_limits<float>::infinity());
  if (!h.hit) return 0;
  return h.backFace ? 2 : 1;
}

void IncidentTracer::ReflectorDirectSh(vec3 x, float sh[12], uint64_t* rays) const {
  for (const ReflectorLight& r : reflectors_) {
    vec3 w;
    double dist;
    float inv;
    if (!ReflectorDirection(x, r, &w, &dist, &inv)) continue;
    ++*rays;
    if (!scene_.Unoccluded(x, w, 0.0f, float(dist * (1.0 - 1e-4)))) continue;
    const vec3 e = r.intensity * inv;
    for (int j = 0; j < 4; ++j)
      for (int c = 0; c < 3; ++c) sh[3 * j + c] += e[c] * ShBasis(j, w);
  }
}

float IncidentTracer::FirstHitDistance(vec3 x, vec3 w, float tMax) const {
  const EmbreeScene::Hit h = scene_.Intersect(x, w, 0.0f, tMax);
  return h.hit ? std::min(h.t, tMax) : tMax;
}

}  // namespace gloam
