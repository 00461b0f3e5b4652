// The shading pass in Highway (shade_kernels.h): vectors of consecutive pixels of a row, every
// lane the operations of ShadeRowScalar in its order. Lights a vector's lanes all miss (outside
// the range or cone, facing away) cost their distance test only; shadow lookups run once per
// map (cube face) the lanes need.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "lighting/shade_kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "core/bsdf.h"
#include "lighting/shade_kernels.h"
#include "lighting/shadow-inl.h"
#include "simd/math-inl.h"
#include "simd/pixel-inl.h"

HWY_BEFORE_NAMESPACE();
namespace gloam::shade_detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
namespace sl = gloam::HWY_NAMESPACE::shadow_lanes;
using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;

HWY_INLINE VF Dot(const VF* a, const VF* b) {
  return hn::Add(hn::Add(hn::Mul(a[0], b[0]), hn::Mul(a[1], b[1])), hn::Mul(a[2], b[2]));
}
HWY_INLINE void Normalize(const VF* s, VF* out) {
  const DF d;
  const VF inv = hn::Div(hn::Set(d, 1.0f), hn::Sqrt(hn::Max(Dot(s, s), hn::Set(d, kMinLen2))));
  for (int k = 0; k < 3; ++k) out[k] = hn::Mul(s[k], inv);
}
HWY_INLINE VF Clamp01(VF x) {
  const DF d;
  return hn::Min(hn::Max(x, hn::Zero(d)), hn::Set(d, 1.0f));
}

// core/bsdf.h's parameters, per lane.
struct Lobe {
  VF diffuse[3], f0[3], alpha2;
};
HWY_INLINE Lobe MakeLobe(const VF* base, VF rough, VF metal) {
  const DF d;
  const VF one = hn::Set(d, 1.0f);
  Lobe m;
  const VF mt = Clamp01(metal), im = hn::Sub(one, mt);
  for (int k = 0; k < 3; ++k) {
    m.diffuse[k] = hn::Mul(base[k], im);
    m.f0[k] = hn::Add(hn::Mul(hn::Set(d, 0.04f), im), hn::Mul(base[k], mt));
  }
  const VF r = Clamp01(rough);
  const VF alpha = hn::Max(hn::Mul(r, r), hn::Set(d, bsdf::kMinAlpha));
  m.alpha2 = hn::Mul(alpha, alpha);
  return m;
}
HWY_INLINE VF Lambda(VF alpha2, VF c) {
  const DF d;
  const VF one = hn::Set(d, 1.0f);
  const VF c2 = hn::Max(hn::Mul(c, c), hn::Set(d, 1e-12f));
  return hn::Mul(hn::Set(d, 0.5f), hn::Sub(hn::Sqrt(hn::Add(one, hn::Div(hn::Mul(alpha2, hn::Sub(one, c2)), c2))), one));
}
// bsdf::EvalSpecCos's weight D G2 / (4 nv) and Schlick weight, alpha2 for the lobe's.
HWY_INLINE VF SpecWeight(VF alpha2, VF nl, VF nv, VF nh, VF vh, VF* fc) {
  const DF d;
  const VF one = hn::Set(d, 1.0f);
  const VF mm = Clamp01(hn::Sub(one, vh));
  const VF m2 = hn::Mul(mm, mm);
  *fc = hn::Mul(hn::Mul(m2, m2), mm);
  const VF dd = hn::Add(hn::Mul(hn::Mul(nh, nh), hn::Sub(alpha2, one)), one);
  const VF D = hn::Div(alpha2, hn::Mul(hn::Mul(hn::Set(d, bsdf::kPi), dd), dd));
  const VF g2 = hn::Div(one, hn::Add(hn::Add(one, Lambda(alpha2, nv)), Lambda(alpha2, nl)));
  return hn::Div(hn::Mul(D, g2), hn::Mul(hn::Set(d, 4.0f), nv));
}
// bsdf::EvalCos with the lobe's alpha2 replaced by `alpha2`.
HWY_INLINE void EvalCos(const Lobe& m, VF alpha2, VF nl, VF nv, VF nh, VF vh, VF* f) {
  const DF d;
  const VF one = hn::Set(d, 1.0f);
  VF fc;
  const VF specW = SpecWeight(alpha2, nl, nv, nh, vh, &fc);
  const VF diffW = hn::Mul(nl, hn::Set(d, bsdf::kInvPi));
  for (int k = 0; k < 3; ++k) {
    const VF fr = hn::Add(m.f0[k], hn::Mul(hn::Sub(one, m.f0[k]), fc));
    f[k] = hn::Add(hn::Mul(fr, specW), hn::Mul(hn::Mul(hn::Sub(one, fr), m.diffuse[k]), diffW));
  }
}
// bsdf::EvalSpecCos, alpha2 likewise.
HWY_INLINE void EvalSpecCos(const Lobe& m, VF alpha2, VF nl, VF nv, VF nh, VF vh, VF* f) {
  const DF d;
  const VF one = hn::Set(d, 1.0f);
  VF fc;
  const VF specW = SpecWeight(alpha2, nl, nv, nh, vh, &fc);
  for (int k = 0; k < 3; ++k) f[k] = hn::Mul(hn::Add(m.f0[k], hn::Mul(hn::Sub(one, m.f0[k]), fc)), specW);
}

