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
// bsdf::EvalCos with the lobe's alpha2 replaced by `alpha2`.
HWY_INLINE void EvalCos(const Lobe& m, VF alpha2, VF nl, VF nv, VF nh, VF vh, VF* f) {
  const DF d;
  const VF one = hn::Set(d, 1.0f);
  const VF mm = Clamp01(hn::Sub(one, vh));
  const VF m2 = hn::Mul(mm, mm);
  const VF fc = hn::Mul(hn::Mul(m2, m2), mm);
  const VF dd = hn::Add(hn::Mul(hn::Mul(nh, nh), hn::Sub(alpha2, one)), one);
  const VF D = hn::Div(alpha2, hn::Mul(hn::Mul(hn::Set(d, bsdf::kPi), dd), dd));
  const VF g2 = hn::Div(one, hn::Add(hn::Add(one, Lambda(alpha2, nv)), Lambda(alpha2, nl)));
  const VF specW = hn::Div(hn::Mul(D, g2), hn::Mul(hn::Set(d, 4.0f), nv));
  const VF diffW = hn::Mul(nl, hn::Set(d, bsdf::kInvPi));
  for (int k = 0; k < 3; ++k) {
    const VF fr = hn::Add(m.f0[k], hn::Mul(hn::Sub(one, m.f0[k]), fc));
    f[k] = hn::Add(hn::Mul(fr, specW), hn::Mul(hn::Mul(hn::Sub(one, fr), m.diffuse[k]), diffW));
  }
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
            // Face per lane (CubeFace of -dv: light to receiver), then one lookup per face used.
            const VF ax = hn::Abs(dv[0]), ay = hn::Abs(dv[1]), az = hn::Abs(dv[2]);
            const MF xMajor = hn::And(hn::Ge(ax, ay), hn::Ge(ax, az)), yMajor = hn::AndNot(xMajor, hn::Ge(ay, az));
            // -dv >= 0 is dv <= 0 (CubeFace tests its argument >= 0).
            const VI fx = hn::IfThenElse(hn::RebindMask(di, hn::Le(dv[0], zero)), hn::Set(di, 0), hn::Set(di, 1));
            const VI fy = hn::IfThenElse(hn::RebindMask(di, hn::Le(dv[1], zero)), hn::Set(di, 2), hn::Set(di, 3));
            const VI fz = hn::IfThenElse(hn::RebindMask(di, hn::Le(dv[2], zero)), hn::Set(di, 4), hn::Set(di, 5));
            const VI face = hn::IfThenElse(hn::RebindMask(di, xMajor), fx, hn::IfThenElse(hn::RebindMask(di, yMajor), fy, fz));
            MF todo = lit;
            for (int fi = 0; fi < 6 && !hn::AllFalse(d, todo); ++fi) {
              const MF sel = hn::And(todo, hn::RebindMask(d, hn::Eq(face, hn::Set(di, fi))));
              if (hn::AllFalse(d, sel)) continue;
              const int map = l.firstMap + fi;
              const VF fv = sl::ShadowLookup(c.localAtlas, map, c.localViews[map], c.localFilter, p, n, w, sel, nullptr);
              vis = hn::IfThenElse(sel, fv, vis);
              todo = hn::AndNot(sel, todo);
            }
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
      VI ii;
      const VF a = DfgNvCoord(nv, &ii);
      const VI k0 = hn::Add(hn::Mul(ii, hn::Set(di, kDfgRough)), DfgRoughBin(rough));
      const VF dfgA = Lerp(c.dfg->a, k0, kDfgRough, a), dfgB = Lerp(c.dfg->b, k0, kDfgRough, a);
      const VF fd = Lerp(c.dfg->fd, ii, 1, a);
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
