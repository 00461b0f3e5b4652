// Shared by the benchmarks: renders a scene repeatedly and reports robust times and the
// checksums that prove the work (covered fraction, fragments that passed the depth test, sum of
// normal.z over covered pixels, summed per row in row order).
#pragma once
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "raster/raster.h"

namespace gloam::perf {

struct FrameResult {
  double bestMs = 0, medianMs = 0;
  double covered = 0, sumNormalZ = 0;
  uint64_t passedFragments = 0;
  RasterStats stats;
  PassTimes lastTimes;
};

inline FrameResult RunFrames(const Scene& scene, const FrameContext& frame, int threads, int frames,
                             RasterOptions options = {}) {
  FrameResult r;
  tbb::task_arena arena(threads);
  Rasterizer rasterizer;
  GBuffer gb;
  std::vector<double> ms;
  arena.execute([&] {
    rasterizer.Render(scene, frame, options, gb, &r.stats);  // warm-up: allocations, page faults
    for (int f = 0; f < frames; ++f) {
      PassTimes times;
      const auto t0 = std::chrono::steady_clock::now();
      rasterizer.Render(scene, frame, options, gb, &r.stats, &times);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      r.lastTimes = times;
    }
  });
  std::sort(ms.begin(), ms.end());
  r.bestMs = ms.front();
  r.medianMs = ms[ms.size() / 2];
  const GBufferChecksums sums = ComputeChecksums(gb);
  r.covered = sums.covered;
  r.sumNormalZ = sums.sumNormalZ;
  r.passedFragments = r.stats.fragmentsPassed;
  return r;
}

}  // namespace gloam::perf
