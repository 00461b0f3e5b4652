// Cascade fitting, the scalar shadow lookup and the sun-visibility pass (shadow.h).
#include "lighting/shadow.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/check.h"
#include "core/pixel.h"
#include "core/trace.h"
#include "lighting/shadow_kernels.h"

namespace gloam {

std::string ShadowSettings::Validate() const {
  if (cascades < 1 || cascades > kMaxSunCascades) return "cascades must be from 1 to 8";
  if (resolution < 64 || resolution > 8192 || resolution % 16) return "the cascade resolution must be a multiple of 16 from 64 to 8192";
  if (!(maxDistance > 0) || !(maxDistance <= 1e6)) return "the shadow distance must be in (0, 1e6] m";
  if (!(splitLambda >= 0 && splitLambda <= 1)) return "the split lambda must be in [0, 1]";
  if (pcfTaps < 1 || pcfTaps > 3) return "the filter's taps must be 1, 2 or 3 a side";
  if (!(normalOffset >= 0 && normalOffset <= 16)) return "the normal offset's margin must be in [0, 16] texels";
  if (!(constantBias >= 0 && constantBias <= 64)) return "the constant bias must be in [0, 64] texels";
  if (!(maxPenumbraTexels >= WidePenumbraTexels(pcfTaps) && maxPenumbraTexels <= 64))
    return "the penumbra cap must be in [2 (taps + 1), 64] texels";
  if (!(areaMaxPenumbraTexels >= WidePenumbraTexels(pcfTaps) && areaMaxPenumbraTexels <= 64))
    return "the area lights' penumbra cap must be in [2 (taps + 1), 64] texels";
  if (localShadows < 0 || localShadows > 16) return "shadowed local lights must be from 0 to 16";
  if (localResolution < 64 || localResolution > 4096 || localResolution % 16)
    return "the local shadow resolution must be a multiple of 16 from 64 to 4096";
  return "";
}

namespace {

// Orthonormal light frame: columns x, y, z with z = toSun (the ortho camera looks down -z).
dmat4 LightFromWorld(vec3 toSun) {
  const dvec3 z = glm::normalize(dvec3(toSun));
  const dvec3 up = std::abs(z.y) < 0.99 ? dvec3(0, 1, 0) : dvec3(1, 0, 0);
  const dvec3 x = glm::normalize(glm::cross(up, z));
  const dvec3 y = glm::cross(z, x);
  dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) {
    m[c][0] = x[c];
    m[c][1] = y[c];
    m[c][2] = z[c];
  }
  return m;  // rows x, y, z: light coordinates of a world point
}

void StoreView(const dmat4& clipFromWorld, double texel, double depthPerMetre, ShadowMapView* v) {
  v->clipFromWorldD = clipFromWorld;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) v->clipFromWorld[4 * c + r] = float(clipFromWorld[c][r]);
  v->texelScale = float(texel);
  v->depthPerMetre = float(depthPerMetre);
  v->orthographic = true;
}

}  // namespace