// Visibility from a cube map's 6 faces (firstMap on): per lane the face CubeFace picks for -dv
// (dv: receiver to light), then one lookup per face the `lanes` use; 1 elsewhere.
HWY_INLINE VF CubeShadow(const ShadeContext& c, const ShadowFilter& filter, int firstMap, const VF* dv, const VF* p,
                         const VF* n, const VF* w, MF lanes) {
  const DF d;
  const DI di;
  const VF zero = hn::Zero(d);
  const VF ax = hn::Abs(dv[0]), ay = hn::Abs(dv[1]), az = hn::Abs(dv[2]);
  const MF xMajor = hn::And(hn::Ge(ax, ay), hn::Ge(ax, az)), yMajor = hn::AndNot(xMajor, hn::Ge(ay, az));
  // -dv >= 0 is dv <= 0 (CubeFace tests its argument >= 0).
  const VI fx = hn::IfThenElse(hn::RebindMask(di, hn::Le(dv[0], zero)), hn::Set(di, 0), hn::Set(di, 1));
  const VI fy = hn::IfThenElse(hn::RebindMask(di, hn::Le(dv[1], zero)), hn::Set(di, 2), hn::Set(di, 3));
  const VI fz = hn::IfThenElse(hn::RebindMask(di, hn::Le(dv[2], zero)), hn::Set(di, 4), hn::Set(di, 5));
  const VI face = hn::IfThenElse(hn::RebindMask(di, xMajor), fx, hn::IfThenElse(hn::RebindMask(di, yMajor), fy, fz));
  VF vis = hn::Set(d, 1.0f);
  MF todo = lanes;
  for (int fi = 0; fi < 6 && !hn::AllFalse(d, todo); ++fi) {
    const MF sel = hn::And(todo, hn::RebindMask(d, hn::Eq(face, hn::Set(di, fi))));
    if (hn::AllFalse(d, sel)) continue;
    const int map = firstMap + fi;
    const VF fv = sl::ShadowLookup(c.localAtlas, map, c.localViews[map], filter, p, n, w, sel, nullptr);
    vis = hn::IfThenElse(sel, fv, vis);
    todo = hn::AndNot(sel, todo);
  }
  return vis;
}

