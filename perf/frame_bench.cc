// The lit frame pass by pass (Google Benchmark): FrameRenderer at 1280x720 on the built-in room
// and, when ../shared is there, San Miguel (textured, camera Camera09, with the sky of the
// README's example). Each iteration is one steady-state frame (a warm-up frame first); every
// pass's mean time is a counter (ms), next to the frame's. The GI volume is baked into the cache
// (apps/bake_cache.h: $GLOAM_CACHE, else ~/.cache/gloam) on the first run.
// Run: build/release/perf/gloam_frame_bench [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>

#include "apps/bake_cache.h"
#include "frame/frame.h"
#include "scene/builtin.h"
#include "scene/load.h"

namespace gloam {
namespace {

struct Setup {
  std::unique_ptr<Scene> scene;
  FrameSettings settings;
};

std::string SharedScene(const char* rel) {
  const char* env = std::getenv("GLOAM_SHARED_DIR");
  const std::filesystem::path p = std::filesystem::path(env ? env : GLOAM_SHARED_DEFAULT) / rel;
  return std::filesystem::exists(p) ? p.string() : "";
}

const Setup* GetSetup(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Setup>> cache;
  auto& s = cache[name];
  if (s) return s.get();
  s = std::make_unique<Setup>();
  if (name == "room") {
    s->scene = std::make_unique<Scene>(MakeBuiltinRoom());
    s->settings.camera = s->scene->cameras[0];
  } else {
    const std::string path = SharedScene("scenes/san-miguel/san-miguel-textured.glb");
    if (path.empty()) return nullptr;
    s->scene = std::make_unique<Scene>(LoadScene(path));
    for (const Camera& c : s->scene->cameras)
      if (c.name == "sanmiguel (Camera09)") s->settings.camera = c;
    // The README's example: the sky it was baked for, its emissive sun quad left out (the
    // cameras.json sun stands for it).
    s->scene->sky = Sky{vec3(0.5f, 0.6f, 0.8f), vec3(0.9f, 0.9f, 0.9f), vec3(0.2f, 0.2f, 0.2f)};
  }
  FrameSettings& f = s->settings;
  f.width = 1280;
  f.height = 720;
  f.lights = LightSetup::FromScene(*s->scene);
  if (name != "room") f.lights.emission = false;
  bool baked = false;
  f.giDirectory = cli::CachedBake(*s->scene, f.lights, cli::CacheBakeSettings(), cli::DefaultCacheRoot(), true, &baked);
  return s.get();
}

void Frame(benchmark::State& state, const std::string& name, int threads) {
  const Setup* s = GetSetup(name);
  if (!s) {
    state.SkipWithError("scene not found (../shared absent)");
    return;
  }
  tbb::task_arena arena(threads);
  FrameRenderer renderer(*s->scene);
  FrameOutputs out;
  arena.execute([&] { renderer.Render(s->settings, &out); });  // allocation, GI load
  std::map<std::string, double> sums;
  for (auto _ : state) {
    arena.execute([&] { renderer.Render(s->settings, &out); });
    for (const PassTime& p : out.times.entries()) sums[p.pass] += p.milliseconds;
  }
  for (const auto& [pass, ms] : sums)
    state.counters[pass] = benchmark::Counter(ms / double(state.iterations()));
  double frameMs = 0;
  for (const auto& [pass, ms] : sums) frameMs += ms;
  state.counters["frame_ms"] = frameMs / double(state.iterations());
  for (const auto& [counter, v] : out.counters)
    if (counter.find("triangles_set_up") != std::string::npos) state.counters[counter] = v;
}

void Register() {
  for (const char* scene : {"room", "san-miguel"})
    for (int threads : {2})
      benchmark::RegisterBenchmark((std::string(scene) + "/720p/threads:" + std::to_string(threads)).c_str(),
                                   [scene, threads](benchmark::State& st) { Frame(st, scene, threads); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->MinTime(2.0);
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
