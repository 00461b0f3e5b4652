// Internal to lighting/: the scalar seamless interpolation of gi_lookup.h written once for any
// per-point value vector, so Sample (the 132 payload values) and SampleIrradiance (the 12 relit
// values, gi_irradiance.h) follow the same lookup, weights, fill rules and operation order.
// gi_lookup.h documents the rules; the SIMD twin is SampleIrradianceBatch (gi_kernels.cc).
#pragma once
#include <algorithm>
#include <cmath>

#include "lighting/gi_lookup.h"

namespace gloam::gi_detail {

// gi_lookup.h "Clearance": how much corner c (bits: x, y, z) of a lattice cell of `level` with
// clearances `clear` sees the point at fraction f of the cell, in [kGiClearanceFloor, 1].
inline float ClearanceVisibility(vec3 f, int c, const float clear[6], int level) {
  float v = 1.0f;
  for (int a = 0; a < 3; ++a) {
    const int b = (c >> a) & 1;
    const float dist = b ? 1.0f - f[a] : f[a];
    float va = ((clear[2 * a + 1 - b] * kGiLevelInvSize[level] + kGiClearanceRamp) - dist) * kGiClearanceInvRamp;
    va = va < kGiClearanceFloor ? kGiClearanceFloor : va;
    va = va > 1.0f ? 1.0f : va;
    v = va < v ? va : v;
  }
  return v;
}

// A fill's weights (gi_lookup.h): t_j as they are when every corner is fully visible; else
// w_j / W with w_j = t_j v_j and W their sum from 0 in order (the plain t_j when W < 1e-4,
// which v_j >= 1/4096 keeps from happening: kept as a guard).
// GiAtlas computes its fills' weights with this function.
inline void FillWeights(float t[8], const float visibility[8]) {
  bool all = true;
  for (int j = 0; j < 8; ++j) all = all && visibility[j] == 1.0f;
  if (all) return;
  float w[8], sum = 0;
  for (int j = 0; j < 8; ++j) {
    w[j] = t[j] * visibility[j];
    sum += w[j];
  }
  if (sum < 1e-4f) return;
  for (int j = 0; j < 8; ++j) t[j] = w[j] / sum;
}

// Fetch(const GiPointRef& ref, float* out) writes the N values of an existing point.
template <int N, class Fetch>
struct Interpolator {
  const CellResolver& resolver;
  const CellView& home;
  const Fetch& fetch;
  GiSampleDebug* debug;

  GiPointRef Resolve(int level, ivec3 v) const { return resolver.Find(level, v + home.key() * kGiCellVoxels[level]); }

  // Value of home-local lattice point v of `level` with home-local centre x; `inFill` when it is
  // a point of a fill. `clear` (or null): the clearance of the data point the value comes from;
  // returns whether there is one (gi_lookup.h "Clearance").
  bool PointValue(int level, ivec3 v, vec3 x, bool inFill, float* out, float* clear = nullptr) const {
    GiPointRef ref = Resolve(level, v);
    if (ref.index < 0 && level == 0) {
      const ivec3 lo(0, home.topLayer0(), 0), hi = lo + home.topDims() - 1;
      if (debug) ++debug->clamps;
      ref = GiPointRef{&home, home.Find(0, glm::clamp(v, lo, hi))};
    }
    if (ref.index >= 0) {
      fetch(ref, out);
      return clear && PointClearance(ref, clear);
    }
    if (debug) ++(inFill ? debug->deepFills : debug->fills);
    FillPlain(level - 1, x, out);
    return false;
  }