SunCascades FitSunCascades(const FrameContext& view, const Bounds3& scene, vec3 toSun, const ShadowSettings& settings) {
  SunCascades out;
  if (scene.Empty()) return out;
  const int n = std::clamp(settings.cascades, 1, kMaxSunCascades);
  const dmat4 lightFromWorld = LightFromWorld(toSun);
  // The scene's extent along the sun: the boxes span it, so every caster is inside.
  double zLo = 1e300, zHi = -1e300;
  dvec3 cornersW[8];
  for (int c = 0; c < 8; ++c) {
    cornersW[c] = dvec3(c & 1 ? scene.hi.x : scene.lo.x, c & 2 ? scene.hi.y : scene.lo.y, c & 4 ? scene.hi.z : scene.lo.z);
    const double z = (lightFromWorld * glm::dvec4(cornersW[c], 1.0)).z;
    zLo = std::min(zLo, z);
    zHi = std::max(zHi, z);
  }
  const double margin = 1e-3 * std::max(1.0, zHi - zLo);
  const double zTop = zHi + margin, depthRange = (zTop - zLo) + margin;
  const int res = settings.resolution;
  out.resolution = res;

  // The slices' centres and radii in the light frame (a Matrix camera: one box over the scene).
  struct Slice {
    dvec3 centreW;
    double radius;
  };
  std::vector<Slice> slices;
  const Camera& cam = view.camera;
  if (cam.projection == Camera::Projection::Matrix) {
    const dvec3 c = (dvec3(scene.lo) + dvec3(scene.hi)) * 0.5;
    slices.push_back({c, 0.5 * glm::length(dvec3(scene.hi) - dvec3(scene.lo)) + 1e-6});
    out.splits[0] = 0;
    out.splits[1] = 1e30;
  } else {
    const dmat4 worldFromView = glm::inverse(view.viewFromWorld);
    // The far end: the scene's diagonal plus the camera's distance to its box, rounded up to a
    // power of 2^(1/4), so that it (and every split and radius) stays the same while the camera
    // moves around inside or near the scene.
    const dvec3 eye = dvec3(worldFromView[3]);
    const dvec3 outside = glm::max(dvec3(0.0), glm::max(dvec3(scene.lo) - eye, eye - dvec3(scene.hi)));
    const double reach = glm::length(dvec3(scene.hi) - dvec3(scene.lo)) + glm::length(outside);
    const double farthest = std::exp2(std::ceil(std::log2(std::max(reach, 1e-3)) * 4.0) / 4.0);
    const double zn = std::max(cam.zNear, 1e-6);
    double zf = std::min(settings.maxDistance, farthest);
    if (cam.projection == Camera::Projection::Orthographic) zf = std::min(zf, cam.zFar);
    if (!(zf > zn)) return out;
    const double aspect = double(view.width) / double(view.height);
    for (int i = 0; i <= n; ++i) {
      const double f = double(i) / n;
      out.splits[i] = settings.splitLambda * zn * std::pow(zf / zn, f) + (1 - settings.splitLambda) * (zn + (zf - zn) * f);
    }
    out.splits[0] = zn;
    out.splits[n] = zf;
    for (int i = 0; i < n; ++i) {
      const double a = out.splits[i], b = out.splits[i + 1];
      double zc, r;
      if (cam.projection == Camera::Projection::Perspective) {
        // The sphere through the slice's near and far corner rings: centre on the axis at
        // (a + b)(1 + k^2) / 2 (k^2 the squared slope of a corner), clamped to the far plane.
        const double ty = std::tan(0.5 * cam.vfovRadians), k2 = ty * ty * (1.0 + aspect * aspect);
        zc = std::min(b, 0.5 * (a + b) * (1.0 + k2));
        r = std::sqrt((b - zc) * (b - zc) + b * b * k2);
      } else {
        const double hy = cam.ymag, hx = cam.ymag * aspect;
        zc = 0.5 * (a + b);
        r = std::sqrt(0.25 * (b - a) * (b - a) + hx * hx + hy * hy);
      }
      slices.push_back({dvec3(worldFromView * glm::dvec4(0, 0, -zc, 1.0)), r});
    }
  }
  out.count = int(slices.size());
  for (int i = 0; i < out.count; ++i) {
    // Radius rounded up to 1/64 m steps above 1 m (sub-metre radii keep theirs): the same in
    // every frame, so is the texel.
    double r = slices[size_t(i)].radius;
    r = r > 1.0 ? std::ceil(r * 64.0) / 64.0 : r;
    const double texel = 2.0 * r / res;
    const dvec3 cl = dvec3(lightFromWorld * glm::dvec4(slices[size_t(i)].centreW, 1.0));
    const double cx = std::floor(cl.x / texel) * texel, cy = std::floor(cl.y / texel) * texel;
    // clip x = (lx - cx) / r, y = (ly - cy) / r, z = 1 + (lz - zTop) / depthRange (1 at the top,
    // towards the sun; 0 at the bottom), w = 1.
    dmat4 clipFromLight(1.0);
    clipFromLight[0][0] = 1.0 / r;
    clipFromLight[1][1] = 1.0 / r;
    clipFromLight[2][2] = 1.0 / depthRange;
    clipFromLight[3][0] = -cx / r;
    clipFromLight[3][1] = -cy / r;
    clipFromLight[3][2] = 1.0 - zTop / depthRange;
    StoreView(clipFromLight * lightFromWorld, texel, 1.0 / depthRange, &out.views[i]);
    out.radius[i] = float(r);
  }
  return out;
}

