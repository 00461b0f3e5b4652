// Shadow maps: the sun's cascades fitted to the view frustum, the local lights' perspective maps,
// and the filtered lookups the lighting passes make into them (technique.md §1.2 pass 1, "direct
// diffuse + specular light (sun shadowed, local lights)").
//
// Conventions
// - A shadow map is a square depth image of Gloam's own rasterizer (raster/raster.h DepthTarget:
//   reversed Z, larger = nearer the light, 0 = nothing drawn), drawn with both sides of every
//   triangle (a shadow ray is stopped by either side, as the references' are) and alpha-tested
//   cut-outs. Maps of one kind live in one atlas plane, `res` texels wide, map m in rows
//   [m res, (m + 1) res), so a lookup is one gather per texel for any map.
// - ShadowMapView::clipFromWorld takes a world point to the map's clip space; ndc = h.xyz / h.w
//   (h.w = 1 for the sun's orthographic cascades), texel coordinates fx = ndcX (res / 2) +
//   (res / 2 - 0.5), fy = ndcY (-res / 2) + (res / 2 - 0.5) (texel centres at integers, row 0 at
//   ndc y = +1, as the rasterizer's pixels).
// - The sun's cascades (FitSunCascades): view depth [zNear, zFar] is split by the practical
//   scheme (splitLambda x logarithmic + (1 - splitLambda) x uniform); each slice's bounding
//   sphere sets a square orthographic box of side 2 r (r depends only on the split depths, the
//   field of view and the aspect, so it is the same in every frame), whose centre is snapped to
//   the texel grid in the light's frame: a camera that moves or turns moves every texel by whole
//   texels, so edges do not shimmer. The box spans the scene's bounds along the sun, so every
//   caster between the sun and a receiver is drawn; instances outside it are culled
//   (rasterizer), per cascade. zFar = min(maxDistance, the scene bounds' diagonal plus the
//   camera's distance to them, rounded up to a power of 2^(1/4)): the same while the camera moves
//   in the scene; beyond it the sun is unshadowed. A cascade whose depth range holds no visible pixel is not
//   drawn (the lookup never picks it).
// - Lookup (SunVisibility, ShadowLookupScalar), in the map's texels, for a receiver p with unit
//   normal n and unit direction to the light l (nl = n.l):
//     1. Cascade: the first whose texel coordinates of p lie inside [kGuard, res - 1 - kGuard]
//        (the filter fits); none: visibility 1.
//     2. Bias policy (t = the texel's world size at p: ShadowMapView::texelScale x h.w):
//        normal offset: p' = p + n (o t sqrt(1 - nl^2)) with o = the filter's reach, (taps + 1)
//        / 2 x sqrt(2) texels (its farthest texel centre, diagonally), plus a margin
//        (ShadowSettings::normalOffset, 0.5 texels). Lifting p' off its plane by o t sin(theta)
//        clears the plane's own depth at every texel of the filter: the plane's depth changes by
//        t tan(theta) per texel, and the lift is worth o t tan(theta) of depth towards the light.
//        So there is no acne at grazing angles and no slope-scaled bias to blow up there. Then a
//        constant depth bias of constantBias texels towards the light (in depth units: t
//        depthPerMetre, or depth / h.w x t for perspective maps). Both are in texels of the map,
//        so they shrink with the cascade's texels: a 0.2 m wall stays solid, a box on a floor
//        does not leak.
//     3. Filter: n x n bilinear comparisons one texel apart (n = ShadowFilter::taps, 1 by
//        default), i.e. (n + 1)^2 texel comparisons from u = fx - (n - 1) / 2 with separable
//        weights (1 - a, 1, ..., 1, a) (a the fraction of u, likewise in y), / n^2. A texel
//        occludes when stored > dR + bias. Each row summed in order from 0, then the rows.
//     4. Penumbra (the sun, and area lights' perspective maps), where cheap: the filter's
//        occluders give the mean blocker depth; the penumbra's width in texels is (dR - blocker)
//        / depthPerMetre x tan(diameter) / t for the sun, (blocker - dR) x D / (zNear
//        texelScale) for a light of diameter D at a perspective map's eye (its depth is zNear /
//        distance, so D (1/d_blocker - 1/d_receiver) / texelScale). Perspective maps, whose
//        penumbrae are wide, also search: a receiver with no occluder in the first filter tests
//        the texels nearest the widest filter's 4 corner taps (biased for that reach), and their
//        occluders give the blocker depth, so the lit half of a penumbra is soft too. Where
//        it exceeds WidePenumbraTexels(taps) (one vector's lanes test it), a second filter of 4 x 4
//        bilinear taps spread over that width (capped at maxPenumbraTexels) replaces the first,
//        with a slope bias of its extra reach ((w / 2 + 1) sqrt(2) - o texels) x min(tan(theta),
//        4), unless the receiver is deep in the umbra (every texel of the first filter and the
//        texels nearest the wide filter's 4 corner taps occlude). Elsewhere (most pixels: lit,
//        fully shadowed, or near their blocker) the first filter is all. For the sun the wide
//        filter softens the umbra's side of an edge (by symmetry the fraction there is right);
//        the lit side keeps the first filter's. A caster thinner than the search's taps are
//        apart (maxPenumbraTexels) can hide from it: its lit side stays hard.
//   Texel coordinates are clamped to the map. All float, no FMA: the Highway kernel
//   (shadow_kernels.cc) gives these bits on every target.
// Thread safety: FitSunCascades and the lookups are pure; RenderSunVisibility uses oneTBB and
// writes only its output plane.
#pragma once
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/gbuffer.h"
#include "core/math.h"
#include "core/plane.h"
#include "scene/lights.h"

