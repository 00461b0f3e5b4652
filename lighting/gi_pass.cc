#include "lighting/gi_pass.h"

#include <algorithm>
#include <chrono>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/check.h"
#include "core/trace.h"
#include "lighting/gi_pass_kernels.h"

namespace gloam {
namespace gi_detail {

// Twin of GiBand's rows, one pixel at a time through the scalar sampler; returns the covered
// pixels.
long GiRowScalar(const GiAtlas& atlas, const GiRowContext& c, int y) {
  long covered = 0;
  const size_t row = size_t(y) * size_t(c.strideF);
  const float ndcY = PixelNdcY(y, c.height);
  for (int x = 0; x < c.width; ++x) {
    const size_t i = row + size_t(x);
    float rgb[3] = {0, 0, 0}, spec[3] = {0, 0, 0};
    if (c.coverage[size_t(y) * size_t(c.strideB) + size_t(x)]) {
      ++covered;
      const float ndcX = PixelNdcX(x, c.width);
      const vec3 p = PixelWorld(c.worldFromClip, ndcX, ndcY, c.depth[i]);
      const vec3 n(c.normalX[i], c.normalY[i], c.normalZ[i]);
      const GiIrradiance e = SampleIrradiance(atlas, atlas, p, &n);
      if (e.level >= 0) {
        for (int k = 0; k < 3; ++k) rgb[k] = e.rgb[k];
        if (c.specR)
          EvalSpecularRadiance(e.sh, n, TowardsViewer(c.view, p), c.roughness[i], spec);
      }
    }
    c.outR[i] = rgb[0];
    c.outG[i] = rgb[1];
    c.outB[i] = rgb[2];
    if (c.specR) {
      c.specR[i] = spec[0];
      c.specG[i] = spec[1];
      c.specB[i] = spec[2];
    }
  }
  return covered;
}

}  // namespace gi_detail

void RenderGi(const GiAtlas& atlas, const GBuffer& gb, const FrameContext& frame, Plane<float> out[3],
              GiPassStats* stats, bool reference, Plane<float>* specular) {
  const auto start = std::chrono::steady_clock::now();
  GLOAM_CHECK(atlas.relit());
  for (int k = 0; k < 3; ++k)
    if (out[k].width() != gb.width || out[k].height() != gb.height) out[k].Allocate(gb.width, gb.height);
  gi_detail::GiRowContext c;
  c.width = gb.width;
  c.height = gb.height;
  c.strideF = gb.depth.rowStride();
  c.strideB = gb.coverage.rowStride();
  GLOAM_CHECK(gb.normalX.rowStride() == c.strideF && out[0].rowStride() == c.strideF);
  c.depth = gb.depth.data();
  c.normalX = gb.normalX.data();
  c.normalY = gb.normalY.data();
  c.normalZ = gb.normalZ.data();
  c.coverage = gb.coverage.data();
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  for (int col = 0; col < 4; ++col)
    for (int r = 0; r < 4; ++r) c.worldFromClip[4 * col + r] = float(worldFromClip[col][r]);
  c.world = &atlas.flat();
  c.outR = out[0].data();
  c.outG = out[1].data();
  c.outB = out[2].data();
  if (specular) {
    for (int k = 0; k < 3; ++k)
      if (specular[k].width() != gb.width || specular[k].height() != gb.height) specular[k].Allocate(gb.width, gb.height);
    c.roughness = gb.roughness.data();
    c.view = MakeViewRule(frame);
    c.specR = specular[0].data();
    c.specG = specular[1].data();
    c.specB = specular[2].data();
  }
  const int bands = (gb.height + gi_detail::kGiBandRows - 1) / gi_detail::kGiBandRows;
  std::vector<long> coveredOfBand(size_t(bands), 0);  // integers: any summing order gives the same
  tbb::parallel_for(tbb::blocked_range<int>(0, bands), [&](const tbb::blocked_range<int>& range) {
    TraceTask task("gi.rows");
    for (int b = range.begin(); b < range.end(); ++b) {
      const int y0 = b * gi_detail::kGiBandRows, y1 = std::min(gb.height, y0 + gi_detail::kGiBandRows);
      long covered = 0;
      if (reference)
        for (int y = y0; y < y1; ++y) covered += gi_detail::GiRowScalar(atlas, c, y);
      else
        covered = gi_detail::GiBand(c, y0, y1);
      coveredOfBand[size_t(b)] = covered;
    }
  });
  if (stats) {
    stats->milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    stats->covered = 0;
    for (const long n : coveredOfBand) stats->covered += n;
  }
}

}  // namespace gloam
