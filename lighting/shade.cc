// The shading pass (shade.h): its scalar twin and its driver.
#include "lighting/shade.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/bsdf.h"
#include "core/check.h"
#include "core/pixel.h"
#include "simd/math_scalar.h"
#include "core/trace.h"
#include "lighting/shade_kernels.h"

namespace gloam {

ShadeLight MakeShadeLight(const PunctualLight& l) {
  ShadeLight s;
  for (int k = 0; k < 3; ++k) {
    s.position[k] = l.position[k];
    s.direction[k] = l.direction[k];
    s.intensity[k] = l.intensity[k];
  }
  s.invRange2 = InvRange2(l);
  s.spot = MakeSpotConstants(l);
  s.isSpot = l.type == PunctualType::Spot;
  return s;
}

ShadeAreaLight MakeShadeAreaLight(const AreaLight& l) {
  ShadeAreaLight s;
  for (size_t t = 0; t + 2 < l.triangles.size(); t += 3) {
    const vec3 a = l.triangles[t], b = l.triangles[t + 1], c = l.triangles[t + 2];
    for (const vec3& v : {a, b, c})
      for (int k = 0; k < 3; ++k) s.triangles.push_back(v[k]);
    const dvec3 nd = glm::cross(dvec3(b) - dvec3(a), dvec3(c) - dvec3(a));
    const double len = glm::length(nd);
    const dvec3 centroid = (dvec3(a) + dvec3(b) + dvec3(c)) / 3.0;
    for (int k = 0; k < 3; ++k) {
      s.normals.push_back(float(nd[k]));
      s.unitNormals.push_back(len > 0 ? float(nd[k] / len) : 0.0f);
      s.centroids.push_back(float(centroid[k]));
    }
    s.areas.push_back(float(0.5 * len));
  }
  for (int k = 0; k < 3; ++k) {
    s.radiance[k] = l.radiance[k];
    s.centroid[k] = l.centroid[k];
    s.normal[k] = l.normal[k];
  }
  s.twoSided = l.twoSided;
  s.area = l.area;
  s.shadowOffset = AreaShadowOffset(l);
  return s;
}

float AreaShadowOffset(const AreaLight& l) { return std::max(0.005f, 0.02f * std::sqrt(l.area)); }

namespace shade_detail {
namespace {

inline float Dot(const float* a, const float* b) { return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]; }
inline void Normalize(const float* s, float* out) {
  const float inv = 1.0f / std::sqrt(std::max(Dot(s, s), kMinLen2));
  for (int k = 0; k < 3; ++k) out[k] = s[k] * inv;
}

}  // namespace

float AreaIrradianceScalar(const ShadeAreaLight& l, const float* p, const float* n) {
  float e = 0;
  const size_t count = l.triangles.size() / 9;
  for (size_t t = 0; t < count; ++t) {
    const float* v = &l.triangles[9 * t];
    const float* ct = &l.centroids[3 * t];
    const float dc[3] = {ct[0] - p[0], ct[1] - p[1], ct[2] - p[2]};
    const float r2 = Dot(dc, dc);
    if (r2 > kAreaFarField * l.areas[t]) {
      const float cp = Dot(n, dc), cl0 = -Dot(&l.unitNormals[3 * t], dc);
      const float cl = l.twoSided ? std::abs(cl0) : cl0;
      if (cp > 0.0f && cl > 0.0f) e = e + ((cp * cl) / (r2 * r2)) * l.areas[t];
      continue;
    }
    float q[3][3], d[3];
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) q[k][c] = v[3 * k + c] - p[c];
      d[k] = Dot(n, q[k]);
    }
    const float toP[3] = {-q[0][0], -q[0][1], -q[0][2]};
    const float side = Dot(&l.normals[3 * t], toP);
    if (!(side > 0.0f) && !l.twoSided) continue;
    float slot[6][3];
    bool kept[6];
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3;
      const float da = d[k], db = d[k1];
      const float f = da / (da - db);
      for (int c = 0; c < 3; ++c) {
        slot[2 * k][c] = q[k][c];
        slot[2 * k + 1][c] = q[k][c] + (q[k1][c] - q[k][c]) * f;
      }
      kept[2 * k] = da >= 0.0f;
      kept[2 * k + 1] = (da >= 0.0f) != (db >= 0.0f);
    }
    int last = -1;
    for (int k = 0; k < 6; ++k)
      if (kept[k]) last = k;
    if (last < 0) continue;
    float run[3] = {slot[last][0], slot[last][1], slot[last][2]};
    float u[6][3];
    for (int k = 0; k < 6; ++k) {
      if (kept[k])
        for (int c = 0; c < 3; ++c) run[c] = slot[k][c];
      Normalize(run, u[k]);
    }
    float sum = 0;
    for (int k = 0; k < 6; ++k) {
      const int k1 = (k + 1) % 6;
      const float chord[3] = {u[k][0] - u[k1][0], u[k][1] - u[k1][1], u[k][2] - u[k1][2]};
      const float theta = scalar::UnitAngle(Dot(u[k], u[k1]), Dot(chord, chord));
      const float g[3] = {u[k][1] * u[k1][2] - u[k][2] * u[k1][1], u[k][2] * u[k1][0] - u[k][0] * u[k1][2],
                          u[k][0] * u[k1][1] - u[k][1] * u[k1][0]};
      const float ng = Dot(n, g) * (1.0f / std::sqrt(std::max(Dot(g, g), 1e-30f)));
      sum = sum + (kept[k1] ? theta * ng : 0.0f);
    }
    e = e + std::abs(sum) * 0.5f;
  }
  return e;
}

