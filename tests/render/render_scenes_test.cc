// Whole-frame render tests on the real scenes of ../shared (each test skips when its file is
// absent): golden checksums, physical sanity, the SIMD rasterizer against the scalar reference
// (small scenes only), and thread-count determinism on San Miguel (6.9 M instanced triangles).
//
// GOLDEN TEST. kGolden holds checksums of the current output of the Rasterizer for each scene
// (exact counts, a hash of the id planes, float sums). Its purpose is to detect ANY change of the
// output on real scenes: a failure says the output changed, not that it is wrong. When a change is
// intended, check it by other means (images, the reference and sanity tests below), then
// regenerate the table:
//   GLOAM_PRINT_CHECKSUMS=1 build/release/tests/render/render_tests --gtest_filter='*Golden*'
// prints one paste-ready kGolden line per scene on stdout; paste them over the table.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>

#include "raster/raster.h"
#include "scene/load.h"
#include "tests/raster/raster_util.h"
#include "tests/test_support.h"

namespace gloam {
namespace {
using test::CoveredPixels;
using test::DiffGBuffers;

// One scene file rendered from one camera at one size.
struct SceneCase {
  const char* testName;  // GoogleTest parameter name
  const char* file;      // below SharedDir()/scenes
  const char* camera;    // the first camera of the cameras.json beside the file (checked)
  int width, height;
  // Plausible covered fraction for this framing, derived from the geometry (see kCases), not from
  // the golden numbers.
  double minCovered, maxCovered;
};

// GoogleTest prints the parameter of a test (in failures and in ctest's test names): the name and
// the size, not the bytes.
void PrintTo(const SceneCase& c, std::ostream* os) { *os << c.testName << " " << c.width << "x" << c.height; }

// Every scene is rendered from the first camera of its cameras.json (for San Miguel: Camera09,
// the one of the performance notes). The glbs also hold these cameras as camera nodes, but named
// "camera:<name>" and with a smaller zNear (0.001 or 0.01 instead of 0.05), so picking by name
// gives the OBJ and the glb of one model the same camera, the one gloam_bench_frame --camera NAME
// picks.
const SceneCase kCases[] = {
    // The box's front opening (2.02 x 1.99 units, 2.9 units in front of the camera) spans about
    // 0.97 x 0.96 of the 39.3 degree square view: about 0.93 of the frame is box.
    {"CornellObj", "cornell-box/CornellBox-Original.obj", "cornell-classic", 512, 512, 0.88, 0.97},
    {"CornellGlb", "cornell-box/cornell-box.glb", "cornell-classic", 512, 512, 0.88, 0.97},
    // The bunny's 0.156 x 0.15 m silhouette at 0.34 m in a 30 degree 16:9 view: its bounding box
    // is about 0.4 of the frame, the bunny itself well over half of its box.
    {"BunnyObj", "bunny/stanford-bunny.obj", "bunny-front", 640, 360, 0.18, 0.40},
    {"BunnyGlb", "bunny/stanford-bunny.glb", "bunny-front", 640, 360, 0.18, 0.40},
    // At eye height inside the walled courtyard, under the galleries: the ground, walls, arcades
    // and furniture fill nearly all of the view.
    {"SanMiguel", "san-miguel/san-miguel.glb", "sanmiguel (Camera09)", 1280, 720, 0.90, 1.0},
    {"SanMiguelTextured", "san-miguel/san-miguel-textured.glb", "sanmiguel (Camera09)", 1280, 720, 0.90, 1.0},
};

struct Golden {
  const char* testName;
  uint64_t fragmentsPassed, covered, trianglesSetUp, instancesDrawn, idHash;
  double sumDepth, sumNormalZ, sumAlbedoR;
};

// Paste GLOAM_PRINT_CHECKSUMS=1 output here (see the top of the file).
const Golden kGolden[] = {
    {"CornellObj", 290733, 243047, 26, 8, 0xd839828ff001e410ull, 3209.6188718331978, 92074.115665867619, 149418.62364256382},
    {"CornellGlb", 290733, 243047, 26, 8, 0xd839828ff001e410ull, 3209.6188718331978, 92098.803169386461, 149418.62364256382},
    {"BunnyObj", 64917, 64460, 29579, 1, 0xca02d156e8d22f8cull, 10631.368654280901, 48756.230018522008, 64460},
    {"BunnyGlb", 64917, 64460, 29579, 1, 0xca02d156e8d22f8cull, 10631.368654280901, 48756.23011458703, 51568.00076842308},
    {"SanMiguel", 2306398, 918111, 512223, 7614, 0x0091232de1098e22ull, 42974.795682643889, 127219.17264829621, 353673.23325407505},
    {"SanMiguelTextured", 2306277, 918111, 512223, 7614, 0x3ff4a08f4ee0c1c6ull, 42974.747284679092, 127251.08261820074, 499649.89058135077},
};

std::string ScenePath(const char* file) {
  const std::string shared = test::SharedDir();
  return shared.empty() ? std::string() : shared + "/scenes/" + file;
}

// Scenes are loaded once per process: San Miguel takes seconds to load and several tests use it.
const Scene& LoadCached(const std::string& path) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  std::unique_ptr<Scene>& s = cache[path];
  if (!s) s = std::make_unique<Scene>(LoadScene(path));
  return *s;
}

// Skips the calling test when ../shared or the file is absent.
#define GLOAM_LOAD_OR_SKIP(scene, c)                                                         \
  const std::string scenePath_ = ScenePath((c).file);                                        \
  if (scenePath_.empty() || !std::filesystem::is_regular_file(scenePath_))                   \
    GTEST_SKIP() << "../shared not found: " << (scenePath_.empty() ? "../shared" : scenePath_); \
  const Scene& scene = LoadCached(scenePath_)

// The camera the case names, after checking that it is the first camera of the cameras.json
// beside the scene file; the first camera of the scene with that name (as gloam_bench_frame
// --camera picks it). Fails the test and returns null when either check fails.
const Camera* CameraFor(const Scene& scene, const std::string& scenePath, const SceneCase& c) {
  Scene json;
  LoadCamerasJson((std::filesystem::path(scenePath).parent_path() / "cameras.json").string(), json);
  if (json.cameras.empty() || json.cameras[0].name != c.camera) {
    ADD_FAILURE() << "the first camera of cameras.json is not \"" << c.camera << "\"";
    return nullptr;
  }
  for (const Camera& k : scene.cameras)
    if (k.name == c.camera) return &k;
  ADD_FAILURE() << "no camera \"" << c.camera << "\" in " << scene.name;
  return nullptr;
}

// 64-bit FNV-1a.
struct Fnv1a {
  uint64_t h = 14695981039346656037ull;
  void Add(uint32_t v) {
    for (int i = 0; i < 4; ++i) {
      h ^= (v >> (8 * i)) & 0xFFu;
      h *= 1099511628211ull;
    }
  }
};

struct Checksums {
  uint64_t fragmentsPassed = 0, covered = 0, trianglesSetUp = 0, instancesDrawn = 0, idHash = 0;
  double sumDepth = 0, sumNormalZ = 0, sumAlbedoR = 0;
};

// Counts from the stats; the id hash over the visible pixels only (never the padding), row-major,
// per pixel primitiveId then instanceId, each little-endian; the float sums over covered pixels,
// summed per row in double and the rows added in order (a fixed order, so the sums are
// reproducible bit for bit).
Checksums ComputeChecksums(const GBuffer& g, const RasterStats& stats) {
  Checksums c;
  c.fragmentsPassed = stats.fragmentsPassed;
  c.trianglesSetUp = stats.trianglesSetUp;
  c.instancesDrawn = stats.instancesDrawn;
  c.covered = CoveredPixels(g);
  Fnv1a hash;
  for (int y = 0; y < g.height; ++y) {
    double depth = 0, nz = 0, r = 0;
    for (int x = 0; x < g.width; ++x) {
      hash.Add(g.primitiveId.at(x, y));
      hash.Add(g.instanceId.at(x, y));
      if (!g.coverage.at(x, y)) continue;
      depth += g.depth.at(x, y);
      nz += g.normalZ.at(x, y);
      r += g.albedoR.at(x, y);
    }
    c.sumDepth += depth;
    c.sumNormalZ += nz;
    c.sumAlbedoR += r;
  }
  c.idHash = hash.h;
  return c;
}

struct RenderedFrame {
  GBuffer gbuffer;
  RasterStats stats;
};

// One render per case per process, shared by the golden and the sanity tests. Uses the default
// task arena (all cores); the bits do not depend on it (checked below on San Miguel).
const RenderedFrame& RenderCached(const SceneCase& c, const Scene& scene, const Camera& camera) {
  static std::map<std::string, std::unique_ptr<RenderedFrame>> cache;
  std::unique_ptr<RenderedFrame>& f = cache[c.testName];
  if (!f) {
    f = std::make_unique<RenderedFrame>();
    Rasterizer r;
    r.Render(scene, FrameContext::Make(camera, c.width, c.height), {}, f->gbuffer, &f->stats);
  }
  return *f;
}

const Golden* GoldenFor(const char* testName) {
  for (const Golden& g : kGolden)
    if (std::string(g.testName) == testName) return &g;
  return nullptr;
}

class RenderScene : public testing::TestWithParam<SceneCase> {};

TEST_P(RenderScene, GoldenChecksums) {
  const SceneCase& c = GetParam();
  GLOAM_LOAD_OR_SKIP(scene, c);
  const Camera* camera = CameraFor(scene, scenePath_, c);
  ASSERT_NE(camera, nullptr);
  const RenderedFrame& f = RenderCached(c, scene, *camera);
  const Checksums now = ComputeChecksums(f.gbuffer, f.stats);
  if (std::getenv("GLOAM_PRINT_CHECKSUMS")) {
    std::printf("    {\"%s\", %llu, %llu, %llu, %llu, 0x%016llxull, %.17g, %.17g, %.17g},\n", c.testName,
                (unsigned long long)now.fragmentsPassed, (unsigned long long)now.covered,
                (unsigned long long)now.trianglesSetUp, (unsigned long long)now.instancesDrawn,
                (unsigned long long)now.idHash, now.sumDepth, now.sumNormalZ, now.sumAlbedoR);
    std::fflush(stdout);
  }
  const Golden* g = GoldenFor(c.testName);
  ASSERT_NE(g, nullptr) << "no kGolden entry for " << c.testName << "; run with GLOAM_PRINT_CHECKSUMS=1";
  EXPECT_EQ(now.fragmentsPassed, g->fragmentsPassed);
  EXPECT_EQ(now.covered, g->covered);
  EXPECT_EQ(now.trianglesSetUp, g->trianglesSetUp);
  EXPECT_EQ(now.instancesDrawn, g->instancesDrawn);
  EXPECT_EQ(now.idHash, g->idHash) << "primitiveId/instanceId planes changed";
  // The output is deterministic and the sums are taken in a fixed order, so they reproduce
  // exactly; the constants are printed with 17 significant digits (a lossless round trip). The
  // tolerance, 1e-12 relative (of max(1, |sum|)), only leaves room for that decimal round trip:
  // it is far below what a visible change does to a sum over 10^5..10^6 pixels.
  auto tol = [](double expected) { return 1e-12 * std::max(1.0, std::abs(expected)); };
  EXPECT_NEAR(now.sumDepth, g->sumDepth, tol(g->sumDepth));
  EXPECT_NEAR(now.sumNormalZ, g->sumNormalZ, tol(g->sumNormalZ));
  EXPECT_NEAR(now.sumAlbedoR, g->sumAlbedoR, tol(g->sumAlbedoR));
}

// Properties every correct frame has, whatever the golden numbers say.
TEST_P(RenderScene, PhysicallyPlausible) {
  const SceneCase& c = GetParam();
  GLOAM_LOAD_OR_SKIP(scene, c);
  const Camera* camera = CameraFor(scene, scenePath_, c);
  ASSERT_NE(camera, nullptr);
  const RenderedFrame& f = RenderCached(c, scene, *camera);
  const GBuffer& g = f.gbuffer;
  ASSERT_EQ(g.width, c.width);
  ASSERT_EQ(g.height, c.height);

  const uint64_t covered = CoveredPixels(g);
  const double fraction = double(covered) / (double(c.width) * c.height);
  EXPECT_GE(fraction, c.minCovered);
  EXPECT_LE(fraction, c.maxCovered);

  // Work counts agree with each other and with the scene.
  EXPECT_EQ(f.stats.instancesDrawn + f.stats.instancesCulled, scene.instances.size());
  EXPECT_GT(f.stats.instancesDrawn, 0u);
  EXPECT_LE(f.stats.trianglesIn, scene.InstancedTriangleCount());
  EXPECT_GE(f.stats.fragmentsPassed, covered);  // every covered pixel was written at least once

  // Per pixel: the G-buffer conventions of core/gbuffer.h. Count violations, report the first.
  uint64_t bad = 0;
  std::string first;
  auto fail = [&](int x, int y, const std::string& what) {
    if (bad++ == 0) {
      std::ostringstream o;
      o << "(" << x << ", " << y << "): " << what;
      first = o.str();
    }
  };
  auto unit = [](float v) { return v >= 0.0f && v <= 1.0f; };  // false for NaN too
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const float depth = g.depth.at(x, y);
      const uint32_t inst = g.instanceId.at(x, y), mat = g.materialId.at(x, y), prim = g.primitiveId.at(x, y);
      if (!g.coverage.at(x, y)) {
        if (depth != 0.0f || inst != kNoId || mat != kNoId || prim != kNoId) fail(x, y, "uncovered pixel not cleared");
        continue;
      }
      if (!(depth > 0.0f && depth <= 1.0f)) fail(x, y, "depth " + std::to_string(depth) + " outside (0, 1]");
      const double nx = g.normalX.at(x, y), ny = g.normalY.at(x, y), nz = g.normalZ.at(x, y);
      const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
      if (!(std::abs(len - 1.0) <= 1e-5)) fail(x, y, "|normal| = " + std::to_string(len));
      if (!unit(g.albedoR.at(x, y)) || !unit(g.albedoG.at(x, y)) || !unit(g.albedoB.at(x, y)))
        fail(x, y, "albedo outside [0, 1]");
      if (!unit(g.roughness.at(x, y)) || !unit(g.metalness.at(x, y))) fail(x, y, "roughness/metalness outside [0, 1]");
      if (inst >= scene.instances.size()) {
        fail(x, y, "instanceId " + std::to_string(inst) + " out of range");
        continue;
      }
      const Mesh& mesh = scene.meshes[scene.instances[inst].mesh];
      if (mat >= scene.materials.size()) fail(x, y, "materialId " + std::to_string(mat) + " out of range");
      else if (mat != mesh.material) fail(x, y, "materialId is not the instance's mesh's material");
      if (prim >= mesh.triangleCount()) fail(x, y, "primitiveId " + std::to_string(prim) + " out of range");
    }
  EXPECT_EQ(bad, 0u) << "first: " << first;
}

