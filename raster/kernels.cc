// SIMD kernels of the rasterizer, written once and compiled for every Highway target.
// Each has a scalar twin (setup.cc for the transform, raster_ref.cc for the tile kernel) with
// the same operations in the same order, so all targets give identical bits (simd/simd.h).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "raster/kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cstring>
#include <limits>

#include "core/color.h"
#include "core/gbuffer.h"
#include "raster/kernels.h"
#include "simd/math-inl.h"

HWY_BEFORE_NAMESPACE();
namespace gloam::raster::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;
using VU = hn::Vec<DU>;

void TransformVerticesImpl(const DrawInfo& draw, uint32_t begin, uint32_t end, const Viewport& vp,
                           FrameVertices& out) {
  const Mesh& mesh = *draw.mesh;
  const float* m = draw.clipFromObject;
  const uint32_t outOffset = draw.vertexOffset;
  const DF df;
  const DI di;
  const size_t N = hn::Lanes(df);
  VF mv[16];
  for (int k = 0; k < 16; ++k) mv[k] = hn::Set(df, m[k]);
  const VF half = hn::Set(df, 0.5f), one = hn::Set(df, 1.0f), zero = hn::Zero(df);
  const VF fw = hn::Set(df, vp.fw), fh = hn::Set(df, vp.fh), s256 = hn::Set(df, 256.0f);
  const VF gx = hn::Set(df, vp.guardX), gy = hn::Set(df, vp.guardY);
  uint32_t i = begin;
  HWY_ALIGN int32_t codes[64];  // >= lanes of any target
  for (; i + N <= end; i += N) {
    const VF x = hn::LoadU(df, &mesh.px[i]), y = hn::LoadU(df, &mesh.py[i]), z = hn::LoadU(df, &mesh.pz[i]);
    VF c[4];
    for (int r = 0; r < 4; ++r)
      c[r] = hn::Add(hn::Add(hn::Add(hn::Mul(mv[r], x), hn::Mul(mv[4 + r], y)), hn::Mul(mv[8 + r], z)), mv[12 + r]);
    const VF gxw = hn::Mul(gx, c[3]), gyw = hn::Mul(gy, c[3]);
    const MF near = hn::Or(hn::Gt(c[2], c[3]), hn::Not(hn::Gt(c[3], zero)));
    VI code = hn::IfThenElseZero(hn::RebindMask(di, near), hn::Set(di, kOutNear));
    code = hn::Or(code, hn::IfThenElseZero(hn::RebindMask(di, hn::Lt(c[2], zero)), hn::Set(di, kOutFar)));
    code = hn::Or(code, hn::IfThenElseZero(hn::RebindMask(di, hn::Gt(c[0], gxw)), hn::Set(di, kOutRight)));
    code = hn::Or(code, hn::IfThenElseZero(hn::RebindMask(di, hn::Lt(c[0], hn::Neg(gxw))), hn::Set(di, kOutLeft)));
    code = hn::Or(code, hn::IfThenElseZero(hn::RebindMask(di, hn::Gt(c[1], gyw)), hn::Set(di, kOutTop)));
    code = hn::Or(code, hn::IfThenElseZero(hn::RebindMask(di, hn::Lt(c[1], hn::Neg(gyw))), hn::Set(di, kOutBottom)));
    const MF inside = hn::RebindMask(df, hn::Eq(code, hn::Zero(di)));
    const VF ndcX = hn::Div(c[0], c[3]), ndcY = hn::Div(c[1], c[3]);
    const VF sx = hn::Mul(hn::Add(hn::Mul(ndcX, half), half), fw);
    const VF sy = hn::Mul(hn::Sub(half, hn::Mul(ndcY, half)), fh);
    // Lanes outside a clip plane may hold inf/NaN; zero them before the integer conversion.
    const VF fxs = hn::IfThenElseZero(inside, hn::Floor(hn::Add(hn::Mul(sx, s256), half)));
    const VF fys = hn::IfThenElseZero(inside, hn::Floor(hn::Add(hn::Mul(sy, s256), half)));
    const size_t o = size_t(outOffset) + i;
    hn::StoreU(hn::Div(c[2], c[3]), df, &out.depth[o]);
    hn::StoreU(hn::Div(one, c[3]), df, &out.invW[o]);
    hn::StoreU(hn::IfThenElse(hn::RebindMask(di, inside), hn::ConvertTo(di, fxs), hn::Set(di, kOutsideX)), di, &out.X[o]);
    hn::StoreU(hn::ConvertTo(di, fys), di, &out.Y[o]);
    hn::Store(code, di, codes);
    for (size_t k = 0; k < N; ++k) out.outcode[o + k] = uint8_t(codes[k]);
  }
  for (; i < end; ++i) TransformVertex(draw, i, vp, out);  // tail: the scalar twin
}

// Triangle setup, N triangles per vector (SIMD twin of setup.cc's SetupScreenTriangle for
// triangles with all three vertices inside the clip volume; the others go to SetupTriangle).
// The 46-bit products (det, edge constants) are exact in double, computed on vector halves.
#if HWY_TARGET != HWY_SCALAR
namespace setup {
using DH = hn::Half<DI>;
using DD = hn::Rebind<double, DH>;
using VD = hn::Vec<DD>;
using DFH = hn::Rebind<float, DD>;

// a * b - c * d of int32 lanes, exact in double, one half of the vector.
HWY_INLINE VD CrossHalf(hn::Vec<DH> a, hn::Vec<DH> b, hn::Vec<DH> c, hn::Vec<DH> d) {
  const DD dd;
  return hn::Sub(hn::Mul(hn::PromoteTo(dd, a), hn::PromoteTo(dd, b)), hn::Mul(hn::PromoteTo(dd, c), hn::PromoteTo(dd, d)));
}
// The float nearest to a * b - c * d (exact integer), per lane.
HWY_INLINE VF CrossToFloat(VI a, VI b, VI c, VI d) {
  const DF df;
  const DH dh;
  const DFH dfh;
  const VD lo = CrossHalf(hn::LowerHalf(dh, a), hn::LowerHalf(dh, b), hn::LowerHalf(dh, c), hn::LowerHalf(dh, d));
  const VD hi = CrossHalf(hn::UpperHalf(dh, a), hn::UpperHalf(dh, b), hn::UpperHalf(dh, c), hn::UpperHalf(dh, d));
  return hn::Combine(df, hn::DemoteTo(dfh, hi), hn::DemoteTo(dfh, lo));
}
// Q = floor((K - bias) / 256) with K = dx (128 - ya) - dy (128 - xa), exact in double; stored
// as double (integral) for the AoS copy.
HWY_INLINE void EdgeQ(VI dx, VI ya, VI dy, VI xa, VI bias, double* out) {
  const DI di;
  const DH dh;
  const DD dd;
  const size_t NH = hn::Lanes(dd);
  const VI c128 = hn::Set(di, 128);
  const VI my = hn::Sub(c128, ya), mx = hn::Sub(c128, xa);
  const VD scale = hn::Set(dd, 1.0 / 256.0);
  const VD klo = hn::Sub(CrossHalf(hn::LowerHalf(dh, dx), hn::LowerHalf(dh, my), hn::LowerHalf(dh, dy), hn::LowerHalf(dh, mx)),
                         hn::PromoteTo(dd, hn::LowerHalf(dh, bias)));
  const VD khi = hn::Sub(CrossHalf(hn::UpperHalf(dh, dx), hn::UpperHalf(dh, my), hn::UpperHalf(dh, dy), hn::UpperHalf(dh, mx)),
                         hn::PromoteTo(dd, hn::UpperHalf(dh, bias)));
  hn::StoreU(hn::Floor(hn::Mul(klo, scale)), dd, out);
  hn::StoreU(hn::Floor(hn::Mul(khi, scale)), dd, out + NH);
}
}  // namespace setup
#endif

