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
// Table: kDfgSize x kDfgSize entries at nv = (i + 0.5) / kDfgSize, r = (j + 0.5) / kDfgSize
// (Fd: kDfgSize entries in nv), built by BuildDfgTable with kDfgSamples Hammersley samples per
// entry and committed as lighting/dfg_table.inc (the tool perf/gloam_dfg_table prints it; a test
// rebuilds it and compares). Lookup: bilinear in (nv kDfgSize - 0.5, r kDfgSize - 0.5), each
// coordinate clamped to [0, kDfgSize - 1]; in this order (float, no FMA):
//   x = clamp(nv * N - 0.5), i = min(floor(x), N - 2), a = x - i (likewise y, j, b)
//   v = (t[i][j] (1 - a) + t[i+1][j] a) (1 - b) + (t[i][j+1] (1 - a) + t[i+1][j+1] a) b
// so a coordinate of N - 1 takes i = N - 2, a = 1. The Highway kernels repeat it (shade_kernels.cc).
// Thread safety: constant data and pure functions.
#pragma once
#include <vector>

namespace gloam {

constexpr int kDfgSize = 32;
constexpr int kDfgSamples = 4096;

struct DfgTable {
  // a[i * kDfgSize + j], b[...]: nv index i, roughness index j.
  float a[kDfgSize * kDfgSize];
  float b[kDfgSize * kDfgSize];
  float fd[kDfgSize];  // nv index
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