INSTANTIATE_TEST_SUITE_P(Real, RenderScene, testing::ValuesIn(kCases),
                         [](const testing::TestParamInfo<SceneCase>& i) { return std::string(i.param.testName); });

// The small scenes: the binned SIMD rasterizer equals the scalar reference bit for bit. (The
// reference walks every pixel of every triangle's bounding box: far too slow for San Miguel.)
class SmallSceneMatchesReference : public testing::TestWithParam<SceneCase> {};

TEST_P(SmallSceneMatchesReference, BitForBit) {
  const SceneCase& c = GetParam();
  GLOAM_LOAD_OR_SKIP(scene, c);
  const Camera* camera = CameraFor(scene, scenePath_, c);
  ASSERT_NE(camera, nullptr);
  const FrameContext frame = FrameContext::Make(*camera, c.width, c.height);
  GBuffer ref, gb;
  RasterStats refStats, stats;
  RasterizeReference(scene, frame, {}, ref, &refStats);
  ASSERT_GT(CoveredPixels(ref), uint64_t(c.width) * c.height / 10);  // the comparison is not vacuous
  Rasterizer r;
  r.Render(scene, frame, {}, gb, &stats);
  EXPECT_EQ(DiffGBuffers(gb, ref), "");
  EXPECT_EQ(stats.fragmentsPassed, refStats.fragmentsPassed);
  EXPECT_EQ(stats.trianglesSetUp, refStats.trianglesSetUp);
  EXPECT_EQ(stats.instancesDrawn, refStats.instancesDrawn);
}