ShadowFilter MakeShadowFilter(const ShadowSettings& s, bool penumbra, float tanDiameter) {
  ShadowFilter f;
  f.taps = s.pcfTaps;
  f.normalOffset = 0.5f * float(s.pcfTaps + 1) * 1.41421356f + s.normalOffset;
  f.constantBias = s.constantBias;
  f.penumbra = penumbra;
  f.tanDiameter = tanDiameter;
  f.maxPenumbraTexels = s.maxPenumbraTexels;
  return f;
}

int LocalShadowViews(const PunctualLight& light, int res, double zNear, ShadowMapView views[6], FrameContext frames[6],
                     int extraTexels) {
  // The guard band plus the filter's two texels: the cone's edge maps to texel res - 1 - m.
  const double m = kShadowGuard + 2 + extraTexels;
  const double widen = double(res) / (double(res) - 2.0 * m - 1.0);
  const dvec3 p(light.position);
  auto make = [&](int k, dvec3 forward, dvec3 up, double tanHalf) {
    Camera cam = Camera::LookAt("shadow", p, p + forward, up, 2.0 * std::atan(tanHalf) * 180.0 / 3.14159265358979323846, zNear);
    frames[k] = FrameContext::Make(cam, res, res);
    ShadowMapView& v = views[k];
    v.clipFromWorldD = frames[k].clipFromWorld;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) v.clipFromWorld[4 * c + r] = float(frames[k].clipFromWorld[c][r]);
    v.texelScale = float(2.0 * tanHalf / res);
    v.depthPerMetre = 0;
    v.zNear = float(zNear);
    v.orthographic = false;
  };
  if (light.type == PunctualType::Spot && double(light.outerConeAngle) <= kMaxSingleMapSpotAngle) {
    const dvec3 f = glm::normalize(dvec3(light.direction));
    make(0, f, std::abs(f.y) < 0.99 ? dvec3(0, 1, 0) : dvec3(1, 0, 0), std::tan(double(light.outerConeAngle)) * widen);
    return 1;
  }
  const dvec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int k = 0; k < 6; ++k) make(k, axes[k], k == 2 || k == 3 ? dvec3(0, 0, 1) : dvec3(0, 1, 0), widen);
  return 6;
}

namespace shadow_detail {

// Map coordinates of p: texel x, y and depth, and h.w.
struct MapCoords {
  float fx, fy, depth, w;
};
// An orthographic view's w row is (0, 0, 0, 1): h.w = 1 exactly and the division by it changes
// nothing, so it is left out (the same bits, fewer operations).
inline MapCoords ToMap(const ShadowMapView& v, int res, vec3 p) {
  const float* m = v.clipFromWorld;
  float h[4];
  const int rows = v.orthographic ? 3 : 4;
  for (int r = 0; r < rows; ++r) h[r] = ((m[r] * p.x + m[4 + r] * p.y) + m[8 + r] * p.z) + m[12 + r];
  const float half = 0.5f * float(res), centre = 0.5f * float(res) - 0.5f;
  if (v.orthographic) return {h[0] * half + centre, h[1] * (-half) + centre, h[2], 1.0f};
  const float inv = 1.0f / h[3];
  return {(h[0] * inv) * half + centre, (h[1] * inv) * (-half) + centre, h[2] * inv, h[3]};
}
inline bool InsideGuard(const MapCoords& c, int res) {
  const float lo = float(kShadowGuard), hi = float(res - 1 - kShadowGuard);
  return c.fx >= lo && c.fx <= hi && c.fy >= lo && c.fy <= hi;
}
inline int ClampTexel(int i, int res) { return std::min(std::max(i, 0), res - 1); }
// The depth gradient over texel coordinates of the plane through q with unit normal n, from two
// steps of t metres along the plane's tangents; 0 where the plane is edge-on to the map.
inline void ReceiverPlane(const ShadowMapView& v, int res, vec3 q, vec3 n, float t, const MapCoords& c, float* gx, float* gy) {
  const vec3 a = std::abs(n.y) < 0.9f ? vec3(0, 1, 0) : vec3(1, 0, 0);
  const vec3 c1(n.y * a.z - n.z * a.y, n.z * a.x - n.x * a.z, n.x * a.y - n.y * a.x);
  const float inv = 1.0f / std::sqrt((c1.x * c1.x + c1.y * c1.y) + c1.z * c1.z);
  const vec3 t1(c1.x * inv, c1.y * inv, c1.z * inv);
  const vec3 t2(n.y * t1.z - n.z * t1.y, n.z * t1.x - n.x * t1.z, n.x * t1.y - n.y * t1.x);
  const MapCoords m1 = ToMap(v, res, vec3(q.x + t1.x * t, q.y + t1.y * t, q.z + t1.z * t));
  const MapCoords m2 = ToMap(v, res, vec3(q.x + t2.x * t, q.y + t2.y * t, q.z + t2.z * t));
  const float du1 = m1.fx - c.fx, dv1 = m1.fy - c.fy, dz1 = m1.depth - c.depth;
  const float du2 = m2.fx - c.fx, dv2 = m2.fy - c.fy, dz2 = m2.depth - c.depth;
  const float det = du1 * dv2 - du2 * dv1;
  const bool ok = std::abs(det) > 1e-6f;
  *gx = ok ? (dz1 * dv2 - dz2 * dv1) / det : 0.0f;
  *gy = ok ? (du1 * dz2 - du2 * dz1) / det : 0.0f;
}
inline float Texel(const ShadowAtlasView& a, int map, int x, int y) {
  return a.depth[(size_t(map) * size_t(a.res) + size_t(ClampTexel(y, a.res))) * size_t(a.stride) + size_t(ClampTexel(x, a.res))];
}

}  // namespace shadow_detail

