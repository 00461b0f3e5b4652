// Line-sweep ambient obscurance as Quantum Break ran it (../shared/design/technique.md §2.5):
// a sweep along 36 screen directions finds each line sample's most contributing occluder with a
// bounded hull stack; each pixel gathers 4 of the directions (3x3 interleave), re-evaluates the
// occluders against its own normal (GTAO's horizon integral) and a near-field sample; a depth-
// and normal-aware 3x3 box filter joins the interleave. The same gather keeps each side's winning
// occluder, whose light the screen-space diffuse reads after shading (ResolveDiffuse, §2.6).
// Optionally (the frame's default) all of it runs at half resolution and is upsampled
// (LsaoSettings::halfResolution). Every stage is a Highway kernel with a scalar twin
// (lsao_kernels.h) giving the same bits.
//
// Conventions
// - Reads only the G-buffer (depth, normals, coverage) and the FrameContext. Works in view space
//   (right-handed, camera at the origin looking down -z, metres): positions are reconstructed
//   from the reversed-Z depth (core/gbuffer.h), normals rotated from world space.
// - Screen directions: slice k (of directions / 2) has angle pi (k + 0.5) / slices; direction 2k
//   steps along +slice, 2k + 1 along -slice. Steps are integer pixel vectors whose Chebyshev
//   length is stepPixels. Screen coordinates: pixel (i, j) has its centre at (i, j).
// - Line samples lie on pixel centres (ezEngine's "we always hit pixels"): a line starts at a
//   pixel and moves by the integer step, and a pixel's view-space point is rebuilt from its view
//   depth alone (lsao::PixelPoint; perspective and orthographic projections). The near-field
//   sample lies off the grid and takes the bilinear interpolation of the reversed-Z depth of its
//   4 pixels: reversed-Z depth is affine in screen space on a plane, so a plane stays a plane
//   (where one of the 4 pixels has no geometry, the nearest pixel's depth is used, and none when
//   it has none).
// - The sweep of direction d walks lines along d; a receiver's occluders lie upstream (towards
//   -d). Lines are lineSpacing pixels apart along the step's minor axis; each line's first sample
//   is shifted by floor(u * step) pixels, u hashed from (direction, line, frame index), and its
//   start rounded to the nearest pixel, so lines run up to half a pixel beside their regular
//   place.
// - Slices are weighted by the azimuth around the view direction they stand for (see
//   lsao::SliceWeight), and AO is visibility / visibility-without-occluders over the same slices.
// - Output: ao in [0.03, 1] (1 = unoccluded) where coverage is set, exactly 1 elsewhere. Sky
//   pixels (coverage 0) are never occluders and never filter into their neighbours.
// - Falloff f(d) = 1 / (1 + (d / radius)^2) of the 3D distance d, or 1 when off. By default each
//   occluder's occlusion (the part of the slice below its horizon) is weighted by f(d), the AO
//   reference's definition 1 - f(d) hit (reference/reference.h); falloffLerp selects GTAO's
//   lerp of the horizon cosine instead.
// Thread safety: an Lsao holds the per-frame buffers; one Run at a time per object. Run uses
//   oneTBB; its output does not depend on the thread count.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/gbuffer.h"
#include "core/plane.h"
#include "screenspace/lsao_kernels.h"
#include "screenspace/lsao_scalar.h"