// The light's area projected along w (from p to its centroid, unit), facing sides only:
// 1/2 Sum_t max(-cross_t . w, 0) (|.| when two-sided).
float ProjectedArea(const ShadeAreaLight& l, const float* w) {
  float sum = 0;
  for (size_t t = 0; t < l.normals.size() / 3; ++t) {
    const float c = -Dot(&l.normals[3 * t], w);
    sum = sum + (l.twoSided ? std::abs(c) : std::max(c, 0.0f));
  }
  return sum * 0.5f;
}

}  // namespace shade_detail

float AreaIrradiance(const ShadeAreaLight& light, vec3 p, vec3 n) {
  const float pp[3] = {p.x, p.y, p.z}, nn[3] = {n.x, n.y, n.z};
  return shade_detail::AreaIrradianceScalar(light, pp, nn);
}

namespace shade_detail {

long ShadeRowScalar(const ShadeContext& c, int y, uint64_t* samples) {
  long covered = 0;
  const float ndcY = PixelNdcY(y, c.height);
  for (int x = 0; x < c.width; ++x) {
    const size_t i = size_t(y) * size_t(c.strideF) + size_t(x);
    const float ndcX = PixelNdcX(x, c.width);
    float out[3] = {0, 0, 0}, direct[3] = {0, 0, 0}, eSun[3] = {0, 0, 0}, eLoc[3] = {0, 0, 0};
    float indD[3] = {0, 0, 0}, indS[3] = {0, 0, 0}, em[3] = {0, 0, 0}, lit[3] = {0, 0, 0}, dw[3] = {0, 0, 0};
    if (!c.coverage[size_t(y) * size_t(c.strideB) + size_t(x)]) {
      if (c.sky || c.sun) {
        const vec3 pn = PixelWorld(c.worldFromClip, ndcX, ndcY, 1.0f);
        const vec3 pf = PixelWorld(c.worldFromClip, ndcX, ndcY, 0.5f);
        const float s[3] = {pf.x - pn.x, pf.y - pn.y, pf.z - pn.z};
        float dir[3];
        Normalize(s, dir);
        if (c.sky)
          for (int k = 0; k < 3; ++k) out[k] = dir[1] >= 0.0f ? c.horizon[k] + (c.zenith[k] - c.horizon[k]) * dir[1] : c.ground[k];
        if (c.sun && Dot(dir, c.toSun) >= c.sunCosMax)
          for (int k = 0; k < 3; ++k) out[k] = out[k] + c.sunL[k];
      }
    } else {
      ++covered;
      const vec3 pw = PixelWorld(c.worldFromClip, ndcX, ndcY, c.depth[i]);
      const float p[3] = {pw.x, pw.y, pw.z};
      const float n[3] = {c.nx[i], c.ny[i], c.nz[i]};
      const vec3 vv = TowardsViewer(c.view, pw);
      const float v[3] = {vv.x, vv.y, vv.z};
      const float nv = std::max(Dot(n, v), kMinNv);
      const float rough = c.rough[i];
      const bsdf::MetallicRoughness mr = bsdf::MetallicRoughness::Make(vec3(c.ar[i], c.ag[i], c.ab[i]), rough, c.metal[i]);
      float lSun[3] = {0, 0, 0}, lLoc[3] = {0, 0, 0};
      if (c.sun) {
        const float nl = Dot(n, c.toSun);
        const float vis = c.sunVis ? c.sunVis[i] : 1.0f;
        if (nl > 0.0f && vis > 0.0f) {
          const float hs[3] = {v[0] + c.toSun[0], v[1] + c.toSun[1], v[2] + c.toSun[2]};
          float h[3];
          Normalize(hs, h);
          bsdf::MetallicRoughness sunLobe = mr;
          sunLobe.alpha2 = mr.alpha2 + c.sunAlpha2;
          const vec3 f = bsdf::EvalCos(sunLobe, nl, nv, Dot(n, h), std::max(0.0f, Dot(v, h)));
          for (int k = 0; k < 3; ++k) {
            lSun[k] = (f[k] * c.sunE[k]) * vis;
            eSun[k] = (c.sunE[k] * nl) * vis;
          }
        }
      }
      for (int li = 0; li < c.lightCount; ++li) {
        const ShadeLight& l = c.lights[li];
        const float d[3] = {l.position[0] - p[0], l.position[1] - p[1], l.position[2] - p[2]};
        const float dist2 = Dot(d, d);
        const float safe2 = std::max(dist2, kMinLen2);
        const float inv = 1.0f / std::sqrt(safe2);
        const float w[3] = {d[0] * inv, d[1] * inv, d[2] * inv};
        float factor = (1.0f / safe2) * RangeWindow(dist2, l.invRange2);
        if (l.isSpot) factor = factor * SpotFalloff(-Dot(w, l.direction), l.spot);
        const float nl = Dot(n, w);
        if (!(nl > 0.0f && factor > 0.0f)) continue;
        ++*samples;
        float vis = 1.0f;
        if (l.firstMap >= 0) {
          const int map = l.firstMap + (l.maps == 6 ? CubeFace(-d[0], -d[1], -d[2]) : 0);
          vis = ShadowLookupScalar(c.localAtlas, map, c.localViews[map], c.localFilter, pw, vec3(n[0], n[1], n[2]),
                                   vec3(w[0], w[1], w[2]));
        }
        const float hs[3] = {v[0] + w[0], v[1] + w[1], v[2] + w[2]};
        float h[3];
        Normalize(hs, h);
        const vec3 f = bsdf::EvalCos(mr, nl, nv, Dot(n, h), std::max(0.0f, Dot(v, h)));
        for (int k = 0; k < 3; ++k) {
          lLoc[k] = lLoc[k] + ((f[k] * l.intensity[k]) * factor) * vis;
          eLoc[k] = eLoc[k] + ((l.intensity[k] * factor) * nl) * vis;
        }
      }
      const DfgTerms t = LookupDfg(*c.dfg, nv, rough);
      for (int ai = 0; ai < c.areaLightCount; ++ai) {
        const ShadeAreaLight& a = c.areaLights[ai];
        const float e = AreaIrradianceScalar(a, p, n);
        const float d[3] = {a.centroid[0] - p[0], a.centroid[1] - p[1], a.centroid[2] - p[2]};
        const float dist2 = std::max(Dot(d, d), kMinLen2);
        const float inv = 1.0f / std::sqrt(dist2);
        const float w[3] = {d[0] * inv, d[1] * inv, d[2] * inv};
        const float nl = Dot(n, w);
        const float proj = ProjectedArea(a, w);
        if (!(e > 0.0f) && !(nl > 0.0f && proj > 0.0f)) continue;
        ++*samples;
        float vis = 1.0f;
        if (a.firstMap >= 0) {
          const float o[3] = {a.centroid[0] + a.normal[0] * a.shadowOffset, a.centroid[1] + a.normal[1] * a.shadowOffset,
                              a.centroid[2] + a.normal[2] * a.shadowOffset};
          const float od[3] = {o[0] - p[0], o[1] - p[1], o[2] - p[2]};
          const float oinv = 1.0f / std::sqrt(std::max(Dot(od, od), kMinLen2));
          const vec3 ow(od[0] * oinv, od[1] * oinv, od[2] * oinv);
          const int map = a.firstMap + CubeFace(-od[0], -od[1], -od[2]);
          vis = ShadowLookupScalar(c.localAtlas, map, c.localViews[map], a.filter, pw, vec3(n[0], n[1], n[2]), ow);
        }
        float spec[3] = {0, 0, 0};
        if (nl > 0.0f && proj > 0.0f) {
          const float hs[3] = {v[0] + w[0], v[1] + w[1], v[2] + w[2]};
          float h[3];
          Normalize(hs, h);
          bsdf::MetallicRoughness lobe = mr;
          lobe.alpha2 = mr.alpha2 + (proj * bsdf::kInvPi) / dist2;
          const vec3 f = bsdf::EvalSpecCos(lobe, nl, nv, Dot(n, h), std::max(0.0f, Dot(v, h)));
          const float scale = (proj / dist2) * vis;
          for (int k = 0; k < 3; ++k) spec[k] = (f[k] * a.radiance[k]) * scale;
        }
        for (int k = 0; k < 3; ++k) {
          const float ek = (a.radiance[k] * e) * vis;
          const float kd = mr.diffuse[k] * bsdf::kInvPi;
          lLoc[k] = lLoc[k] + (((kd * ((1.0f - mr.f0[k]) * t.fd)) * ek) + spec[k]);
          eLoc[k] = eLoc[k] + ek;
        }
      }
      const float ao = c.ao ? c.ao[i] : 1.0f;
      const uint32_t mat = c.material[size_t(y) * size_t(c.strideU) + size_t(x)];
      for (int k = 0; k < 3; ++k) {
        direct[k] = lSun[k] + lLoc[k];
        const float kd = mr.diffuse[k] * bsdf::kInvPi;
        if (c.gi[0]) indD[k] = ((kd * ((1.0f - mr.f0[k]) * t.fd)) * ao) * c.gi[k][i];
        if (c.giSpec[0]) indS[k] = (((mr.f0[k] * t.a) + t.b) * ao) * c.giSpec[k][i];
        if (c.emission && mat < c.materials) em[k] = c.emission[3 * size_t(mat) + size_t(k)];
        out[k] = ((direct[k] + indD[k]) + indS[k]) + em[k];
        if (c.litDiffuse) {
          lit[k] = kd * ((eSun[k] + eLoc[k]) + (c.gi[0] ? ao * c.gi[k][i] : 0.0f));
          dw[k] = kd * ((1.0f - mr.f0[k]) * t.fd);
        }
      }
    }
    if (c.litDiffuse) {
      c.litDiffuse[size_t(y) * size_t(c.strideU) + size_t(x)] = scalar::EncodeRgbe(lit[0], lit[1], lit[2]);
      for (int k = 0; k < 3; ++k) c.diffuseWeight[k][i] = dw[k];
    }
    for (int k = 0; k < 3; ++k) c.out[k][i] = out[k];
    if (c.direct[0])
      for (int k = 0; k < 3; ++k) {
        c.direct[k][i] = direct[k];
        c.sunDirect[k][i] = eSun[k];
        c.localDirect[k][i] = eLoc[k];
        c.indDiffuse[k][i] = indD[k];
        c.indSpecular[k][i] = indS[k];
        c.emitted[k][i] = em[k];
      }
  }
  return covered;
}

}  // namespace shade_detail