#if HWY_TARGET == HWY_SCALAR
// One lane: the SIMD batch would be the scalar setup with extra steps.
void SetupTrianglesImpl(const FrameVertices& verts, const DrawInfo& draw, uint32_t drawIndex, uint32_t primBegin,
                        uint32_t primEnd, const Viewport& vp, std::vector<TriSetup>& out, SetupCounters& counters) {
  const uint32_t* idx = draw.mesh->indices.data();
  const uint32_t o = draw.vertexOffset;
  for (uint32_t p = primBegin; p < primEnd; ++p)
    SetupTriangle(verts, o + idx[3 * p], o + idx[3 * p + 1], o + idx[3 * p + 2], draw, drawIndex, p, vp, out, counters);
}
#else
void SetupTrianglesImpl(const FrameVertices& verts, const DrawInfo& draw, uint32_t drawIndex, uint32_t primBegin,
                        uint32_t primEnd, const Viewport& vp, std::vector<TriSetup>& out, SetupCounters& counters) {
  const DF df;
  const DI di;
  const int N = int(hn::Lanes(df));
  const Mesh& mesh = *draw.mesh;
  const int32_t* indices = reinterpret_cast<const int32_t*>(mesh.indices.data());
  const bool hasUv = !mesh.u.empty();
  const VI iota = hn::Iota(di, 0);
  const VI offset = hn::Set(di, int32_t(draw.vertexOffset));
  const VI outside = hn::Set(di, kOutsideX);
  const float inv256 = 1.0f / 256.0f;
  // SoA results of one batch, copied to TriSetup records lane by lane in order.
  HWY_ALIGN int32_t sA[3][64], sB[3][64], sBox[4][64], sVert[3][64], sFast[64], sKeep[64];
  HWY_ALIGN float sPlane[4][3][64], sNormal[3][3][64];
  HWY_ALIGN int32_t sFront[64];
  HWY_ALIGN double sQ[3][64];
  for (uint32_t p0 = primBegin; p0 < primEnd; p0 += uint32_t(N)) {
    const int count = int(std::min<uint32_t>(uint32_t(N), primEnd - p0));
    const auto valid = hn::FirstN(di, size_t(count));
    const VI tri3 = hn::Mul(hn::IfThenElseZero(valid, hn::Add(hn::Set(di, int32_t(p0)), iota)), hn::Set(di, 3));
    VI vi[3], X[3], Y[3];
    auto fast = valid;
    for (int k = 0; k < 3; ++k) {
      vi[k] = hn::Add(hn::GatherIndex(di, indices, hn::Add(tri3, hn::Set(di, k))), offset);
      X[k] = hn::GatherIndex(di, verts.X.data(), vi[k]);
      Y[k] = hn::GatherIndex(di, verts.Y.data(), vi[k]);
      fast = hn::And(fast, hn::Not(hn::Eq(X[k], outside)));
    }
    // det = (v1 - v0) x (v2 - v0); its float is exact in sign and correctly rounded.
    const VF detF = setup::CrossToFloat(hn::Sub(X[1], X[0]), hn::Sub(Y[2], Y[0]), hn::Sub(X[2], X[0]), hn::Sub(Y[1], Y[0]));
    const auto negative = hn::RebindMask(di, hn::Lt(detF, hn::Zero(df)));
    auto keep = hn::And(fast, hn::Not(hn::RebindMask(di, hn::Eq(detF, hn::Zero(df)))));
    // Front faces are counter-clockwise in NDC: det < 0 in y-down screen space (setup.cc).
    const auto front = draw.mirrored ? hn::Not(negative) : negative;
    if (draw.cullBackFaces) keep = hn::And(keep, front);
    // Orient det > 0: swap vertices 1 and 2 where det < 0.
    VF depth[3], invW[3], b1[3], b2[3];
    for (int k = 0; k < 3; ++k) {
      const VI safe = hn::IfThenElse(fast, vi[k], offset);  // lanes that gather no vertex data
      depth[k] = hn::GatherIndex(df, verts.depth.data(), safe);
      invW[k] = hn::GatherIndex(df, verts.invW.data(), safe);
    }
    const auto negF = hn::RebindMask(df, negative);
    VI sx[3] = {X[0], hn::IfThenElse(negative, X[2], X[1]), hn::IfThenElse(negative, X[1], X[2])};
    VI sy[3] = {Y[0], hn::IfThenElse(negative, Y[2], Y[1]), hn::IfThenElse(negative, Y[1], Y[2])};
    const VF d1 = hn::IfThenElse(negF, depth[2], depth[1]), d2 = hn::IfThenElse(negF, depth[1], depth[2]);
    const VF w1 = hn::IfThenElse(negF, invW[2], invW[1]), w2 = hn::IfThenElse(negF, invW[1], invW[2]);
    depth[1] = d1, depth[2] = d2, invW[1] = w1, invW[2] = w2;
    const VF one = hn::Set(df, 1.0f), zero = hn::Zero(df);
    b1[0] = zero, b2[0] = zero;
    b1[1] = hn::IfThenElse(negF, zero, one), b2[1] = hn::IfThenElse(negF, one, zero);
    b1[2] = hn::IfThenElse(negF, one, zero), b2[2] = hn::IfThenElse(negF, zero, one);
    const VF det = hn::Abs(detF);
    // Pixel-centre bounding box, clamped to the viewport.
    const VI minX = hn::Min(sx[0], hn::Min(sx[1], sx[2])), maxX = hn::Max(sx[0], hn::Max(sx[1], sx[2]));
    const VI minY = hn::Min(sy[0], hn::Min(sy[1], sy[2])), maxY = hn::Max(sy[0], hn::Max(sy[1], sy[2]));
    const VI px0 = hn::Max(hn::Zero(di), hn::ShiftRight<8>(hn::Add(minX, hn::Set(di, 127))));
    const VI px1 = hn::Min(hn::Set(di, vp.width - 1), hn::ShiftRight<8>(hn::Sub(maxX, hn::Set(di, 128))));
    const VI py0 = hn::Max(hn::Zero(di), hn::ShiftRight<8>(hn::Add(minY, hn::Set(di, 127))));
    const VI py1 = hn::Min(hn::Set(di, vp.height - 1), hn::ShiftRight<8>(hn::Sub(maxY, hn::Set(di, 128))));
    keep = hn::And(keep, hn::And(hn::Not(hn::Gt(px0, px1)), hn::Not(hn::Gt(py0, py1))));
    hn::Store(hn::VecFromMask(di, fast), di, sFast);
    hn::Store(hn::VecFromMask(di, keep), di, sKeep);
    if (!hn::AllFalse(di, keep)) {
      hn::Store(px0, di, sBox[0]);
      hn::Store(py0, di, sBox[1]);
      hn::Store(px1, di, sBox[2]);
      hn::Store(py1, di, sBox[3]);
      hn::Store(hn::VecFromMask(di, front), di, sFront);
      for (int i = 0; i < 3; ++i) {
        const int a = (i + 1) % 3, b = (i + 2) % 3;
        const VI dx = hn::Sub(sx[b], sx[a]), dy = hn::Sub(sy[b], sy[a]);
        const auto topLeft = hn::Or(hn::And(hn::Eq(dy, hn::Zero(di)), hn::Gt(dx, hn::Zero(di))), hn::Lt(dy, hn::Zero(di)));
        const VI bias = hn::IfThenZeroElse(topLeft, hn::Set(di, 1));
        hn::Store(hn::Neg(dy), di, sA[i]);
        hn::Store(dx, di, sB[i]);
        setup::EdgeQ(dx, sy[a], dy, sx[a], bias, sQ[i]);
        hn::Store(vi[i], di, sVert[i]);
      }
      // Planes, as in SetupScreenTriangle.
      const VF s256 = hn::Set(df, inv256);
      const VF x0 = hn::Mul(hn::ConvertTo(df, sx[0]), s256), y0 = hn::Mul(hn::ConvertTo(df, sy[0]), s256);
      const VF dx1 = hn::Mul(hn::ConvertTo(df, hn::Sub(sx[1], sx[0])), s256), dy1 = hn::Mul(hn::ConvertTo(df, hn::Sub(sy[1], sy[0])), s256);
      const VF dx2 = hn::Mul(hn::ConvertTo(df, hn::Sub(sx[2], sx[0])), s256), dy2 = hn::Mul(hn::ConvertTo(df, hn::Sub(sy[2], sy[0])), s256);
      const VF invDet = hn::Div(hn::Set(df, 65536.0f), hn::IfThenElse(hn::RebindMask(df, keep), det, one));
      const VF half = hn::Set(df, 0.5f);
      const VF refX = hn::Sub(hn::Add(hn::ConvertTo(df, px0), half), x0);
      const VF refY = hn::Sub(hn::Add(hn::ConvertTo(df, py0), half), y0);
      auto plane = [&](VF a0, VF a1, VF a2, float (*dst)[64]) {
        const VF dv1 = hn::Sub(a1, a0), dv2 = hn::Sub(a2, a0);
        const VF gx = hn::Mul(hn::Sub(hn::Mul(dv1, dy2), hn::Mul(dv2, dy1)), invDet);
        const VF gy = hn::Mul(hn::Sub(hn::Mul(dx1, dv2), hn::Mul(dx2, dv1)), invDet);
        hn::Store(hn::Add(hn::Add(a0, hn::Mul(gx, refX)), hn::Mul(gy, refY)), df, dst[0]);
        hn::Store(gx, df, dst[1]);
        hn::Store(gy, df, dst[2]);
      };
      plane(depth[0], depth[1], depth[2], sPlane[kPlaneDepth]);
      plane(invW[0], invW[1], invW[2], sPlane[kPlaneW]);
      plane(hn::Mul(b1[0], invW[0]), hn::Mul(b1[1], invW[1]), hn::Mul(b1[2], invW[2]), sPlane[kPlaneP1]);
      plane(hn::Mul(b2[0], invW[0]), hn::Mul(b2[1], invW[1]), hn::Mul(b2[2], invW[2]), sPlane[kPlaneP2]);
      // World normals of the original corners: the SIMD twin of TransformNormal.
      for (int k = 0; k < 3; ++k) {
        const VI m = hn::IfThenElseZero(keep, hn::Sub(vi[k], offset));
        const VF ox = hn::GatherIndex(df, mesh.nx.data(), m), oy = hn::GatherIndex(df, mesh.ny.data(), m);
        const VF oz = hn::GatherIndex(df, mesh.nz.data(), m);
        const float* nm = draw.worldNormalFromObject;
        VF w[3];
        for (int r = 0; r < 3; ++r)
          w[r] = hn::Add(hn::Add(hn::Mul(hn::Set(df, nm[r]), ox), hn::Mul(hn::Set(df, nm[3 + r]), oy)),
                         hn::Mul(hn::Set(df, nm[6 + r]), oz));
        const VF len2 = hn::Add(hn::Add(hn::Mul(w[0], w[0]), hn::Mul(w[1], w[1])), hn::Mul(w[2], w[2]));
        const VF inv = hn::IfThenElseZero(hn::Gt(len2, zero), hn::Div(one, hn::Sqrt(len2)));
        for (int r = 0; r < 3; ++r) hn::Store(hn::Mul(w[r], inv), df, sNormal[k][r]);
      }
    }
    for (int l = 0; l < count; ++l) {
      const uint32_t prim = p0 + uint32_t(l);
      if (!sFast[l]) {
        const uint32_t* tri = &mesh.indices[size_t(prim) * 3];
        const uint32_t o = draw.vertexOffset;
        SetupTriangle(verts, o + tri[0], o + tri[1], o + tri[2], draw, drawIndex, prim, vp, out, counters);
        continue;
      }
      if (!sKeep[l]) continue;
      TriSetup& t = out.emplace_back();
      for (int i = 0; i < 3; ++i) {
        t.A[i] = sA[i][l];
        t.B[i] = sB[i][l];
        t.Q[i] = int64_t(sQ[i][l]);
      }
      t.x0 = int16_t(sBox[0][l]);
      t.y0 = int16_t(sBox[1][l]);
      t.x1 = int16_t(sBox[2][l]);
      t.y1 = int16_t(sBox[3][l]);
      for (int pl = 0; pl < 4; ++pl)
        for (int c = 0; c < 3; ++c) t.plane[pl][c] = sPlane[pl][c][l];
      t.draw = drawIndex;
      t.prim = prim;
      t.flags = (sFront[l] != 0 ? 0u : uint32_t(kTriBackFace)) | (draw.alphaTest ? uint32_t(kTriAlphaTest) : 0u);
      for (int k = 0; k < 3; ++k) {  // attributes in the original vertex order
        const uint32_t v = uint32_t(sVert[k][l]);
        const uint32_t m = v - draw.vertexOffset;
        for (int r = 0; r < 3; ++r) t.n[k][r] = sNormal[k][r][l];
        t.uv[k][0] = hasUv ? mesh.u[m] : 0.0f;
        t.uv[k][1] = hasUv ? mesh.v[m] : 0.0f;
      }
      ++counters.setUp;
    }
  }
}
#endif  // HWY_TARGET == HWY_SCALAR

