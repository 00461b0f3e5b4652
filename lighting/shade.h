// The lit frame's shading pass: direct light and the compose of technique.md §1.3, in one pass
// over the G-buffer (Highway, bit for bit its scalar twin, for any thread count):
//
//   L_direct = f(v, l_sun) cos E_sun V_sun + Sum_i f(v, l_i) cos I_i W_i / r_i^2 V_i
//   L        = L_direct + (diffuse / pi) (1 - F0) Fd AO E_vol + (F0 A + B) AO L_vol(R) + L_emission
//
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

struct ShadeInputs {
  const GBuffer* gbuffer = nullptr;
  FrameContext frame;
  // The sun (LightSetup::sun), its visibility plane (null: unshadowed), the sky (background only:
  // its light reaches the surfaces through the GI volume).
  const Sun* sun = nullptr;
  const Plane<float>* sunVisibility = nullptr;
  const Sky* sky = nullptr;
  // Punctual lights and their shadow maps.
  std::vector<ShadeLight> lights;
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
};

struct ShadeStats {
  uint64_t shaded = 0;        // covered pixels
  uint64_t lightSamples = 0;  // (pixel, punctual light) pairs that reached the BSDF
};

void RenderShade(const ShadeInputs& in, ShadeStats* stats = nullptr, bool reference = false);

}  // namespace gloam
