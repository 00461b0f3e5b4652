// The binned SIMD rasterizer against the scalar reference (bit for bit, every compiled target),
// thread-count determinism, hard cases and precision bounds.
#include <gtest/gtest.h>
#include <hwy/targets.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/color.h"
#include "raster/raster.h"
#include "scene/builtin.h"
#include "simd/simd.h"
#include "tests/raster/raster_util.h"

namespace gloam {
namespace {
using test::DiffGBuffers;

Camera MatrixCamera() {
  Camera cam;
  cam.projection = Camera::Projection::Matrix;
  dmat4 clip(1.0);
  clip[2][2] = -0.5;
  clip[3][2] = 0.5;
  cam.clipFromWorldGiven = clip;
  return cam;
}

Texture CheckerTexture(int size, int squares, bool withHoles) {
  Texture t;
  t.name = "checker";
  TextureMip m;
  m.width = m.height = size;
  m.texels.resize(size_t(size) * size);
  const int cell = size / squares;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const bool dark = ((x / cell) ^ (y / cell)) & 1;
      const uint8_t v = dark ? 40 : 220;
      const uint8_t a = withHoles && dark && ((x / cell) % 3 == 0) ? 0 : 255;
      m.texels[size_t(y) * size + x] = v | (uint32_t(v) << 8) | (uint32_t(v) << 16) | (uint32_t(a) << 24);
    }
  t.mips.push_back(std::move(m));
  BuildMipChain(t);
  return t;
}

// The room plus an alpha-tested textured plane and a mirrored instance: every raster feature.
Scene FeatureScene() {
  Scene s = MakeBuiltinRoom();
  s.textures.push_back(CheckerTexture(64, 8, true));
  Material leaf;
  leaf.name = "cut-out";
  leaf.baseColorTexture = int(s.textures.size() - 1);
  leaf.alphaMode = AlphaMode::Mask;
  leaf.doubleSided = true;
  leaf.roughness = 0.7f;
  leaf.metallic = 0.0f;
  s.materials.push_back(leaf);
  s.meshes.push_back(MakeGridMesh(3, uint32_t(s.materials.size() - 1)));
  Instance in;
  in.mesh = uint32_t(s.meshes.size() - 1);
  in.worldFromObject = glm::translate(dmat4(1.0), dvec3(-1.5, 1.3, -1.0)) *
                       glm::rotate(dmat4(1.0), 0.6, dvec3(0, 1, 0)) * glm::scale(dmat4(1.0), dvec3(-0.8, 0.8, 0.8));
  s.instances.push_back(in);
  return s;
}

struct Case {
  const char* name;
  Scene (*make)();
  const char* camera;
  int width, height;
};

Scene Room() { return FeatureScene(); }
Scene Sphere() { return MakeSphereOnPlane(); }
Scene Soup() { return MakeSoup(3000, 40, 203, 117); }
Scene Quads() { return MakeQuads(4, true); }

const Case kCases[] = {
    {"room overview", Room, "overview", 211, 127},
    {"room floor (grazing)", Room, "floor", 160, 96},
    {"room corner", Room, "corner", 131, 200},
    {"sphere on plane", Sphere, "", 150, 100},
    {"soup", Soup, "", 203, 117},
    {"quads back to front", Quads, "", 100, 70},
};

Camera CameraFor(const Scene& s, const char* name) {
  for (const Camera& c : s.cameras)
    if (c.name == name) return c;
  return s.cameras.empty() ? MatrixCamera() : s.cameras[0];
}

// Bit-identical G-buffers from the SIMD rasterizer on every compiled target and the scalar
// reference.
TEST(Raster, MatchesReferenceBitForBitOnEveryTarget) {
  for (const Case& c : kCases) {
    const Scene scene = c.make();
    const FrameContext frame = FrameContext::Make(CameraFor(scene, c.camera), c.width, c.height);
    GBuffer ref;
    RasterStats refStats;
    RasterizeReference(scene, frame, {}, ref, &refStats);
    ASSERT_GT(refStats.fragmentsPassed, 0u) << c.name;
    for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
      hwy::SetSupportedTargetsForTest(target);
      Rasterizer r;
      GBuffer gb;
      RasterStats stats;
      r.Render(scene, frame, {}, gb, &stats);
      EXPECT_EQ(DiffGBuffers(gb, ref), "") << c.name << " on " << hwy::TargetName(target);
      EXPECT_EQ(stats.fragmentsPassed, refStats.fragmentsPassed) << c.name << " on " << hwy::TargetName(target);
      EXPECT_EQ(stats.trianglesSetUp, refStats.trianglesSetUp);
    }
    hwy::SetSupportedTargetsForTest(0);
  }
}