// Plane evaluation v = (c + a fx) + b fy (fixed_point.h).
HWY_INLINE VF EvalPlane(const float* p, VF fx, VF fy) {
  const DF df;
  return hn::Add(hn::Add(hn::Set(df, p[0]), hn::Mul(hn::Set(df, p[1]), fx)), hn::Mul(hn::Set(df, p[2]), fy));
}

HWY_INLINE VF Lerp(VF a, VF b, VF t) { return hn::Add(a, hn::Mul(t, hn::Sub(b, a))); }
HWY_INLINE VF Interp(float a0, float d1, float d2, VF b1, VF b2) {
  const DF df;
  return hn::Add(hn::Add(hn::Set(df, a0), hn::Mul(b1, hn::Set(df, d1))), hn::Mul(b2, hn::Set(df, d2)));
}

// Wraps a texture coordinate into [0, 1] per the sampler mode.
HWY_INLINE VF WrapCoord(VF u, WrapMode mode) {
  const DF df;
  if (mode == WrapMode::Repeat) return hn::Sub(u, hn::Floor(u));
  if (mode == WrapMode::ClampToEdge) return hn::Min(hn::Max(u, hn::Zero(df)), hn::Set(df, 1.0f));
  const VF two = hn::Set(df, 2.0f), one = hn::Set(df, 1.0f);
  const VF t = hn::Sub(u, hn::Mul(two, hn::Floor(hn::Mul(u, hn::Set(df, 0.5f)))));
  return hn::IfThenElse(hn::Gt(t, one), hn::Sub(two, t), t);
}