const SceneCase kSmallCases[] = {
    {"CornellObj", "cornell-box/CornellBox-Original.obj", "cornell-classic", 320, 240, 0, 1},
    {"CornellGlb", "cornell-box/cornell-box.glb", "cornell-classic", 320, 240, 0, 1},
    {"BunnyObj", "bunny/stanford-bunny.obj", "bunny-front", 320, 240, 0, 1},
    {"BunnyGlb", "bunny/stanford-bunny.glb", "bunny-front", 320, 240, 0, 1},
};
INSTANTIATE_TEST_SUITE_P(Real, SmallSceneMatchesReference, testing::ValuesIn(kSmallCases),
                         [](const testing::TestParamInfo<SceneCase>& i) { return std::string(i.param.testName); });

// San Miguel: one thread and two threads give the same bits and the same counts (the chunking
// and the per-tile chunk order do not depend on the thread count; raster.h).
class BigSceneDeterminism : public testing::TestWithParam<SceneCase> {};

TEST_P(BigSceneDeterminism, OneAndTwoThreadsGiveSameBits) {
  const SceneCase& c = GetParam();
  GLOAM_LOAD_OR_SKIP(scene, c);
  const Camera* camera = CameraFor(scene, scenePath_, c);
  ASSERT_NE(camera, nullptr);
  const FrameContext frame = FrameContext::Make(*camera, c.width, c.height);
  GBuffer one, two;
  RasterStats s1, s2;
  Rasterizer r1, r2;
  tbb::task_arena(1).execute([&] { r1.Render(scene, frame, {}, one, &s1); });
  tbb::task_arena(2).execute([&] { r2.Render(scene, frame, {}, two, &s2); });
  ASSERT_GT(CoveredPixels(one), 0u);
  EXPECT_EQ(DiffGBuffers(one, two), "");
  EXPECT_EQ(s1.fragmentsPassed, s2.fragmentsPassed);
  EXPECT_EQ(s1.trianglesSetUp, s2.trianglesSetUp);
  EXPECT_EQ(s1.binEntries, s2.binEntries);
  EXPECT_EQ(s1.trianglesClipped, s2.trianglesClipped);
  EXPECT_EQ(s1.instancesDrawn, s2.instancesDrawn);
}

