// The scalar reference rasterizer (raster.h). Deliberately naive: no bins, no tiles, no blocks,
// no SIMD; coverage straight from the int64 edge function definition. Its shading formulas are
// the scalar twins of kernels.cc, operation for operation, so tests can demand identical bits.
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/color.h"
#include "raster/raster.h"
#include "raster/setup.h"
#include "simd/math_scalar.h"

namespace gloam {
using namespace raster;

namespace {

float EvalPlane(const float* p, float fx, float fy) { return (p[0] + p[1] * fx) + p[2] * fy; }
float Lerp(float a, float b, float t) { return a + t * (b - a); }
float Interp(float a0, float d1, float d2, float b1, float b2) { return (a0 + b1 * d1) + b2 * d2; }

void SampleTrilinear(const TexView& t, float u, float v, float dudx, float dvdx, float dudy, float dvdy,
                     float rgba[4]) {
  const float ax = dudx * t.widthF[0], ay = dvdx * t.heightF[0];
  const float bx = dudy * t.widthF[0], by = dvdy * t.heightF[0];
  const float ra = ax * ax + ay * ay, rb = bx * bx + by * by;
  // Comparisons, as in the SIMD kernel: NaN takes the same branch everywhere.
  float rho2 = ra > rb ? ra : rb;
  rho2 = rho2 > 1e-30f ? rho2 : 1e-30f;
  rho2 = rho2 < 1e30f ? rho2 : 1e30f;
  float lod = 0.5f * scalar::Log2(rho2);
  lod = std::min(std::max(lod, 0.0f), float(t.levels - 1));
  const float l0f = std::floor(lod);
  const float frac = lod - l0f;
  const int l0 = int(l0f), l1 = std::min(l0 + 1, t.levels - 1);
  const float inf = std::numeric_limits<float>::infinity();
  const float uf = std::abs(u) < inf ? u : 0.0f, vf = std::abs(v) < inf ? v : 0.0f;
  const float su = WrapCoord(uf, t.wrapS), sv = WrapCoord(vf, t.wrapT);
  float a[4], b[4];
  Bilinear(t, l0, su, sv, a);
  Bilinear(t, l1, su, sv, b);
  for (int k = 0; k < 4; ++k) rgba[k] = Lerp(a[k], b[k], frac);
}

}  // namespace

void RasterizeReference(const Scene& scene, const FrameContext& frame, const RasterOptions& options,
                        GBuffer& gb, RasterStats* statsOut) {
  RasterStats stats;
  const Viewport vp = Viewport::Make(frame.width, frame.height);
  if (gb.width != frame.width || gb.height != frame.height) gb.Allocate(frame.width, frame.height);
  gb.Clear();
  std::vector<TexView> texViews;
  std::vector<std::vector<uint32_t>> texStorage;
  BuildTexViews(scene, texViews, texStorage);
  std::vector<DrawInfo> draws;
  BuildDraws(scene, frame, texViews, draws, &stats.instancesCulled, options.cullBackFaces, nullptr, options.skipInstance);
  stats.instancesDrawn = draws.size();
  FrameVertices verts;
  TransformAllVertices(draws, vp, verts);
  std::vector<TriSetup> tris;
  std::vector<SnappedTriangle> snapped;
  SetupCounters counters;
  for (uint32_t di = 0; di < draws.size(); ++di) {
    const DrawInfo& draw = draws[di];
    const Mesh& mesh = *draw.mesh;
    stats.trianglesIn += mesh.triangleCount();
    for (uint32_t prim = 0; prim < mesh.triangleCount(); ++prim) {
      tris.clear();
      snapped.clear();
      const uint32_t o = draw.vertexOffset;
      SetupTriangle(verts, o + mesh.indices[3 * prim], o + mesh.indices[3 * prim + 1], o + mesh.indices[3 * prim + 2],
                    draw, di, prim, vp, tris, counters, &snapped);
      for (size_t ti = 0; ti < tris.size(); ++ti) {
        const TriSetup& t = tris[ti];
        ShadeConst sc;
        ComputeShadeConst(t, draw, &sc);
        const ShadeMaterial& sm0 = *sc.mat;
        for (int py = t.y0; py <= t.y1; ++py) {
          for (int px = t.x0; px <= t.x1; ++px) {
            const bool inside = CoversPixel(snapped[ti], px, py);
            if (!inside) continue;
            const float fx = float(px - t.x0), fy = float(py - t.y0);
            const float z = EvalPlane(t.plane[kPlaneDepth], fx, fy);
            if (!(z > gb.depth.at(px, py))) continue;
            if (options.depthOnly && !(sm0.tex && sm0.alphaMask)) {
              gb.depth.at(px, py) = z;
              gb.coverage.at(px, py) = 1;
              ++stats.fragmentsPassed;
              continue;
            }
            const float w = EvalPlane(t.plane[kPlaneW], fx, fy);
            const float invW = 1.0f / w;
            const float b1 = EvalPlane(t.plane[kPlaneP1], fx, fy) * invW;
            const float b2 = EvalPlane(t.plane[kPlaneP2], fx, fy) * invW;
            const ShadeTri& st = sc.tri;
            const ShadeMaterial& sm = *sc.mat;
            float albedo[3] = {sm.base[0], sm.base[1], sm.base[2]};
            if (sm.hasColor)
              for (int k = 0; k < 3; ++k) albedo[k] = albedo[k] * Interp(st.c0[k], st.cd1[k], st.cd2[k], b1, b2);
            if (sm.tex) {
              const float u = Interp(st.uv0[0], st.uvd1[0], st.uvd2[0], b1, b2);
              const float v = Interp(st.uv0[1], st.uvd1[1], st.uvd2[1], b1, b2);
              const float dudx = (st.dUdx - u * st.dWdx) * invW, dudy = (st.dUdy - u * st.dWdy) * invW;
              const float dvdx = (st.dVdx - v * st.dWdx) * invW, dvdy = (st.dVdy - v * st.dWdy) * invW;
              float rgba[4];
              SampleTrilinear(*sm.tex, u, v, dudx, dvdx, dudy, dvdy, rgba);
              for (int k = 0; k < 3; ++k) albedo[k] = albedo[k] * rgba[k];
              if (sm.alphaMask && !(sm.base[3] * rgba[3] >= sm.alphaCutoff)) continue;
            }
            if (options.depthOnly) {
              gb.depth.at(px, py) = z;
              gb.coverage.at(px, py) = 1;
              ++stats.fragmentsPassed;
              continue;
            }
            float n[3];
            for (int k = 0; k < 3; ++k) n[k] = Interp(st.n0[k], st.nd1[k], st.nd2[k], b1, b2);
            const float len2 = (n[0] * n[0] + n[1] * n[1]) + n[2] * n[2];
            const float inv = (len2 > 0.0f ? 1.0f / std::sqrt(len2) : 0.0f) * st.normalSign;
            gb.depth.at(px, py) = z;
            gb.normalX.at(px, py) = n[0] * inv;
            gb.normalY.at(px, py) = n[1] * inv;
            gb.normalZ.at(px, py) = n[2] * inv;
            gb.albedoR.at(px, py) = albedo[0];
            gb.albedoG.at(px, py) = albedo[1];
            gb.albedoB.at(px, py) = albedo[2];
            gb.roughness.at(px, py) = sm.roughness;
            gb.metalness.at(px, py) = sm.metalness;
            gb.materialId.at(px, py) = sm.materialId;
            gb.instanceId.at(px, py) = sm.instanceId;
            gb.primitiveId.at(px, py) = st.primitiveId;
            gb.coverage.at(px, py) = 1;
            ++stats.fragmentsPassed;
          }
        }
      }
    }
  }
  stats.trianglesClipped = counters.clipped;
  stats.trianglesSetUp = counters.setUp;
  if (statsOut) *statsOut = stats;
}

}  // namespace gloam