// Texel coordinates x0, x1 = x0 + 1 and weight of x1 along one axis of a level of size `size`.
HWY_INLINE void AxisTexels(VF uw, VI size, WrapMode mode, VI* x0, VI* x1, VF* frac) {
  const DF df;
  const DI di;
  const VF x = hn::Sub(hn::Mul(uw, hn::ConvertTo(df, size)), hn::Set(df, 0.5f));
  const VF xf = hn::Floor(x);
  *frac = hn::Sub(x, xf);
  VI a = hn::ConvertTo(di, xf);
  VI b = hn::Add(a, hn::Set(di, 1));
  if (mode == WrapMode::Repeat) {
    a = hn::IfThenElse(hn::Lt(a, hn::Zero(di)), hn::Add(a, size), a);
    b = hn::IfThenElse(hn::Gt(b, hn::Sub(size, hn::Set(di, 1))), hn::Sub(b, size), b);
  } else {
    a = hn::Max(a, hn::Zero(di));
    b = hn::Min(b, hn::Sub(size, hn::Set(di, 1)));
  }
  *x0 = a;
  *x1 = b;
}

HWY_INLINE void Fetch(const TexView& t, VI index, VF rgba[4]) {
  const DF df;
  const DI di;
  const DU du;
  const auto texel = hn::BitCast(du, hn::GatherIndex(di, reinterpret_cast<const int32_t*>(t.texels), index));
  const auto mask = hn::Set(du, 0xFFu);
  const VI c0 = hn::BitCast(di, hn::And(texel, mask));
  const VI c1 = hn::BitCast(di, hn::And(hn::ShiftRight<8>(texel), mask));
  const VI c2 = hn::BitCast(di, hn::And(hn::ShiftRight<16>(texel), mask));
  const VI c3 = hn::BitCast(di, hn::ShiftRight<24>(texel));
  if (t.srgb) {
    const float* lut = SrgbToLinearTable();
    rgba[0] = hn::GatherIndex(df, lut, c0);
    rgba[1] = hn::GatherIndex(df, lut, c1);
    rgba[2] = hn::GatherIndex(df, lut, c2);
  } else {
    const VF s = hn::Set(df, 255.0f);
    rgba[0] = hn::Div(hn::ConvertTo(df, c0), s);
    rgba[1] = hn::Div(hn::ConvertTo(df, c1), s);
    rgba[2] = hn::Div(hn::ConvertTo(df, c2), s);
  }
  rgba[3] = hn::Div(hn::ConvertTo(df, c3), hn::Set(df, 255.0f));
}

HWY_INLINE void Bilinear(const TexView& t, VI level, VF su, VF sv, VF rgba[4]) {
  const DI di;
  const VI w = hn::GatherIndex(di, t.width, level), h = hn::GatherIndex(di, t.height, level);
  const VI off = hn::GatherIndex(di, t.offset, level);
  VI x0, x1, y0, y1;
  VF fx, fy;
  AxisTexels(su, w, t.wrapS, &x0, &x1, &fx);
  AxisTexels(sv, h, t.wrapT, &y0, &y1, &fy);
  const VI row0 = hn::Add(off, hn::Mul(y0, w)), row1 = hn::Add(off, hn::Mul(y1, w));
  VF c00[4], c10[4], c01[4], c11[4];
  Fetch(t, hn::Add(row0, x0), c00);
  Fetch(t, hn::Add(row0, x1), c10);
  Fetch(t, hn::Add(row1, x0), c01);
  Fetch(t, hn::Add(row1, x1), c11);
  for (int k = 0; k < 4; ++k) rgba[k] = Lerp(Lerp(c00[k], c10[k], fx), Lerp(c01[k], c11[k], fx), fy);
}