void RenderShade(const ShadeInputs& in, ShadeStats* stats, bool reference) {
  const GBuffer& gb = *in.gbuffer;
  const int w = gb.width, h = gb.height;
  auto alloc = [&](Plane<float>* const* planes) {
    for (int k = 0; k < 3; ++k) {
      GLOAM_CHECK(planes[k]);
      if (planes[k]->width() != w || planes[k]->height() != h) planes[k]->Allocate(w, h);
      GLOAM_CHECK(planes[k]->rowStride() == gb.depth.rowStride());
    }
  };
  alloc(in.out);
  shade_detail::ShadeContext c;
  c.width = w;
  c.height = h;
  c.strideF = gb.depth.rowStride();
  c.strideU = gb.materialId.rowStride();
  c.strideB = gb.coverage.rowStride();
  c.depth = gb.depth.data();
  c.nx = gb.normalX.data();
  c.ny = gb.normalY.data();
  c.nz = gb.normalZ.data();
  c.ar = gb.albedoR.data();
  c.ag = gb.albedoG.data();
  c.ab = gb.albedoB.data();
  c.rough = gb.roughness.data();
  c.metal = gb.metalness.data();
  c.material = gb.materialId.data();
  c.coverage = gb.coverage.data();
  WorldFromClipFloat(in.frame, c.worldFromClip);
  c.view = MakeViewRule(in.frame);
  if (in.sun) {
    c.sun = true;
    const vec3 e = SunIlluminance(*in.sun);
    const double radius = 0.5 * double(in.sun->angularDiameterRadians);
    for (int k = 0; k < 3; ++k) {
      c.toSun[k] = in.sun->directionToSun[k];
      c.sunE[k] = e[k];
      c.sunL[k] = in.sun->radiance[k];
    }
    c.sunCosMax = float(std::cos(radius));
    c.sunAlpha2 = float(std::tan(radius) * std::tan(radius));
    if (in.sunVisibility) {
      GLOAM_CHECK(in.sunVisibility->width() == w && in.sunVisibility->rowStride() == c.strideF);
      c.sunVis = in.sunVisibility->data();
    }
  }
  if (in.sky) {
    c.sky = true;
    for (int k = 0; k < 3; ++k) {
      c.zenith[k] = in.sky->zenith[k];
      c.horizon[k] = in.sky->horizon[k];
      c.ground[k] = in.sky->ground[k];
    }
  }
  c.lights = in.lights.data();
  c.lightCount = int(in.lights.size());
  c.areaLights = in.areaLights.data();
  c.areaLightCount = int(in.areaLights.size());
  c.localAtlas = in.localAtlas;
  c.localViews = in.localViews;
  c.localFilter = in.localFilter;
  if (in.ao) {
    GLOAM_CHECK(in.ao->rowStride() == c.strideF);
    c.ao = in.ao->data();
  }
  if (in.gi[0])
    for (int k = 0; k < 3; ++k) {
      GLOAM_CHECK(in.gi[k]->rowStride() == c.strideF);
      c.gi[k] = in.gi[k]->data();
    }
  if (in.giSpecular[0])
    for (int k = 0; k < 3; ++k) {
      GLOAM_CHECK(in.giSpecular[k]->rowStride() == c.strideF);
      c.giSpec[k] = in.giSpecular[k]->data();
    }
  c.dfg = &Dfg();
  // No emissive material: no emission lookups at all.
  if (std::any_of(in.emission.begin(), in.emission.end(), [](float e) { return e != 0.0f; })) {
    c.emission = in.emission.data();
    c.materials = uint32_t(in.emission.size() / 3);
  }
  for (int k = 0; k < 3; ++k) c.out[k] = in.out[k]->data();
  if (in.components) {
    for (Plane<float>* const* p : {in.direct, in.sunDirect, in.localDirect, in.indirectDiffuse, in.indirectSpecular, in.emitted})
      alloc(p);
    for (int k = 0; k < 3; ++k) {
      c.direct[k] = in.direct[k]->data();
      c.sunDirect[k] = in.sunDirect[k]->data();
      c.localDirect[k] = in.localDirect[k]->data();
      c.indDiffuse[k] = in.indirectDiffuse[k]->data();
      c.indSpecular[k] = in.indirectSpecular[k]->data();
      c.emitted[k] = in.emitted[k]->data();
    }
  }
  if (in.litDiffuse) {
    alloc(in.diffuseWeight);
    if (in.litDiffuse->width() != w || in.litDiffuse->height() != h) in.litDiffuse->Allocate(w, h);
    GLOAM_CHECK(in.litDiffuse->rowStride() == c.strideU);
    c.litDiffuse = in.litDiffuse->data();
    for (int k = 0; k < 3; ++k) {
      GLOAM_CHECK(in.diffuseWeight[k]->rowStride() == c.strideF);
      c.diffuseWeight[k] = in.diffuseWeight[k]->data();
    }
  }
  const int bands = (h + shade_detail::kShadeBandRows - 1) / shade_detail::kShadeBandRows;
  std::vector<long> covered(size_t(bands), 0);
  std::vector<uint64_t> samples(size_t(bands), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, bands), [&](const tbb::blocked_range<int>& range) {
    TraceTask task("shade.rows");
    for (int b = range.begin(); b < range.end(); ++b) {
      const int y0 = b * shade_detail::kShadeBandRows, y1 = std::min(h, y0 + shade_detail::kShadeBandRows);
      long n = 0;
      uint64_t s = 0;
      for (int y = y0; y < y1; ++y) n += reference ? shade_detail::ShadeRowScalar(c, y, &s) : shade_detail::ShadeRow(c, y, &s);
      covered[size_t(b)] = n;
      samples[size_t(b)] = s;
    }
  });
  if (stats) {
    *stats = {};
    for (int b = 0; b < bands; ++b) stats->shaded += uint64_t(covered[size_t(b)]), stats->lightSamples += samples[size_t(b)];
  }
}

}  // namespace gloam
