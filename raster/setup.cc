// Per-triangle setup shared by the binned rasterizer and the reference. See setup.h and
// fixed_point.h for the formats; every float expression here is evaluated once per triangle.
#include "raster/setup.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/color.h"

namespace gloam::raster {

Viewport Viewport::Make(int width, int height) {
  Viewport vp;
  vp.width = width;
  vp.height = height;
  vp.fw = float(width);
  vp.fh = float(height);
  vp.guardX = 1.0f + 2.0f * float(kGuardBandPixels) / vp.fw;
  vp.guardY = 1.0f + 2.0f * float(kGuardBandPixels) / vp.fh;
  return vp;
}

void FrameVertices::Resize(size_t n) {
  for (auto* v : {&depth, &invW}) v->resize(n);
  X.resize(n);
  Y.resize(n);
  outcode.resize(n);
}

uint8_t Outcode(float x, float y, float z, float w, const Viewport& vp) {
  const float gxw = vp.guardX * w, gyw = vp.guardY * w;
  uint8_t code = 0;
  if (z > w || !(w > 0.0f)) code |= kOutNear;
  if (z < 0.0f) code |= kOutFar;
  if (x > gxw) code |= kOutRight;
  if (x < -gxw) code |= kOutLeft;
  if (y > gyw) code |= kOutTop;
  if (y < -gyw) code |= kOutBottom;
  return code;
}

ScreenVertex ProjectToScreen(const ClipVertex& v, const Viewport& vp) {
  ScreenVertex s;
  const float ndcX = v.x / v.w, ndcY = v.y / v.w;
  const float sx = (ndcX * 0.5f + 0.5f) * vp.fw;
  const float sy = (0.5f - ndcY * 0.5f) * vp.fh;
  s.X = int32_t(std::floor(sx * 256.0f + 0.5f));
  s.Y = int32_t(std::floor(sy * 256.0f + 0.5f));
  s.depth = v.z / v.w;
  s.invW = 1.0f / v.w;
  s.b1 = v.b1;
  s.b2 = v.b2;
  return s;
}

void TransformPoint(const float* m, float x, float y, float z, float out[4]) {
  for (int r = 0; r < 4; ++r) out[r] = ((m[r] * x + m[4 + r] * y) + m[8 + r] * z) + m[12 + r];
}

void TransformNormal(const float* m, float x, float y, float z, float out[3]) {
  float w[3];
  for (int r = 0; r < 3; ++r) w[r] = (m[r] * x + m[3 + r] * y) + m[6 + r] * z;
  const float len2 = (w[0] * w[0] + w[1] * w[1]) + w[2] * w[2];
  const float inv = len2 > 0.0f ? 1.0f / std::sqrt(len2) : 0.0f;
  for (int r = 0; r < 3; ++r) out[r] = w[r] * inv;
}

void TransformVertex(const DrawInfo& draw, uint32_t i, const Viewport& vp, FrameVertices& out) {
  const Mesh& mesh = *draw.mesh;
  float c[4];
  TransformPoint(draw.clipFromObject, mesh.px[i], mesh.py[i], mesh.pz[i], c);
  const size_t o = size_t(draw.vertexOffset) + i;
  out.depth[o] = c[2] / c[3];
  out.invW[o] = 1.0f / c[3];
  out.outcode[o] = Outcode(c[0], c[1], c[2], c[3], vp);
  out.X[o] = kOutsideX;  // outside vertices can be far beyond int32 when projected
  out.Y[o] = 0;
  if (out.outcode[o] == 0) {
    const ScreenVertex s = ProjectToScreen({c[0], c[1], c[2], c[3], 0, 0}, vp);
    out.X[o] = s.X;
    out.Y[o] = s.Y;
  }
}

void TransformAllVertices(const std::vector<DrawInfo>& draws, const Viewport& vp, FrameVertices& out) {
  size_t total = 0;
  for (const DrawInfo& d : draws) total += d.mesh->vertexCount();
  out.Resize(total);
  for (const DrawInfo& d : draws)
    for (uint32_t i = 0; i < d.mesh->vertexCount(); ++i) TransformVertex(d, i, vp, out);
}

namespace {

// Signed distance of a clip vertex to clip plane `bit` (inside >= 0); matches Outcode's tests.
float PlaneDistance(const ClipVertex& v, int bit, const Viewport& vp) {
  switch (bit) {
    case kOutNear: return v.w - v.z;
    case kOutFar: return v.z;
    case kOutRight: return vp.guardX * v.w - v.x;
    case kOutLeft: return vp.guardX * v.w + v.x;
    case kOutTop: return vp.guardY * v.w - v.y;
    default: return vp.guardY * v.w + v.y;
  }
}

bool Less(const ClipVertex& a, const ClipVertex& b) {
  const float ka[6] = {a.x, a.y, a.z, a.w, a.b1, a.b2}, kb[6] = {b.x, b.y, b.z, b.w, b.b1, b.b2};
  for (int i = 0; i < 6; ++i)
    if (ka[i] != kb[i]) return ka[i] < kb[i];
  return false;
}

// The point where segment PQ crosses plane `bit`, computed from the canonically first endpoint so
// two triangles sharing the edge get the identical point whichever way they walk it.
ClipVertex Intersect(const ClipVertex& p, const ClipVertex& q, int bit, const Viewport& vp) {
  const ClipVertex& a = Less(p, q) ? p : q;
  const ClipVertex& b = Less(p, q) ? q : p;
  const float da = PlaneDistance(a, bit, vp), db = PlaneDistance(b, bit, vp);
  const float t = da / (da - db);
  ClipVertex r;
  r.x = a.x + t * (b.x - a.x);
  r.y = a.y + t * (b.y - a.y);
  r.z = a.z + t * (b.z - a.z);
  r.w = a.w + t * (b.w - a.w);
  r.b1 = a.b1 + t * (b.b1 - a.b1);
  r.b2 = a.b2 + t * (b.b2 - a.b2);
  return r;
}

// Frame-vertex indices of the original triangle, for its attributes.
struct Corners {
  uint32_t i[3];
};

void SetupScreenTriangle(const Corners& corners, ScreenVertex v0, ScreenVertex v1, ScreenVertex v2, const DrawInfo& draw,
                         uint32_t drawIndex, uint32_t prim, const Viewport& vp,
                         std::vector<TriSetup>& out, SetupCounters& counters,
                         std::vector<SnappedTriangle>* snapped) {
  int64_t det = int64_t(v1.X - v0.X) * (v2.Y - v0.Y) - int64_t(v2.X - v0.X) * (v1.Y - v0.Y);
  if (det == 0) return;
  // glTF front faces are counter-clockwise in NDC (y up), i.e. det < 0 in y-down screen space;
  // a mirroring instance transform flips that.
  const bool front = (det < 0) != draw.mirrored;
  if (!front && draw.cullBackFaces) return;
  if (det < 0) {
    std::swap(v1, v2);
    det = -det;
  }
  const int32_t minX = std::min({v0.X, v1.X, v2.X}), maxX = std::max({v0.X, v1.X, v2.X});
  const int32_t minY = std::min({v0.Y, v1.Y, v2.Y}), maxY = std::max({v0.Y, v1.Y, v2.Y});
  const int64_t px0 = std::max<int64_t>(0, CeilDiv256(int64_t(minX) - 128));
  const int64_t px1 = std::min<int64_t>(vp.width - 1, FloorDiv256(int64_t(maxX) - 128));
  const int64_t py0 = std::max<int64_t>(0, CeilDiv256(int64_t(minY) - 128));
  const int64_t py1 = std::min<int64_t>(vp.height - 1, FloorDiv256(int64_t(maxY) - 128));
  if (px0 > px1 || py0 > py1) return;  // covers no pixel centre

  TriSetup& t = out.emplace_back();  // filled in place: no copy of the 176-byte record
  const ScreenVertex* v[3] = {&v0, &v1, &v2};
  if (snapped) snapped->push_back({{v0.X, v1.X, v2.X}, {v0.Y, v1.Y, v2.Y}});
  for (int i = 0; i < 3; ++i) {
    const ScreenVertex& a = *v[(i + 1) % 3];
    const ScreenVertex& b = *v[(i + 2) % 3];
    const int64_t dx = int64_t(b.X) - a.X, dy = int64_t(b.Y) - a.Y;
    const bool topLeft = (dy == 0 && dx > 0) || dy < 0;
    const int64_t k = dx * (128 - int64_t(a.Y)) - dy * (128 - int64_t(a.X));
    t.A[i] = int32_t(-dy);
    t.B[i] = int32_t(dx);
    t.Q[i] = FloorDiv256(k - (topLeft ? 0 : 1));
  }
  t.x0 = int16_t(px0);
  t.y0 = int16_t(py0);
  t.x1 = int16_t(px1);
  t.y1 = int16_t(py1);

  // Plane equations, stored at the bounding box's first pixel centre. Float is enough: the
  // inputs are float, the gradient uses one reciprocal of the exact integer det.
  const float x0 = float(v0.X) * (1.0f / 256.0f), y0 = float(v0.Y) * (1.0f / 256.0f);
  const float dx1 = float(v1.X - v0.X) * (1.0f / 256.0f), dy1 = float(v1.Y - v0.Y) * (1.0f / 256.0f);
  const float dx2 = float(v2.X - v0.X) * (1.0f / 256.0f), dy2 = float(v2.Y - v0.Y) * (1.0f / 256.0f);
  const float invDet = 65536.0f / float(det);
  const float refX = (float(px0) + 0.5f) - x0, refY = (float(py0) + 0.5f) - y0;
  auto plane = [&](float a0, float a1, float a2, float* p) {
    const float dv1 = a1 - a0, dv2 = a2 - a0;
    const float gx = (dv1 * dy2 - dv2 * dy1) * invDet;
    const float gy = (dx1 * dv2 - dx2 * dv1) * invDet;
    p[0] = (a0 + gx * refX) + gy * refY;
    p[1] = gx;
    p[2] = gy;
  };
  plane(v0.depth, v1.depth, v2.depth, t.plane[kPlaneDepth]);
  plane(v0.invW, v1.invW, v2.invW, t.plane[kPlaneW]);
  plane(v0.b1 * v0.invW, v1.b1 * v1.invW, v2.b1 * v2.invW, t.plane[kPlaneP1]);
  plane(v0.b2 * v0.invW, v1.b2 * v1.invW, v2.b2 * v2.invW, t.plane[kPlaneP2]);
  t.draw = drawIndex;
  t.prim = prim;
  t.flags = (front ? 0u : uint32_t(kTriBackFace)) | (draw.alphaTest ? uint32_t(kTriAlphaTest) : 0u);
  const Mesh& mesh = *draw.mesh;
  const bool hasUv = !mesh.u.empty();
  for (int k = 0; k < 3; ++k) {
    const uint32_t i = corners.i[k];
    const uint32_t m = i - draw.vertexOffset;
    TransformNormal(draw.worldNormalFromObject, mesh.nx[m], mesh.ny[m], mesh.nz[m], t.n[k]);
    t.uv[k][0] = hasUv ? mesh.u[m] : 0.0f;
    t.uv[k][1] = hasUv ? mesh.v[m] : 0.0f;
  }
  ++counters.setUp;
}

}  // namespace

void SetupTriangle(const FrameVertices& verts, uint32_t i0, uint32_t i1, uint32_t i2,
                   const DrawInfo& draw, uint32_t drawIndex, uint32_t prim, const Viewport& vp,
                   std::vector<TriSetup>& out, SetupCounters& counters, std::vector<SnappedTriangle>* snapped) {
  const uint8_t o0 = verts.outcode[i0], o1 = verts.outcode[i1], o2 = verts.outcode[i2];
  if ((o0 & o1 & o2) != 0) return;  // entirely outside one plane
  const uint32_t idx[3] = {i0, i1, i2};
  const Corners corners{{i0, i1, i2}};
  if ((o0 | o1 | o2) == 0) {
    ScreenVertex s[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = idx[k];
      s[k] = {verts.X[i], verts.Y[i], verts.depth[i], verts.invW[i], k == 1 ? 1.0f : 0.0f, k == 2 ? 1.0f : 0.0f};
    }
    SetupScreenTriangle(corners, s[0], s[1], s[2], draw, drawIndex, prim, vp, out, counters, snapped);
    return;
  }
  // Sutherland-Hodgman in homogeneous clip space against the planes some vertex is outside of,
  // in a fixed plane order. The polygon keeps the triangle's winding; it is emitted as a fan.
  ++counters.clipped;
  ClipVertex poly[2][kMaxClipVertices];
  int n = 3;
  for (int k = 0; k < 3; ++k) {
    const uint32_t i = idx[k];
    const uint32_t m = i - draw.vertexOffset;
    float c[4];
    TransformPoint(draw.clipFromObject, draw.mesh->px[m], draw.mesh->py[m], draw.mesh->pz[m], c);
    poly[0][k] = {c[0], c[1], c[2], c[3], k == 1 ? 1.0f : 0.0f, k == 2 ? 1.0f : 0.0f};
  }
  int cur = 0;
  const uint8_t planes = o0 | o1 | o2;
  for (int bit = 1; bit <= kOutBottom; bit <<= 1) {
    if (!(planes & bit)) continue;
    const ClipVertex* in = poly[cur];
    ClipVertex* outPoly = poly[cur ^ 1];
    int m = 0;
    for (int k = 0; k < n; ++k) {
      const ClipVertex& p = in[k];
      const ClipVertex& q = in[(k + 1) % n];
      const bool pin = PlaneDistance(p, bit, vp) >= 0.0f, qin = PlaneDistance(q, bit, vp) >= 0.0f;
      if (m + 2 > kMaxClipVertices) return;  // degenerate beyond repair: drop (setup.h)
      if (pin) outPoly[m++] = p;
      if (pin != qin) outPoly[m++] = Intersect(p, q, bit, vp);
    }
    n = m;
    cur ^= 1;
    if (n < 3) return;
  }
  ScreenVertex s[kMaxClipVertices];
  for (int k = 0; k < n; ++k) {
    if (!(poly[cur][k].w > 0.0f)) return;
    s[k] = ProjectToScreen(poly[cur][k], vp);
  }
  for (int k = 1; k + 1 < n; ++k)
    SetupScreenTriangle(corners, s[0], s[k], s[k + 1], draw, drawIndex, prim, vp, out, counters, snapped);
}

bool CoversPixel(const SnappedTriangle& t, int px, int py) {
  const int64_t PX = 256 * int64_t(px) + 128, PY = 256 * int64_t(py) + 128;
  for (int i = 0; i < 3; ++i) {
    const int64_t ax = t.X[(i + 1) % 3], ay = t.Y[(i + 1) % 3];
    const int64_t dx = t.X[(i + 2) % 3] - ax, dy = t.Y[(i + 2) % 3] - ay;
    const int64_t e = dx * (PY - ay) - dy * (PX - ax);
    const bool topLeft = (dy == 0 && dx > 0) || dy < 0;
    if (!(e > 0 || (e == 0 && topLeft))) return false;
  }
  return true;
}

void ComputeShadeConst(const TriSetup& t, const DrawInfo& draw, ShadeConst* sc) {
  const Mesh& mesh = *draw.mesh;
  ShadeTri* s = &sc->tri;
  for (int r = 0; r < 3; ++r) {
    s->n0[r] = t.n[0][r];
    s->nd1[r] = t.n[1][r] - t.n[0][r];
    s->nd2[r] = t.n[2][r] - t.n[0][r];
  }
  for (int r = 0; r < 2; ++r) {
    s->uv0[r] = t.uv[0][r];
    s->uvd1[r] = t.uv[1][r] - t.uv[0][r];
    s->uvd2[r] = t.uv[2][r] - t.uv[0][r];
  }
  if (draw.shade.hasColor) {
    const uint32_t* tri = &mesh.indices[size_t(t.prim) * 3];
    const std::vector<float>* ch[3] = {&mesh.cr, &mesh.cg, &mesh.cb};
    for (int r = 0; r < 3; ++r) {
      const float a = (*ch[r])[tri[0]], b = (*ch[r])[tri[1]], c = (*ch[r])[tri[2]];
      s->c0[r] = a;
      s->cd1[r] = b - a;
      s->cd2[r] = c - a;
    }
  }  // else the colour fields are never read
  const float* pw = t.plane[kPlaneW];
  const float* p1 = t.plane[kPlaneP1];
  const float* p2 = t.plane[kPlaneP2];
  s->dWdx = pw[1];
  s->dWdy = pw[2];
  if (draw.shade.tex) {  // else the uv derivatives are never read
    s->dUdx = (s->uv0[0] * pw[1] + s->uvd1[0] * p1[1]) + s->uvd2[0] * p2[1];
    s->dUdy = (s->uv0[0] * pw[2] + s->uvd1[0] * p1[2]) + s->uvd2[0] * p2[2];
    s->dVdx = (s->uv0[1] * pw[1] + s->uvd1[1] * p1[1]) + s->uvd2[1] * p2[1];
    s->dVdy = (s->uv0[1] * pw[2] + s->uvd1[1] * p1[2]) + s->uvd2[1] * p2[2];
  }
  for (int r = 0; r < 3; ++r) {
    s->planeW[r] = pw[r];
    s->planeP1[r] = p1[r];
    s->planeP2[r] = p2[r];
  }
  s->x0 = t.x0;
  s->y0 = t.y0;
  s->normalSign = (t.flags & kTriBackFace) ? -1.0f : 1.0f;
  s->draw = t.draw;
  s->primitiveId = t.prim;
  sc->mat = &draw.shade;
}

float WrapCoord(float u, WrapMode mode) {
  if (mode == WrapMode::Repeat) return u - std::floor(u);
  if (mode == WrapMode::ClampToEdge) return std::min(std::max(u, 0.0f), 1.0f);
  const float t = u - 2.0f * std::floor(u * 0.5f);
  return t > 1.0f ? 2.0f - t : t;
}

namespace {
float Lerp(float a, float b, float t) { return a + t * (b - a); }

void AxisTexels(float uw, int32_t size, WrapMode mode, int32_t* x0, int32_t* x1, float* frac) {
  const float x = uw * float(size) - 0.5f;
  const float xf = std::floor(x);
  *frac = x - xf;
  int32_t a = int32_t(xf), b = a + 1;
  if (mode == WrapMode::Repeat) {
    if (a < 0) a += size;
    if (b >= size) b -= size;
  } else {
    a = std::max(a, 0);
    b = std::min(b, size - 1);
  }
  *x0 = a;
  *x1 = b;
}

void Fetch(const TexView& t, int32_t index, float rgba[4]) {
  const uint32_t texel = t.texels[index];
  const uint32_t c[4] = {texel & 0xFF, (texel >> 8) & 0xFF, (texel >> 16) & 0xFF, texel >> 24};
  for (int k = 0; k < 3; ++k) rgba[k] = t.srgb ? SrgbToLinear(uint8_t(c[k])) : float(int32_t(c[k])) / 255.0f;
  rgba[3] = float(int32_t(c[3])) / 255.0f;
}
}  // namespace

void Bilinear(const TexView& t, int level, float su, float sv, float rgba[4]) {
  const int32_t w = t.width[level], h = t.height[level], off = t.offset[level];
  int32_t x0, x1, y0, y1;
  float fx, fy;
  AxisTexels(su, w, t.wrapS, &x0, &x1, &fx);
  AxisTexels(sv, h, t.wrapT, &y0, &y1, &fy);
  float c00[4], c10[4], c01[4], c11[4];
  Fetch(t, off + y0 * w + x0, c00);
  Fetch(t, off + y0 * w + x1, c10);
  Fetch(t, off + y1 * w + x0, c01);
  Fetch(t, off + y1 * w + x1, c11);
  for (int k = 0; k < 4; ++k) rgba[k] = Lerp(Lerp(c00[k], c10[k], fx), Lerp(c01[k], c11[k], fx), fy);
}

void BuildTexViews(const Scene& scene, std::vector<TexView>& views,
                   std::vector<std::vector<uint32_t>>& storage) {
  views.assign(scene.textures.size(), TexView{});
  storage.resize(scene.textures.size());
  for (size_t i = 0; i < scene.textures.size(); ++i) {
    const Texture& tex = scene.textures[i];
    TexView& v = views[i];
    std::vector<uint32_t>& all = storage[i];
    all.clear();
    v.levels = int(std::min<size_t>(tex.mips.size(), 16));
    for (int l = 0; l < v.levels; ++l) {
      const TextureMip& m = tex.mips[l];
      v.offset[l] = int32_t(all.size());
      v.width[l] = m.width;
      v.height[l] = m.height;
      v.widthF[l] = float(m.width);
      v.heightF[l] = float(m.height);
      all.insert(all.end(), m.texels.begin(), m.texels.end());
    }
    v.texels = all.data();
    v.srgb = tex.srgb;
    v.wrapS = tex.wrapS;
    v.wrapT = tex.wrapT;
    if (v.levels == 0) v.texels = nullptr;
  }
}

void BuildDraws(const Scene& scene, const FrameContext& frame, const std::vector<TexView>& texViews,
                std::vector<DrawInfo>& draws, uint64_t* culled, bool cullBackFaces, const double* ndcRect,
                uint32_t skipInstance) {
  const double rx0 = ndcRect ? ndcRect[0] : -1.0, ry0 = ndcRect ? ndcRect[1] : -1.0;
  const double rx1 = ndcRect ? ndcRect[2] : 1.0, ry1 = ndcRect ? ndcRect[3] : 1.0;
  draws.clear();
  uint64_t culledCount = 0;
  uint32_t vertexOffset = 0;
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Mesh& mesh = scene.meshes[inst.mesh];
    if (mesh.triangleCount() == 0 || i == skipInstance) continue;
    const dmat4 clipFromObject = frame.clipFromWorld * inst.worldFromObject;
    // Frustum culling: all 8 corners of the object-space box outside one clip plane.
    uint32_t allOut = 0x3F;
    for (int c = 0; c < 8; ++c) {
      const glm::dvec4 p = clipFromObject * glm::dvec4(c & 1 ? mesh.bounds.hi.x : mesh.bounds.lo.x,
                                                      c & 2 ? mesh.bounds.hi.y : mesh.bounds.lo.y,
                                                      c & 4 ? mesh.bounds.hi.z : mesh.bounds.lo.z, 1.0);
      uint32_t code = 0;
      if (p.z > p.w) code |= 1;
      if (p.z < 0) code |= 2;
      if (p.x > rx1 * p.w) code |= 4;
      if (p.x < rx0 * p.w) code |= 8;
      if (p.y > ry1 * p.w) code |= 16;
      if (p.y < ry0 * p.w) code |= 32;
      allOut &= code;
    }
    if (allOut) {
      ++culledCount;
      continue;
    }
    if (IsCutOutEverywhere(scene, mesh)) {
      ++culledCount;
      continue;
    }
    DrawInfo d;
    d.instance = i;
    d.mesh = &mesh;
    d.materialIndex = mesh.material;
    d.material = &scene.materials[mesh.material];
    d.cullBackFaces = cullBackFaces && !d.material->doubleSided;
    d.baseColor = d.material->baseColorTexture >= 0 && texViews[d.material->baseColorTexture].texels
                      ? &texViews[d.material->baseColorTexture]
                      : nullptr;
    d.alphaTest = d.material->alphaMode == AlphaMode::Mask && d.baseColor && !mesh.u.empty();
    ShadeMaterial& sm = d.shade;
    sm.hasUv = !mesh.u.empty();
    sm.hasColor = !mesh.cr.empty();
    for (int r = 0; r < 4; ++r) sm.base[r] = d.material->baseColorFactor[r];
    sm.roughness = d.material->roughness;
    sm.metalness = d.material->metallic;
    sm.alphaMask = d.material->alphaMode == AlphaMode::Mask;
    sm.alphaCutoff = d.material->alphaCutoff;
    sm.tex = sm.hasUv ? d.baseColor : nullptr;
    sm.materialId = d.materialIndex;
    sm.instanceId = d.instance;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) d.clipFromObject[c * 4 + r] = float(clipFromObject[c][r]);
    const glm::dmat3 m3(inst.worldFromObject);
    const glm::dmat3 nrm = glm::transpose(glm::inverse(m3));
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) d.worldNormalFromObject[c * 3 + r] = float(nrm[c][r]);
    d.mirrored = glm::determinant(m3) < 0;
    d.vertexOffset = vertexOffset;
    vertexOffset += mesh.vertexCount();
    draws.push_back(d);
  }
  if (culled) *culled = culledCount;
}

}  // namespace gloam::raster