  // Plain trilinear interpolation of `level` at home-local position x.
  void FillPlain(int level, vec3 x, float* out) const {
    const float s = kGiLevelSize[level];
    const vec3 u = x * kGiLevelInvSize[level] - 0.5f;
    const vec3 fl = glm::floor(u);
    const ivec3 i0(fl);
    const vec3 f = u - fl;
    float val[8][N], t[8];
    float visibility[8];
    for (int j = 0; j < 8; ++j) {
      const ivec3 b(j & 1, (j >> 1) & 1, j >> 2);
      const float tx = b.x ? f.x : 1.0f - f.x, ty = b.y ? f.y : 1.0f - f.y, tz = b.z ? f.z : 1.0f - f.z;
      t[j] = (tx * ty) * tz;
      const ivec3 v = i0 + b;
      const vec3 xc = (vec3(v) + 0.5f) * s;
      float clear[6];
      visibility[j] = PointValue(level, v, xc, true, val[j], clear) ? ClearanceVisibility(f, j, clear, level) : 1.0f;
    }
    FillWeights(t, visibility);
    for (int k = 0; k < N; ++k) out[k] = 0;
    for (int j = 0; j < 8; ++j)
      for (int k = 0; k < N; ++k) out[k] += t[j] * val[j][k];
  }
};

// The interpolated N values at world point p (home = the resident cell containing p); returns
// the lattice level used. `normal` may be null (no geometry weights).
template <int N, class Fetch>
int Interpolate(const CellResolver& resolver, const CellView& home, vec3 p, const vec3* normal, const Fetch& fetch,
                float* out, GiSampleDebug* debug) {
  if (debug) *debug = GiSampleDebug{};
  const Interpolator<N, Fetch> in{resolver, home, fetch, debug};
  const vec3 local = CellLocal(home, p);
  const GiLookup lk = Lookup(home, p);
  int level = std::max(lk.level, 0);
  // gi_lookup.h "Level": one finer where p's voxel has children and one of the finer level's
  // 8 lattice points around p exists.
  if (lk.level == 0 || lk.level == 1) {
    if (home.nodes()[lk.index].childMask != 0) {
      const int finer = lk.level + 1;
      const ivec3 j0(glm::floor(local * kGiLevelInvSize[finer] - 0.5f));
      bool any = false;
      for (int c = 0; c < 8; ++c) any = any || in.Resolve(finer, j0 + ivec3(c & 1, (c >> 1) & 1, c >> 2)).index >= 0;
      if (any) level = finer;
    }
  }
  const float s = kGiLevelSize[level];
  const vec3 u = local * kGiLevelInvSize[level] - 0.5f;
  const vec3 fl = glm::floor(u);
  const ivec3 i0(fl);
  const vec3 f = u - fl;
  float corner[8][N];
  float t[8], tg[8], w[8];
  float visibility[8];
  for (int c = 0; c < 8; ++c) {
    const ivec3 b(c & 1, (c >> 1) & 1, c >> 2);
    const ivec3 v = i0 + b;
    const vec3 xc = (vec3(v) + 0.5f) * s;
    const float tx = b.x ? f.x : 1.0f - f.x, ty = b.y ? f.y : 1.0f - f.y, tz = b.z ? f.z : 1.0f - f.z;
    t[c] = (tx * ty) * tz;
    float g = 1.0f;
    if (normal) {
      const vec3 d(b.x ? 1.0f - f.x : -f.x, b.y ? 1.0f - f.y : -f.y, b.z ? 1.0f - f.z : -f.z);  // x_c - local, in voxels
      const float len = std::sqrt((d.x * d.x + d.y * d.y) + d.z * d.z);
      if (len >= kGiGeometryNear) g = std::max(0.0f, ((normal->x * d.x + normal->y * d.y) + normal->z * d.z) / len);
    }
    if (debug) {
      debug->corner[c] = home.origin() + xc;
      debug->trilinear[c] = t[c];
      debug->present[c] = in.Resolve(level, v).index >= 0;
    }
    float clear[6];
    visibility[c] = in.PointValue(level, v, xc, false, corner[c], clear) ? ClearanceVisibility(f, c, clear, level) : 1.0f;
    tg[c] = t[c] * g;
    w[c] = tg[c] * visibility[c];
    if (debug) debug->visibility[c] = visibility[c];
  }
  float sumG = 0, sum = 0;
  for (int c = 0; c < 8; ++c) {
    sumG += tg[c];
    sum += w[c];
  }
  if (sumG < 1e-4f) {  // QB's fallback, decided by the geometry weights alone
    sum = 0;
    for (int c = 0; c < 8; ++c) {
      w[c] = t[c] * visibility[c];
      sum += w[c];
    }
    if (debug) debug->fallback = true;
  }
  const float inv = 1.0f / sum;  // one division, then products
  for (int c = 0; c < 8; ++c) w[c] = w[c] * inv;
  if (debug)
    for (int c = 0; c < 8; ++c) debug->weight[c] = w[c];
  for (int k = 0; k < N; ++k) {
    float a = 0;
    for (int c = 0; c < 8; ++c) a += w[c] * corner[c][k];
    out[k] = a;
  }
  return level;
}

}  // namespace gloam::gi_detail
