// GI lookup benchmarks (Google Benchmark), performance.md §4.
//
// Data: the built-in room's 8 cells built from its triangles with a smooth synthetic payload
// (every component, K_tod = 2), relit; or, when GLOAM_GI_DIR names a directory of baked cell files
// (gi_atlas.h names), every cell within 1 km of the room's overview camera.
// (a) ns per sample per thread of the SIMD sampler and the scalar reference, with and without
//     normals, on a coherent point set (a random walk with 5 cm steps: consecutive points close
//     together) and a random one (uniform in the data's bounds), 65,536 points each.
// (b) Peers, when OpenVDB and NanoVDB are installed: the tree's relit L00 RGB (the no-normal
//     sample's first three values) resampled on the L2 lattice (0.5 m) over the data's bounds
//     into an OpenVDB Vec3SGrid and a NanoVDB grid made from it, every voxel active; sampled
//     trilinearly at the same points (index position p / 0.5 - 0.5: voxel centres are L2 data
//     point centres) with tools::BoxSampler and createSampler<1>. The peer point sets keep only
//     points whose tree lookup is L2 with all 8 corners present: there the tree interpolates
//     exactly the values the grid holds, so the three means must agree (to 1e-4; checked, the
//     benchmark fails otherwise). Bytes per data point for each structure are counters.
// (c) RenderGi at 1280x720 on the room's overview camera, 2 threads.
// (d) With GLOAM_GI_DIR: streaming in the resident set from scratch, 2 threads: a new GiAtlas
//     on the directory, Update (list, read and validate every file within 1 km, lay out the
//     tables, bricks and fills) and the first Relight.
// Another scene: GLOAM_GI_SCENE (a scene spec for MakeOrLoadScene, e.g. the San Miguel .glb)
// replaces the room for the point sets' bounds, the cells' centre and the G-buffer, seen from
// the camera named GLOAM_GI_CAMERA (default: its first). Bake that scene's cells first
// (gloam bake) and point GLOAM_GI_DIR at them.
// Run: build/release/perf/gloam_gi_bench --benchmark_min_time=0.5
#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "lighting/gi_atlas.h"
#include "lighting/gi_pass.h"
#include "raster/raster.h"
#include "scene/builtin.h"
#include "tests/lighting/gi_world_util.h"

#ifdef GLOAM_HAVE_VDB
#include <nanovdb/util/OpenToNanoVDB.h>
#include <nanovdb/util/SampleFromVoxels.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#endif

