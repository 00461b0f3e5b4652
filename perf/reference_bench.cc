// The reference's throughput beside Embree's raw rate on the same scene and the same kind of rays
// (../shared/design/performance.md section 3), so the reference's own overhead is visible.
// - ReferenceAo: gloam's AO reference (primary ray, then spp cosine-weighted closest-hit rays per
//   pixel, hashing, basis, falloff, per-pixel statistics), Mrays/s over all rays it traces.
// - EmbreeRawAoRays: rtcIntersect1 alone over a fixed batch of the same kind of rays (surface
//   points of the view, cosine-distributed directions), Mrays/s.
// - EmbreeRawAoPackets: the same batch through rtcIntersect16, one packet per surface point,
//   default (incoherent) flags, as the reference traces its AO rays.
// All on 2 threads (tbb::task_arena), the built-in room at 320x180 unless ../shared has San Miguel.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "reference/reference.h"
#include "scene/builtin.h"
#include "scene/load.h"

namespace gloam {
namespace {

struct Workload {
  Scene scene;
  std::unique_ptr<EmbreeScene> embree;
  FrameContext frame;
  std::vector<RTCRayHit> rays;  // AO-like rays from the view's surface points, 16 per point
  std::vector<RTCRayHit16> packets;  // the same rays, one packet per point
};

Workload& Get(const std::string& which) {
  static std::map<std::string, std::unique_ptr<Workload>> cache;
  auto& w = cache[which];
  if (w) return *w;
  w = std::make_unique<Workload>();
  if (which == "san-miguel") {
    const char* env = std::getenv("GLOAM_SHARED_DIR");
    const std::filesystem::path p = std::filesystem::path(env ? env : GLOAM_SHARED_DEFAULT) / "scenes/san-miguel/san-miguel.glb";
    w->scene = LoadScene(p.string());
  } else {
    w->scene = MakeBuiltinRoom();
  }
  Camera cam = w->scene.cameras[0];
  for (const Camera& c : w->scene.cameras)
    if (c.name == "sanmiguel (Camera09)") cam = c;
  w->frame = FrameContext::Make(cam, 320, 180);
  w->embree = std::make_unique<EmbreeScene>(w->scene);
  // Surface points from primary rays, 16 cosine-ish directions each (a simple LCG: the batch
  // only has to look like AO rays, not match the reference's samples).
  const dmat4 worldFromClip = glm::inverse(w->frame.clipFromWorld);
  uint32_t state = 12345;
  auto rnd = [&] {
    state = state * 1664525u + 1013904223u;
    return double(state >> 8) / 16777216.0;
  };
  for (int y = 0; y < 180; y += 2)
    for (int x = 0; x < 320; x += 2) {
      const double nx = (x + 0.5) / 320 * 2 - 1, ny = 1 - (y + 0.5) / 180 * 2;
      const glm::dvec4 a = worldFromClip * glm::dvec4(nx, ny, 1, 1), b = worldFromClip * glm::dvec4(nx, ny, 0.5, 1);
      const dvec3 o = dvec3(a) / a.w, f = dvec3(b) / b.w;
      const EmbreeScene::Hit h = w->embree->Intersect(vec3(o), vec3(glm::normalize(f - o)), 0, 1e30f);
      if (!h.hit) continue;
      const vec3 n = h.shadingNormal;
      const vec3 t = glm::normalize(std::abs(n.x) > 0.5f ? glm::cross(n, vec3(0, 1, 0)) : glm::cross(n, vec3(1, 0, 0)));
      const vec3 bt = glm::cross(n, t);
      for (int s = 0; s < 16; ++s) {
        const double u1 = rnd(), u2 = rnd(), r = std::sqrt(u1), phi = 6.283185307179586 * u2;
        const vec3 d = glm::normalize(t * float(r * std::cos(phi)) + bt * float(r * std::sin(phi)) + n * float(std::sqrt(1 - u1)));
        RTCRayHit rh{};
        const vec3 org = h.position + n * 1e-3f;
        rh.ray.org_x = org.x, rh.ray.org_y = org.y, rh.ray.org_z = org.z;
        rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
        rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.mask = ~0u;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        w->rays.push_back(rh);
      }
    }
  w->packets.resize(w->rays.size() / 16);
  for (size_t i = 0; i < w->rays.size(); ++i) {
    const RTCRay& r = w->rays[i].ray;
    RTCRayHit16& p = w->packets[i / 16];
    const size_t k = i % 16;
    p.ray.org_x[k] = r.org_x, p.ray.org_y[k] = r.org_y, p.ray.org_z[k] = r.org_z;
    p.ray.dir_x[k] = r.dir_x, p.ray.dir_y[k] = r.dir_y, p.ray.dir_z[k] = r.dir_z;
    p.ray.tnear[k] = r.tnear, p.ray.tfar[k] = r.tfar, p.ray.time[k] = 0;
    p.ray.mask[k] = r.mask, p.ray.id[k] = 0, p.ray.flags[k] = 0;
    p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  return *w;
}

void ReferenceAo(benchmark::State& state, const std::string& which) {
  Workload& w = Get(which);
  tbb::task_arena arena(2);
  ReferenceImage img;
  uint64_t rays = 0;
  for (auto _ : state) {
    arena.execute([&] { RenderAoReference(*w.embree, w.frame, AoDefinition{}, 16, &img); });
    uint64_t covered = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) covered += img.coverage.at(x, y);
    rays = uint64_t(img.width) * img.height + covered * 16;
  }
  state.counters["Mrays/s"] = benchmark::Counter(double(rays) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

void EmbreeRawAoRays(benchmark::State& state, const std::string& which) {
  Workload& w = Get(which);
  RTCScene scene = static_cast<RTCScene>(w.embree->NativeScene());
  tbb::task_arena arena(2);
  std::vector<RTCRayHit> work = w.rays;
  for (auto _ : state) {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, work.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        for (size_t i = r.begin(); i < r.end(); ++i) {
          RTCRayHit rh = w.rays[i];
          rtcIntersect1(scene, &ctx, &rh);
          work[i].hit.geomID = rh.hit.geomID;
        }
      });
    });
  }
  state.counters["Mrays/s"] = benchmark::Counter(double(w.rays.size()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

void EmbreeRawAoPackets(benchmark::State& state, const std::string& which) {
  Workload& w = Get(which);
  RTCScene scene = static_cast<RTCScene>(w.embree->NativeScene());
  tbb::task_arena arena(2);
  std::vector<RTCRayHit16> work = w.packets;
  alignas(64) int valid[16];
  for (int& v : valid) v = -1;
  for (auto _ : state) {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, work.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        for (size_t i = r.begin(); i < r.end(); ++i) {
          RTCRayHit16 rh = w.packets[i];
          rtcIntersect16(valid, scene, &ctx, &rh);
          std::copy(rh.hit.geomID, rh.hit.geomID + 16, work[i].hit.geomID);
        }
      });
    });
  }
  state.counters["Mrays/s"] = benchmark::Counter(double(w.rays.size()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

void Register() {
  std::vector<std::string> scenes = {"room"};
  const char* env = std::getenv("GLOAM_SHARED_DIR");
  if (std::filesystem::exists(std::filesystem::path(env ? env : GLOAM_SHARED_DEFAULT) / "scenes/san-miguel/san-miguel.glb"))
    scenes.push_back("san-miguel");
  for (const std::string& s : scenes) {
    benchmark::RegisterBenchmark(("ReferenceAo/" + s + "/320x180/16spp/threads:2").c_str(),
                                 [s](benchmark::State& st) { ReferenceAo(st, s); })
        ->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark(("EmbreeRawAoRays/" + s + "/threads:2").c_str(),
                                 [s](benchmark::State& st) { EmbreeRawAoRays(st, s); })
        ->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark(("EmbreeRawAoPackets/" + s + "/threads:2").c_str(),
                                 [s](benchmark::State& st) { EmbreeRawAoPackets(st, s); })
        ->Unit(benchmark::kMillisecond)->UseRealTime();
  }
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
