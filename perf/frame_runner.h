// Shared by the benchmarks: renders frames through FrameRenderer (frame/frame.h), as `gloam
// render` does, and reports robust times, the last frame's per-pass times and the checksums that
// prove the work (covered fraction, fragments that passed the depth test, sum of normal.z over
// covered pixels, summed per row in row order).
#pragma once
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "frame/frame.h"

namespace gloam::perf {

struct FrameResult {
  double bestMs = 0, medianMs = 0;
  double covered = 0, sumNormalZ = 0;
  uint64_t passedFragments = 0;
  RasterStats stats;
  PassTimes lastTimes;
  std::map<std::string, std::vector<double>> passMs;  // every timed frame's time of each pass
  std::vector<std::pair<std::string, double>> counters;
  // The median over the timed frames of a pass's time (0 when it never ran).
  double PassMedian(const std::string& pass) const {
    auto it = passMs.find(pass);
    if (it == passMs.end() || it->second.empty()) return 0;
    std::vector<double> v = it->second;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  }
};

// One warm-up frame (allocations, page faults, GI load), then `frames` timed frames.
inline FrameResult RunFrames(const Scene& scene, const FrameSettings& settings, int threads, int frames) {
  FrameResult r;
  tbb::task_arena arena(threads);
  FrameRenderer renderer(scene);
  FrameOutputs out;
  std::vector<double> ms;
  arena.execute([&] {
    renderer.Render(settings, &out);
    for (int f = 0; f < frames; ++f) {
      const auto t0 = std::chrono::steady_clock::now();
      renderer.Render(settings, &out);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      for (const PassTime& p : out.times.entries()) r.passMs[p.pass].push_back(p.milliseconds);
    }
  });
  std::sort(ms.begin(), ms.end());
  r.bestMs = ms.front();
  r.medianMs = ms[ms.size() / 2];
  r.lastTimes = out.times;
  r.stats = out.raster;
  r.counters = out.counters;
  if (out.gbuffer) {  // none with depthOnly
    const GBufferChecksums sums = ComputeChecksums(*out.gbuffer);
    r.covered = sums.covered;
    r.sumNormalZ = sums.sumNormalZ;
  }
  r.passedFragments = r.stats.fragmentsPassed;
  return r;
}

// The rasterizer alone (FrameSettings::GBufferOnly): the peer comparison's workload.
inline FrameResult RunFrames(const Scene& scene, const FrameContext& frame, int threads, int frames) {
  return RunFrames(scene, FrameSettings::GBufferOnly(frame.camera, frame.width, frame.height), threads, frames);
}

}  // namespace gloam::perf
