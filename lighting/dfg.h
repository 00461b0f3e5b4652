// The split-sum pre-integrated BSDF terms (Karis 2013) of core/bsdf.h's model, the compose's
// weights for light that arrives from everywhere (the GI volume's, later the probes' and SSR's):
//
//   specular:  Integral f_spec(v, l) cos dl = F0 A(nv, r) + B(nv, r)      (per channel of F0)
//   diffuse:   Integral (1 - F(v.h)) cos / pi dl = (1 - F0) Fd(nv)
//
// with f_spec = F D G2 / (4 nv nl) and F = F0 + (1 - F0) Fc (core/bsdf.h), r the perceptual
// roughness (alpha = r^2, clamped as there), A = E[w (1 - Fc)], B = E[w Fc] over visible-normal
// samples (w = G2 / G1, the lobe's sample weight), Fd = E[1 - Fc] over cosine-distributed l.
// The diffuse term is our addition: the BSDF weights its Lambert lobe by 1 - F(v.h), so uniform
// light meets (1 - F0) Fd of it, not all (0.87-0.96 of a dielectric's, by nv).
//
// Table: kDfgNv x kDfgRough entries at nv = (i + 0.5) / kDfgNv and r = (j + 0.5) / kDfgRough (Fd:
// kDfgNv entries in nv), built by BuildDfgTable with kDfgSamples Hammersley samples per entry and
// committed as lighting/dfg_table.inc (the tool perf/gloam_dfg_table prints it; a test rebuilds
// it and compares). Lookup: linear in nv, the nearest of the 64 roughness bins (one gather less
// per term than bilinear: A and B change by at most 0.01 across a bin, and a surface's roughness
// is one value per material, so no band shows), in this order (float, no FMA):
//   x = clamp(nv * kDfgNv - 0.5, 0, kDfgNv - 1), i = min(floor(x), kDfgNv - 2), a = x - i
//   j = min(int(clamp(r, 0, 1) * kDfgRough), kDfgRough - 1)
//   v = t[i][j] (1 - a) + t[i+1][j] a
// so a coordinate of kDfgNv - 1 takes i = kDfgNv - 2, a = 1. The Highway kernels repeat it
// (shade_kernels.cc).
// Thread safety: constant data and pure functions.
#pragma once
#include <vector>

namespace gloam {

constexpr int kDfgNv = 32, kDfgRough = 64;
constexpr int kDfgSamples = 4096;

struct DfgTable {
  // a[i * kDfgRough + j], b[...]: nv index i, roughness index j.
  float a[kDfgNv * kDfgRough];
  float b[kDfgNv * kDfgRough];
  float fd[kDfgNv];  // nv index
};

// The committed table (dfg_table.inc).
const DfgTable& Dfg();
// Builds the table from `samples` samples per entry (deterministic; library sin/cos in the
// visible-normal sampler, so another libm may differ in the last bits).
DfgTable BuildDfgTable(int samples);

// The lookups (scalar; the kernels' twins).
struct DfgTerms {
  float a, b, fd;
};
DfgTerms LookupDfg(const DfgTable& t, float nv, float roughness);

}  // namespace gloam