float ShadowLookupScalar(const ShadowAtlasView& atlas, int map, const ShadowMapView& view, const ShadowFilter& filter,
                         vec3 p, vec3 n, vec3 l, ShadowLookupInfo* info) {
  using namespace shadow_detail;
  const int res = atlas.res;
  const MapCoords c0 = ToMap(view, res, p);
  if (info) *info = {InsideGuard(c0, res), false};
  const float nl = (n.x * l.x + n.y * l.y) + n.z * l.z;
  const float sinT = std::sqrt(std::max(0.0f, 1.0f - nl * nl));
  const float t = view.texelScale * c0.w;
  const float off = (filter.normalOffset * t) * sinT;
  const vec3 q(p.x + n.x * off, p.y + n.y * off, p.z + n.z * off);
  const MapCoords c = ToMap(view, res, q);
  const float biasD = view.orthographic ? (filter.constantBias * t) * view.depthPerMetre
                                        : c.depth * (filter.constantBias * view.texelScale);
  const float ref = c.depth + biasD;
  // Clamped a little beyond the map first (only far-off receivers move; their texels clamp).
  const float fx = std::min(std::max(c.fx, -2.0f), float(res + 1)), fy = std::min(std::max(c.fy, -2.0f), float(res + 1));
  // taps bilinear taps one texel apart a side: (taps + 1)^2 texels from u = f - (taps - 1) / 2,
  // weights (1 - a, 1, ..., 1, a) in each axis.
  const int taps = filter.taps, m = taps + 1;
  const float back = 0.5f * float(taps - 1);
  const float ux = fx - back, uy = fy - back;
  const float ux0 = std::floor(ux), uy0 = std::floor(uy);
  const float ax = ux - ux0, ay = uy - uy0;
  const int x0 = int(ux0), y0 = int(uy0);
  float wx[4], wy[4];
  for (int k = 0; k < m; ++k) {
    wx[k] = k == 0 ? 1.0f - ax : k == taps ? ax : 1.0f;
    wy[k] = k == 0 ? 1.0f - ay : k == taps ? ay : 1.0f;
  }
  float rows = 0, blockSum = 0, blockCount = 0;
  for (int j = 0; j < m; ++j) {
    float row = 0;
    for (int k = 0; k < m; ++k) {
      const float s = Texel(atlas, map, x0 + k, y0 + j);
      const bool occ = s > ref;
      row = row + wx[k] * (occ ? 0.0f : 1.0f);
      blockSum = blockSum + (occ ? s : 0.0f);
      blockCount = blockCount + (occ ? 1.0f : 0.0f);
    }
    rows = rows + wy[j] * row;
  }
  float vis = rows * kTapNorm[taps];
  const bool penumbra = filter.penumbra && (view.orthographic || filter.lightDiameter > 0.0f);
  const float tanT = std::min(sinT / std::max(nl, 1e-4f), 4.0f);
  float searchSum = blockSum, searchCount = blockCount;
  // Perspective maps (area lights): the receiver's plane through q, as depth = ref + gx (x - fx)
  // + gy (y - fy) over texel coordinates (exact for a plane: a perspective map's depth is affine
  // in its texel coordinates over one), is the reference of every wide tap.
  float gx = 0, gy = 0;
  if (penumbra && !view.orthographic) ReceiverPlane(view, res, q, n, t, c, &gx, &gy);
  auto planeRef = [&](int ix, int iy) { return ref + (gx * (float(ix) - fx) + gy * (float(iy) - fy)); };
  if (penumbra && !view.orthographic && blockCount == 0.0f) {
    // The blocker search of perspective maps (area lights, whose penumbrae are wide): without a
    // blocker in the first filter, the texels nearest the widest filter's corner taps find the
    // casters of the penumbra's lit half.
    const float spacingMax = filter.maxPenumbraTexels * (1.0f / 3.0f);
    for (int k = 0; k < 4; ++k) {
      const float cx = fx + (k & 1 ? 1.5f : -1.5f) * spacingMax, cy = fy + (k & 2 ? 1.5f : -1.5f) * spacingMax;
      const int ix = int(std::floor(cx + 0.5f)), iy = int(std::floor(cy + 0.5f));
      const float s = Texel(atlas, map, ix, iy);
      if (s > planeRef(ix, iy)) {
        searchSum = searchSum + s;
        searchCount = searchCount + 1.0f;
      }
    }
  }
  if (penumbra && searchCount > 0.0f) {
    const float blocker = searchSum / searchCount;
    const float width = view.orthographic ? ((blocker - c.depth) / view.depthPerMetre) * filter.tanDiameter / t
                                          : (blocker - c.depth) * (filter.lightDiameter / (view.zNear * view.texelScale));
    const float w = std::min(width, filter.maxPenumbraTexels);
    const float spacing = view.orthographic ? w * (1.0f / 3.0f) : w * kRotatedTapSpacing;
    auto tapX = [&](int j, int k) { return view.orthographic ? fx + (float(k) - 1.5f) * spacing : fx + kRotatedTapX[4 * j + k] * spacing; };
    auto tapY = [&](int j, int k) { return view.orthographic ? fy + (float(j) - 1.5f) * spacing : fy + kRotatedTapY[4 * j + k] * spacing; };
    const float extra = std::max(0.0f, (0.5f * w + 1.0f) * 1.41421356f - filter.normalOffset);
    const float ref2 = ref + ((extra * tanT) * t) * view.depthPerMetre;  // the sun's
    // Deep in the umbra (every texel of the first filter occludes, and so do the texels nearest
    // the wide filter's 4 corner taps) the wide filter would find no light: skipped.
    auto refAt = [&](int ix, int iy) { return view.orthographic ? ref2 : planeRef(ix, iy); };
    bool umbra = blockCount == float(m * m);
    for (int k = 0; k < 4 && umbra; ++k) {
      const float cx = tapX(k & 2 ? 3 : 0, k & 1 ? 3 : 0), cy = tapY(k & 2 ? 3 : 0, k & 1 ? 3 : 0);
      const int ix = int(std::floor(cx + 0.5f)), iy = int(std::floor(cy + 0.5f));
      umbra = Texel(atlas, map, ix, iy) > refAt(ix, iy);
    }
    if (width > WidePenumbraTexels(taps) && !umbra) {
      float sum = 0;
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k) {
          const float tx = tapX(j, k), ty = tapY(j, k);
          const float tx0 = std::floor(tx), ty0 = std::floor(ty);
          const float a = tx - tx0, b = ty - ty0;
          const int ix = int(tx0), iy = int(ty0);
          const float l00 = Texel(atlas, map, ix, iy) > refAt(ix, iy) ? 0.0f : 1.0f;
          const float l10 = Texel(atlas, map, ix + 1, iy) > refAt(ix + 1, iy) ? 0.0f : 1.0f;
          const float l01 = Texel(atlas, map, ix, iy + 1) > refAt(ix, iy + 1) ? 0.0f : 1.0f;
          const float l11 = Texel(atlas, map, ix + 1, iy + 1) > refAt(ix + 1, iy + 1) ? 0.0f : 1.0f;
          sum = sum + (((1.0f - a) * l00 + a * l10) * (1.0f - b) + ((1.0f - a) * l01 + a * l11) * b);
        }
      vis = sum * (1.0f / 16.0f);
      if (info) info->wide = true;
    }
  }
  return vis;
}