TEST(Raster, DepthOnlyModeMatchesReferenceAndFullDepth) {
  const Scene scene = FeatureScene();
  const FrameContext frame = FrameContext::Make(CameraFor(scene, "overview"), 190, 110);
  RasterOptions depthOnly;
  depthOnly.depthOnly = true;
  GBuffer a, b, full;
  Rasterizer r;
  r.Render(scene, frame, depthOnly, a);
  RasterizeReference(scene, frame, depthOnly, b);
  // Depth-only mode defines depth and coverage; the other planes are not written.
  for (int y = 0; y < 110; ++y)
    for (int x = 0; x < 190; ++x) {
      ASSERT_EQ(a.depth.at(x, y), b.depth.at(x, y)) << x << "," << y;
      ASSERT_EQ(a.coverage.at(x, y), b.coverage.at(x, y)) << x << "," << y;
    }
  r.Render(scene, frame, {}, full);
  // Cut-outs are alpha-tested in depth-only mode too, so the depth is the full render's, bit for
  // bit (a leaf's shadow keeps its holes).
  for (int y = 0; y < 110; ++y)
    for (int x = 0; x < 190; ++x) ASSERT_EQ(a.depth.at(x, y), full.depth.at(x, y)) << x << "," << y;
  // A depth target (4 bytes a pixel, no G-buffer) gets the same bits on every target.
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    DepthTarget t;
    Rasterizer fresh;
    fresh.RenderDepth(scene, frame, {}, t);
    EXPECT_EQ(t.depth.sizeBytes(), full.depth.sizeBytes());
    for (int y = 0; y < 110; ++y)
      for (int x = 0; x < 190; ++x) ASSERT_EQ(t.depth.at(x, y), full.depth.at(x, y)) << hwy::TargetName(target);
  }
  hwy::SetSupportedTargetsForTest(0);
}

// cullBackFaces = false draws the back of a single-sided quad (shadow maps: either side stops light).
TEST(Raster, BothSidesWhenBackFaceCullingIsOff) {
  Scene s;
  s.name = "quad";
  s.materials.push_back(Material{});  // single-sided
  s.meshes.push_back(MakeGridMesh(1, 0));  // z = 0, facing +z
  s.instances.push_back(Instance{0, dmat4(1.0), "quad"});
  s.cameras.push_back(Camera::LookAt("behind", {0, 0, -3}, {0, 0, 0}, {0, 1, 0}, 60));
  const FrameContext frame = FrameContext::Make(s.cameras[0], 64, 64);
  RasterOptions both;
  both.cullBackFaces = false;
  DepthTarget culled, drawn;
  Rasterizer r;
  r.RenderDepth(s, frame, {}, culled);
  r.RenderDepth(s, frame, both, drawn);
  EXPECT_EQ(culled.depth.at(32, 32), 0.0f);
  EXPECT_GT(drawn.depth.at(32, 32), 0.0f);
  GBuffer ref;
  both.depthOnly = true;
  RasterizeReference(s, frame, both, ref);
  EXPECT_EQ(ref.depth.at(32, 32), drawn.depth.at(32, 32));
}