// Trilinear sample; LOD from the screen-space uv derivatives (largest axis, in level-0 texels).
HWY_INLINE void SampleTrilinear(const TexView& t, VF u, VF v, VF dudx, VF dvdx, VF dudy, VF dvdy, VF rgba[4]) {
  const DF df;
  const DI di;
  const VF tw = hn::Set(df, t.widthF[0]), th = hn::Set(df, t.heightF[0]);
  const VF ax = hn::Mul(dudx, tw), ay = hn::Mul(dvdx, th), bx = hn::Mul(dudy, tw), by = hn::Mul(dvdy, th);
  // Selections written as comparisons, not Min/Max, so NaN takes the same branch on every target
  // and in the scalar twin (x86's and HWY_SCALAR's Max treat a NaN operand differently).
  const VF ra = hn::Add(hn::Mul(ax, ax), hn::Mul(ay, ay)), rb = hn::Add(hn::Mul(bx, bx), hn::Mul(by, by));
  VF rho2 = hn::IfThenElse(hn::Gt(ra, rb), ra, rb);
  rho2 = hn::IfThenElse(hn::Gt(rho2, hn::Set(df, 1e-30f)), rho2, hn::Set(df, 1e-30f));  // NaN -> 1e-30
  rho2 = hn::IfThenElse(hn::Lt(rho2, hn::Set(df, 1e30f)), rho2, hn::Set(df, 1e30f));
  VF lod = hn::Mul(hn::Set(df, 0.5f), gloam::HWY_NAMESPACE::Log2(df, rho2));
  lod = hn::Min(hn::Max(lod, hn::Zero(df)), hn::Set(df, float(t.levels - 1)));
  const VF l0f = hn::Floor(lod);
  const VF frac = hn::Sub(lod, l0f);
  const VI l0 = hn::ConvertTo(di, l0f);
  const VI l1 = hn::Min(hn::Add(l0, hn::Set(di, 1)), hn::Set(di, t.levels - 1));
  // Non-finite coordinates (never produced by validated scenes) sample at 0, not out of bounds.
  const VF inf = hn::Set(df, std::numeric_limits<float>::infinity());
  const VF uf = hn::IfThenElseZero(hn::Lt(hn::Abs(u), inf), u), vf = hn::IfThenElseZero(hn::Lt(hn::Abs(v), inf), v);
  const VF su = WrapCoord(uf, t.wrapS), sv = WrapCoord(vf, t.wrapT);
  VF a[4], b[4];
  Bilinear(t, l0, su, sv, a);
  Bilinear(t, l1, su, sv, b);
  for (int k = 0; k < 4; ++k) rgba[k] = Lerp(a[k], b[k], frac);
}

// Where the per-triangle shading constants of a vector's lanes come from: one triangle for all
// lanes (broadcast), or each lane's own (gathered from the tile's ShadeConst array). Both feed
// the same formulas, so they give the same bits.
struct BroadcastSrc {
  const float* tri;  // the ShadeTri, as floats
  HWY_INLINE VF F(size_t field) const { return hn::Set(DF(), tri[field]); }
  HWY_INLINE VI I(size_t field) const {
    int32_t v;
    std::memcpy(&v, tri + field, 4);
    return hn::Set(DI(), v);
  }
};
struct GatherSrc {
  const float* base;  // &shade[0].tri, as floats
  VI index;           // per lane: local triangle * floats per ShadeConst
  HWY_INLINE VF F(size_t field) const { return hn::GatherIndex(DF(), base + field, index); }
  HWY_INLINE VI I(size_t field) const {
    return hn::GatherIndex(DI(), reinterpret_cast<const int32_t*>(base + field), index);
  }
};

template <class Src>
HWY_INLINE VF EvalPlaneSrc(const Src& src, size_t field, VF fx, VF fy) {
  return hn::Add(hn::Add(src.F(field), hn::Mul(src.F(field + 1), fx)), hn::Mul(src.F(field + 2), fy));
}
template <class Src>
HWY_INLINE VF InterpSrc(const Src& src, size_t a0, size_t d1, size_t d2, VF b1, VF b2) {
  return hn::Add(hn::Add(src.F(a0), hn::Mul(b1, src.F(d1))), hn::Mul(b2, src.F(d2)));
}

struct Attributes {
  VF albedo[3];
  VF alpha;
  VF b1, b2;
};

// Pixel offsets of lanes from their triangle's plane origin: fx = (px + lane) - x0, fy = py - y0.
template <class Src>
HWY_INLINE void PixelOffsets(const Src& src, int px, int py, VF* fx, VF* fy) {
  const DF df;
  const DI di;
  *fx = hn::ConvertTo(df, hn::Sub(hn::Add(hn::Set(di, px), hn::Iota(di, 0)), src.I(GLOAM_SHADE_FIELD(x0))));
  *fy = hn::ConvertTo(df, hn::Sub(hn::Set(di, py), src.I(GLOAM_SHADE_FIELD(y0))));
}

