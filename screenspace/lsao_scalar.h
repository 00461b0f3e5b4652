// Internal to screenspace/: LSAO's per-sample math in scalar form, shared by the scalar kernels
// (the reference), the brute-force screen-space reference and, operation for operation, the
// SIMD kernels. Float only, IEEE-exact operations only (simd/simd.h's rules), so every target
// can reproduce these bits.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "simd/math_scalar.h"

namespace gloam::lsao {

using scalar::Acos;  // simd/math_scalar.h

struct Vec3f {
  float x, y, z;
};
inline float Dot(Vec3f a, Vec3f b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
inline Vec3f Sub(Vec3f a, Vec3f b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3f Scale(Vec3f a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3f Cross(Vec3f a, Vec3f b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// What every kernel needs of the frame, in float.
struct FrameSetup {
  int width = 0, height = 0;
  bool perspective = true;
  Vec3f orthoView{0, 0, 1};  // towards the camera, for non-perspective projections
  float invRadius2 = 0;      // 1 / radius^2, 0 without falloff
  float bias = 0.85f;
};

// The quadrature weight of a slice at a receiver. Evenly spaced screen directions are not evenly
// spaced in azimuth around the view direction v away from the image centre (perspective), and
// integer steps are not evenly spaced in screen angle; GTAO's slice average is exact only for
// uniform azimuths. The slice whose screen direction maps to view-space t (a unit screen step)
// and which spans span radians of screen angle stands for dphi = span |det(tx, ty, v)| /
// |t - v (v . t)|^2 radians of azimuth (tx, ty: the view-space images of unit screen steps along
// x and y, detTxTy = tx x ty). Returns dphi / pi: the weights of all slices sum to 1.
inline float SliceWeight(Vec3f v, Vec3f t, Vec3f detTxTy, float span) {
  const float vt = Dot(v, t);
  const Vec3f tp = Sub(t, Scale(v, vt));
  const float tp2 = Dot(tp, tp);
  if (!(tp2 > 1e-30f)) return 0.0f;
  return span * std::abs(Dot(detTxTy, v)) / tp2 * 0.318309886f;
}

// A tap of the depth- and normal-aware filters (AO's 3x3 box, the screen-space diffuse's a trous
// passes) at neighbour q (normal nq) of centre p (normal n): false when q has no geometry or lies
// off p's plane by tau or more (the centre always counts); else its weight, 1 at the centre and
// max(0, n . nq)^4 elsewhere.
inline bool FilterTap(Vec3f p, Vec3f n, Vec3f q, Vec3f nq, float tau, bool centre, float* weight) {
  if (!(q.z < 0.0f)) return false;
  if (!(std::abs(Dot(n, Sub(q, p))) < tau) && !centre) return false;
  const float cn = std::max(0.0f, Dot(n, nq));
  const float c2 = cn * cn;
  *weight = centre ? 1.0f : c2 * c2;
  return true;
}

// f(d) = 1 / (1 + d^2 / r^2) (invRadius2 = 1 / r^2), or 1 without falloff (invRadius2 = 0).
inline float Falloff(float dist2, float invRadius2) { return 1.0f / (1.0f + dist2 * invRadius2); }

// The sweep's score of occluder o for receiver q (view direction vq, unit): cosine of the
// direction to o from vq, and max(0, cos + bias) f(|o - q|). Coincident points score nothing.
inline void SweepScore(Vec3f q, Vec3f vq, Vec3f o, float bias, float invRadius2, float* cosv, float* score) {
  const Vec3f w = Sub(o, q);
  const float d2 = Dot(w, w);
  if (!(d2 > 1e-20f)) {
    *cosv = -1.0f;
    *score = 0.0f;
    return;
  }
  const float c = Dot(w, vq) / std::sqrt(d2);
  *cosv = c;
  const float e = std::max(0.0f, c + bias);
  *score = e * e * Falloff(d2, invRadius2);
}

// One side of a slice at a receiver: its view direction v, the slice's in-plane unit vector
// towards the occluders `side` (perpendicular to v) and the plane's unit normal `axis`.
struct SideFrame {
  Vec3f v, side, axis;
  float len, cg, sg;  // |projected normal|, cos and sin of its angle from v towards `side`
};

// The frame of the side towards screen direction t (view space, unit, any length > 0 works) for
// receiver view direction v and normal n. Returns false when the slice degenerates.
inline bool MakeSide(Vec3f v, Vec3f t, Vec3f n, SideFrame* f) {
  Vec3f a = Cross(v, t);
  const float a2 = Dot(a, a);
  if (!(a2 > 1e-20f)) return false;
  a = Scale(a, 1.0f / std::sqrt(a2));
  const Vec3f u = Cross(a, v);
  const float an = Dot(a, n);
  const Vec3f np = Sub(n, Scale(a, an));
  const float l2 = Dot(np, np);
  if (!(l2 > 1e-12f)) return false;
  const float len = std::sqrt(l2);
  f->v = v;
  f->side = u;
  f->axis = a;
  f->len = len;
  f->cg = Dot(np, v) / len;
  f->sg = Dot(np, u) / len;
  return true;
}

// The other side of the same slice (towards -t): same plane and projected normal, mirrored.
inline SideFrame OtherSide(const SideFrame& f) {
  SideFrame o = f;
  o.side = Scale(f.side, -1.0f);
  o.axis = Scale(f.axis, -1.0f);
  o.sg = -f.sg;
  return o;
}

// Both sides of a slice without occluders: |n_p| (cos g + g sin g), g = atan2(sg, cg), in the
// form |n_p| (cg + acos(cg) |sg|).
inline float UnoccludedSlice(const SideFrame& f) { return f.len * (f.cg + Acos(f.cg) * std::abs(f.sg)); }

// A side's occluders, accumulated in one of two definitions of the falloff:
// - weighted (default): the occluded part of the side below candidate O's horizon counts with
//   weight f(|O - p|): occlusion = max over O of f(d_O) (U - V(h_O)), visibility = U - occlusion,
//   with U the side's unoccluded visibility and V(h) SideVisibility. It is the ray-traced
//   reference's 1 - f(d) hit (technique.md §4) when everything below a horizon lies at its
//   occluder's distance, as a height field has it.
// - lerp (GTAO's, technique.md §2.5's recommendation): one horizon from the largest
//   lerp(cos_low, cos_raw, f(d)).
// Both are the plain horizon without falloff.
struct SideAccum {
  float cosMax;     // lerp: the largest lerped cosine so far
  float occlusion;  // weighted: the largest weighted occlusion so far
};

// The raw cosine of candidate o (its direction from p against v) and its falloff weight; false
// for a coincident point.
inline bool CandidateRaw(const SideFrame& f, Vec3f p, Vec3f o, float invRadius2, float* raw, float* weight) {
  const Vec3f w = Sub(o, p);
  const float d2 = Dot(w, w);
  if (!(d2 > 1e-20f)) return false;
  *raw = Dot(w, f.v) / std::sqrt(d2);
  *weight = Falloff(d2, invRadius2);
  return true;
}

// GTAO's visibility of one side with horizon cosine c (>= cos_low): |n_p| iarc(h),
// iarc(h) = (cos g + 2 h sin g - cos(2h - g)) / 4, h = acos(c).
inline float SideVisibility(const SideFrame& f, float c) {
  c = std::min(std::max(c, -f.sg), 1.0f);
  const float h = Acos(c);
  const float sh = std::sqrt(std::max(0.0f, 1.0f - c * c));
  const float cos2h = c * c - sh * sh, sin2h = 2.0f * c * sh;
  const float cos2hg = cos2h * f.cg + sin2h * f.sg;
  return f.len * (((f.cg + 2.0f * h * f.sg) - cos2hg) * 0.25f);
}

}  // namespace gloam::lsao

namespace gloam::lsao {
inline SideAccum StartSide(const SideFrame& f) { return SideAccum{-f.sg, 0.0f}; }

// Adds candidate o to a side (see SideAccum); `unoccluded` is SideVisibility(f, -f.sg). Returns
// whether o is now the side's winner (it raised the value strictly): the occluder whose light
// the screen-space diffuse takes (technique.md §2.6).
inline bool AddCandidate(const SideFrame& f, Vec3f p, Vec3f o, float invRadius2, bool lerp, float unoccluded,
                         SideAccum* a) {
  float raw, weight;
  if (!CandidateRaw(f, p, o, invRadius2, &raw, &weight)) return false;
  const float low = -f.sg;
  if (lerp) {
    const float c = low + weight * (raw - low);
    const bool wins = c > a->cosMax;
    a->cosMax = std::max(a->cosMax, c);
    return wins;
  }
  if (!(raw > low)) return false;
  const float occ = weight * (unoccluded - SideVisibility(f, raw));
  const bool wins = occ > a->occlusion;
  a->occlusion = std::max(a->occlusion, occ);
  return wins;
}

inline float FinishSide(const SideFrame& f, bool lerp, float unoccluded, const SideAccum& a) {
  return lerp ? SideVisibility(f, a.cosMax) : unoccluded - a.occlusion;
}

// The part of the side that its winner occludes, as the screen-space diffuse weighs the winner's
// light: the falloff-weighted occlusion, or (lerp) the side's visibility lost below the lerped
// horizon, at least 0 (rounding can leave a lerped horizon's difference just below). `vis` is
// FinishSide's value.
inline float OccludedPart(const SideFrame& f, bool lerp, const SideAccum& a, float vis) {
  return lerp ? std::max(0.0f, SideVisibility(f, -f.sg) - vis) : a.occlusion;
}
}  // namespace gloam::lsao
