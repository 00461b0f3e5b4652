// The lit frame's shading pass: direct light and the compose of technique.md §1.3, in one pass
// over the G-buffer (Highway, bit for bit its scalar twin, for any thread count):
//
//   L_direct = f(v, l_sun) cos E_sun V_sun + Sum_i f(v, l_i) cos I_i W_i / r_i^2 V_i
//   L        = L_direct + (diffuse / pi) (1 - F0) Fd AO E_vol + (F0 A + B) AO L_vol(R) + L_emission
//
// - Area lights (ShadeAreaLight below) add their analytic diffuse and representative-point
//   specular light to L_direct.
// - f: core/bsdf.h's glTF metallic-roughness BSDF (the references' own), evaluated per light;
//   for the sun, alpha^2 + tan^2(its angular radius), so a mirror's highlight spreads over the
//   disc instead of a point. E_sun = SunIlluminance (scene/lights.h); V_sun the cascades'
//   visibility (shadow.h, its own pass, a plane here). Punctual lights: I their intensity, W
//   their range and cone windows (scene/lights.h), V their shadow map's lookup (shadow-inl.h) for
//   those that have one.
// - Indirect diffuse: E_vol the GI volume's irradiance, times the split-sum diffuse weight (1 -
//   F0) Fd(nv) (lighting/dfg.h) and AO. Indirect specular: L_vol(R) the volume's radiance towards
//   the reflection direction (gi_pass.h), times the split-sum specular term and AO, until the
//   probes and SSR replace it (their slot).
// - v = normalize(p_near - p), p_near the pixel's point on the near plane (perspective and
//   orthographic cameras alike); nv = max(n.v, 1e-4). Vectors are normalised as s (1 / sqrt(max(
//   s.s, 1e-20))).
// - Uncovered pixels show the sky (Sky::Radiance of the pixel's ray) and the sun's disc, as the
//   path-traced frame does; no lighting runs there.
// - Operation order per channel: direct = L_sun + L_local (lights in order from 0), L = (((direct
//   + indirect diffuse) + indirect specular) + emission).
// Thread safety: RenderShade uses oneTBB; it writes only the output planes.
#pragma once
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/gbuffer.h"
#include "core/plane.h"
#include "lighting/dfg.h"
#include "lighting/shadow.h"
#include "scene/lights.h"