const SceneCase kBigCases[] = {
    {"SanMiguel", "san-miguel/san-miguel.glb", "sanmiguel (Camera09)", 1280, 720, 0, 1},
    {"SanMiguelTextured", "san-miguel/san-miguel-textured.glb", "sanmiguel (Camera09)", 1280, 720, 0, 1},
};
INSTANTIATE_TEST_SUITE_P(Real, BigSceneDeterminism, testing::ValuesIn(kBigCases),
                         [](const testing::TestParamInfo<SceneCase>& i) { return std::string(i.param.testName); });

// The glbs of the Cornell box and the bunny are conversions of the OBJs with the triangles in the
// same order and the same winding (../shared/scenes/*/README.md); only normals (loader-generated
// for the OBJs) and base colours may differ. Same camera, so the same pixels are covered by the
// same triangles at the same depth, bit for bit: a check of both loaders' geometry paths.
TEST(RenderScenes, ObjAndGlbOfOneModelCoverTheSamePixels) {
  const std::pair<int, int> pairs[] = {{0, 1}, {2, 3}};  // indices into kCases
  for (auto [o, b] : pairs) {
    const SceneCase& co = kCases[o];
    const SceneCase& cb = kCases[b];
    const std::string po = ScenePath(co.file), pb = ScenePath(cb.file);
    if (po.empty() || !std::filesystem::is_regular_file(po) || !std::filesystem::is_regular_file(pb))
      GTEST_SKIP() << "../shared not found: " << (po.empty() ? "../shared" : po);
    const Scene& so = LoadCached(po);
    const Scene& sb = LoadCached(pb);
    const Camera* camo = CameraFor(so, po, co);
    const Camera* camb = CameraFor(sb, pb, cb);
    ASSERT_TRUE(camo && camb);
    const GBuffer& go = RenderCached(co, so, *camo).gbuffer;
    const GBuffer& gb = RenderCached(cb, sb, *camb).gbuffer;
    uint64_t differ = 0;
    for (int y = 0; y < go.height; ++y)
      for (int x = 0; x < go.width; ++x)
        differ += go.coverage.at(x, y) != gb.coverage.at(x, y) || go.depth.at(x, y) != gb.depth.at(x, y) ||
                  go.primitiveId.at(x, y) != gb.primitiveId.at(x, y);
    EXPECT_EQ(differ, 0u) << co.testName << " vs " << cb.testName;
    EXPECT_GT(CoveredPixels(go), 0u);
  }
}

}  // namespace
}  // namespace gloam
