// Rasterizer benchmarks (Google Benchmark): the comparison scenes of
// ../shared/design/performance.md section 2 at 1280x720, and San Miguel when ../shared is
// there. Each benchmark reports Mtri/s and Mpix/s and the checksums as counters, so a run proves
// it did the same work as the peer. Thread counts are in the benchmark's name.
// Run: ./dev bench   (or gloam_raster_bench --benchmark_repetitions=5 for medians).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>

#include "perf/frame_runner.h"
#include "scene/builtin.h"
#include "scene/load.h"

namespace gloam {
namespace {

const Scene& CachedScene(const std::string& spec) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  auto& s = cache[spec];
  if (!s) s = std::make_unique<Scene>(MakeOrLoadScene(spec, 1280, 720));
  return *s;
}

std::string SanMiguelPath() {
  const char* env = std::getenv("GLOAM_SHARED_DIR");
  const std::filesystem::path shared = env ? env : GLOAM_SHARED_DEFAULT;
  const auto p = shared / "scenes" / "san-miguel" / "san-miguel.glb";
  return std::filesystem::exists(p) ? p.string() : "";
}

void RunScene(benchmark::State& state, const std::string& spec, int threads) {
  if (spec.empty()) {
    state.SkipWithError("scene not found (../shared absent)");
    return;
  }
  const Scene& scene = CachedScene(spec);
  // San Miguel: its cameras.json's Camera09, the view the README and the render tests use.
  Camera cam = scene.cameras.empty() ? Camera() : scene.cameras[0];
  for (const Camera& c : scene.cameras)
    if (c.name == "sanmiguel (Camera09)") cam = c;
  const FrameContext frame = FrameContext::Make(cam, 1280, 720);
  tbb::task_arena arena(threads);
  Rasterizer r;
  GBuffer gb;
  RasterStats stats;
  arena.execute([&] { r.Render(scene, frame, {}, gb, &stats); });
  for (auto _ : state) arena.execute([&] { r.Render(scene, frame, {}, gb, &stats); });
  const GBufferChecksums sums = ComputeChecksums(gb);
  state.counters["Mtri/s"] = benchmark::Counter(double(stats.trianglesIn) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mpix/s"] = benchmark::Counter(1280.0 * 720.0 * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["covered"] = sums.covered;
  state.counters["passed"] = double(stats.fragmentsPassed);
  state.counters["sum_nz"] = sums.sumNormalZ;
  state.counters["tris"] = double(stats.trianglesIn);
}

void Register() {
  const char* scenes[] = {"quads:1", "mesh:100000", "mesh:1000000", "soup:100000:32", "quadsb:10", "room"};
  for (const char* s : scenes)
    benchmark::RegisterBenchmark((std::string(s) + "/720p/threads:2").c_str(),
                                 [s](benchmark::State& st) { RunScene(st, s, 2); })
        ->Unit(benchmark::kMillisecond)->UseRealTime()
        ->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
  for (int threads : {1, 2})
    benchmark::RegisterBenchmark(("san-miguel/720p/threads:" + std::to_string(threads)).c_str(),
                                 [threads](benchmark::State& st) { RunScene(st, SanMiguelPath(), threads); })
        ->Unit(benchmark::kMillisecond)->UseRealTime()
        ->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
}

}  // namespace
}  // namespace gloam

int main(int argc, char** argv) {
  gloam::Register();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
