// Path-traced references (Embree): irradiance split into the components Gloam's GI volume stores,
// glossy reflection over the GGX lobe, and the full frame. Same triangles, instances, materials,
// alpha cut-outs and camera rays as the AO reference (reference.h); random numbers hashed from
// (pixel, sample, pass, dimension), so the output is identical for any thread count.
//
// Light transport
// - Lights (scene/lights.h, LightSetup): the sun (a disc of Sun::angularDiameterRadians around
//   directionToSun, radiance Sun::radiance), the sky (Sky::Radiance for every escaping direction,
//   the sun's disc included), emissive surfaces ("local lights": Material::emissive, from the
//   front side, from both sides when double-sided) and punctual lights (KHR_lights_punctual point
//   and spot lights, also local light: local_direct seen from the shading point, local_indirect
//   after a bounce; delta lights, light-sampled at every vertex with the extension's range and
//   cone windows). Emissive materials whose constant alpha is cut out do not exist, as in the
//   rasterizer; emissive cut-out textures are found by hits only (not light-sampled).
// - Reflector lights (technique.md §2.3): bake-only point lights (LightSetup::reflectors) that
//   stand in for bounce and fill light. They light the GI bake's LocalIrr in full (direct and
//   bounced) and nothing at run time, so the references count them in full in local_indirect,
//   the layer LocalIrr is compared with. Delta lights: light-sampled at every vertex, never hit.
// - Estimator: at every vertex, next-event estimation of the sun and of the emissive triangles
//   (chosen by power, uniform on the triangle) and one BSDF sample, combined with the power
//   heuristic; the sky is met by BSDF samples only. Russian roulette after
//   PathDefinition::rouletteAfter bounces (unbiased). Bias: only the bounce cap, which drops light
//   that needs more than maxBounces surface vertices between the shading point and the light.
// - Materials: reference/bsdf.h (glTF metallic-roughness; or Lambert, for the furnace tests).
//
// Definitions of the outputs (per pixel of the camera view, at the surface the G-buffer shows;
// p its point, n its shading normal turned to the camera, v the direction to the camera):
// - Irradiance E(p, n) = Integral over the hemisphere of n of L_in(w) (n . w) dw, split by path
//   ownership as technique.md section 2.3 assigns it: sun_direct (the sun seen from p), sun_indirect
//   (sun light after >= 1 bounce), sky (direct and bounced), local_direct, local_indirect (with
//   the reflector lights' direct and bounced light). Only the components of lights the setup
//   has are written; "irradiance" is their sum. "frame_direct" is what the lit frame computes
//   as direct light (sun_direct, the punctual lights and the area lights seen from p;
//   scene/lights.h), "frame_indirect" the rest (what AO x the GI volume stands for there).
// - Reflection: R(p, v) = Integral L_in(w) f1(v, w) (n . w) dw / Integral f1(v, w) (n . w) dw with
//   f1 the GGX specular BRDF with F = 1 at the pixel's roughness: the lobe-weighted mean of the
//   incident radiance, which the composite multiplies by the split-sum DFG term (technique.md 1.3).
//   "specular" is the reflected radiance itself, with the Schlick Fresnel of the pixel's F0.
// - Full: the outgoing radiance towards the camera, L_e + Integral L_in f (n . w) dw; where the
//   camera ray escapes, the sky (and the sun's disc).
// Each layer carries a per-pixel standard error (for R: the delta-method error of the ratio).
//
// Thread safety: a PathTracer is immutable after construction; any number of threads may use it.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "reference/reference.h"

namespace gloam {

struct PathDefinition {
  int maxBounces = 16;    // surface vertices allowed between the shading point and the light
  int rouletteAfter = 3;  // bounces before Russian roulette starts
  bool lambert = false;   // every material a Lambertian of its base colour (furnace tests)
};

struct RgbLayer {
  std::string name;
  Plane<float> value[3], stderr[3];  // R, G, B
};

struct PathReference {
  int width = 0, height = 0, spp = 0;
  std::vector<RgbLayer> layers;
  Plane<uint8_t> coverage;
  uint64_t rays = 0;  // every ray traced (camera, bounce and shadow rays)
  const RgbLayer* Find(const std::string& name) const;
};

enum class PathPass { Irradiance, Reflection, Full };

// One reference image of the camera view. `progress` as for RenderAoReference.
void RenderPathReference(const EmbreeScene& scene, const FrameContext& frame, const LightSetup& lights,
                         const PathDefinition& def, PathPass pass, int spp, PathReference* out,
                         const std::function<void(double)>& progress = {});

// Irradiance components at one point (p, with geometric normal ng and shading normal n, both unit
// and on the same side), from `spp` samples hashed from (pointKey, sample): for tests, and for
// the GI bake's receivers.
struct IrradianceComponents {
  vec3 sunDirect{0.0f}, sunIndirect{0.0f}, sky{0.0f}, localDirect{0.0f};
  vec3 localIndirect{0.0f};  // with the reflector lights in full
  vec3 Total() const { return sunDirect + sunIndirect + sky + localDirect + localIndirect; }
};
IrradianceComponents EstimateIrradiance(const EmbreeScene& scene, const LightSetup& lights, const PathDefinition& def,
                                        vec3 p, vec3 ng, vec3 n, int spp, uint64_t pointKey);

}  // namespace gloam