namespace shadow_detail {

long SunRowScalar(const SunRowContext& c, int y, long* wide) {
  // `wide` counts the lookups whose penumbra filter was widened.
  long lookups = 0;
  const float ndcY = PixelNdcY(y, c.height);
  const vec3 l(c.toSun[0], c.toSun[1], c.toSun[2]);
  for (int x = 0; x < c.width; ++x) {
    const size_t i = size_t(y) * size_t(c.strideF) + size_t(x);
    float vis = 0;
    if (c.coverage[size_t(y) * size_t(c.strideB) + size_t(x)]) {
      const vec3 n(c.normalX[i], c.normalY[i], c.normalZ[i]);
      const float nl = (n.x * l.x + n.y * l.y) + n.z * l.z;
      if (nl > 0.0f) {
        ++lookups;
        const vec3 p = PixelWorld(c.worldFromClip, PixelNdcX(x, c.width), ndcY, c.depth[i]);
        vis = 1.0f;
        for (int k = FirstCascade(c, c.depth[i]); k < c.cascades; ++k) {
          const MapCoords mc = ToMap(c.views[k], c.atlas.res, p);
          if (!InsideGuard(mc, c.atlas.res)) continue;
          ShadowLookupInfo info;
          vis = ShadowLookupScalar(c.atlas, k, c.views[k], c.filter, p, n, l, &info);
          *wide += info.wide;
          break;
        }
      }
    }
    c.out[i] = vis;
  }
  return lookups;
}

}  // namespace shadow_detail