namespace gloam {

struct LsaoSettings {
  int directions = 36;        // even, 2..180; a multiple of 18 when interleaved
  int stepPixels = 10;        // Chebyshev length of the step between line samples, 1..64
  int lineSpacing = 2;        // pixels between lines, 1..16
  float nearFieldPixels = 2;  // distance of the near-field sample, 0 (off) .. 16
  double radius = 2.0;        // metres
  bool falloff = true;
  bool falloffLerp = false;   // GTAO's falloff lerp instead of the weighted occlusion (lsao_scalar.h)
  bool interleave = true;     // 4 directions per pixel on a 3x3 pattern; off: all per pixel
  bool filter = true;         // the 3x3 depth- and normal-aware box filter
  float tangentBias = 0.85f;  // the sweep's fixed tangent plane: score = max(0, cos + bias)^2 f(d)
  // Entries of the sweep's ring stack: 4, 8, 16, 32 or 64. A full stack forgets its oldest
  // occluder. The LSAO reference implementations use 16 (not a QB figure); at 1280x720 that
  // loses occluders: San Miguel's RMSE against the 3D reference is 1.28x the brute force's with
  // 16 entries, 1.10x with 32, for 1-2 ms more sweep (README).
  int stackSize = 32;
  // Keep each gathered side's winning occluder for the screen-space diffuse (ResolveDiffuse);
  // needs the interleave (4 sides a pixel: 32 bytes a pixel).
  bool diffuse = false;
  // The screen-space diffuse weighs each winner's light by how its surface faces the receiver,
  // max(0, -n_o . normalize(o - p)) (technique.md §2.6's optional weight).
  bool diffuseFacing = false;
  // Run every stage at half the frame's width and height (both even; otherwise at full size):
  // the G-buffer's 2x2 blocks averaged (exact on planes: reversed-Z depth is affine in screen
  // space; a block across an edge takes its nearest pixel), AO and E_ss upsampled to the frame
  // with bilinear, depth- and normal-aware weights (lsao_kernels.h UpsampleContext). Steps,
  // spacing and the near field are in half-resolution pixels.
  bool halfResolution = false;
  // "" when valid, else what is wrong (names the setting).
  std::string Validate() const;
};

struct LsaoStats {
  double setupMs = 0, sweepMs = 0, gatherMs = 0, filterMs = 0, diffuseMs = 0;
  uint64_t lines = 0, lineSamples = 0;
};

class Lsao {
 public:
  // The AO of the frame into `ao` (allocated to the frame's size). Throws std::invalid_argument
  // when settings.Validate() fails. `reference` runs the scalar twins of the SIMD kernels (same
  // bits).
  void Run(const GBuffer& gbuffer, const FrameContext& frame, const LsaoSettings& settings, Plane<float>* ao,
           LsaoStats* stats = nullptr, bool reference = false);

  // The screen-space diffuse irradiance E_ss (technique.md §2.6) of the last Run (which must
  // have had settings.diffuse): for each pixel's gathered sides, the winning occluder's radiance
  // in `lit` (the frame's size, RGBE words: simd/math_scalar.h EncodeRgbe; the lit diffuse
  // radiance the receiver sees, e.g. albedo / pi x (E_direct + AO E_vol)), weighed by the part of the side it occludes, then AO's
  // depth- and normal-aware 3x3 filter twice, the second time with taps 3 pixels apart
  // (lsao_kernels.h DiffuseContext): E_ss = pi Sum w Sum_sides weight L / Sum w unoccluded. With
  // one radiance L at every occluder it is pi L times the occluded part over the same 9 x 9
  // footprint. 0 where there is no geometry. `ss` (3 planes) is allocated to the frame's size.
  // `reference`: the scalar twins.
  // `maxLit` > 0 is the firefly clamp: a winner's colour is scaled so that its largest channel
  // is at most maxLit (the frame passes a multiple of the lit buffer's median).
  void ResolveDiffuse(const Plane<uint32_t>& lit, Plane<float>* ss[3], LsaoStats* stats = nullptr,
                      bool reference = false, float maxLit = 0.0f);
  // The winners of the last Run with settings.diffuse (lsao_kernels.h GatherContext::winner).
  // (With settings.halfResolution, the half-size run's.)
  const std::vector<int32_t>& winners() const { return halfMode_ ? half_->winner_ : winner_; }
  const std::vector<float>& winnerWeights() const { return halfMode_ ? half_->winnerWeight_ : winnerWeight_; }

  // For tests and the diffuse pass: the directions of the last Run and their occluders: for
  // direction d, line l, sample j, occluders()[dir.offset + j * dir.lines + l] is the
  // index along the same line of the sample's most contributing occluder, or kNoOccluder
  // (lsao::SamplePixel gives a sample's pixel from lineStarts()).
  static constexpr uint16_t kNoOccluder = 0xFFFF;
  const std::vector<lsao::GatherDirection>& directions() const { return directions_; }
  const std::vector<uint16_t>& occluders() const { return halfMode_ ? half_->occluders_ : occluders_; }
  const std::vector<int32_t>& lineStarts() const { return lineStart_; }
  // The slices pixel (x, y) gathers (both directions of each): with the interleave, slices
  // p + 9 i (p = x mod 3 + 3 (y mod 3)), so each 3x3 block covers every slice once; without it,
  // all. Returns the count written to `out` (room for `slices` entries).
  static int GatheredSlices(int x, int y, int slices, bool interleave, int* out);
  // Per-line jitter u in [0, 1) of direction d, line l (frame index f).
  static float LineJitter(int direction, int line, uint32_t frameIndex);