// shade.cc's AreaIrradianceScalar per lane: E / L of the light's triangles at p, unit normal n.
HWY_INLINE VF AreaIrradiance(const ShadeAreaLight& l, const VF* p, const VF* n, MF lanes) {
  const DF d;
  const VF zero = hn::Zero(d);
  VF e = zero;
  const size_t count = l.triangles.size() / 9;
  for (size_t t = 0; t < count; ++t) {
    const float* v = &l.triangles[9 * t];
    VF dc[3];
    for (int c = 0; c < 3; ++c) dc[c] = hn::Sub(hn::Set(d, l.centroids[3 * t + c]), p[c]);
    const VF r2 = Dot(dc, dc);
    const MF far = hn::Gt(r2, hn::Set(d, kAreaFarField * l.areas[t]));
    VF term = zero;
    if (!hn::AllFalse(d, hn::And(lanes, far))) {
      const VF un[3] = {hn::Set(d, l.unitNormals[3 * t]), hn::Set(d, l.unitNormals[3 * t + 1]), hn::Set(d, l.unitNormals[3 * t + 2])};
      const VF cp = Dot(n, dc), cl0 = hn::Neg(Dot(un, dc));
      const VF cl = l.twoSided ? hn::Abs(cl0) : cl0;
      const MF ok = hn::And(far, hn::And(hn::Gt(cp, zero), hn::Gt(cl, zero)));
      term = hn::IfThenElseZero(ok, hn::Mul(hn::Div(hn::Mul(cp, cl), hn::Mul(r2, r2)), hn::Set(d, l.areas[t])));
    }
    if (hn::AllFalse(d, hn::AndNot(far, lanes))) {
      e = hn::Add(e, term);
      continue;
    }
    VF q[3][3], dn[3];
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) q[k][c] = hn::Sub(hn::Set(d, v[3 * k + c]), p[c]);
      dn[k] = Dot(n, q[k]);
    }
    MF on = hn::AndNot(far, lanes);
    if (!l.twoSided) {
      const VF toP[3] = {hn::Neg(q[0][0]), hn::Neg(q[0][1]), hn::Neg(q[0][2])};
      const VF tn[3] = {hn::Set(d, l.normals[3 * t]), hn::Set(d, l.normals[3 * t + 1]), hn::Set(d, l.normals[3 * t + 2])};
      on = hn::And(on, hn::Gt(Dot(tn, toP), zero));
    }
    VF slot[6][3];
    MF kept[6];
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3;
      const VF da = dn[k], db = dn[k1];
      const VF f = hn::Div(da, hn::Sub(da, db));
      for (int c = 0; c < 3; ++c) {
        slot[2 * k][c] = q[k][c];
        slot[2 * k + 1][c] = hn::Add(q[k][c], hn::Mul(hn::Sub(q[k1][c], q[k][c]), f));
      }
      const MF ga = hn::Ge(da, zero), gb = hn::Ge(db, zero);
      kept[2 * k] = ga;
      kept[2 * k + 1] = hn::Xor(ga, gb);
    }
    MF any = hn::Or(hn::Or(kept[0], kept[2]), kept[4]);
    on = hn::And(on, any);  // a vertex below the plane with none above crosses nothing
    if (hn::AllFalse(d, on)) {
      e = hn::Add(e, term);
      continue;
    }
    // An edge's term: its angle times n . the unit normal of the plane through p and the edge.
    auto edge = [&](const VF* a, const VF* b) {
      const VF chord[3] = {hn::Sub(a[0], b[0]), hn::Sub(a[1], b[1]), hn::Sub(a[2], b[2])};
      const VF theta = gloam::HWY_NAMESPACE::UnitAngle(d, Dot(a, b), Dot(chord, chord));
      const VF g[3] = {hn::Sub(hn::Mul(a[1], b[2]), hn::Mul(a[2], b[1])), hn::Sub(hn::Mul(a[2], b[0]), hn::Mul(a[0], b[2])),
                       hn::Sub(hn::Mul(a[0], b[1]), hn::Mul(a[1], b[0]))};
      const VF ng = hn::Mul(Dot(n, g), hn::Div(hn::Set(d, 1.0f), hn::Sqrt(hn::Max(Dot(g, g), hn::Set(d, 1e-30f)))));
      return hn::Mul(theta, ng);
    };
    VF sum = zero;
    if (hn::AllFalse(d, hn::AndNot(hn::And(hn::And(kept[0], kept[2]), kept[4]), on))) {
      // Unclipped on every lane (the common case): the 6 slots are the 3 vertices each followed
      // by its copy, whose edges add +0, so the 3 edges alone give the same sum, bit for bit.
      VF u[3][3];
      for (int k = 0; k < 3; ++k) Normalize(q[k], u[k]);
      for (int k = 0; k < 3; ++k) sum = hn::Add(sum, edge(u[k], u[(k + 1) % 3]));
    } else {
      VF run[3] = {zero, zero, zero};
      for (int k = 0; k < 6; ++k)
        for (int c = 0; c < 3; ++c) run[c] = hn::IfThenElse(kept[k], slot[k][c], run[c]);
      VF u[6][3];
      for (int k = 0; k < 6; ++k) {
        for (int c = 0; c < 3; ++c) run[c] = hn::IfThenElse(kept[k], slot[k][c], run[c]);
        Normalize(run, u[k]);
      }
      for (int k = 0; k < 6; ++k) sum = hn::Add(sum, hn::IfThenElseZero(kept[(k + 1) % 6], edge(u[k], u[(k + 1) % 6])));
    }
    e = hn::Add(e, hn::IfThenElse(on, hn::Mul(hn::Abs(sum), hn::Set(d, 0.5f)), term));
  }
  return e;
}

