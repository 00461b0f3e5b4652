// The lights of a scene, as every consumer reads them: the frame renderer (frame/), the GI bake
// (lighting/bake/) and the ray-traced references (reference/). One description, so a light means
// the same radiometric quantity everywhere.
//
// Conventions
// - World space (scene.h): right-handed, +Y up, metres. Colours are linear RGB in the scene's
//   radiance units (whatever the scene's emissive factors and sun are in; glTF's photometric
//   units are taken as they come, without a conversion to watts).
// - Sun: a disc of angular diameter `angularDiameterRadians` around `directionToSun`, of uniform
//   radiance `radiance`. A surface facing it, fully lit, receives E_sun = pi radiance sin^2(a)
//   with a half the diameter (SunIlluminance), the same as the path tracer's integral of the disc.
// - Sky: radiance by direction (Sky::Radiance); the sun's disc is not part of it.
// - Emissive surfaces: Material::emissive from the triangles' front side (both sides when the
//   material is double-sided); LightSetup::emission turns them all on or off. The small ones are
//   area lights (IsAreaLight below).
// - Punctual lights (glTF KHR_lights_punctual): `intensity` is the radiant intensity, colour x
//   the extension's intensity (candela in glTF, here the scene's radiance units times m^2); a
//   surface facing a point light at distance r receives
//     E = intensity / r^2 x RangeWindow(r)
//   and a spot light multiplies that by SpotFalloff(cos of the angle to its axis). Both windows
//   follow the extension's recommended formulas (PunctualAttenuation below). A spot light shines
//   along `direction` (its node's -Z axis); point lights shine everywhere.
// - Reflector lights (technique.md §2.3): bake-only point lights that stand in for bounce and
//   fill light. They light the GI volume's LocalIrr in full (direct and bounced) and nothing at
//   run time; the references count them in full in local_indirect.
// Thread safety: values only.
#pragma once
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/math.h"