 private:
  // Validation, frame constants and the set-up stage (positions, normals, depth): all the
  // horizon-marching baseline needs.
  void Setup(const GBuffer& gbuffer, const FrameContext& frame, const LsaoSettings& settings, bool reference);

  std::vector<lsao::GatherDirection> directions_;
  std::vector<uint16_t> occluders_;
  std::vector<int32_t> lineStart_;  // per direction, per line: its first sample's pixel (major, minor)
  std::vector<int32_t> winner_;       // kWinnerSlots a pixel (settings.diffuse)
  // settings.halfResolution: the half-size run, its inputs and outputs.
  std::unique_ptr<Lsao> half_;
  GBuffer halfGb_;
  FrameContext halfFrame_;
  Plane<float> halfAo_, halfSs_[3];
  Plane<uint32_t> halfLit_;
  bool halfMode_ = false;
  void Upsample(const Plane<float>* const in[], Plane<float>* const out[], int channels, float fallback,
                bool reference) const;
  std::vector<float> winnerWeight_;
  Plane<float> ssRaw_[3], ssSum_[4];  // ResolveDiffuse's unfiltered sums and its filter's first pass
  bool filtered_ = true, diffuseReady_ = false, facing_ = false;
  // Per pixel, from its gathered slices: the estimated visibility and what it would be with no
  // occluder; the output is their ratio (filtered: the ratio of their weighted sums), so any
  // subset of slices (interleave, image borders, rejected neighbours) leaves a plane at 1.
  Plane<float> posX_, posY_, posZ_, nrmX_, nrmY_, nrmZ_, partial_, unoccluded_;
  float viewFromClip_[16] = {};
  float rayX_[4] = {}, rayY_[4] = {};  // lsao::PixelPoint's
  Plane<float> depth_;  // the G-buffer's depth, 0 where there is no geometry
  lsao::FrameSetup frameSetup_;
  friend void RenderHorizonAo(const GBuffer&, const FrameContext&, const LsaoSettings&, int, int, Plane<float>*, bool);
  friend void RenderScreenSpaceDiffuseReference(const GBuffer&, const FrameContext&, const LsaoSettings&, int,
                                                const Plane<uint32_t>&, Plane<float>*[3]);
};

// Plain per-pixel horizon marching (GTAO-like) with LSAO's math: `slices` evenly spaced slices
// (both sides), `steps` samples a side at distances (i + 0.5) / steps of the march length, no
// interleave, no filter. The march length is the projected size of 4 radii (f < 1/17), or, with
// steps = 0, every pixel up to the screen edge or 8 radii (f < 1/65; the screen edge without
// falloff): the brute-force screen-space reference of technique.md §4 (LSAO reference (1)).
// With steps > 0 it runs in Highway (the baseline in the same SIMD layer as LSAO); `reference`
// runs its scalar twin (same bits). The every-pixel brute force is scalar.
void RenderHorizonAo(const GBuffer& gbuffer, const FrameContext& frame, const LsaoSettings& settings, int slices,
                     int steps, Plane<float>* ao, bool reference = false);
// The brute-force screen-space reference of the screen-space diffuse (the quantity E_ss
// estimates): the irradiance at each pixel from the surfaces the depth buffer holds, lit by `lit`
// (as ResolveDiffuse's), seen over `slices` evenly spaced slices (both sides) by marching every
// pixel to the screen edge or 8 radii: each sample that raises a side's horizon (cosine c_i above
// every earlier one, from the normal's tangent) adds the band it uncovers, lit by its nearest
// pixel and weighted by the falloff of its distance:
//   E = pi Sum_slices weight Sum_sides Sum_i f(d_i) (V(c_(i-1)) - V(c_i)) L_i / Sum weight U,
// V and U as RenderHorizonAo's (lsao_scalar.h). With one occluder per side it is LSAO's
// E_ss; with every sample, the light of the whole height field. Scalar, for the harness and
// tests. `out` (3 planes) is allocated to the frame's size; 0 where there is no geometry.
void RenderScreenSpaceDiffuseReference(const GBuffer& gbuffer, const FrameContext& frame, const LsaoSettings& settings,
                                       int slices, const Plane<uint32_t>& lit, Plane<float>* out[3]);

inline void RenderScreenSpaceAoReference(const GBuffer& gbuffer, const FrameContext& frame,
                                         const LsaoSettings& settings, int slices, Plane<float>* ao) {
  RenderHorizonAo(gbuffer, frame, settings, slices, 0, ao);
}

}  // namespace gloam