// Perspective-correct barycentrics, albedo and alpha at the lanes of `lanes`; `m` is the
// material every lane shares.
template <class Src>
HWY_INLINE void ShadeAlbedo(const Src& src, const ShadeMaterial& m, VF fx, VF fy, MF lanes, Attributes* a) {
  const DF df;
  const VF w = EvalPlaneSrc(src, GLOAM_SHADE_FIELD(planeW), fx, fy);
  const VF invW = hn::Div(hn::Set(df, 1.0f), w);
  a->b1 = hn::Mul(EvalPlaneSrc(src, GLOAM_SHADE_FIELD(planeP1), fx, fy), invW);
  a->b2 = hn::Mul(EvalPlaneSrc(src, GLOAM_SHADE_FIELD(planeP2), fx, fy), invW);
  for (int k = 0; k < 3; ++k) a->albedo[k] = hn::Set(df, m.base[k]);
  a->alpha = hn::Set(df, m.base[3]);
  if (m.hasColor)
    for (int k = 0; k < 3; ++k)
      a->albedo[k] = hn::Mul(a->albedo[k], InterpSrc(src, GLOAM_SHADE_FIELD(c0) + k, GLOAM_SHADE_FIELD(cd1) + k,
                                                     GLOAM_SHADE_FIELD(cd2) + k, a->b1, a->b2));
  if (m.tex) {
    // Lanes outside `lanes` extrapolate the planes and may hold inf/NaN: zero them so every
    // gather index stays inside the texture.
    const VF u = hn::IfThenElseZero(lanes, InterpSrc(src, GLOAM_SHADE_FIELD(uv0), GLOAM_SHADE_FIELD(uvd1),
                                                     GLOAM_SHADE_FIELD(uvd2), a->b1, a->b2));
    const VF v = hn::IfThenElseZero(lanes, InterpSrc(src, GLOAM_SHADE_FIELD(uv0) + 1, GLOAM_SHADE_FIELD(uvd1) + 1,
                                                     GLOAM_SHADE_FIELD(uvd2) + 1, a->b1, a->b2));
    const VF iw = hn::IfThenElseZero(lanes, invW);
    const VF dWdx = src.F(GLOAM_SHADE_FIELD(dWdx)), dWdy = src.F(GLOAM_SHADE_FIELD(dWdy));
    const VF dudx = hn::Mul(hn::Sub(src.F(GLOAM_SHADE_FIELD(dUdx)), hn::Mul(u, dWdx)), iw);
    const VF dudy = hn::Mul(hn::Sub(src.F(GLOAM_SHADE_FIELD(dUdy)), hn::Mul(u, dWdy)), iw);
    const VF dvdx = hn::Mul(hn::Sub(src.F(GLOAM_SHADE_FIELD(dVdx)), hn::Mul(v, dWdx)), iw);
    const VF dvdy = hn::Mul(hn::Sub(src.F(GLOAM_SHADE_FIELD(dVdy)), hn::Mul(v, dWdy)), iw);
    VF rgba[4];
    SampleTrilinear(*m.tex, u, v, dudx, dvdx, dudy, dvdy, rgba);
    for (int k = 0; k < 3; ++k) a->albedo[k] = hn::Mul(a->albedo[k], rgba[k]);
    a->alpha = hn::Mul(a->alpha, rgba[3]);
  }
}

// Every plane's value at the lanes: normal xyz, albedo rgb, roughness, metalness.
template <class Src>
HWY_INLINE void ShadeLanes(const Src& src, const ShadeMaterial& m, int px, int py, MF lanes, VF out[8]) {
  const DF df;
  VF fx, fy;
  PixelOffsets(src, px, py, &fx, &fy);
  Attributes a;
  ShadeAlbedo(src, m, fx, fy, lanes, &a);
  VF n[3];
  for (int k = 0; k < 3; ++k)
    n[k] = InterpSrc(src, GLOAM_SHADE_FIELD(n0) + k, GLOAM_SHADE_FIELD(nd1) + k, GLOAM_SHADE_FIELD(nd2) + k, a.b1, a.b2);
  const VF len2 = hn::Add(hn::Add(hn::Mul(n[0], n[0]), hn::Mul(n[1], n[1])), hn::Mul(n[2], n[2]));
  const VF inv = hn::Mul(hn::IfThenElseZero(hn::Gt(len2, hn::Zero(df)), hn::Div(hn::Set(df, 1.0f), hn::Sqrt(len2))),
                         src.F(GLOAM_SHADE_FIELD(normalSign)));
  out[0] = hn::Mul(n[0], inv);
  out[1] = hn::Mul(n[1], inv);
  out[2] = hn::Mul(n[2], inv);
  out[3] = a.albedo[0];
  out[4] = a.albedo[1];
  out[5] = a.albedo[2];
  out[6] = hn::Set(df, m.roughness);
  out[7] = hn::Set(df, m.metalness);
}

// The shading constants of tile triangle `local`, computed on first use (raster.cc sizes the
// array for the whole tile, so references stay valid).
HWY_INLINE const ShadeConst& Shade(const TileJob& job, uint32_t local) {
  TileScratch& s = *job.scratch;
  if (!s.shadeReady[local]) {
    const TriSetup& t = *s.tris[local];
    ComputeShadeConst(t, job.draws[t.draw], &s.shade[local]);
    s.shadeReady[local] = 1;
  }
  return s.shade[local];
}

// Depth test (and alpha test) of triangle `local` on one vector of pixels at (px, py), lanes in
// `cover`; updates the tile's visibility buffer. Returns the number of lanes written.
HWY_INLINE size_t VisibilityVector(const TileJob& job, const TriSetup& t, uint32_t local, bool alphaTest,
                                   hn::Mask<DI> cover, int px, int py, VF fy) {
  const DF df;
  const DI di;
  const DU du;
  TileScratch& scratch = *job.scratch;
  MF pass = hn::RebindMask(df, cover);
  if (hn::AllFalse(df, pass)) return 0;
  const VF fx = hn::ConvertTo(df, hn::Add(hn::Set(di, px - t.x0), hn::Iota(di, 0)));
  const VF z = EvalPlane(t.plane[kPlaneDepth], fx, fy);
  const size_t o = size_t(py - job.y0) * kTileSize + size_t(px - job.x0);
  float* zRow = scratch.depth + o;
  const VF zOld = hn::Load(df, zRow);
  pass = hn::And(pass, hn::Gt(z, zOld));
  if (hn::AllFalse(df, pass)) return 0;
  if (alphaTest) {
    const ShadeConst& sc = Shade(job, local);
    Attributes a;
    ShadeAlbedo(BroadcastSrc{reinterpret_cast<const float*>(&sc.tri)}, *sc.mat, fx, fy, pass, &a);
    pass = hn::And(pass, hn::Ge(a.alpha, hn::Set(df, sc.mat->alphaCutoff)));
    if (hn::AllFalse(df, pass)) return 0;
  }
  // Shading constants now, while the record is in L1: the resolve would fetch it again.
  if (!alphaTest && !job.depthOnly) Shade(job, local);
  hn::Store(hn::IfThenElse(pass, z, zOld), df, zRow);
  if (!job.depthOnly) {  // depth-only tiles resolve depth alone: no triangle ids
    uint32_t* idRow = scratch.id + o;
    hn::Store(hn::IfThenElse(hn::RebindMask(du, pass), hn::Set(du, local), hn::Load(du, idRow)), du, idRow);
  }
  return hn::CountTrue(df, pass);
}

