// Fill rule and watertightness, on the coverage definition and on the full SIMD rasterizer.
#include <gtest/gtest.h>

#include <vector>

#include "raster/raster.h"
#include "raster/setup.h"
#include "scene/builtin.h"
#include "tests/raster/raster_util.h"

namespace gloam {
namespace {
using namespace raster;
using test::TestRng;

// Per-pixel hit counts of every set-up triangle of the scene (after clipping and culling), by the
// coverage definition. Also checks, per pixel of every bounding box, that the kernel's
// E' = A px + B py + Q form agrees with the definition.
std::vector<int> HitCounts(const Scene& scene, const FrameContext& frame, uint64_t* mismatches, uint64_t* clipped) {
  const Viewport vp = Viewport::Make(frame.width, frame.height);
  std::vector<TexView> tv;
  std::vector<std::vector<uint32_t>> st;
  BuildTexViews(scene, tv, st);
  std::vector<DrawInfo> draws;
  BuildDraws(scene, frame, tv, draws, nullptr);
  std::vector<int> hits(size_t(frame.width) * frame.height, 0);
  *mismatches = 0;
  SetupCounters counters;
  FrameVertices fv;
  TransformAllVertices(draws, vp, fv);
  for (uint32_t d = 0; d < draws.size(); ++d) {
    const Mesh& mesh = *draws[d].mesh;
    const uint32_t o = draws[d].vertexOffset;
    std::vector<TriSetup> tris;
    std::vector<SnappedTriangle> snapped;
    for (uint32_t p = 0; p < mesh.triangleCount(); ++p)
      SetupTriangle(fv, o + mesh.indices[3 * p], o + mesh.indices[3 * p + 1], o + mesh.indices[3 * p + 2], draws[d], d, p,
                    vp, tris, counters, &snapped);
    EXPECT_EQ(snapped.size(), tris.size());
    for (size_t ti = 0; ti < tris.size(); ++ti)
      for (int py = tris[ti].y0; py <= tris[ti].y1; ++py)
        for (int px = tris[ti].x0; px <= tris[ti].x1; ++px) {
          const TriSetup& t = tris[ti];
          const bool def = CoversPixel(snapped[ti], px, py);
          bool fast = true;
          for (int i = 0; i < 3; ++i) fast = fast && int64_t(t.A[i]) * px + int64_t(t.B[i]) * py + t.Q[i] >= 0;
          if (def != fast) ++*mismatches;
          if (def) ++hits[size_t(py) * frame.width + px];
        }
  }
  *clipped = counters.clipped;
  return hits;
}

Scene SingleMeshScene(Mesh mesh, dmat4 worldFromObject) {
  Scene s;
  s.name = "test";
  Material m;
  m.doubleSided = true;
  s.materials.push_back(m);
  mesh.material = 0;
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back(Instance{0, worldFromObject, "mesh"});
  return s;
}

// A triangle fan around a centre vertex: many edges meet at one point.
Mesh MakeFan(int blades) {
  Mesh m;
  auto add = [&](float x, float y) {
    m.px.push_back(x), m.py.push_back(y), m.pz.push_back(0);
    m.nx.push_back(0), m.ny.push_back(0), m.nz.push_back(1);
  };
  add(0, 0);
  for (int i = 0; i < blades; ++i) {
    const double a = 2 * 3.14159265358979 * i / blades;
    add(float(1.5 * std::cos(a)), float(1.5 * std::sin(a)));
  }
  for (int i = 0; i < blades; ++i) {
    m.indices.push_back(0);
    m.indices.push_back(1 + i);
    m.indices.push_back(1 + (i + 1) % blades);
  }
  ComputeBounds(m);
  return m;
}

// Every pixel is covered exactly once by a screen-filling mesh (grid or fan) under random
// sub-pixel placements: no cracks, no double hits, and E' agrees with the definition everywhere.
TEST(Coverage, ScreenFillingMeshesCoverEveryPixelExactlyOnce) {
  TestRng rng(7);
  for (int trial = 0; trial < 12; ++trial) {
    const bool fan = trial % 2 == 1;
    Mesh mesh = fan ? MakeFan(97) : MakeGridMesh(37, 0);
    // Grid spans [-1, 1]^2: scale it to overfill the view, then shift and rotate by random
    // sub-pixel amounts.
    const double angle = rng.Next() * 0.2;
    const dmat4 world = glm::translate(dmat4(1.0), dvec3(rng.Next() * 0.01, rng.Next() * 0.01, 0)) *
                        glm::rotate(dmat4(1.0), angle, dvec3(0, 0, 1)) * glm::scale(dmat4(1.0), dvec3(fan ? 1.2 : 1.6));
    Scene scene = SingleMeshScene(std::move(mesh), world);
    Camera cam;
    cam.projection = Camera::Projection::Matrix;
    dmat4 clip(1.0);
    clip[2][2] = -0.5;
    clip[3][2] = 0.5;
    cam.clipFromWorldGiven = clip;
    const FrameContext frame = FrameContext::Make(cam, 97 + trial, 61 + 3 * trial);
    uint64_t mismatches = 0, clipped = 0;
    const std::vector<int> hits = HitCounts(scene, frame, &mismatches, &clipped);
    EXPECT_EQ(mismatches, 0u) << "trial " << trial;
    for (size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(hits[i], 1) << "trial " << trial << " pixel " << i;
  }
}

// A camera inside a coarse sphere, close to its wall: triangles cross the near plane, have
// vertices behind the camera and far outside the guard band, and must still cover every pixel
// exactly once.
TEST(Coverage, InsideCoarseSphereWithNearPlaneAndGuardBandClipping) {
  TestRng rng(11);
  uint64_t totalClipped = 0;
  for (int trial = 0; trial < 10; ++trial) {
    Scene scene = SingleMeshScene(MakeSphereMesh(1.0f, 10, 6, 0), dmat4(1.0));
    const dvec3 eye(0.85 + 0.05 * rng.Next(), 0.1 * rng.Next(), 0.1 * rng.Next());
    const dvec3 target = eye + dvec3(-1.0, 0.3 * (rng.Next() - 0.5), 0.3 * (rng.Next() - 0.5));
    const Camera cam = Camera::LookAt("in", eye, target, {0, 1, 0}, 100 + 10 * rng.Next(), 0.01);
    const FrameContext frame = FrameContext::Make(cam, 160, 90);
    uint64_t mismatches = 0, clipped = 0;
    const std::vector<int> hits = HitCounts(scene, frame, &mismatches, &clipped);
    totalClipped += clipped;
    EXPECT_EQ(mismatches, 0u);
    for (size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(hits[i], 1) << "trial " << trial << " pixel " << i;
  }
  EXPECT_GT(totalClipped, 10u) << "the test must exercise clipping";
}

// The full SIMD rasterizer leaves no pixel uncovered on the same kind of scene (ties in depth
// are resolved first-wins, so fragmentsPassed counts each pixel once).
TEST(Coverage, SimdRasterizerFillsTheSphereInterior) {
  Scene scene = SingleMeshScene(MakeSphereMesh(1.0f, 16, 9, 0), dmat4(1.0));
  const Camera cam = Camera::LookAt("in", {0.8, 0.05, 0.02}, {-1, 0.1, 0.05}, {0, 1, 0}, 110, 0.01);
  const FrameContext frame = FrameContext::Make(cam, 257, 131);
  Rasterizer r;
  GBuffer gb;
  RasterStats stats;
  r.Render(scene, frame, {}, gb, &stats);
  EXPECT_EQ(test::CoveredPixels(gb), 257u * 131u);
  EXPECT_EQ(stats.fragmentsPassed, 257u * 131u);
  EXPECT_GT(stats.trianglesClipped, 0u);
}

// Exact fill-rule cases on a 8x8 image with hand-placed triangles in pixel coordinates.
TEST(Coverage, TopLeftRuleOnPixelCentres) {
  // Two triangles sharing the diagonal of the square [2, 6] x [2, 6] in pixels: the square's
  // 16 pixel centres are covered once each, pixels on the shared diagonal by one triangle only.
  auto px = [](float x) { return x / 8.0f * 2.0f - 1.0f; };
  auto py = [](float y) { return 1.0f - y / 8.0f * 2.0f; };
  Mesh m;
  const float c[4][2] = {{2, 2}, {6, 2}, {6, 6}, {2, 6}};
  for (auto& v : c) {
    m.px.push_back(px(v[0])), m.py.push_back(py(v[1])), m.pz.push_back(0);
    m.nx.push_back(0), m.ny.push_back(0), m.nz.push_back(1);
  }
  m.indices = {0, 1, 2, 0, 2, 3};
  ComputeBounds(m);
  Scene scene = SingleMeshScene(m, dmat4(1.0));
  Camera cam;
  cam.projection = Camera::Projection::Matrix;
  dmat4 clip(1.0);
  clip[2][2] = -0.5;
  clip[3][2] = 0.5;
  cam.clipFromWorldGiven = clip;
  const FrameContext frame = FrameContext::Make(cam, 8, 8);
  uint64_t mismatches = 0, clipped = 0;
  const std::vector<int> hits = HitCounts(scene, frame, &mismatches, &clipped);
  // Pixel centres x + 0.5 in (2, 6): pixels 2..5; edges at exactly 2.0 and 6.0 are never on a
  // centre, so the square covers pixels 2..5 x 2..5; the diagonal passes through centres
  // (2.5, 2.5) ... (5.5, 5.5) and each goes to exactly one triangle.
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) EXPECT_EQ(hits[y * 8 + x], (x >= 2 && x <= 5 && y >= 2 && y <= 5) ? 1 : 0) << x << "," << y;
  EXPECT_EQ(mismatches, 0u);
  // A square whose edges lie exactly on pixel centres (x = 2.5 .. 5.5): the left and top edges
  // own their centres, the right and bottom do not.
  Mesh e = m;
  const float c2[4][2] = {{2.5f, 2.5f}, {5.5f, 2.5f}, {5.5f, 5.5f}, {2.5f, 5.5f}};
  for (int k = 0; k < 4; ++k) e.px[k] = px(c2[k][0]), e.py[k] = py(c2[k][1]);
  ComputeBounds(e);
  const std::vector<int> h2 = HitCounts(SingleMeshScene(e, dmat4(1.0)), frame, &mismatches, &clipped);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) EXPECT_EQ(h2[y * 8 + x], (x >= 2 && x <= 4 && y >= 2 && y <= 4) ? 1 : 0) << x << "," << y;
}

}  // namespace
}  // namespace gloam