// LookupDfg's nv coordinate (a, and the index i) and roughness bin j.
HWY_INLINE VF DfgNvCoord(VF x, VI* i) {
  const DF d;
  const DI di;
  x = hn::Min(hn::Max(hn::Sub(hn::Mul(x, hn::Set(d, float(kDfgNv))), hn::Set(d, 0.5f)), hn::Zero(d)),
              hn::Set(d, float(kDfgNv - 1)));
  const VF fi = hn::Min(hn::Floor(x), hn::Set(d, float(kDfgNv - 2)));
  *i = hn::ConvertTo(di, fi);
  return hn::Sub(x, fi);
}
HWY_INLINE VI DfgRoughBin(VF r) {
  const DF d;
  const DI di;
  return hn::Min(hn::ConvertTo(di, hn::Mul(Clamp01(r), hn::Set(d, float(kDfgRough)))), hn::Set(di, kDfgRough - 1));
}
// t[k] (1 - a) + t[k + stride] a.
HWY_INLINE VF Lerp(const float* t, VI k, int stride, VF a) {
  const DF d;
  const DI di;
  return hn::Add(hn::Mul(hn::GatherIndex(d, t, k), hn::Sub(hn::Set(d, 1.0f), a)),
                 hn::Mul(hn::GatherIndex(d, t, hn::Add(k, hn::Set(di, stride))), a));
}

