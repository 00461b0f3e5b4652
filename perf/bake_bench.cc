// The GI bake's ray throughput beside Embree's raw rate on the same scene (issue 5's goal: at
// least 70 %), on 2 threads (tbb::task_arena):
// - BakeCell: one cell of the built-in room, or San Miguel's largest cell when ../shared has it,
//   32 directions per data point; Mrays/s over every ray the bake traces (inside tests, path
//   segments, shadow rays) in its tracing time, the tree build's time, and the cell's time.
// - EmbreeRawBakeRays: rtcIntersect1 alone over rays from the same cell's data points in
//   uniformly distributed directions (closest hit), Mrays/s.
// - EmbreeReplayBakeRays: the very rays the cell's bake traces (logged once on one thread by
//   EmbreeScene::LogRaysOnThisThread: inside tests, path segments from surfaces, shadow rays),
//   replayed with rtcIntersect1 / rtcOccluded1 alone, Mrays/s: Embree's raw rate on the bake's
//   own ray mix, the fair denominator for BakeCell's rate.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <xmmintrin.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>

#include "core/hash.h"
#include "lighting/bake/bake.h"
#include "lighting/tree_build.h"
#include "reference/reference.h"
#include "scene/builtin.h"
#include "scene/load.h"

namespace gloam {
namespace {

struct Workload {
  Scene scene;
  std::unique_ptr<EmbreeScene> embree;
  std::vector<vec3> soup;
  ivec3 key{0};
  std::vector<RTCRayHit> rays;
};

Workload* Get(const std::string& which) {
  static std::map<std::string, std::unique_ptr<Workload>> cache;
  auto& w = cache[which];
  if (w) return w.get();
  if (which == "san-miguel") {
    const char* env = std::getenv("GLOAM_SHARED_DIR");
    const std::filesystem::path p = std::filesystem::path(env ? env : GLOAM_SHARED_DEFAULT) / "scenes/san-miguel/san-miguel.glb";
    if (!std::filesystem::exists(p)) return nullptr;
    w = std::make_unique<Workload>();
    w->scene = LoadScene(p.string());
  } else {
    w = std::make_unique<Workload>();
    w->scene = MakeBuiltinRoom();
  }
  w->embree = std::make_unique<EmbreeScene>(w->scene);
  w->soup = SceneTriangleSoup(w->scene);
  const CellTree tree = BuildCellTree(w->soup, w->key);
  for (const DataPoint& d : ListDataPoints(tree)) {
    const vec3 o = DataPointCentre(w->key, d);
    for (int s = 0; s < 8; ++s) {
      const uint64_t h = Mix64(uint64_t(w->rays.size()) * 0x9E3779B97F4A7C15ull);
      const float z = 1.0f - 2.0f * float(h >> 40) / 16777216.0f, phi = 6.2831853f * float((h >> 16) & 0xFFFFFF) / 16777216.0f;
      const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
      RTCRayHit rh{};
      rh.ray.org_x = o.x, rh.ray.org_y = o.y, rh.ray.org_z = o.z;
      rh.ray.dir_x = r * std::cos(phi), rh.ray.dir_y = r * std::sin(phi), rh.ray.dir_z = z;
      rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.mask = ~0u;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      w->rays.push_back(rh);
    }
  }
  return w.get();
}

void BakeOneCell(benchmark::State& state, const std::string& which) {
  Workload* w = Get(which);
  if (!w) return state.SkipWithError("scene not found (../shared absent)");
  tbb::task_arena arena(2);
  BakeSettings settings;
  settings.directions = 32;
  BakeCellStats st;
  LightSetup lights = LightSetup::FromScene(w->scene);
  if (which == "san-miguel") lights.emission = false, lights.sky = Sky{vec3(1.0f), vec3(1.0f), vec3(1.0f)};
  for (auto _ : state) arena.execute([&] { BakeCell(*w->embree, w->soup, lights, w->key, settings, &st); });
  // Rays over the tracing time only (the tree build traces none), and the whole cell's time.
  state.counters["Mrays/s"] = st.traceMs > 0 ? double(st.rays) / (st.traceMs * 1e3) : 0.0;
  state.counters["tree_ms"] = st.treeMs;
  state.counters["points"] = double(st.nodes + st.leaves);
}

// Runs trace(ctx, i) for i in [0, n) on 2 threads with Embree's float modes, once per iteration.
template <class Trace>
void TraceOnTwoThreads(benchmark::State& state, size_t n, const Trace& trace) {
  tbb::task_arena arena(2);
  for (auto _ : state)
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024), [&](const tbb::blocked_range<size_t>& r) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        for (size_t i = r.begin(); i < r.end(); ++i) trace(&ctx, i);
      });
    });
  state.counters["Mrays/s"] = benchmark::Counter(double(n) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

void EmbreeRawBakeRays(benchmark::State& state, const std::string& which) {
  Workload* w = Get(which);
  if (!w) return state.SkipWithError("scene not found (../shared absent)");
  RTCScene scene = static_cast<RTCScene>(w->embree->NativeScene());
  std::vector<unsigned> hits(w->rays.size());
  TraceOnTwoThreads(state, w->rays.size(), [&](RTCIntersectContext* ctx, size_t i) {
    RTCRayHit rh = w->rays[i];
    rtcIntersect1(scene, ctx, &rh);
    hits[i] = rh.hit.geomID;
  });
}

void EmbreeReplayBakeRays(benchmark::State& state, const std::string& which) {
  Workload* w = Get(which);
  if (!w) return state.SkipWithError("scene not found (../shared absent)");
  static std::map<std::string, std::vector<EmbreeScene::LoggedRay>> logs;
  std::vector<EmbreeScene::LoggedRay>& log = logs[which];
  if (log.empty()) {
    BakeSettings settings;
    settings.directions = 32;
    LightSetup lights = LightSetup::FromScene(w->scene);
    if (which == "san-miguel") lights.emission = false, lights.sky = Sky{vec3(1.0f), vec3(1.0f), vec3(1.0f)};
    tbb::task_arena one(1);  // the bake's work then runs on this thread, whose rays are logged
    one.execute([&] {
      EmbreeScene::LogRaysOnThisThread(&log);
      BakeCellStats st;
      BakeCell(*w->embree, w->soup, lights, w->key, settings, &st);
      EmbreeScene::LogRaysOnThisThread(nullptr);
    });
  }
  RTCScene scene = static_cast<RTCScene>(w->embree->NativeScene());
  std::vector<unsigned> hits(log.size());
  TraceOnTwoThreads(state, log.size(), [&](RTCIntersectContext* ctx, size_t i) {
    const EmbreeScene::LoggedRay& l = log[i];
    RTCRayHit rh{};
    rh.ray.org_x = l.origin.x, rh.ray.org_y = l.origin.y, rh.ray.org_z = l.origin.z;
    rh.ray.dir_x = l.dir.x, rh.ray.dir_y = l.dir.y, rh.ray.dir_z = l.dir.z;
    rh.ray.tnear = l.tnear, rh.ray.tfar = l.tfar, rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    if (l.anyHit) {
      rtcOccluded1(scene, ctx, &rh.ray);
      hits[i] = rh.ray.tfar < 0 ? 1u : 0u;
    } else {
      rtcIntersect1(scene, ctx, &rh);
      hits[i] = rh.hit.geomID;
    }
  });
  state.counters["rays"] = double(log.size());
}

const bool kRegistered = [] {
  for (const std::string s : {"room", "san-miguel"}) {
    benchmark::RegisterBenchmark(("BakeCell/" + s + "/threads:2").c_str(), [s](benchmark::State& st) { BakeOneCell(st, s); })
        ->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark(("EmbreeRawBakeRays/" + s + "/threads:2").c_str(),
                                 [s](benchmark::State& st) { EmbreeRawBakeRays(st, s); })
        ->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark(("EmbreeReplayBakeRays/" + s + "/threads:2").c_str(),
                                 [s](benchmark::State& st) { EmbreeReplayBakeRays(st, s); })
        ->Unit(benchmark::kMillisecond)->UseRealTime();
  }
  return true;
}();

}  // namespace
}  // namespace gloam

BENCHMARK_MAIN();
