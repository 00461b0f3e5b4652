// LSAO benchmarks (Google Benchmark): the whole pass (set-up, sweep, gather, filter) at QB's
// settings on the built-in room, the Cornell box and San Miguel (when ../shared is there) at
// 1280x720, and the plain horizon-marching baseline at equal settings for a ratio in the same
// process. Counters: each stage's time, the best of the iterations and their mean (these
// machines are noisy: compare runs back to back, as ratios). The G-buffer is rasterized once.
// Run: build/release/perf/gloam_lsao_bench --benchmark_repetitions=3
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>

#include "raster/raster.h"
#include "scene/builtin.h"
#include "scene/load.h"
#include "screenspace/lsao.h"

namespace gloam {
namespace {

struct Prepared {
  Scene scene;
  FrameContext frame;
  GBuffer gb;
};

std::string SharedScene(const char* relative) {
  const char* env = std::getenv("GLOAM_SHARED_DIR");
  const std::filesystem::path p = std::filesystem::path(env ? env : GLOAM_SHARED_DEFAULT) / "scenes" / relative;
  return std::filesystem::exists(p) ? p.string() : "";
}

// The scene's G-buffer at 1280x720 from the camera the README's tables use.
const Prepared* Prepare(const std::string& spec, const char* camera) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  auto& p = cache[spec];
  if (!p) {
    p = std::make_unique<Prepared>();
    p->scene = MakeOrLoadScene(spec, 1280, 720);
    Camera cam = p->scene.cameras.empty() ? Camera() : p->scene.cameras[0];
    for (const Camera& c : p->scene.cameras)
      if (c.name == camera) cam = c;
    p->frame = FrameContext::Make(cam, 1280, 720);
    Rasterizer r;
    r.Render(p->scene, p->frame, {}, p->gb);
  }
  return p.get();
}

void RunLsao(benchmark::State& state, const std::string& spec, const char* camera, int threads) {
  if (spec.empty()) {
    state.SkipWithError("scene not found (../shared absent)");
    return;
  }
  const Prepared* p = Prepare(spec, camera);
  tbb::task_arena arena(threads);
  Lsao lsao;
  Plane<float> ao;
  LsaoStats st, best, sum;
  best.setupMs = best.sweepMs = best.gatherMs = best.filterMs = 1e30;
  arena.execute([&] { lsao.Run(p->gb, p->frame, LsaoSettings{}, &ao, &st); });  // allocations
  int n = 0;
  for (auto _ : state) {
    arena.execute([&] { lsao.Run(p->gb, p->frame, LsaoSettings{}, &ao, &st); });
    best.setupMs = std::min(best.setupMs, st.setupMs), sum.setupMs += st.setupMs;
    best.sweepMs = std::min(best.sweepMs, st.sweepMs), sum.sweepMs += st.sweepMs;
    best.gatherMs = std::min(best.gatherMs, st.gatherMs), sum.gatherMs += st.gatherMs;
    best.filterMs = std::min(best.filterMs, st.filterMs), sum.filterMs += st.filterMs;
    ++n;
  }
  state.counters["setup_best"] = best.setupMs;
  state.counters["sweep_best"] = best.sweepMs;
  state.counters["gather_best"] = best.gatherMs;
  state.counters["filter_best"] = best.filterMs;
  state.counters["sweep_mean"] = sum.sweepMs / n;
  state.counters["gather_mean"] = sum.gatherMs / n;
  double aoSum = 0;  // a checksum of the work: the mean AO, summed in row order
  for (int y = 0; y < ao.height(); ++y)
    for (int x = 0; x < ao.width(); ++x) aoSum += ao.at(x, y);
  state.counters["mean_ao"] = aoSum / (double(ao.width()) * ao.height());
}

void RunHorizon(benchmark::State& state, int slices, int steps, int threads) {
  const Prepared* p = Prepare("room", "overview");
  tbb::task_arena arena(threads);
  Plane<float> ao;
  for (auto _ : state) arena.execute([&] { RenderHorizonAo(p->gb, p->frame, LsaoSettings{}, slices, steps, &ao); });
}

void Register() {
  struct Case {
    const char* name;
    std::string spec;
    const char* camera;
  };
  const Case cases[] = {{"room", "room", "overview"},
                        {"cornell", SharedScene("cornell-box/cornell-box.glb"), "cornell-classic"},
                        {"san-miguel", SharedScene("san-miguel/san-miguel-textured.glb"), "sanmiguel (Camera09)"}};
  for (const Case& c : cases)
    benchmark::RegisterBenchmark(("lsao/" + std::string(c.name) + "/720p/threads:2").c_str(),
                                 [c](benchmark::State& st) { RunLsao(st, c.spec, c.camera, 2); })
        ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
  benchmark::RegisterBenchmark("horizon-8x16/room/720p/threads:2",
                               [](benchmark::State& st) { RunHorizon(st, 8, 16, 2); })
      ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
}

const bool kRegistered = (Register(), true);

}  // namespace
}  // namespace gloam

BENCHMARK_MAIN();