namespace gloam {

constexpr int kMaxSunCascades = 8;
constexpr int kShadowGuard = 3;            // texels a lookup keeps from a map's edge to pick it
// The penumbra width (texels) above which the wide filter replaces the first: twice the first
// filter's (taps + 1) texels, where it starts to show.
constexpr float WidePenumbraTexels(int taps) { return 2.0f * float(taps + 1); }

struct ShadowSettings {
  int cascades = 4;            // 1..8
  // Measured on the room at 1280x720 (README, "Shadows"): 1024 texels and 1 tap a side give
  // 0.1 % of the pixels wrong by more than 0.5 for about 5 ms; wider filters blur the sun's
  // narrow penumbra and measure worse.
  int resolution = 1024;       // texels a side of every cascade, a multiple of 16, 64..8192
  double maxDistance = 200.0;  // metres of view depth the cascades cover at most
  double splitLambda = 0.8;    // 0 uniform .. 1 logarithmic splits
  int pcfTaps = 1;             // bilinear taps a side of the filter, 1..3 (above)
  float normalOffset = 0.5f;   // texels beyond the filter's reach (above)
  float constantBias = 1.0f;   // texels
  bool penumbra = true;        // widen the filter by the sun's angular diameter (above)
  float maxPenumbraTexels = 16.0f;
  // Area lights' penumbrae are wide (a light of 0.1 m at 0.5 m from a box's edge): their filter
  // spreads up to this many texels of their cube faces (the Cornell box's soft shadows need
  // about 40 at 512 texels; wider filters band, 4 x 4 taps).
  float areaMaxPenumbraTexels = 32.0f;
  // Local lights: the brightest `localShadows` (ranked by intensity / max(1 m, distance to the
  // camera)^2) get maps of localResolution texels: a spot light of outer cone <= 60 degrees one
  // perspective map, a point light (or a wider spot) six cube faces.
  int localShadows = 4;        // 0..16
  int localResolution = 512;   // a multiple of 16, 64..4096
  // "" when valid, else what is wrong (names the setting).
  std::string Validate() const;
};

struct ShadowMapView {
  float clipFromWorld[16] = {};  // column-major
  float texelScale = 0;          // world size of a texel at h.w = 1 (orthographic: the texel's size)
  float depthPerMetre = 0;       // orthographic: depth units per metre towards the light; 0: perspective
  float zNear = 0;               // perspective: the near plane, metres (depth = zNear / distance)
  bool orthographic = true;
  // Orthographic only, for the rasterizer and for culling: the same matrix in double.
  dmat4 clipFromWorldD{1.0};
};

// The sun's cascades of one frame.
struct SunCascades {
  int count = 0;             // 0: no shadow (the sun is unshadowed everywhere)
  int resolution = 0;
  double splits[kMaxSunCascades + 1] = {};  // view depth (metres) where each cascade starts; splits[count] = zFar
  ShadowMapView views[kMaxSunCascades];
  float radius[kMaxSunCascades] = {};       // bounding-sphere radius, metres
};

// Fits the cascades of `view` (perspective or orthographic cameras; a Matrix camera gets one
// cascade over the whole scene) for a sun in unit direction `toSun`, over world bounds `scene`.
SunCascades FitSunCascades(const FrameContext& view, const Bounds3& scene, vec3 toSun, const ShadowSettings& settings);

// The shadow maps of a punctual light: a spot light whose outer cone is at most 60 degrees gets
// one perspective map along its axis, any other light six cube faces (+x, -x, +y, -y, +z, -z,
// shade_detail::CubeFace's order), each widened so that its cone (or 90 degree face) plus the
// filter's reach lands inside the guard band. Perspective, reversed Z, infinite far plane, near
// plane `zNear` metres. Returns the map count (1 or 6); views[k] for the lookups, frames[k] for
// the rasterizer. extraTexels widens the band further (the reach of an area light's penumbra
// filter, so that it reads the face it picked, not texels clamped at its edge).
constexpr double kMaxSingleMapSpotAngle = 3.14159265358979323846 / 3.0;
int LocalShadowViews(const PunctualLight& light, int res, double zNear, ShadowMapView views[6], FrameContext frames[6],
                     int extraTexels = 0);

// The atlas the lookups read: `maps` square maps of `res` texels, map m at rows [m res, ...).
struct ShadowAtlasView {
  const float* depth = nullptr;
  int stride = 0;  // floats per row
  int res = 0;
  int maps = 0;
};

// The wide filter of perspective maps (area lights): its 4 x 4 grid turned by atan(1/4), so
// that the taps' 16 x (and y) coordinates are evenly spaced and a straight edge along a map axis
// crosses them one at a time (16 steps across the penumbra, not 4). Offsets in units of the
// spacing, which is w / (3 (cos + sin)): the taps span w along each axis.
constexpr float kRotatedTapX[16] = {-1.09141031f, -0.121267813f, 0.848874688f, 1.81901719f, -1.33394594f, -0.363803438f,
                                    0.606339063f, 1.57648156f,   -1.57648156f, -0.606339063f, 0.363803438f, 1.33394594f,
                                    -1.81901719f, -0.848874688f, 0.121267813f, 1.09141031f};
constexpr float kRotatedTapY[16] = {-1.81901719f, -1.57648156f, -1.33394594f, -1.09141031f, -0.848874688f, -0.606339063f,
                                    -0.363803438f, -0.121267813f, 0.121267813f, 0.363803438f, 0.606339063f, 0.848874688f,
                                    1.09141031f,   1.33394594f,   1.57648156f,   1.81901719f};
constexpr float kRotatedTapSpacing = 0.274873708f;

// The filter's parameters of one lookup (above).
constexpr float kTapNorm[4] = {0.0f, 1.0f, 0.25f, 1.0f / 9.0f};  // 1 / taps^2
struct ShadowFilter {
  int taps = 1;  // bilinear taps a side, 1..3: (taps + 1)^2 texels
  float normalOffset = 1.92f;  // texels, all of it (MakeShadowFilter: reach + margin)
  float constantBias = 1.0f;
  bool penumbra = false;
  float tanDiameter = 0;  // tan of the light's angular diameter (sun), for the penumbra width
  float lightDiameter = 0;  // perspective maps (area lights): the light's diameter, metres
  float maxPenumbraTexels = 16.0f;
};

// The lookup's filter for these settings (the normal offset = the filter's reach + the margin).
ShadowFilter MakeShadowFilter(const ShadowSettings& settings, bool penumbra, float tanDiameter);

// Visibility of a light through map `map` of `atlas` for receiver p (unit normal n, unit
// direction to the light l), steps 2-4 above. `info` (when given) says whether p's texel
// coordinates fit the map's guard band (step 1) and whether the penumbra filter was widened.
struct ShadowLookupInfo {
  bool inside = false, wide = false;
};
float ShadowLookupScalar(const ShadowAtlasView& atlas, int map, const ShadowMapView& view, const ShadowFilter& filter,
                         vec3 p, vec3 n, vec3 l, ShadowLookupInfo* info = nullptr);

// The texels of each cascade the lookups of this frame's pixels read around: per cascade, the
// bounding box of floor(fx), floor(fy) over the covered pixels facing the sun that pick it
// (step 1 above; empty when none do, x0 > x1). A lookup reads within
// ShadowLookupReach(filter) texels of it, so a cascade needs rendering only there (the
// rasterizer's scissor) and not at all when no pixel picks it. Same bits scalar and SIMD (the
// lookup's own selection).
struct TexelRect {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -(1 << 30), y1 = -(1 << 30);
  bool Empty() const { return x0 > x1 || y0 > y1; }
};
void SunReceiverBounds(const GBuffer& gbuffer, const FrameContext& frame, const SunCascades& cascades, vec3 toSun,
                       TexelRect out[kMaxSunCascades], bool reference = false);
// How far from its receiver's texel a lookup reads, in texels: the normal offset, the filter's
// reach, the wide penumbra filter's half width and its corner taps, and 2 to spare.
int ShadowLookupReach(const ShadowFilter& filter);

// The sun's visibility at every covered pixel (0 elsewhere and where n.l <= 0: a surface facing
// away gets no sun whatever the map says), through the cascades drawn into `atlas`.
// reference = true runs ShadowLookupScalar per pixel (the Highway kernel's twin, same bits).
struct SunShadowPassStats {
  uint64_t lookups = 0;  // pixels that needed one (covered, facing the sun)
  uint64_t wide = 0;     // of them, those the penumbra filter widened
};
void RenderSunVisibility(const GBuffer& gbuffer, const FrameContext& frame, const SunCascades& cascades,
                         const ShadowAtlasView& atlas, const ShadowFilter& filter, vec3 toSun, Plane<float>* out,
                         SunShadowPassStats* stats = nullptr, bool reference = false);

}  // namespace gloam