namespace shadow_detail {
void BoundsRowsScalar(const SunRowContext& c, int y0, int y1, TexelRect* rects) {
  const vec3 l(c.toSun[0], c.toSun[1], c.toSun[2]);
  for (int y = y0; y < y1; ++y) {
    const float ndcY = PixelNdcY(y, c.height);
    for (int x = 0; x < c.width; ++x) {
      const size_t i = size_t(y) * size_t(c.strideF) + size_t(x);
      if (!c.coverage[size_t(y) * size_t(c.strideB) + size_t(x)]) continue;
      const float nl = (c.normalX[i] * l.x + c.normalY[i] * l.y) + c.normalZ[i] * l.z;
      if (!(nl > 0.0f)) continue;
      const vec3 p = PixelWorld(c.worldFromClip, PixelNdcX(x, c.width), ndcY, c.depth[i]);
      for (int k = FirstCascade(c, c.depth[i]); k < c.cascades; ++k) {
        const MapCoords mc = ToMap(c.views[k], c.atlas.res, p);
        if (!InsideGuard(mc, c.atlas.res)) continue;
        const int tx = int(std::floor(mc.fx)), ty = int(std::floor(mc.fy));
        TexelRect& r = rects[k];
        r.x0 = std::min(r.x0, tx), r.x1 = std::max(r.x1, tx), r.y0 = std::min(r.y0, ty), r.y1 = std::max(r.y1, ty);
        break;
      }
    }
  }
}

// The frame's constants shared by the sun's passes.
SunRowContext SunContext(const GBuffer& gb, const FrameContext& frame, const SunCascades& cascades, vec3 toSun) {
  SunRowContext c;
  c.width = gb.width;
  c.height = gb.height;
  c.strideF = gb.depth.rowStride();
  c.strideB = gb.coverage.rowStride();
  c.depth = gb.depth.data();
  c.normalX = gb.normalX.data();
  c.normalY = gb.normalY.data();
  c.normalZ = gb.normalZ.data();
  c.coverage = gb.coverage.data();
  WorldFromClipFloat(frame, c.worldFromClip);
  c.toSun[0] = toSun.x;
  c.toSun[1] = toSun.y;
  c.toSun[2] = toSun.z;
  c.cascades = cascades.count;
  c.views = cascades.views;
  c.atlas.res = cascades.resolution;
  const Camera& cam = frame.camera;
  c.projection = cam.projection == Camera::Projection::Perspective ? 0 : cam.projection == Camera::Projection::Orthographic ? 1 : 2;
  c.zNear = float(cam.zNear);
  c.zFar = float(cam.zFar);
  for (int k = 0; k <= kMaxSunCascades; ++k) c.splits[k] = float(cascades.splits[k]);
  return c;
}
}  // namespace shadow_detail