TEST(Raster, SameBitsForAnyThreadCountAndRepeatedRuns) {
  // Allow more threads than cores, so 3 and 8 really run that many.
  tbb::global_control allowThreads(tbb::global_control::max_allowed_parallelism, 8);
  const Scene scene = FeatureScene();
  const FrameContext frame = FrameContext::Make(CameraFor(scene, "overview"), 320, 200);
  GBuffer first;
  Rasterizer r0;
  tbb::task_arena(1).execute([&] { r0.Render(scene, frame, {}, first); });
  for (int threads : {1, 2, 3, 8}) {
    tbb::task_arena arena(threads);
    for (int run = 0; run < 2; ++run) {
      Rasterizer r;
      GBuffer gb;
      arena.execute([&] { r.Render(scene, frame, {}, gb); });
      EXPECT_EQ(DiffGBuffers(gb, first), "") << threads << " threads, run " << run;
    }
  }
  // Re-rendering with the same Rasterizer (reused buffers) gives the same bits too.
  GBuffer again;
  r0.Render(scene, frame, {}, again);
  r0.Render(scene, frame, {}, again);
  EXPECT_EQ(DiffGBuffers(again, first), "");
}

Scene OneTriangle(vec3 a, vec3 b, vec3 c, bool doubleSided = true) {
  Scene s;
  s.name = "triangle";
  Material m;
  m.doubleSided = doubleSided;
  s.materials.push_back(m);
  Mesh mesh;
  for (vec3 p : {a, b, c}) {
    mesh.px.push_back(p.x), mesh.py.push_back(p.y), mesh.pz.push_back(p.z);
    mesh.nx.push_back(0), mesh.ny.push_back(0), mesh.nz.push_back(1);
  }
  mesh.indices = {0, 1, 2};
  ComputeBounds(mesh);
  s.meshes.push_back(mesh);
  s.instances.push_back(Instance{0, dmat4(1.0), "t"});
  return s;
}

struct HardResult {
  RasterStats stats;
  uint64_t covered;
};
// Renders with the reference and with the SIMD rasterizer on every compiled target; all must
// agree bit for bit. Returns the SIMD result's counts.
HardResult RenderBoth(const Scene& s, const Camera& cam, int w = 64, int h = 48) {
  const FrameContext frame = FrameContext::Make(cam, w, h);
  GBuffer b;
  RasterStats sb;
  RasterizeReference(s, frame, {}, b, &sb);
  HardResult result{};
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    GBuffer a;
    RasterStats sa;
    Rasterizer().Render(s, frame, {}, a, &sa);
    EXPECT_EQ(DiffGBuffers(a, b), "") << hwy::TargetName(target);
    EXPECT_EQ(sa.fragmentsPassed, sb.fragmentsPassed) << hwy::TargetName(target);
    EXPECT_EQ(sa.trianglesSetUp, sb.trianglesSetUp) << hwy::TargetName(target);
    result = {sa, test::CoveredPixels(a)};
  }
  hwy::SetSupportedTargetsForTest(0);
  return result;
}