long ShadeRowImpl(const ShadeContext& c, int y, uint64_t* samples) {
  namespace px = gloam::HWY_NAMESPACE;
  const DF d;
  const DI di;
  const DU du;
  const hn::Rebind<uint8_t, DI> d8;
  const size_t N = hn::Lanes(d);
  const size_t row = size_t(y) * size_t(c.strideF), rowU = size_t(y) * size_t(c.strideU);
  const uint8_t* cov = c.coverage + size_t(y) * size_t(c.strideB);
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  const VF ndcY = px::PixelNdcYLanes(d, hn::Set(d, float(y)), c.height);
  const VF toSun[3] = {hn::Set(d, c.toSun[0]), hn::Set(d, c.toSun[1]), hn::Set(d, c.toSun[2])};
  long coveredCount = 0;
  for (int x = 0; x < c.width; x += int(N)) {  // rows are padded to whole vectors
    const VI xi = hn::Add(hn::Set(di, x), hn::Iota(di, 0));
    const MF covered = hn::RebindMask(
        d, hn::And(hn::Lt(xi, hn::Set(di, c.width)), hn::Not(hn::Eq(hn::PromoteTo(di, hn::LoadU(d8, cov + x)), hn::Zero(di)))));
    const size_t i = row + size_t(x);
    const VF ndcX = px::PixelNdcXLanes(d, hn::ConvertTo(d, xi), c.width);
    VF out[3] = {zero, zero, zero}, direct[3] = {zero, zero, zero}, eSun[3] = {zero, zero, zero};
    VF eLoc[3] = {zero, zero, zero}, indD[3] = {zero, zero, zero}, indS[3] = {zero, zero, zero}, em[3] = {zero, zero, zero};
    VF lit[3] = {zero, zero, zero}, dw[3] = {zero, zero, zero};
    // The background: every lane, kept where not covered.
    if (!hn::AllTrue(d, covered) && (c.sky || c.sun)) {
      VF pn[3], pf[3], s[3], dir[3];
      px::PixelWorldLanes(d, c.worldFromClip, ndcX, ndcY, one, pn);
      px::PixelWorldLanes(d, c.worldFromClip, ndcX, ndcY, hn::Set(d, 0.5f), pf);
      for (int k = 0; k < 3; ++k) s[k] = hn::Sub(pf[k], pn[k]);
      Normalize(s, dir);
      VF bg[3] = {zero, zero, zero};
      if (c.sky) {
        const MF up = hn::Ge(dir[1], zero);
        for (int k = 0; k < 3; ++k)
          bg[k] = hn::IfThenElse(up,
                                 hn::Add(hn::Set(d, c.horizon[k]), hn::Mul(hn::Set(d, c.zenith[k] - c.horizon[k]), dir[1])),
                                 hn::Set(d, c.ground[k]));
      }
      if (c.sun) {
        const MF disc = hn::Ge(Dot(dir, toSun), hn::Set(d, c.sunCosMax));
        for (int k = 0; k < 3; ++k) bg[k] = hn::IfThenElse(disc, hn::Add(bg[k], hn::Set(d, c.sunL[k])), bg[k]);
      }
      for (int k = 0; k < 3; ++k) out[k] = hn::IfThenZeroElse(covered, bg[k]);
    }
    if (!hn::AllFalse(d, covered)) {
      coveredCount += long(hn::CountTrue(d, covered));
      VF p[3];
      px::PixelWorldLanes(d, c.worldFromClip, ndcX, ndcY, hn::LoadU(d, c.depth + i), p);
      const VF n[3] = {hn::LoadU(d, c.nx + i), hn::LoadU(d, c.ny + i), hn::LoadU(d, c.nz + i)};
      VF v[3];
      px::TowardsViewerLanes(d, c.view.perspective, c.view.eye, c.view.towards, p, v);
      const VF nv = hn::Max(Dot(n, v), hn::Set(d, kMinNv));
      const VF rough = hn::LoadU(d, c.rough + i);
      const VF base[3] = {hn::LoadU(d, c.ar + i), hn::LoadU(d, c.ag + i), hn::LoadU(d, c.ab + i)};
      const Lobe lobe = MakeLobe(base, rough, hn::LoadU(d, c.metal + i));
      VF lSun[3] = {zero, zero, zero}, lLoc[3] = {zero, zero, zero};
      if (c.sun) {
        const VF nl = Dot(n, toSun);
        const VF vis = c.sunVis ? hn::LoadU(d, c.sunVis + i) : one;
        const MF lit = hn::And(covered, hn::And(hn::Gt(nl, zero), hn::Gt(vis, zero)));
        if (!hn::AllFalse(d, lit)) {
          VF hs[3], h[3], f[3];
          for (int k = 0; k < 3; ++k) hs[k] = hn::Add(v[k], toSun[k]);
          Normalize(hs, h);
          EvalCos(lobe, hn::Add(lobe.alpha2, hn::Set(d, c.sunAlpha2)), nl, nv, Dot(n, h), hn::Max(zero, Dot(v, h)), f);
          for (int k = 0; k < 3; ++k) {
            lSun[k] = hn::IfThenElseZero(lit, hn::Mul(hn::Mul(f[k], hn::Set(d, c.sunE[k])), vis));
            eSun[k] = hn::IfThenElseZero(lit, hn::Mul(hn::Mul(hn::Set(d, c.sunE[k]), nl), vis));
          }
        }
      }
      VI ii;
      const VF a = DfgNvCoord(nv, &ii);
      const VI k0 = hn::Add(hn::Mul(ii, hn::Set(di, kDfgRough)), DfgRoughBin(rough));
      const VF dfgA = Lerp(c.dfg->a, k0, kDfgRough, a), dfgB = Lerp(c.dfg->b, k0, kDfgRough, a);
      const VF fd = Lerp(c.dfg->fd, ii, 1, a);
      for (int li = 0; li < c.lightCount; ++li) {
        const ShadeLight& l = c.lights[li];
        VF dv[3], w[3];
        for (int k = 0; k < 3; ++k) dv[k] = hn::Sub(hn::Set(d, l.position[k]), p[k]);
        const VF dist2 = Dot(dv, dv);
        const VF safe2 = hn::Max(dist2, hn::Set(d, kMinLen2));
        const VF inv = hn::Div(one, hn::Sqrt(safe2));
        for (int k = 0; k < 3; ++k) w[k] = hn::Mul(dv[k], inv);
        VF window = one;
        if (l.invRange2 > 0.0f) {
          const VF q = hn::Mul(dist2, hn::Set(d, l.invRange2));
          window = Clamp01(hn::Sub(one, hn::Mul(q, q)));
        }
        VF factor = hn::Mul(hn::Div(one, safe2), window);
        if (l.isSpot) {
          const VF dir[3] = {hn::Set(d, l.direction[0]), hn::Set(d, l.direction[1]), hn::Set(d, l.direction[2])};
          const VF t = Clamp01(hn::Add(hn::Mul(hn::Neg(Dot(w, dir)), hn::Set(d, l.spot.scale)), hn::Set(d, l.spot.offset)));
          factor = hn::Mul(factor, hn::Mul(t, t));
        }
        const VF nl = Dot(n, w);
        const MF lit = hn::And(covered, hn::And(hn::Gt(nl, zero), hn::Gt(factor, zero)));
        if (hn::AllFalse(d, lit)) continue;
        *samples += hn::CountTrue(d, lit);
        VF vis = one;
        if (l.firstMap >= 0) {
          if (l.maps == 6) {
            vis = CubeShadow(c, c.localFilter, l.firstMap, dv, p, n, w, lit);
          } else {
            vis = sl::ShadowLookup(c.localAtlas, l.firstMap, c.localViews[l.firstMap], c.localFilter, p, n, w, lit, nullptr);
          }
        }
        VF hs[3], h[3], f[3];
        for (int k = 0; k < 3; ++k) hs[k] = hn::Add(v[k], w[k]);
        Normalize(hs, h);
        EvalCos(lobe, lobe.alpha2, nl, nv, Dot(n, h), hn::Max(zero, Dot(v, h)), f);
        for (int k = 0; k < 3; ++k) {
          const VF I = hn::Set(d, l.intensity[k]);
          lLoc[k] = hn::Add(lLoc[k], hn::IfThenElseZero(lit, hn::Mul(hn::Mul(hn::Mul(f[k], I), factor), vis)));
          eLoc[k] = hn::Add(eLoc[k], hn::IfThenElseZero(lit, hn::Mul(hn::Mul(hn::Mul(I, factor), nl), vis)));
        }
      }
      for (int ai = 0; ai < c.areaLightCount; ++ai) {
        const ShadeAreaLight& al = c.areaLights[ai];
        const VF e = AreaIrradiance(al, p, n, covered);
        VF dv[3], w[3];
        for (int k = 0; k < 3; ++k) dv[k] = hn::Sub(hn::Set(d, al.centroid[k]), p[k]);
        const VF dist2 = hn::Max(Dot(dv, dv), hn::Set(d, kMinLen2));
        const VF inv = hn::Div(one, hn::Sqrt(dist2));
        for (int k = 0; k < 3; ++k) w[k] = hn::Mul(dv[k], inv);
        const VF nl = Dot(n, w);
        VF proj = zero;  // shade.cc's ProjectedArea
        for (size_t t = 0; t < al.normals.size() / 3; ++t) {
          const VF tn[3] = {hn::Set(d, al.normals[3 * t]), hn::Set(d, al.normals[3 * t + 1]), hn::Set(d, al.normals[3 * t + 2])};
          const VF cl = hn::Neg(Dot(tn, w));
          proj = hn::Add(proj, al.twoSided ? hn::Abs(cl) : hn::Max(cl, zero));
        }
        proj = hn::Mul(proj, hn::Set(d, 0.5f));
        const MF front = hn::And(hn::Gt(nl, zero), hn::Gt(proj, zero));
        const MF lit = hn::And(covered, hn::Or(hn::Gt(e, zero), front));
        if (hn::AllFalse(d, lit)) continue;
        *samples += hn::CountTrue(d, lit);
        VF vis = one;
        if (al.firstMap >= 0) {
          VF od[3], ow[3];
          for (int k = 0; k < 3; ++k) od[k] = hn::Sub(hn::Set(d, al.centroid[k] + al.normal[k] * al.shadowOffset), p[k]);
          const VF oinv = hn::Div(one, hn::Sqrt(hn::Max(Dot(od, od), hn::Set(d, kMinLen2))));
          for (int k = 0; k < 3; ++k) ow[k] = hn::Mul(od[k], oinv);
          vis = CubeShadow(c, al.filter, al.firstMap, od, p, n, ow, lit);
        }
        VF spec[3] = {zero, zero, zero};
        const MF specLanes = hn::And(lit, front);
        if (!hn::AllFalse(d, specLanes)) {
          VF hs[3], h[3];
          for (int k = 0; k < 3; ++k) hs[k] = hn::Add(v[k], w[k]);
          Normalize(hs, h);
          const VF alpha2 = hn::Add(lobe.alpha2, hn::Div(hn::Mul(proj, hn::Set(d, bsdf::kInvPi)), dist2));
          EvalSpecCos(lobe, alpha2, nl, nv, Dot(n, h), hn::Max(zero, Dot(v, h)), spec);
          const VF scale = hn::Mul(hn::Div(proj, dist2), vis);
          for (int k = 0; k < 3; ++k)
            spec[k] = hn::IfThenElseZero(specLanes, hn::Mul(hn::Mul(spec[k], hn::Set(d, al.radiance[k])), scale));
        }
        for (int k = 0; k < 3; ++k) {
          const VF ek = hn::Mul(hn::Mul(hn::Set(d, al.radiance[k]), e), vis);
          const VF kd = hn::Mul(lobe.diffuse[k], hn::Set(d, bsdf::kInvPi));
          const VF lk = hn::Add(hn::Mul(hn::Mul(kd, hn::Mul(hn::Sub(one, lobe.f0[k]), fd)), ek), spec[k]);
          lLoc[k] = hn::Add(lLoc[k], hn::IfThenElseZero(lit, lk));
          eLoc[k] = hn::Add(eLoc[k], hn::IfThenElseZero(lit, ek));
        }
      }
      const VF ao = c.ao ? hn::LoadU(d, c.ao + i) : one;
      VI emIndex = hn::Zero(di);
      MF hasEm = hn::FirstN(d, 0);
      if (c.emission) {
        const auto mat = hn::LoadU(du, c.material + rowU + size_t(x));
        const auto valid = hn::And(hn::RebindMask(du, covered), hn::Lt(mat, hn::Set(du, c.materials)));
        hasEm = hn::RebindMask(d, valid);
        emIndex = hn::Mul(hn::BitCast(di, hn::IfThenElseZero(valid, mat)), hn::Set(di, 3));
      }
      for (int k = 0; k < 3; ++k) {
        direct[k] = hn::Add(lSun[k], lLoc[k]);
        const VF kd = hn::Mul(lobe.diffuse[k], hn::Set(d, bsdf::kInvPi));
        if (c.gi[0])
          indD[k] = hn::Mul(hn::Mul(hn::Mul(kd, hn::Mul(hn::Sub(one, lobe.f0[k]), fd)), ao), hn::LoadU(d, c.gi[k] + i));
        if (c.giSpec[0])
          indS[k] = hn::Mul(hn::Mul(hn::Add(hn::Mul(lobe.f0[k], dfgA), dfgB), ao), hn::LoadU(d, c.giSpec[k] + i));
        if (c.emission)
          em[k] = hn::IfThenElseZero(hasEm, hn::GatherIndex(d, c.emission, hn::Add(emIndex, hn::Set(di, k))));
        for (VF* q : {&direct[k], &indD[k], &indS[k], &eSun[k], &eLoc[k]}) *q = hn::IfThenElseZero(covered, *q);
        const VF lit = hn::Add(hn::Add(hn::Add(direct[k], indD[k]), indS[k]), em[k]);
        out[k] = hn::IfThenElse(covered, lit, out[k]);
      }
      if (c.litDiffuse)
        for (int k = 0; k < 3; ++k) {
          const VF kd = hn::Mul(lobe.diffuse[k], hn::Set(d, bsdf::kInvPi));
          const VF vol = c.gi[0] ? hn::Mul(ao, hn::LoadU(d, c.gi[k] + i)) : zero;
          lit[k] = hn::IfThenElseZero(covered, hn::Mul(kd, hn::Add(hn::Add(eSun[k], eLoc[k]), vol)));
          dw[k] = hn::IfThenElseZero(covered, hn::Mul(kd, hn::Mul(hn::Sub(one, lobe.f0[k]), fd)));
        }
    }
    if (c.litDiffuse) {
      hn::StoreU(gloam::HWY_NAMESPACE::EncodeRgbe(d, lit[0], lit[1], lit[2]), du, c.litDiffuse + rowU + size_t(x));
      for (int k = 0; k < 3; ++k) hn::StoreU(dw[k], d, c.diffuseWeight[k] + i);
    }
    for (int k = 0; k < 3; ++k) hn::StoreU(out[k], d, c.out[k] + i);
    if (c.direct[0])
      for (int k = 0; k < 3; ++k) {
        hn::StoreU(direct[k], d, c.direct[k] + i);
        hn::StoreU(eSun[k], d, c.sunDirect[k] + i);
        hn::StoreU(eLoc[k], d, c.localDirect[k] + i);
        hn::StoreU(indD[k], d, c.indDiffuse[k] + i);
        hn::StoreU(indS[k], d, c.indSpecular[k] + i);
        hn::StoreU(em[k], d, c.emitted[k] + i);
      }
  }
  return coveredCount;
}

}  // namespace gloam::shade_detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gloam::shade_detail {
HWY_EXPORT(ShadeRowImpl);
long ShadeRow(const ShadeContext& c, int y, uint64_t* samples) { return HWY_DYNAMIC_DISPATCH(ShadeRowImpl)(c, y, samples); }
}  // namespace gloam::shade_detail
#endif
