// Relighting of the GI payload (technique.md §2.3 "Runtime"): per resident cell and per frame (or
// whenever the lighting changes), every data point's payload collapses into its current L1
// radiance SH, RGB:
//
//   L = LocalIrr + SunTransport(t) * I_sun_rgb + T_sky * skySh
//
// Conventions
// - Relit planes: 12 float planes, plane p = 3 coef + channel (coef: L1 SH 0..3 in the order
//   Y00, Y1-1 (y), Y10 (z), Y11 (x); channel R, G, B), the same order as LocalIrr. Plane p of a
//   cell starts at out + p * planeStride (the file's planeStride, a multiple of 64), so with a
//   64-byte-aligned `out` every plane is 64-byte aligned; the padding elements [numData,
//   planeStride) come out as whatever the zero padding of the file gives (0).
// - skySh: the sky's radiance projected to L1 SH, RGB, index 3 coef + channel (ProjectSkyToSh).
// - Sun keyframes (K_tod, keyframe times t_0 < ... < t_{K-1} from the file): t <= t_0 (or NaN)
//   takes keyframe 0, t >= t_{K-1} the last one, otherwise the segment t_j <= t < t_{j+1} with
//   a = (t - t_j) / (t_{j+1} - t_j), weights w0 = 1 - a, w1 = a. A single keyframe (K_tod = 1,
//   a clamped time, or a = 0) uses T_j alone, without the interpolation.
// - Operation order, per data point, channel ch, coefficient r (float, no FMA):
//     local = LocalIrr[3 r + ch]
//     sun   = (T_j * w0 + T_{j+1} * w1) * I[ch]      (single keyframe: T_j * I[ch])
//     sky   = ((S[r,0] s[0] + S[r,1] s[1]) + S[r,2] s[2]) + S[r,3] s[3],
//             S[r,c] = SkyTransport[3 (4 r + c) + ch], s[c] = skySh[3 c + ch]
//     L     = (local + sun) + sky
//   An absent component is left out of the sums (it costs nothing); with none, L = 0.
// - RelightCell (Highway, every target) gives the same bits as RelightCellScalar.
// Thread safety: pure functions of their inputs; different cells may be relit concurrently.
#pragma once
#include <cstdint>

#include "lighting/gi_file.h"

namespace gloam {

// The lighting a frame's GI uses.
struct GiLighting {
  float time = 0;               // time of day, in the units of the files' sunTimes
  vec3 sunIlluminance{0.0f};    // I_sun, RGB
  float skySh[12] = {};         // sky radiance, L1 SH x RGB, index 3 coef + channel
};

// The keyframes and weights relighting uses for `cell` at `time` (rules above). single: use k0.
struct GiSunKeys {
  int k0 = 0, k1 = 0;
  float w0 = 1, w1 = 0;
  bool single = true;
};
GiSunKeys SunKeyframes(const CellView& cell, float time);

// The binary16 planes relighting reads: plane 0 of each present component (nullptr if absent),
// the two sun keyframes' plane 0, and the keys.
struct GiRelightSources {
  const uint16_t *local = nullptr, *sun0 = nullptr, *sun1 = nullptr, *sky = nullptr;
  GiSunKeys keys;
  size_t stride = 0;
};
GiRelightSources RelightSources(const CellView& cell, float time);

// Writes the 12 relit planes of `cell` to out[0, 12 planeStride); `out` 64-byte aligned.
void RelightCellScalar(const CellView& cell, const GiLighting& lighting, float* out);
void RelightCell(const CellView& cell, const GiLighting& lighting, float* out);

// L1 SH projection (index 3 coef + channel) of the radiance of a Sky (scene/scene.h):
// horizon + (zenith - horizon) y for directions with y >= 0, ground below. Closed form in
// double, rounded once to float: with H, Z, G the colours,
//   L00   = Y00 (2 pi H + pi (Z - H) + 2 pi G)
//   L1-1  = 0.488603 (pi H + (2 pi / 3)(Z - H) - pi G)
//   L10 = L11 = 0 (the sky depends on y alone).
void ProjectSkyToSh(vec3 zenith, vec3 horizon, vec3 ground, float out[12]);

}  // namespace gloam