TEST(Raster, HardTriangles) {
  const Camera persp = Camera::LookAt("p", {0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90, 0.1);
  const Camera ortho = MatrixCamera();
  // Fully behind the camera: nothing.
  EXPECT_EQ(RenderBoth(OneTriangle({-1, -1, 1}, {1, -1, 1}, {0, 1, 1}), persp).covered, 0u);
  // Crossing the near plane, with one vertex behind the camera: clipped, covers part of the view.
  HardResult r = RenderBoth(OneTriangle({-1, -1, -2}, {1, -1, -2}, {0, -0.5f, 3}), persp);
  EXPECT_GT(r.covered, 100u);
  EXPECT_EQ(r.stats.trianglesClipped, 1u);
  // Straddling the guard band: a huge triangle around the view, clipped against it, covers all.
  r = RenderBoth(OneTriangle({-5000, -5000, -1}, {5000, -5000, -1}, {0, 5000, -1}), persp);
  EXPECT_EQ(r.covered, 64u * 48u);
  EXPECT_EQ(r.stats.trianglesClipped, 1u);
  // Huge coordinates (1e6 m away, 1e6 m wide) still resolve.
  r = RenderBoth(OneTriangle({-1e6f, -1e6f, -1e6f}, {1e6f, -1e6f, -1e6f}, {0, 1e6f, -1e6f}), persp);
  EXPECT_GT(r.covered, 1000u);
  // Zero area, collinear, repeated vertices: nothing set up, nothing drawn.
  for (const Scene& s : {OneTriangle({0, 0, 0}, {0, 0, 0}, {0, 0, 0}), OneTriangle({-0.5f, 0, 0}, {0, 0, 0}, {0.5f, 0, 0}),
                         OneTriangle({-0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {0.5f, 0.5f, 0})}) {
    r = RenderBoth(s, ortho);
    EXPECT_EQ(r.covered, 0u);
    EXPECT_EQ(r.stats.trianglesSetUp, 0u);
  }
  // A sliver one pixel centre wide: covers exactly the column of centres it contains.
  // Pixel x = 10 has its centre at ndc (10.5 / 64) * 2 - 1.
  const float cx = 10.5f / 64 * 2 - 1, eps = 0.1f / 64;
  r = RenderBoth(OneTriangle({cx - eps, -1, 0}, {cx + eps, -1, 0}, {cx, 1, 0}), ortho);
  EXPECT_EQ(r.covered, 48u);  // the sliver's axis is the column's centre line: every row
  // Sub-pixel triangles: one that contains a pixel centre covers it once; one between centres
  // covers nothing.
  const float cy = 1 - 20.5f / 48 * 2, d = 0.2f / 64;
  EXPECT_EQ(RenderBoth(OneTriangle({cx - d, cy - d, 0}, {cx + d, cy - d, 0}, {cx, cy + d, 0}), ortho).covered, 1u);
  const float gx = 11.0f / 64 * 2 - 1, gy = 1 - 21.0f / 48 * 2;
  EXPECT_EQ(RenderBoth(OneTriangle({gx - d, gy - d, 0}, {gx + d, gy - d, 0}, {gx, gy + d, 0}), ortho).covered, 0u);
}

// The fixed-point budget at its limits: 8192-pixel-wide and -tall images (the largest allowed)
// with triangles far beyond the guard band, behind the camera and huge, and triangles right at
// the small/large kernel-path thresholds (box 15 vs 16 px, edges just under and over 64 px).
TEST(Raster, FixedPointBudgetAtTheLimits) {
  const Camera persp = Camera::LookAt("p", {0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90, 0.01);
  for (const auto& [w, h] : {std::pair{8192, 16}, std::pair{16, 8192}}) {
    // A huge floor 1 m below the eye, far beyond the guard band on both sides (clipped against
    // it) and with a vertex behind the camera (clipped at the near plane): the lower half.
    HardResult r = RenderBoth(OneTriangle({-1e6f, -1, -1e6f}, {1e6f, -1, -1e6f}, {0, -1, 1e6f}), persp, w, h);
    EXPECT_GT(r.covered, uint64_t(w) * h * 4 / 10);
    EXPECT_LE(r.covered, uint64_t(w) * h / 2);
    EXPECT_EQ(r.stats.trianglesClipped, 1u);
    // A fan of thin triangles spanning the whole long side, unclipped: large |A|, |B| in the
    // block path.
    Scene fan = OneTriangle({-0.999f, -0.999f, -1}, {0.999f, -0.998f, -1}, {0.999f, 0.999f, -1});
    r = RenderBoth(fan, MatrixCamera(), w, h);
    EXPECT_GT(r.covered, uint64_t(w) * h / 3);
  }
  // Small/large path thresholds on a 128 x 128 image (pixel = 2/128 NDC).
  const float px = 2.0f / 128;
  for (float size : {14.9f, 15.1f, 15.9f, 16.1f, 63.0f, 65.0f}) {
    const float x0 = -0.5f + 0.37f * px, y0 = -0.4f + 0.61f * px;
    const HardResult r =
        RenderBoth(OneTriangle({x0, y0, 0}, {x0 + size * px, y0, 0}, {x0, y0 + size * px, 0}), MatrixCamera(), 128, 128);
    // A right triangle of legs `size` px covers about size^2 / 2 pixel centres.
    EXPECT_NEAR(double(r.covered), size * size / 2, size * 1.5) << size;
  }
}

// A texture edited in place, with TexturesChanged(), is seen by the next frame; the same
// Rasterizer alternating between two scenes shows each scene's own textures.
TEST(Raster, TextureEditsAndSceneSwitchesAreNotCached) {
  Scene a = FeatureScene();
  Scene b = FeatureScene();
  for (uint32_t& t : b.textures[0].mips[0].texels) t = 0xFF2040A0u;
  BuildMipChain(b.textures[0]);
  b.TexturesChanged();
  const FrameContext frame = FrameContext::Make(CameraFor(a, "floor"), 96, 64);
  Rasterizer r;
  for (int round = 0; round < 2; ++round) {
    for (Scene* s : {&a, &b}) {
      GBuffer got, want;
      r.Render(*s, frame, {}, got);
      RasterizeReference(*s, frame, {}, want);
      EXPECT_EQ(DiffGBuffers(got, want), "") << "round " << round << (s == &a ? " scene a" : " scene b");
    }
    // Edit a's floor texture in place between rounds.
    for (uint32_t& t : a.textures[0].mips[0].texels) t = 0xFF808080u;
    BuildMipChain(a.textures[0]);
    a.TexturesChanged();
  }
}

TEST(Raster, BackFacesCulledPerMaterialAndFlippedWhenDoubleSided) {
  const Camera cam = MatrixCamera();
  // Counter-clockwise in NDC: front facing.
  Scene front = OneTriangle({-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0, 0.5f, 0}, false);
  Scene back = OneTriangle({-0.5f, -0.5f, 0}, {0, 0.5f, 0}, {0.5f, -0.5f, 0}, false);
  EXPECT_GT(RenderBoth(front, cam).covered, 0u);
  EXPECT_EQ(RenderBoth(back, cam).covered, 0u);
  back.materials[0].doubleSided = true;
  const FrameContext frame = FrameContext::Make(cam, 64, 48);
  GBuffer gb;
  Rasterizer().Render(back, frame, {}, gb);
  EXPECT_EQ(gb.normalZ.at(32, 24), -1.0f);  // the vertex normal (0, 0, 1), flipped
}

// glTF alpha is the base colour factor's alpha times the texture's: an untextured masked
// material is all cut (alpha below the cutoff) or all drawn.
TEST(Raster, UntexturedMaskedMaterialUsesTheFactorAlpha) {
  const Camera cam = MatrixCamera();
  Scene s = OneTriangle({-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0, 0.5f, 0}, false);
  s.materials[0].alphaMode = AlphaMode::Mask;
  s.materials[0].alphaCutoff = 0.5f;
  s.materials[0].baseColorFactor.w = 0.6f;
  EXPECT_GT(RenderBoth(s, cam).covered, 0u);
  s.materials[0].baseColorFactor.w = 0.4f;
  EXPECT_EQ(RenderBoth(s, cam).covered, 0u);
}

// Depth precision on a plane seen at grazing angles: the G-buffer depth against the exact
// reversed-Z depth of the plane point under each pixel centre. Vertices are snapped to 1/256
// pixel, which moves the rendered plane by up to 1/512 pixel in x and y: a view-distance error of
// up to d * (pixelAngle / 512) * sqrt(2) / sin(incidence). Bound checked per pixel: the relative
// depth error stays below that snapping bound plus 4e-6 (float evaluation of the plane).
TEST(Raster, DepthPrecisionAtGrazingAngles) {
  for (double elevationDeg : {30.0, 5.0, 1.0}) {
    Scene s = MakeSphereOnPlane();
    s.instances.pop_back();  // the plane only
    const double el = elevationDeg * 3.14159265358979 / 180.0;
    const dvec3 eye(0, 1.0, 0);
    const dvec3 dir(0, -std::sin(el), -std::cos(el));
    const Camera cam = Camera::LookAt("g", eye, eye + dir, {0, 1, 0}, 40, 0.05);
    const int W = 160, H = 120;
    const FrameContext frame = FrameContext::Make(cam, W, H);
    GBuffer gb;
    Rasterizer().Render(s, frame, {}, gb);
    const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
    const double pixelAngle = 2 * std::tan(20 * 3.14159265358979 / 180) / H;
    double maxRatio = 0, maxRel = 0;
    int checked = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        if (!gb.coverage.at(x, y)) continue;
        const double ndcX = (x + 0.5) / W * 2 - 1, ndcY = 1 - (y + 0.5) / H * 2;
        glm::dvec4 far = worldFromClip * glm::dvec4(ndcX, ndcY, 0.5, 1.0);
        const dvec3 p = dvec3(far) / far.w;
        const dvec3 ray = glm::normalize(p - eye);
        if (ray.y >= 0) continue;
        const double t = -eye.y / ray.y;
        const dvec3 hit = eye + ray * t;
        if (std::abs(hit.x) > 9.9 || std::abs(hit.z) > 9.9) continue;  // beyond the 20 m plane's edge
        const glm::dvec4 c = frame.clipFromWorld * glm::dvec4(hit, 1.0);
        const double exact = c.z / c.w;
        const double rel = std::abs(gb.depth.at(x, y) - exact) / exact;
        const double bound = pixelAngle / 512 * std::sqrt(2.0) / std::abs(ray.y) + 4e-6;
        maxRatio = std::max(maxRatio, rel / bound);
        maxRel = std::max(maxRel, rel);
        ++checked;
      }
    RecordProperty("max_relative_depth_error_" + std::to_string(int(elevationDeg)) + "deg", std::to_string(maxRel));
    EXPECT_GT(checked, 1000) << elevationDeg;
    EXPECT_LT(maxRatio, 1.0) << "elevation " << elevationDeg << " deg, max relative error " << maxRel;
  }
}

// Perspective-correct uv: a checker-textured plane at a steep angle. Where the exact uv under a
// pixel centre is more than 1.5 texels (at the sampled mip) from a checker edge, the albedo must
// be the pure light or dark value. Affine interpolation would get whole bands wrong.
TEST(Raster, PerspectiveCorrectUvOnAChecker) {
  Scene s;
  s.name = "checker plane";
  s.textures.push_back(CheckerTexture(256, 8, false));
  Material m;
  m.baseColorTexture = 0;
  s.materials.push_back(m);
  Mesh quad;  // two triangles only: maximal perspective distortion within each triangle
  const float P[4][2] = {{-4, -4}, {4, -4}, {4, 4}, {-4, 4}};
  const float UV[4][2] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  for (int k = 0; k < 4; ++k) {
    quad.px.push_back(P[k][0]), quad.py.push_back(0), quad.pz.push_back(-P[k][1]);
    quad.nx.push_back(0), quad.ny.push_back(1), quad.nz.push_back(0);
    quad.u.push_back(UV[k][0]), quad.v.push_back(UV[k][1]);
  }
  quad.indices = {0, 1, 2, 0, 2, 3};
  ComputeBounds(quad);
  s.meshes.push_back(quad);
  s.instances.push_back(Instance{0, dmat4(1.0), "quad"});
  const dvec3 eye(0, 1.2, 4.5);
  const Camera cam = Camera::LookAt("c", eye, {0, 0, -1}, {0, 1, 0}, 60, 0.05);
  const int W = 200, H = 150;
  const FrameContext frame = FrameContext::Make(cam, W, H);
  GBuffer gb;
  Rasterizer().Render(s, frame, {}, gb);
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  const float light = SrgbToLinear(220), dark = SrgbToLinear(40);
  int checked = 0, wrong = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!gb.coverage.at(x, y)) continue;
      const double ndcX = (x + 0.5) / W * 2 - 1, ndcY = 1 - (y + 0.5) / H * 2;
      const glm::dvec4 f = worldFromClip * glm::dvec4(ndcX, ndcY, 0.5, 1.0);
      const dvec3 ray = glm::normalize(dvec3(f) / f.w - eye);
      const dvec3 hit = eye + ray * (-eye.y / ray.y);
      const double u = (hit.x + 4) / 8, v = (hit.z + 4) / 8;  // v = 0 at z = -4 (far edge)
      // Distance to the nearest checker edge in level-0 texels; the footprint of a pixel in
      // texels bounds the mip level's blur.
      const double tu = u * 256, tv = v * 256;
      const double edge = std::min(std::abs(tu / 32 - std::round(tu / 32)), std::abs(tv / 32 - std::round(tv / 32))) * 32;
      const double dist = glm::length(hit - eye);
      const double footprint = 32.0 * dist * (2 * std::tan(30 * 3.14159265358979 / 180) / H) / std::abs(ray.y);
      if (edge < 1.5 * std::max(1.0, footprint) + 1.0) continue;
      const bool isDark = ((int(tu / 32) ^ int(tv / 32)) & 1) != 0;
      ++checked;
      if (std::abs(gb.albedoR.at(x, y) - (isDark ? dark : light)) > 1e-3f) ++wrong;
    }
  EXPECT_GT(checked, 3000);
  EXPECT_EQ(wrong, 0) << "of " << checked;
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {

// FNV-1a over every plane's bits (visible pixels only, row by row, planes in GBuffer order).
uint64_t HashGBuffer(GBuffer& g) {
  uint64_t h = 1469598103934665603ull;
  auto add = [&](const void* p, size_t n) {
    const unsigned char* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  for (Plane<float>* p : g.floatPlanes())
    for (int y = 0; y < g.height; ++y) add(p->row(y), size_t(g.width) * 4);
  for (Plane<uint32_t>* p : g.idPlanes())
    for (int y = 0; y < g.height; ++y) add(p->row(y), size_t(g.width) * 4);
  for (int y = 0; y < g.height; ++y) add(g.coverage.row(y), size_t(g.width));
  return h;
}

// Golden hashes of the built-in scenes (no ../shared needed). The output is the same on every
// target and thread count (tests above), so one hash per view pins it down; any change to the
// rasterizer's output changes it. To regenerate after an intended change:
// GLOAM_PRINT_CHECKSUMS=1 raster_tests --gtest_filter='*Golden*' and paste the printed lines.
TEST(Raster, GoldenHashesOfBuiltinScenes) {
  struct Golden {
    const char* scene;
    const char* camera;
    uint64_t hash;
    uint64_t fragments;
  };
  const Golden kGolden[] = {
      {"room", "overview", 0x176f7eb941e685d1ull, 63959},
      {"room", "corner", 0x2bc9c3899b77f5b1ull, 76061},
      {"room", "floor", 0x0681ed2ad91505ecull, 62809},
      {"sphere-on-plane", "default", 0x3e1ddb178999a526ull, 38916},
  };
  const bool print = std::getenv("GLOAM_PRINT_CHECKSUMS") != nullptr;
  for (const Golden& g : kGolden) {
    const Scene scene = MakeOrLoadScene(g.scene, 320, 180);
    const FrameContext frame = FrameContext::Make(CameraFor(scene, g.camera), 320, 180);
    GBuffer gb;
    RasterStats stats;
    Rasterizer().Render(scene, frame, {}, gb, &stats);
    const uint64_t h = HashGBuffer(gb);
    if (print) std::printf("      {\"%s\", \"%s\", 0x%016llxull, %llu},\n", g.scene, g.camera, (unsigned long long)h,
                           (unsigned long long)stats.fragmentsPassed);
    EXPECT_EQ(h, g.hash) << g.scene << " / " << g.camera;
    EXPECT_EQ(stats.fragmentsPassed, g.fragments) << g.scene << " / " << g.camera;
  }
}

}  // namespace
}  // namespace gloam