namespace gloam {
namespace {

constexpr size_t kPoints = 65536;

struct Points {
  std::vector<float> px, py, pz, nx, ny, nz;
  size_t size() const { return px.size(); }
  void Add(vec3 p, vec3 n) {
    px.push_back(p.x), py.push_back(p.y), pz.push_back(p.z);
    nx.push_back(n.x), ny.push_back(n.y), nz.push_back(n.z);
  }
};

uint32_t Hash(uint32_t a) {
  a ^= a >> 16;
  a *= 0x7feb352dU;
  a ^= a >> 15;
  a *= 0x846ca68bU;
  return a ^ (a >> 16);
}
float Unit(uint32_t k) { return float(Hash(k) % 65536u) / 65536.0f; }
vec3 UnitNormal(uint32_t k) {
  return glm::normalize(vec3(Unit(3 * k) - 0.5f, Unit(3 * k + 1) - 0.5f + 0.01f, Unit(3 * k + 2) - 0.5f));
}

struct Data {
  Scene room;
  Bounds3 bounds;
  std::unique_ptr<GiAtlas> atlas;
  size_t dataPoints = 0, payloadBytes = 0;
  Points coherent, random, coherentL2, randomL2;
  FrameContext frame;
  GBuffer gb;
  GiLighting lighting;
#ifdef GLOAM_HAVE_VDB
  openvdb::Vec3SGrid::Ptr vdb;
  nanovdb::GridHandle<nanovdb::HostBuffer> nano;
  double vdbBytes = 0, nanoBytes = 0, voxels = 0;
#endif
};

// Whether the scalar lookup of p is at L2 with every corner present.
bool PlainL2(const GiAtlas& a, vec3 p) {
  GiSampleDebug d;
  const GiIrradiance e = SampleIrradiance(a, a, p, nullptr, &d);
  if (e.level != 2) return false;
  for (bool b : d.present)
    if (!b) return false;
  return true;
}

const Data& Get() {
  static std::unique_ptr<Data> data;
  if (data) return *data;
  data = std::make_unique<Data>();
  Data& d = *data;
  const char* sceneSpec = std::getenv("GLOAM_GI_SCENE");
  d.room = sceneSpec ? MakeOrLoadScene(sceneSpec, 1280, 720) : MakeBuiltinRoom();
  Camera camera = d.room.cameras.empty() ? Camera() : d.room.cameras[0];
  if (const char* name = std::getenv("GLOAM_GI_CAMERA"))
    for (const Camera& c : d.room.cameras)
      if (c.name == name) camera = c;
  const std::vector<vec3> soup = test::SceneSoup(d.room, &d.bounds);
  GiLighting lighting;
  lighting.time = 7.0f;
  lighting.sunIlluminance = vec3(3.0f, 2.7f, 2.4f);
  ProjectSkyToSh(vec3(0.3f, 0.5f, 1.0f), vec3(0.8f, 0.8f, 0.9f), vec3(0.2f, 0.15f, 0.1f), lighting.skySh);
  if (const char* dir = std::getenv("GLOAM_GI_DIR")) {
    d.atlas = std::make_unique<GiAtlas>(dir);
    d.atlas->Update(vec3(camera.worldFromView[3]), 1000.0f);
  } else {
    d.atlas = std::make_unique<GiAtlas>();
    auto smooth = [](int plane, vec3 c) {
      return 0.4f + 0.25f * std::sin(0.9f * c.x + 0.37f * float(plane)) * std::cos(0.6f * c.z - 0.2f * c.y) +
             0.03f * float(plane % 5);
    };
    for (CellBuffer& b : test::BuildWorldCells(soup, d.bounds, kGiAllComponents, 2, smooth))
      d.atlas->AddCell(std::move(b));
  }
  d.atlas->Relight(lighting);
  d.lighting = lighting;
  for (ivec3 k : d.atlas->ResidentKeys()) {
    d.dataPoints += d.atlas->CellAt(k)->numData();
    d.payloadBytes += d.atlas->CellAt(k)->header().totalBytes;
  }
  // Point sets inside the room's bounds.
  const vec3 lo = d.bounds.lo + 0.05f, hi = d.bounds.hi - 0.05f;
  vec3 p = (lo + hi) * 0.5f;
  for (uint32_t k = 0; d.coherent.size() < kPoints; ++k) {
    p = glm::clamp(p + 0.05f * UnitNormal(k + 77777u), lo, hi);
    d.coherent.Add(p, UnitNormal(k));
  }
  for (uint32_t k = 0; d.random.size() < kPoints; ++k) {
    const vec3 q = lo + (hi - lo) * vec3(Unit(5 * k + 1000000u), Unit(5 * k + 1000001u), Unit(5 * k + 1000002u));
    d.random.Add(q, UnitNormal(k));
  }
  for (const auto& [from, to] : {std::pair{&d.coherent, &d.coherentL2}, std::pair{&d.random, &d.randomL2}})
    for (size_t i = 0; i < from->size(); ++i) {
      const vec3 q(from->px[i], from->py[i], from->pz[i]);
      if (PlainL2(*d.atlas, q)) to->Add(q, vec3(from->nx[i], from->ny[i], from->nz[i]));
    }
  d.frame = FrameContext::Make(camera, 1280, 720);
  Rasterizer().Render(d.room, d.frame, {}, d.gb);
#ifdef GLOAM_HAVE_VDB
  openvdb::initialize();
  d.vdb = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
  auto acc = d.vdb->getAccessor();
  const ivec3 i0(glm::floor(d.bounds.lo / 0.5f)), i1(glm::floor(d.bounds.hi / 0.5f));
  for (int z = i0.z - 1; z <= i1.z + 1; ++z)
    for (int y = i0.y - 1; y <= i1.y + 1; ++y)
      for (int x = i0.x - 1; x <= i1.x + 1; ++x) {
        const GiIrradiance e = SampleIrradiance(*d.atlas, *d.atlas, (vec3(x, y, z) + 0.5f) * 0.5f, nullptr);
        acc.setValue(openvdb::Coord(x, y, z), openvdb::Vec3s(e.sh[0], e.sh[1], e.sh[2]));
      }
  d.voxels = double(d.vdb->activeVoxelCount());
  d.vdbBytes = double(d.vdb->memUsage());
  d.nano = nanovdb::openToNanoVDB(*d.vdb);
  d.nanoBytes = double(d.nano.size());
#endif
  std::printf("[ gi data ] %zu cells, %zu data points, %zu coherent / %zu random points plain-L2 (of %zu)\n",
              d.atlas->residentCount(), d.dataPoints, d.coherentL2.size(), d.randomL2.size(), kPoints);
  const GiAtlas::BrickStats bs = d.atlas->brickStats();
  std::printf("[ gi bricks ] %zu bricks, %zu brick points, %zu fills, %.1f bytes per data point (atlas total %.1f)\n",
              bs.bricks, bs.points, bs.fills, double(bs.bytes) / double(d.dataPoints),
              double(d.atlas->bytes()) / double(d.dataPoints));
  return d;
}

const Points& Set(const Data& d, bool coherent, bool peers) {
  return peers ? (coherent ? d.coherentL2 : d.randomL2) : (coherent ? d.coherent : d.random);
}

void Finish(benchmark::State& state, size_t n, double mean) {
  state.counters["ns_per_sample"] = benchmark::Counter(
      double(n) * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["mean"] = mean;
}

// args: coherent, normals, peer point set
void BM_GiSimd(benchmark::State& state) {
  const Data& d = Get();
  const Points& pts = Set(d, state.range(0), state.range(2));
  const size_t n = pts.size();
  std::vector<float> out(12 * n);
  float* planes[12];
  for (int k = 0; k < 12; ++k) planes[k] = out.data() + k * n;
  for (auto _ : state) {
    if (state.range(1))
      SampleIrradianceBatch(d.atlas->flat(), n, pts.px.data(), pts.py.data(), pts.pz.data(), pts.nx.data(),
                            pts.ny.data(), pts.nz.data(), planes[0], planes[1], planes[2]);
    else
      SampleShBatch(d.atlas->flat(), n, pts.px.data(), pts.py.data(), pts.pz.data(), planes);
    benchmark::DoNotOptimize(out.data());
  }
  double mean = 0;
  for (size_t i = 0; i < n; ++i) mean += out[i];
  Finish(state, n, mean / double(n));
  state.counters["bytes_per_point"] = double(d.atlas->bytes()) / double(d.dataPoints);
  state.counters["payload_bytes_per_point"] = double(d.payloadBytes) / double(d.dataPoints);
}

void BM_GiScalar(benchmark::State& state) {
  const Data& d = Get();
  const Points& pts = Set(d, state.range(0), state.range(2));
  const size_t n = pts.size();
  double mean = 0;
  for (auto _ : state) {
    mean = 0;
    for (size_t i = 0; i < n; ++i) {
      const vec3 p(pts.px[i], pts.py[i], pts.pz[i]), nn(pts.nx[i], pts.ny[i], pts.nz[i]);
      const GiIrradiance e = SampleIrradiance(*d.atlas, *d.atlas, p, state.range(1) ? &nn : nullptr);
      mean += state.range(1) ? e.rgb[0] : e.sh[0];
    }
    benchmark::DoNotOptimize(mean);
  }
  Finish(state, n, mean / double(n));
}

#ifdef GLOAM_HAVE_VDB
void BM_OpenVdb(benchmark::State& state) {
  const Data& d = Get();
  const Points& pts = Set(d, state.range(0), true);
  const size_t n = pts.size();
  double mean = 0;
  for (auto _ : state) {
    auto acc = d.vdb->getConstAccessor();
    mean = 0;
    for (size_t i = 0; i < n; ++i) {
      const openvdb::Vec3R ip(pts.px[i] * 2.0 - 0.5, pts.py[i] * 2.0 - 0.5, pts.pz[i] * 2.0 - 0.5);
      mean += openvdb::tools::BoxSampler::sample(acc, ip)[0];
    }
    benchmark::DoNotOptimize(mean);
  }
  Finish(state, n, mean / double(n));
  state.counters["bytes_per_point"] = d.vdbBytes / d.voxels;
}

void BM_NanoVdb(benchmark::State& state) {
  const Data& d = Get();
  const Points& pts = Set(d, state.range(0), true);
  const size_t n = pts.size();
  const auto* grid = d.nano.grid<nanovdb::Vec3f>();
  double mean = 0;
  for (auto _ : state) {
    const auto acc = grid->getAccessor();  // the sampler keeps a reference to it
    auto sampler = nanovdb::createSampler<1>(acc);
    mean = 0;
    for (size_t i = 0; i < n; ++i)
      mean += sampler(nanovdb::Vec3f(pts.px[i] * 2.0f - 0.5f, pts.py[i] * 2.0f - 0.5f, pts.pz[i] * 2.0f - 0.5f))[0];
    benchmark::DoNotOptimize(mean);
  }
  Finish(state, n, mean / double(n));
  state.counters["bytes_per_point"] = d.nanoBytes / d.voxels;
}

// The check of (b): the three means on the plain-L2 point sets.
void BM_PeerMeansAgree(benchmark::State& state) {
  const Data& d = Get();
  for (auto _ : state) {
    for (bool coherent : {true, false}) {
      const Points& pts = Set(d, coherent, true);
      const size_t n = pts.size();
      std::vector<float> sh(12 * n);
      float* planes[12];
      for (int k = 0; k < 12; ++k) planes[k] = sh.data() + k * n;
      SampleShBatch(d.atlas->flat(), n, pts.px.data(), pts.py.data(), pts.pz.data(), planes);
      auto acc = d.vdb->getConstAccessor();
      const auto nacc = d.nano.grid<nanovdb::Vec3f>()->getAccessor();
      auto sampler = nanovdb::createSampler<1>(nacc);
      double tree = 0, vdb = 0, nano = 0;
      for (size_t i = 0; i < n; ++i) {
        tree += sh[i];
        vdb += openvdb::tools::BoxSampler::sample(
            acc, openvdb::Vec3R(pts.px[i] * 2.0 - 0.5, pts.py[i] * 2.0 - 0.5, pts.pz[i] * 2.0 - 0.5))[0];
        nano += sampler(nanovdb::Vec3f(pts.px[i] * 2.0f - 0.5f, pts.py[i] * 2.0f - 0.5f, pts.pz[i] * 2.0f - 0.5f))[0];
      }
      tree /= double(n), vdb /= double(n), nano /= double(n);
      std::printf("[ peer means, %s ] tree %.7f, OpenVDB %.7f, NanoVDB %.7f over %zu points\n",
                  coherent ? "coherent" : "random", tree, vdb, nano, n);
      state.counters[coherent ? "coherent_tree_minus_openvdb" : "random_tree_minus_openvdb"] = tree - vdb;
      state.counters[coherent ? "coherent_tree_minus_nanovdb" : "random_tree_minus_nanovdb"] = tree - nano;
      if (std::abs(tree - vdb) > 1e-4 || std::abs(tree - nano) > 1e-4) state.SkipWithError("means differ by > 1e-4");
    }
  }
}
BENCHMARK(BM_PeerMeansAgree)->Iterations(1);
BENCHMARK(BM_OpenVdb)->ArgNames({"coherent"})->Arg(1)->Arg(0);
BENCHMARK(BM_NanoVdb)->ArgNames({"coherent"})->Arg(1)->Arg(0);
#endif

void BM_RenderGi(benchmark::State& state) {
  const Data& d = Get();
  tbb::task_arena arena(int(state.range(0)));
  Plane<float> out[3];
  GiPassStats st;
  for (auto _ : state) arena.execute([&] { RenderGi(*d.atlas, d.gb, d.frame, out, &st, false); });
  state.counters["covered"] = double(st.covered);
  state.counters["ms"] = benchmark::Counter(1e-3, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// A new atlas on GLOAM_GI_DIR: Update then the first Relight (2 threads).
void BM_GiAtlasLoad(benchmark::State& state) {
  const Data& d = Get();
  const char* dir = std::getenv("GLOAM_GI_DIR");
  if (!dir) return state.SkipWithError("needs GLOAM_GI_DIR (baked cells)");
  const vec3 camera = vec3(d.frame.camera.worldFromView[3]);
  tbb::task_arena arena(2);
  size_t cells = 0;
  for (auto _ : state)
    arena.execute([&] {
      GiAtlas atlas(dir);
      cells = atlas.Update(camera, 1000.0f).loaded.size();
      atlas.Relight(d.lighting);
    });
  state.counters["cells"] = double(cells);
}

// Relighting every resident cell, bricks included (2 threads).
void BM_GiRelight(benchmark::State& state) {
  const Data& d = Get();
  tbb::task_arena arena(2);
  for (auto _ : state) arena.execute([&] { d.atlas->Relight(d.lighting); });
}

// The cells' relit planes alone (what Relight did before the bricks), for the bricks' share.
void BM_GiRelightPlanesOnly(benchmark::State& state) {
  const Data& d = Get();
  const std::vector<ivec3> keys = d.atlas->ResidentKeys();
  std::vector<CellBuffer> out;
  for (ivec3 k : keys) out.emplace_back(size_t(12) * d.atlas->CellAt(k)->planeStride() * sizeof(float));
  tbb::task_arena arena(2);
  for (auto _ : state)
    arena.execute([&] {
      tbb::parallel_for(size_t(0), keys.size(), [&](size_t i) {
        RelightCell(*d.atlas->CellAt(keys[i]), d.lighting, reinterpret_cast<float*>(out[i].data()));
      });
    });
}

void LookupArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"coherent", "normals", "plainL2"});
  for (int peers : {0, 1})
    for (int c : {1, 0})
      for (int n : {1, 0}) b->Args({c, n, peers});
}
BENCHMARK(BM_GiSimd)->Apply(LookupArgs);
BENCHMARK(BM_GiScalar)->Apply(LookupArgs);
BENCHMARK(BM_GiAtlasLoad)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GiRelight)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GiRelightPlanesOnly)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderGi)->ArgNames({"threads"})->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace gloam

BENCHMARK_MAIN();