namespace gloam {

// A punctual light as the pass reads it.
struct ShadeLight {
  float position[3] = {}, direction[3] = {}, intensity[3] = {};
  float invRange2 = 0;
  SpotConstants spot;
  bool isSpot = false;
  int firstMap = -1;  // its first map in the local shadow atlas; -1: unshadowed
  int maps = 0;       // 1 (a spot's perspective map) or 6 (cube faces +x, -x, +y, -y, +z, -z)
};
ShadeLight MakeShadeLight(const PunctualLight& light);

// An area light (scene/lights.h) as the pass reads it. Its diffuse light is exact for the
// polygon, unshadowed, times its shadow map's visibility from a point just in front of it:
//   E(p, n) = L / 2 |Sum_k acos(u_k . u_k+1) n . normalize(u_k x u_k+1)|
// per triangle (Lambert's formula over the triangle clipped to p's upper hemisphere, u_k its
// vertices seen from p, unit), summed over the triangles whose front faces p (or both sides of a
// two-sided light), then the split-sum diffuse weight (1 - F0) Fd(nv) diffuse / pi, as the
// volume's light takes it. Its specular light: a representative point at the light's centroid,
// of intensity L A_proj (A_proj: the facing triangles' area projected along the direction to
// it) and the lobe widened to alpha^2 + A_proj / (pi r^2) (so the lobe's area in the light's
// direction covers the light's solid angle). Its shadow maps (6 cube faces) are drawn without
// the light's own instance.
// Clipping, in this order: per edge (a, b) of the triangle (q = vertex - p, d = n . q), slot 2k
// = a, kept when d_a >= 0; slot 2k + 1 = a + (b - a) (d_a / (d_a - d_b)), kept when the edge
// crosses the plane; a dropped slot takes the last kept slot before it (cyclically), and edge
// (k, k + 1) adds its term only when slot k + 1 was kept; the angles are UnitAngle's
// (simd/math_scalar.h). Far from a triangle (r^2 > kAreaFarField A at its centroid) the
// formula's terms cancel to float's rounding (its sum falls as A / r^2, each term as sqrt(A) /
// r), so there the triangle is a point: E = A cos_p cos_l / r^2, whose error is of order A / r^2
// (1e-3 at the switch; the formula's own, measured: 1e-4 below it). shade.cc's AreaIrradiance
// has the arithmetic; the kernel repeats it.
constexpr float kAreaFarField = 1024.0f;
struct ShadeAreaLight {
  std::vector<float> triangles;  // 9 floats a triangle, world space
  std::vector<float> normals;    // 3 floats a triangle: cross(v1 - v0, v2 - v0), its front
  std::vector<float> unitNormals, centroids;  // 3 floats a triangle
  std::vector<float> areas;                   // a float a triangle, m^2
  float radiance[3] = {};
  bool twoSided = false;
  float centroid[3] = {}, normal[3] = {}, area = 0;
  float shadowOffset = 0;  // its shadow maps look from centroid + normal shadowOffset
  int firstMap = -1;       // its 6 cube faces in the local shadow atlas; -1: unshadowed
  ShadowFilter filter;     // its lookups' (penumbra by its diameter, lighting/shadow.h)
};
ShadeAreaLight MakeShadeAreaLight(const AreaLight& light);
// E / L at p (unit normal n) of the light's triangles, unshadowed (above).
float AreaIrradiance(const ShadeAreaLight& light, vec3 p, vec3 n);
// How far in front of the light its shadow maps look from (ShadeAreaLight::shadowOffset).
float AreaShadowOffset(const AreaLight& light);

struct ShadeInputs {
  const GBuffer* gbuffer = nullptr;
  FrameContext frame;
  // The sun (LightSetup::sun), its visibility plane (null: unshadowed), the sky (background only:
  // its light reaches the surfaces through the GI volume).
  const Sun* sun = nullptr;
  const Plane<float>* sunVisibility = nullptr;
  const Sky* sky = nullptr;
  // Punctual lights, area lights and their shadow maps.
  std::vector<ShadeLight> lights;
  std::vector<ShadeAreaLight> areaLights;
  ShadowAtlasView localAtlas;
  const ShadowMapView* localViews = nullptr;
  ShadowFilter localFilter;
  // Indirect light (null: none): AO, the volume's irradiance and its radiance towards R.
  const Plane<float>* ao = nullptr;
  const Plane<float>* gi[3] = {};
  const Plane<float>* giSpecular[3] = {};
  // Emitted radiance per material (Material::emissive), 3 floats each; empty: no emission.
  std::vector<float> emission;
  // Outputs, allocated to the G-buffer's size when they differ: the final radiance, and with
  // `components` the parts: direct (radiance), sun_direct and local_direct (irradiance, the
  // references' layers), indirect_diffuse, indirect_specular, emission (radiance).
  Plane<float>* out[3] = {};
  bool components = false;
  Plane<float>* direct[3] = {};
  Plane<float>* sunDirect[3] = {};
  Plane<float>* localDirect[3] = {};
  Plane<float>* indirectDiffuse[3] = {};
  Plane<float>* indirectSpecular[3] = {};
  Plane<float>* emitted[3] = {};
  // For the screen-space diffuse (screenspace/lsao.h ResolveDiffuse), when set: the lit diffuse
  // radiance a neighbour sees, diffuse / pi (E_sun + E_local + AO E_vol), one 32-bit RGBE word a
  // pixel (the resolve gathers it: one read a colour) (Lambert: irradiance
  // from the direct lights, their shadows included, and the volume's light with AO), and the
  // weight the compose gives an irradiance, (diffuse / pi) (1 - F0) Fd(nv), so that the frame
  // adds E_ss as it adds AO E_vol. 0 where no geometry is.
  Plane<uint32_t>* litDiffuse = nullptr;  // packed RGBE (simd/math_scalar.h EncodeRgbe)
  Plane<float>* diffuseWeight[3] = {};
};

struct ShadeStats {
  uint64_t shaded = 0;        // covered pixels
  uint64_t lightSamples = 0;  // (pixel, punctual light) pairs that reached the BSDF
};

void RenderShade(const ShadeInputs& in, ShadeStats* stats = nullptr, bool reference = false);

}  // namespace gloam
