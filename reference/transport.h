// Incident radiance at points in the air, for the GI bake (technique.md §2.3): what arrives at a
// data point x from a direction w, split by the owner of each path as §2.3's table assigns it,
// so the runtime can add each light's part with its current colour:
// - sunIndirect: sunlight after >= 1 bounce (the sun seen directly from x is the runtime's
//   shadow-mapped direct light), for a white sun of unit illuminance: sun radiance x the disc's
//   solid angle = 1. The runtime multiplies by the sun's illuminance, RGB.
// - localDirect / localIndirect: emission of the scene's emissive surfaces ("local lights") seen
//   directly from x / after >= 1 bounce (indirect: the area lights' and the punctual lights'
//   bounce too); areaDirect: the area lights (scene/lights.h) seen directly, the frame's own.
// - reflectorIndirect: the reflector lights' light after >= 1 bounce (their direct light at x is
//   a delta per light, which direction sampling cannot find: ReflectorDirectSh adds it).
// - skyBasis[k]: the radiance the sky brings, directly and bounced, when the sky's radiance is
//   the real SH basis function Y_k (k: Y00, Y1-1 (y), Y10 (z), Y11 (x)); by linearity a sky with
//   SH coefficients s_k brings sum_k s_k skyBasis[k].
// The path tracer is the references' (pathtrace.h: next-event estimation of the sun and the
// emitters at every surface vertex, MIS, Russian roulette, the glTF BSDF); x itself is a point in
// the air, so nothing is light-sampled there. Random numbers are hashed from (key, sample).
// Thread safety: immutable after construction; call PrepareThread() once on every thread that
// traces (Embree's float modes).
#pragma once
#include <cstdint>
#include <memory>

#include "reference/pathtrace.h"

namespace gloam {
namespace refdetail {
class Tracer;
}

struct IncidentSample {
  vec3 sunIndirect{0.0f}, localDirect{0.0f}, areaDirect{0.0f}, localIndirect{0.0f}, reflectorIndirect{0.0f};
  vec3 skyBasis[4] = {vec3(0.0f), vec3(0.0f), vec3(0.0f), vec3(0.0f)};
};

class IncidentTracer {
 public:
  // `lights` gives the sun's direction and disc (its radiance is ignored: unit illuminance),
  // whether emissive surfaces light the scene, and whether there is a sky (its radiance is
  // ignored: the basis functions).
  IncidentTracer(const EmbreeScene& scene, const LightSetup& lights, const PathDefinition& def);
  ~IncidentTracer();
  bool HasSun() const { return hasSun_; }
  bool HasSky() const { return hasSky_; }
  bool HasLocal() const;
  static void PrepareThread();

  // One path sample from x along unit direction w.
  IncidentSample Trace(vec3 x, vec3 w, uint64_t key, uint32_t sample, uint64_t* rays) const;
  // The first surface along w from x: 0 none, 1 its front, 2 its back (the inside-geometry
  // test: a point inside a closed object sees back faces).
  int FirstHitSide(vec3 x, vec3 w) const;
  // The distance to the first surface along unit w from x, or tMax when there is none before it.
  float FirstHitDistance(vec3 x, vec3 w, float tMax) const;
  // The L1 SH projection of the reflector lights' direct radiance at x (sh[3 j + channel], j in
  // GiShBasis's order): each light x can see adds intensity / r^2 Y_j(w) (the projection of a
  // delta from direction w), exactly; one shadow ray a light.
  void ReflectorDirectSh(vec3 x, float sh[12], uint64_t* rays) const;

 private:
  const EmbreeScene& scene_;
  std::unique_ptr<refdetail::Tracer> tracer_;
  std::vector<ReflectorLight> reflectors_;
  bool hasSun_ = false, hasSky_ = false;
};

// The real SH basis functions of bands 0 and 1 in IncidentSample's order.
float GiShBasis(int k, vec3 w);

}  // namespace gloam