void SunReceiverBounds(const GBuffer& gb, const FrameContext& frame, const SunCascades& cascades, vec3 toSun,
                       TexelRect out[kMaxSunCascades], bool reference) {
  const shadow_detail::SunRowContext c = shadow_detail::SunContext(gb, frame, cascades, toSun);
  const int bands = (gb.height + 15) / 16;
  std::vector<TexelRect> rects(size_t(bands) * kMaxSunCascades);
  tbb::parallel_for(tbb::blocked_range<int>(0, bands), [&](const tbb::blocked_range<int>& range) {
    TraceTask task("shadow.bounds.rows");
    for (int b = range.begin(); b < range.end(); ++b) {
      const int y0 = b * 16, y1 = std::min(gb.height, y0 + 16);
      TexelRect* r = rects.data() + size_t(b) * kMaxSunCascades;
      reference ? shadow_detail::BoundsRowsScalar(c, y0, y1, r) : shadow_detail::BoundsRows(c, y0, y1, r);
    }
  });
  for (int k = 0; k < kMaxSunCascades; ++k) {
    out[k] = TexelRect{};
    for (int b = 0; b < bands; ++b) {
      const TexelRect& r = rects[size_t(b) * kMaxSunCascades + size_t(k)];
      out[k].x0 = std::min(out[k].x0, r.x0), out[k].x1 = std::max(out[k].x1, r.x1);
      out[k].y0 = std::min(out[k].y0, r.y0), out[k].y1 = std::max(out[k].y1, r.y1);
    }
  }
}

int ShadowLookupReach(const ShadowFilter& f) {
  const float wide = f.penumbra ? 0.5f * f.maxPenumbraTexels + 1.0f : 0.0f;
  return int(std::ceil(f.normalOffset)) + (f.taps + 1) / 2 + 1 + int(std::ceil(wide)) + 2;
}

void RenderSunVisibility(const GBuffer& gb, const FrameContext& frame, const SunCascades& cascades,
                         const ShadowAtlasView& atlas, const ShadowFilter& filter, vec3 toSun, Plane<float>* out,
                         SunShadowPassStats* stats, bool reference) {
  if (out->width() != gb.width || out->height() != gb.height) out->Allocate(gb.width, gb.height);
  GLOAM_CHECK(out->rowStride() == gb.depth.rowStride());
  GLOAM_CHECK(cascades.count == 0 || (atlas.res == cascades.resolution && atlas.maps >= cascades.count));
  shadow_detail::SunRowContext c = shadow_detail::SunContext(gb, frame, cascades, toSun);
  c.atlas = atlas;
  c.filter = filter;
  c.out = out->data();
  const int bands = (gb.height + shadow_detail::kSunBandRows - 1) / shadow_detail::kSunBandRows;
  std::vector<long> lookups(size_t(bands), 0), wide(size_t(bands), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, bands), [&](const tbb::blocked_range<int>& range) {
    TraceTask task("shadow.lookup.rows");
    for (int b = range.begin(); b < range.end(); ++b) {
      const int y0 = b * shadow_detail::kSunBandRows, y1 = std::min(gb.height, y0 + shadow_detail::kSunBandRows);
      long n = 0, w = 0;
      if (reference)
        for (int y = y0; y < y1; ++y) n += shadow_detail::SunRowScalar(c, y, &w);
      else
        n = shadow_detail::SunBand(c, y0, y1, &w);
      lookups[size_t(b)] = n;
      wide[size_t(b)] = w;
    }
  });
  if (stats) {
    *stats = {};
    for (int b = 0; b < bands; ++b) stats->lookups += uint64_t(lookups[size_t(b)]), stats->wide += uint64_t(wide[size_t(b)]);
  }
}

}  // namespace gloam