// Phase 1, visibility: every binned triangle in submission order updates the tile's depth and
// triangle index (alpha-tested materials run their texture lookup here, before the depth write).
// Phase 2, resolve: each pixel is shaded once, by the triangle that won it, and every G-buffer
// plane of the tile is written exactly once.
constexpr int kSmallTriangle = 16;

uint64_t RasterizeTileImpl(const TileJob& job) {
  const DF df;
  const DI di;
  const DU du;
  const int N = int(hn::Lanes(df));
  const GBufferView& gb = job.gb;
  TileScratch& scratch = *job.scratch;
  const VI iota = hn::Iota(di, 0);
  const int tw = job.x1 - job.x0, th = job.y1 - job.y0;
  const int twv = (tw + N - 1) / N * N;  // row length walked in whole vectors (inside the padding)
  for (int y = 0; y < th; ++y)
    for (int x = 0; x < twv; x += N) {
      hn::Store(hn::Zero(df), df, scratch.depth + y * kTileSize + x);
      if (!job.depthOnly) hn::Store(hn::Set(du, kNoId), du, scratch.id + y * kTileSize + x);
    }
  scratch.tris.clear();
  scratch.shadeReady.clear();
  uint64_t passed = 0;

  for (size_t c = 0; c < job.runCount; ++c) {
    const ChunkRun& run = job.runs[c];
    for (uint32_t e = 0; e < run.count; ++e) {
      const TriSetup& t = run.tris[e];
      const int xs = std::max<int>(t.x0, job.x0), xe = std::min<int>(t.x1, job.x1 - 1);
      const int ys = std::max<int>(t.y0, job.y0), ye = std::min<int>(t.y1, job.y1 - 1);
      if (xs > xe || ys > ye) continue;
      const uint32_t local = uint32_t(scratch.tris.size());
      scratch.tris.push_back(&t);
      scratch.shadeReady.push_back(0);
      const bool alphaTest = (t.flags & kTriAlphaTest) != 0;
      VI aIota[3];
      for (int i = 0; i < 3; ++i) aIota[i] = hn::Mul(hn::Set(di, t.A[i]), iota);
      const int vx0 = job.x0 + (xs - job.x0) / N * N;  // first vector's x, tile-aligned
      int32_t maxAbsEdge = 0;
      for (int i = 0; i < 3; ++i) maxAbsEdge = std::max(maxAbsEdge, std::max(std::abs(t.A[i]), std::abs(t.B[i])));
      if (t.x1 - t.x0 < kSmallTriangle && t.y1 - t.y0 < kSmallTriangle && maxAbsEdge < (1 << 14)) {
        // Small triangle (edges shorter than 64 px, box under kSmallTriangle px): walk its box's
        // rows directly. Every point evaluated lies within 96 px of each vertex, so
        // |E'| < 2 * 2^14 * 96 < 2^22 and int32 lanes are exact.
        int32_t e0[3];
        for (int i = 0; i < 3; ++i) e0[i] = int32_t(int64_t(t.A[i]) * vx0 + int64_t(t.B[i]) * ys + t.Q[i]);
        for (int py = ys; py <= ye; ++py) {
          const VF fy = hn::Set(df, float(py - t.y0));
          const int dy = py - ys;
          for (int px = vx0; px <= xe; px += N) {
            const int dx = px - vx0;
            auto cover = hn::FirstN(di, size_t(std::min(N, job.x1 - px)));
            for (int i = 0; i < 3; ++i) {
              const VI ev = hn::Add(hn::Set(di, e0[i] + t.A[i] * dx + t.B[i] * dy), aIota[i]);
              cover = hn::And(cover, hn::Gt(ev, hn::Set(di, -1)));  // ev >= 0
            }
            passed += VisibilityVector(job, t, local, alphaTest, cover, px, py, fy);
          }
        }
        continue;
      }
      // Large triangle: 16 x 4 blocks with trivial reject and accept per edge, evaluated in
      // int64 at the block's corner; only edges crossing a block are evaluated per pixel.
      const int bx0 = job.x0 + (xs - job.x0) / kBlockWidth * kBlockWidth;
      const int by0 = job.y0 + (ys - job.y0) / kBlockHeight * kBlockHeight;
      for (int by = by0; by <= ye; by += kBlockHeight) {
        for (int bx = bx0; bx <= xe; bx += kBlockWidth) {
          bool partial[3];
          int32_t ec[3];
          bool reject = false;
          for (int i = 0; i < 3; ++i) {
            const int64_t corner = int64_t(t.A[i]) * bx + int64_t(t.B[i]) * by + t.Q[i];
            const int64_t sx = int64_t(t.A[i]) * (kBlockWidth - 1), sy = int64_t(t.B[i]) * (kBlockHeight - 1);
            const int64_t emax = corner + std::max<int64_t>(0, sx) + std::max<int64_t>(0, sy);
            const int64_t emin = corner + std::min<int64_t>(0, sx) + std::min<int64_t>(0, sy);
            if (emax < 0) reject = true;
            partial[i] = emin < 0;
            ec[i] = partial[i] ? int32_t(corner) : 0;
          }
          if (reject) continue;
          const int r0 = std::max(by, ys) - by, r1 = std::min(by + kBlockHeight - 1, ye) - by;
          const int j0 = (std::max(bx, xs) - bx) / N * N, j1 = std::min(bx + kBlockWidth - 1, xe) - bx;
          for (int r = r0; r <= r1; ++r) {
            const int py = by + r;
            const VF fy = hn::Set(df, float(py - t.y0));
            for (int j = j0; j <= j1; j += N) {
              const int px = bx + j;
              auto cover = hn::FirstN(di, size_t(std::min(N, job.x1 - px)));
              for (int i = 0; i < 3; ++i) {
                if (!partial[i]) continue;
                const VI ev = hn::Add(hn::Set(di, ec[i] + t.A[i] * j + t.B[i] * r), aIota[i]);
                cover = hn::And(cover, hn::Gt(ev, hn::Set(di, -1)));  // ev >= 0
              }
              passed += VisibilityVector(job, t, local, alphaTest, cover, px, py, fy);
            }
          }
        }
      }
    }
  }

  // Resolve. A vector whose lanes all show one triangle shades with broadcast constants; lanes of
  // several triangles of one draw gather each lane's constants (tiny triangles); lanes of
  // several draws shade once per distinct triangle.
  GLOAM_DCHECK(scratch.shade.size() >= scratch.tris.size());  // sized by raster.cc
  constexpr size_t kStride = sizeof(ShadeConst) / sizeof(float);
  static_assert(sizeof(ShadeConst) % sizeof(float) == 0, "gathers index ShadeConst in floats");
  const float* shadeBase = reinterpret_cast<const float*>(scratch.shade.data());  // may be empty
  HWY_ALIGN uint32_t ids[64];
  for (int ty = 0; ty < th; ++ty) {
    const int py = job.y0 + ty;
    const size_t rowF = size_t(py) * gb.strideF, rowU = size_t(py) * gb.strideU;
    for (int tx = 0; tx < twv; tx += N) {
      const int px = job.x0 + tx;
      // Ordinary stores: non-temporal ones (hn::Stream) measured 1.35x slower on quads:1 here.
      const VF z = hn::Load(df, scratch.depth + ty * kTileSize + tx);
      hn::Store(z, df, gb.depth + rowF + px);
      // Coverage: 1 where a triangle won the pixel (depth > 0).
      const VI covered = hn::IfThenElseZero(hn::RebindMask(di, hn::Gt(z, hn::Zero(df))), hn::Set(di, 1));
      if (gb.coverage)  // null for a depth target
        hn::StoreU(hn::DemoteTo(hn::Rebind<uint8_t, DI>(), covered), hn::Rebind<uint8_t, DI>(), gb.coverage + size_t(py) * gb.strideB + px);
      if (job.depthOnly) continue;
      const VU idv = hn::Load(du, scratch.id + ty * kTileSize + tx);
      VF out[8];
      for (VF& o : out) o = hn::Zero(df);
      VU mat = hn::Set(du, kNoId), inst = mat, prim = mat;
      const MF active = hn::RebindMask(df, hn::Ne(idv, hn::Set(du, kNoId)));
      // The first active lane by a scalar scan of the stored ids: FindFirstTrue's mask round
      // trip through memory stalled store forwarding (13 % of the tile time on soup).
      hn::Store(idv, du, ids);
      int firstLane = 0;
      while (firstLane < N && ids[firstLane] == kNoId) ++firstLane;
      if (firstLane < N) {
        const uint32_t first = ids[firstLane];
        // Every triangle in the visibility buffer had its constants computed in phase 1.
        const ShadeConst& sc0 = scratch.shade[first];
        const bool oneTriangle =
            hn::AllTrue(df, hn::Or(hn::Not(active), hn::RebindMask(df, hn::Eq(idv, hn::Set(du, first)))));
        // Inactive lanes gather the first lane's constants: in bounds, results discarded.
        const VU safeId = hn::IfThenElse(hn::RebindMask(du, active), idv, hn::Set(du, first));
        const VI index = hn::Mul(hn::BitCast(di, safeId), hn::Set(di, int32_t(kStride)));
        const GatherSrc src{shadeBase, index};
        const bool oneDraw =
            oneTriangle || hn::AllTrue(di, hn::Eq(src.I(GLOAM_SHADE_FIELD(draw)), hn::Set(di, int32_t(sc0.tri.draw))));
        if (oneDraw) {
          VF vals[8];
          if (oneTriangle) {
            ShadeLanes(BroadcastSrc{reinterpret_cast<const float*>(&sc0.tri)}, *sc0.mat, px, py, active, vals);
          } else {
            ShadeLanes(src, *sc0.mat, px, py, active, vals);
            prim = hn::BitCast(du, src.I(GLOAM_SHADE_FIELD(primitiveId)));
          }
          for (int k = 0; k < 8; ++k) out[k] = hn::IfThenElse(active, vals[k], out[k]);
          const auto activeU = hn::RebindMask(du, active);
          mat = hn::IfThenElse(activeU, hn::Set(du, sc0.mat->materialId), mat);
          inst = hn::IfThenElse(activeU, hn::Set(du, sc0.mat->instanceId), inst);
          prim = hn::IfThenElse(activeU, oneTriangle ? hn::Set(du, sc0.tri.primitiveId) : prim, hn::Set(du, kNoId));
        } else {
          MF todo = active;
          while (!hn::AllFalse(df, todo)) {
            const uint32_t local = ids[hn::FindFirstTrue(df, todo)];
            const MF lanes = hn::And(todo, hn::RebindMask(df, hn::Eq(idv, hn::Set(du, local))));
            todo = hn::AndNot(lanes, todo);
            const ShadeConst& sc = scratch.shade[local];
            VF vals[8];
            ShadeLanes(BroadcastSrc{reinterpret_cast<const float*>(&sc.tri)}, *sc.mat, px, py, lanes, vals);
            for (int k = 0; k < 8; ++k) out[k] = hn::IfThenElse(lanes, vals[k], out[k]);
            const auto lanesU = hn::RebindMask(du, lanes);
            mat = hn::IfThenElse(lanesU, hn::Set(du, sc.mat->materialId), mat);
            inst = hn::IfThenElse(lanesU, hn::Set(du, sc.mat->instanceId), inst);
            prim = hn::IfThenElse(lanesU, hn::Set(du, sc.tri.primitiveId), prim);
          }
        }
      }
      float* planes[8] = {gb.nx, gb.ny, gb.nz, gb.ar, gb.ag, gb.ab, gb.rough, gb.metal};
      for (int k = 0; k < 8; ++k) hn::Store(out[k], df, planes[k] + rowF + px);
      hn::Store(mat, du, gb.mat + rowU + px);
      hn::Store(inst, du, gb.inst + rowU + px);
      hn::Store(prim, du, gb.prim + rowU + px);
    }
  }
  return passed;
}

}  // namespace gloam::raster::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace gloam::raster {
HWY_EXPORT(TransformVerticesImpl);
HWY_EXPORT(RasterizeTileImpl);
HWY_EXPORT(SetupTrianglesImpl);

void SetupTriangles(const FrameVertices& verts, const DrawInfo& draw, uint32_t drawIndex, uint32_t primBegin,
                    uint32_t primEnd, const Viewport& vp, std::vector<TriSetup>& out, SetupCounters& counters) {
  HWY_DYNAMIC_DISPATCH(SetupTrianglesImpl)(verts, draw, drawIndex, primBegin, primEnd, vp, out, counters);
}

void TransformVertices(const DrawInfo& draw, uint32_t begin, uint32_t end, const Viewport& vp,
                       FrameVertices& out) {
  HWY_DYNAMIC_DISPATCH(TransformVerticesImpl)(draw, begin, end, vp, out);
}
uint64_t RasterizeTile(const TileJob& job) { return HWY_DYNAMIC_DISPATCH(RasterizeTileImpl)(job); }
}  // namespace gloam::raster
#endif