namespace gloam {

struct Sun {
  vec3 directionToSun{0, 1, 0};  // world space, unit
  vec3 radiance{0.0f};           // linear RGB
  float angularDiameterRadians = 0.0093f;
};

// Illuminance of the whole disc on a surface facing it: pi L sin^2(half diameter), in double
// rounded once (exact for a disc of uniform radiance; the path tracer's NEE estimates the same).
inline vec3 SunIlluminance(const Sun& sun) {
  const double s = std::sin(0.5 * double(sun.angularDiameterRadians));
  return vec3(dvec3(sun.radiance) * (3.14159265358979323846 * s * s));
}

// Sky radiance, linear RGB: `zenith` straight up, `horizon` at the horizon, linear in the
// direction's y (the sine of its elevation) in between, `ground` for every direction below the
// horizon. Equal colours give a uniform sky. Low order on purpose: an upward-facing open point
// receives E = pi horizon + (2 pi / 3) (zenith - horizon) + ... exactly, which tests check, and
// an L1 SH projection of it is nearly exact. (Environment maps, such as San Miguel's
// cameras.json names, are not supported: such a scene has no sky unless one is given.)
struct Sky {
  vec3 zenith{0.0f}, horizon{0.0f}, ground{0.0f};
  vec3 Radiance(vec3 dirWorld) const { return dirWorld.y >= 0.0f ? horizon + (zenith - horizon) * dirWorld.y : ground; }
};

enum class PunctualType : uint8_t { Point, Spot };

struct PunctualLight {
  std::string name;  // the glTF light's (or node's) name, for messages
  PunctualType type = PunctualType::Point;
  vec3 position{0.0f};        // world space, m
  vec3 direction{0, 0, -1};   // spot: unit, the direction it shines along
  vec3 intensity{0.0f};       // colour x intensity (above)
  float range = 0;            // m; 0 = infinite (the extension's "undefined")
  float innerConeAngle = 0;   // spot, radians: 0 <= inner < outer <= pi / 2
  float outerConeAngle = 0.78539816f;
};

// The extension's recommended attenuation, shared by the frame's kernels (their scalar twins)
// and the references, in this operation order (float, no FMA):
//   RangeWindow(d2) = range > 0 ? clamp(1 - (d2 / range^2)^2, 0, 1) : 1     ((d/range)^4)
//   SpotFalloff(cd) = t * t, t = clamp(cd * scale + offset, 0, 1),
//     scale = 1 / max(0.001, cos(inner) - cos(outer)), offset = -cos(outer) * scale
// SpotConstants computes scale and offset once per light, in double rounded once.
struct SpotConstants {
  float scale = 0, offset = 1;  // point lights: t = 1 everywhere
};
inline SpotConstants MakeSpotConstants(const PunctualLight& l) {
  SpotConstants c;
  if (l.type != PunctualType::Spot) return c;
  const double ci = std::cos(double(l.innerConeAngle)), co = std::cos(double(l.outerConeAngle));
  const double scale = 1.0 / std::max(0.001, ci - co);
  c.scale = float(scale);
  c.offset = float(-co * scale);
  return c;
}
inline float RangeWindow(float dist2, float invRange2) {
  if (!(invRange2 > 0.0f)) return 1.0f;
  const float q = dist2 * invRange2;
  return std::clamp(1.0f - q * q, 0.0f, 1.0f);
}
inline float SpotFalloff(float cosToAxis, const SpotConstants& c) {
  const float t = std::clamp(cosToAxis * c.scale + c.offset, 0.0f, 1.0f);
  return t * t;
}
// 1 / range^2 (0 for an infinite range).
inline float InvRange2(const PunctualLight& l) { return l.range > 0 ? float(1.0 / (double(l.range) * l.range)) : 0.0f; }

// A bake-only point light: `intensity` is its radiant intensity, linear RGB in the radiance
// units of the scene's lights times m^2 (a surface facing it at distance r receives intensity /
// r^2). The same in every direction.
struct ReflectorLight {
  vec3 position{0.0f};  // world space, m
  vec3 intensity{0.0f};
};

struct Scene;

// Area lights: the emissive instances the frame lights analytically (their direct light, with a
// shadow map), small enough to integrate per pixel: at most kMaxAreaLightTriangles triangles, an
// emissive material that is not alpha-tested by a texture (where it exists is known at hits
// only) and not cut out everywhere. Every other emitter (a lamp shade of many triangles, a
// glowing sign) lights the frame through the GI volume alone, direct light included
// (BakeSettings::emissiveDirect). All three consumers decide with IsAreaLight.
constexpr uint32_t kMaxAreaLightTriangles = 16;
struct AreaLight {
  uint32_t instance = 0;
  // World space, 3 vertices a triangle in the mesh's order; the front (emitting) side is the one
  // cross(v1 - v0, v2 - v0) points to, as the path tracer's light sampling takes it.
  std::vector<vec3> triangles;
  vec3 radiance{0.0f};          // Material::emissive
  bool twoSided = false;        // the material is double-sided: both sides emit
  vec3 centroid{0.0f};          // area-weighted, world space
  vec3 normal{0, 1, 0};         // area-weighted front normal, unit
  float area = 0;               // m^2
};
bool IsAreaLight(const Scene& scene, uint32_t instance);
// The scene's area lights, in instance order.
std::vector<AreaLight> FindAreaLights(const Scene& scene);

// Every light a frame, a bake or a reference is lit by.
struct LightSetup {
  std::optional<Sun> sun;
  std::optional<Sky> sky;
  bool emission = true;                    // emissive surfaces light the scene
  // The emitters IsAreaLight picks are the frame's direct lights (analytic, shadow-mapped): the
  // bake leaves their direct light out of the volume, the references count it as the frame's
  // direct light. false: every emitter's light goes through the volume.
  bool areaLights = true;
  std::vector<PunctualLight> punctual;     // the scene's KHR_lights_punctual lights
  std::vector<ReflectorLight> reflectors;  // bake-only lights (above); none in a scene file
  // The scene's own sun, sky, emission and punctual lights.
  static LightSetup FromScene(const Scene& scene);
};

// "" when the light is valid, else what is wrong: a finite position (within 1e7 m), a unit
// direction, a finite intensity >= 0, a range >= 0, 0 <= inner < outer <= pi / 2.
std::string ValidatePunctualLight(const PunctualLight& light);

}  // namespace gloam
