// The Embree AO reference: analytic scenes with known answers, thread-count determinism and
// 1/sqrt(spp) convergence.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>

#include "raster/raster.h"
#include "reference/reference.h"
#include "reference/sampling.h"
#include "scene/builtin.h"

namespace gloam {
namespace {

Scene PlaneScene(bool withSphere, float sphereRadius, float sphereHeight) {
  Scene s = MakeSphereOnPlane();  // a 20 x 20 m plane at y = 0, a unit sphere resting on it
  if (!withSphere) {
    s.instances.pop_back();
  } else {
    s.meshes[1] = MakeSphereMesh(sphereRadius, 256, 128, 1);
    s.instances[1].worldFromObject = glm::translate(dmat4(1.0), dvec3(0, sphereHeight, 0));
  }
  return s;
}

// A z = 0 square of [-1, 1]^2 facing +z, uv = ((x + 1) / 2, (y + 1) / 2), with material m.
Scene SquareScene(const Material& m) {
  Scene s;
  s.materials.push_back(m);
  s.meshes.push_back(MakeGridMesh(1, 0));
  s.instances.push_back(Instance{0, dmat4(1.0), "square"});
  return s;
}

// Alpha cut-outs as the rasterizer tests them: a 2 x 1 texture, left texel alpha 0, right 255.
// Rays through texel centres see the exact texel alpha (bilinear weight 0 on the neighbour).
TEST(EmbreeSceneHits, AlphaMaskCutsOutAndShadeSamplesTheTexture) {
  Material m;
  m.alphaMode = AlphaMode::Mask;
  m.baseColorTexture = 0;
  m.baseColorFactor = vec4(0.5f, 1.0f, 1.0f, 1.0f);
  Scene s = SquareScene(m);
  Texture t;
  t.srgb = false;
  t.wrapS = t.wrapT = WrapMode::ClampToEdge;
  t.mips.push_back(TextureMip{2, 1, {0x00FFFFFFu, 0xFF336699u}});
  s.textures.push_back(t);
  const EmbreeScene es(s);
  EXPECT_FALSE(es.Intersect({-0.5f, 0, 1}, {0, 0, -1}, 0, 10).hit);
  EXPECT_LT(es.OcclusionDistance({-0.5f, 0, 1}, {0, 0, -1}, 0, 10), 0.0f);
  EXPECT_TRUE(es.Unoccluded({-0.5f, 0, 1}, {0, 0, -1}, 0, 10));
  const EmbreeScene::Hit h = es.Intersect({0.5f, 0, 1}, {0, 0, -1}, 0, 10);
  ASSERT_TRUE(h.hit);
  EXPECT_FALSE(es.Unoccluded({0.5f, 0, 1}, {0, 0, -1}, 0, 10));
  const EmbreeScene::Surface surf = es.Shade(h);
  EXPECT_FLOAT_EQ(surf.baseColor.x, 0.5f * 0x99 / 255.0f);  // R is the lowest byte
  EXPECT_FLOAT_EQ(surf.baseColor.y, 0x66 / 255.0f);
  EXPECT_FLOAT_EQ(surf.baseColor.z, 0x33 / 255.0f);
  // Without a texture the factor's alpha decides for the whole surface.
  s.materials[0].baseColorTexture = -1;
  s.materials[0].baseColorFactor.w = 0.2f;
  EXPECT_FALSE(EmbreeScene(s).Intersect({0.5f, 0, 1}, {0, 0, -1}, 0, 10).hit);
}

// Camera rays skip back faces of single-sided materials (the rasterizer culls them); other rays
// hit them, with normals turned to the ray.
TEST(EmbreeSceneHits, PrimaryRaysSkipCulledBackFaces) {
  Scene s = SquareScene(Material{});
  const EmbreeScene es(s);
  const EmbreeScene::Hit back = es.Intersect({0, 0, -1}, {0, 0, 1}, 0, 10);
  ASSERT_TRUE(back.hit);
  EXPECT_TRUE(back.backFace);
  EXPECT_EQ(back.geometricNormal.z, -1.0f);
  EXPECT_FALSE(es.IntersectPrimary({0, 0, -1}, {0, 0, 1}).hit);
  EXPECT_TRUE(es.IntersectPrimary({0, 0, 1}, {0, 0, -1}).hit);
  s.materials[0].doubleSided = true;
  EXPECT_TRUE(EmbreeScene(s).IntersectPrimary({0, 0, -1}, {0, 0, 1}).hit);
}

// A point on an open plane sees no occluder: every sample is exactly 1.
TEST(ReferenceAo, OpenPlaneIsExactlyUnoccluded) {
  const Scene s = PlaneScene(false, 0, 0);
  const EmbreeScene es(s);
  const Camera cam = Camera::LookAt("down", {0, 3, 3}, {0, 0, 0}, {0, 1, 0}, 40);
  ReferenceImage img;
  RenderAoReference(es, FrameContext::Make(cam, 32, 24), AoDefinition{}, 16, &img);
  int covered = 0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x) {
      if (!img.coverage.at(x, y)) continue;
      ++covered;
      EXPECT_EQ(img.value.at(x, y), 1.0f);
      EXPECT_EQ(img.stderr.at(x, y), 0.0f);
    }
  EXPECT_EQ(covered, 32 * 24);
}

// A sphere of radius R whose centre is at distance d from a point on the plane, seen at angle
// beta from the normal and entirely above the horizon, occludes the cosine-weighted fraction
// (R / d)^2 cos(beta) (falloff off). 16384 samples: the standard error is below 0.004; the
// tolerance is 4.5 standard errors plus the tessellation's effect (256 x 128 segments, < 1e-3).
TEST(ReferenceAo, SphereOverPlaneMatchesTheAnalyticFraction) {
  const float R = 0.5f, h = 1.5f;
  const Scene s = PlaneScene(true, R, h);
  const EmbreeScene es(s);
  AoDefinition def;
  def.falloff = false;
  for (float x : {0.0f, 0.4f, 0.8f, 1.2f}) {
    const double d = std::sqrt(double(x) * x + double(h) * h), cosBeta = h / d;
    ASSERT_LT(std::asin(R / d), std::acos(0.0) - std::acos(cosBeta)) << "sphere must be above the horizon";
    const double expected = 1.0 - (R / d) * (R / d) * cosBeta;
    const AoEstimate e = EstimateAo(es, vec3(x, 0, 0), vec3(0, 1, 0), def, 16384, uint64_t(x * 1000));
    EXPECT_NEAR(e.value, expected, 4.5 * e.stderr + 1e-3) << "x = " << x;
    EXPECT_LT(e.stderr, 0.004);
  }
}

// With falloff, occluders far away matter less: the same point is less occluded.
TEST(ReferenceAo, FalloffReducesOcclusionWithDistance) {
  const Scene s = PlaneScene(true, 0.5f, 1.5f);
  const EmbreeScene es(s);
  AoDefinition off, near, far;
  off.falloff = false;
  near.radius = 100.0;  // f ~ 1 at these distances
  far.radius = 0.5;
  const auto v = [&](const AoDefinition& d) { return EstimateAo(es, vec3(0, 0, 0), vec3(0, 1, 0), d, 4096, 7).value; };
  EXPECT_NEAR(v(near), v(off), 2e-3);
  EXPECT_GT(v(far), v(off) + 0.05);  // hits at ~1 m count for 1/(1 + 4) only
}

TEST(ReferenceAo, SameBitsForAnyThreadCount) {
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 4);
  const Scene s = MakeBuiltinRoom();
  const EmbreeScene es(s);
  const FrameContext frame = FrameContext::Make(s.cameras[0], 48, 32);
  ReferenceImage one, two;
  tbb::task_arena(1).execute([&] { RenderAoReference(es, frame, AoDefinition{}, 8, &one); });
  tbb::task_arena(3).execute([&] { RenderAoReference(es, frame, AoDefinition{}, 8, &two); });
  int occluded = 0;
  for (int y = 0; y < 32; ++y) {
    EXPECT_EQ(std::memcmp(one.value.row(y), two.value.row(y), 48 * 4), 0) << y;
    EXPECT_EQ(std::memcmp(one.stderr.row(y), two.stderr.row(y), 48 * 4), 0) << y;
    for (int x = 0; x < 48; ++x) occluded += one.value.at(x, y) < 0.9f;
  }
  EXPECT_GT(occluded, 100) << "the room must have occluded pixels for this test to mean anything";
}

// The error against a high-spp reference falls as 1/sqrt(spp): from 16 to 256 spp the RMS error
// shrinks by 4, here accepted between 2.5 and 6.
TEST(ReferenceAo, ErrorFallsAsOneOverSqrtSpp) {
  const Scene s = MakeBuiltinRoom();
  const EmbreeScene es(s);
  const FrameContext frame = FrameContext::Make(s.cameras[1], 40, 30);
  ReferenceImage ref, lo, hi;
  RenderAoReference(es, frame, AoDefinition{}, 4096, &ref);
  RenderAoReference(es, frame, AoDefinition{}, 16, &lo);
  RenderAoReference(es, frame, AoDefinition{}, 256, &hi);
  // Different spp share their first samples (same hash sequence), so compare against samples
  // that overlap only partly; the reference's own error (1/16 of the 16-spp one) is negligible.
  double e16 = 0, e256 = 0;
  int n = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      if (!ref.coverage.at(x, y)) continue;
      e16 += std::pow(lo.value.at(x, y) - ref.value.at(x, y), 2);
      e256 += std::pow(hi.value.at(x, y) - ref.value.at(x, y), 2);
      ++n;
    }
  ASSERT_GT(n, 600);
  const double ratio = std::sqrt(e16 / e256);
  EXPECT_GT(ratio, 2.5);
  EXPECT_LT(ratio, 6.0);
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {

Camera TopDownOrtho(double halfHeight) {
  Camera cam;
  cam.projection = Camera::Projection::Orthographic;
  cam.worldFromView = glm::inverse(glm::lookAtRH(dvec3(0, 10, 0), dvec3(0, 0, 0), dvec3(0, 0, -1)));
  cam.zNear = 0.1;
  cam.zFar = 20;
  cam.ymag = halfHeight;
  return cam;
}

// The depth buffer of a plane is the plane: nothing above it, every sample unoccluded.
TEST(ReferenceAoHeightfield, PlaneIsUnoccluded) {
  const Scene s = PlaneScene(false, 0, 0);
  const FrameContext frame = FrameContext::Make(TopDownOrtho(3), 40, 30);
  GBuffer gb;
  Rasterizer().Render(s, frame, {}, gb);
  ReferenceImage img;
  RenderAoHeightfieldReference(gb, frame, AoDefinition{}, 64, &img);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      ASSERT_EQ(img.coverage.at(x, y), 1);
      EXPECT_EQ(img.value.at(x, y), 1.0f) << x << "," << y;
    }
}

// Seen straight down (orthographic), the height field of a sphere over a plane is the sphere's
// upper half extruded down to the plane: it contains the sphere, so it occludes at least as much.
// The plane's pixels are darker than in the 3D reference on average (tolerance: 3 standard errors
// of the difference of the means), and clearly darker in the ring under the sphere's silhouette,
// where the column blocks the rays that pass under the real sphere.
TEST(ReferenceAoHeightfield, SphereSeenFromAboveOccludesAtLeastAsMuchAsInThreeD) {
  const Scene s = PlaneScene(true, 0.5f, 0.8f);
  const FrameContext frame = FrameContext::Make(TopDownOrtho(1.5), 60, 60);
  GBuffer gb;
  Rasterizer().Render(s, frame, {}, gb);
  AoDefinition def;
  def.falloff = false;
  ReferenceImage hf, full;
  RenderAoHeightfieldReference(gb, frame, def, 256, &hf);
  const EmbreeScene es(s);
  RenderAoReference(es, frame, def, 256, &full);
  double sumDiff = 0, var = 0, ringDiff = 0;
  int n = 0, ring = 0;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 60; ++x) {
      if (gb.instanceId.at(x, y) != 0) continue;  // plane pixels only
      const double d = double(hf.value.at(x, y)) - full.value.at(x, y);
      sumDiff += d;
      var += double(hf.stderr.at(x, y)) * hf.stderr.at(x, y) + double(full.stderr.at(x, y)) * full.stderr.at(x, y);
      ++n;
      const double r = std::hypot((x + 0.5) / 60 * 3 - 1.5, (y + 0.5) / 60 * 3 - 1.5);
      if (r > 0.5 && r < 0.7) ringDiff += d, ++ring;
    }
  ASSERT_GT(n, 2000);
  ASSERT_GT(ring, 50);
  EXPECT_LT(sumDiff / n, 3 * std::sqrt(var) / n);
  EXPECT_LT(ringDiff / ring, -0.02);
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {

// RenderAoReference's image, with every pixel estimated by EstimateAoSingleRays.
ReferenceImage SingleRayAoImage(const EmbreeScene& es, const FrameContext& frame, const AoDefinition& def, int spp) {
  ReferenceImage img;
  img.value.Allocate(frame.width, frame.height);
  img.stderr.Allocate(frame.width, frame.height);
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  refdetail::ForEachRow(frame.height, [&](int y) {
    for (int x = 0; x < frame.width; ++x) {
      vec3 o, dir;
      refdetail::PixelRay(frame, worldFromClip, x, y, &o, &dir);
      const EmbreeScene::Hit h = es.IntersectPrimary(o, dir);
      const uint64_t key = uint64_t(y) * frame.width + x;
      const AoEstimate e =
          h.hit ? EstimateAoSingleRays(es, h.position, h.shadingNormal, def, spp, key) : AoEstimate{0, 0};
      img.value.at(x, y) = float(e.value);
      img.stderr.at(x, y) = float(e.stderr);
    }
  }, {});
  return img;
}

// EstimateAo traces 16-ray packets: every pixel must have the bits of the one-ray-at-a-time
// path, for whole and partial packets and the few rays traced singly (1 and 18 spp), with and
// without falloff and a finite maxDistance, in the room and through alpha cut-outs (the filter
// then sees 16-wide packets).
TEST(ReferenceAo, PacketsGiveTheBitsOfSingleRays) {
  Scene masked = PlaneScene(false, 0, 0);
  masked.name = "plane under a cut-out checker";
  Material m;
  m.alphaMode = AlphaMode::Mask;
  m.baseColorTexture = 0;
  masked.materials.push_back(m);
  Texture checker;
  checker.srgb = false;
  checker.mips.push_back(TextureMip{4, 4, {}});
  for (int k = 0; k < 16; ++k) checker.mips[0].texels.push_back((k + k / 4) % 2 ? 0xFFFFFFFFu : 0x00FFFFFFu);
  masked.textures.push_back(checker);
  masked.meshes.push_back(MakeGridMesh(1, uint32_t(masked.materials.size() - 1)));
  const dmat4 lying =
      glm::translate(dmat4(1.0), dvec3(0, 0.4, 0)) * glm::rotate(dmat4(1.0), -glm::half_pi<double>(), dvec3(1, 0, 0));
  masked.instances.push_back(Instance{uint32_t(masked.meshes.size() - 1), lying, "checker"});
  // A flat plate whose shading normals lie in its plane (as a chair's foot in San Miguel): the
  // origins' offset does not leave the plane, so rays meet it again at t ~ 1e-9 or just miss it,
  // where any difference in rounding between the two traversals shows first.
  Scene grazing = SquareScene(Material{});
  grazing.name = "plate with in-plane shading normals";
  Mesh& sq = grazing.meshes[0];
  for (uint32_t k = 0; k < sq.vertexCount(); ++k) {
    const float y = sq.py[k];
    sq.py[k] = 0.003f, sq.pz[k] = -y;
    sq.nx[k] = 0.8f, sq.ny[k] = 0.0f, sq.nz[k] = 0.6f;
  }
  ComputeBounds(sq);
  grazing.instances[0].worldFromObject = glm::translate(dmat4(1.0), dvec3(20.9263, 0.0461043, 2.32606)) *
                                         glm::rotate(dmat4(1.0), glm::pi<double>(), dvec3(0, 1, 0));
  const Camera above = Camera::LookAt("above", {20.9, 1.5, 3.6}, {20.9263, 0.049, 2.32606}, {0, 1, 0}, 40);
  const Scene room = MakeBuiltinRoom();
  AoDefinition near;
  near.falloff = false;
  near.maxDistance = 1.5;
  struct Case {
    const Scene* scene;
    Camera camera;
    AoDefinition def;
    int spp;
  };
  const Camera down = Camera::LookAt("down", {0, 2, 2}, {0, 0, 0}, {0, 1, 0}, 50);
  const AoDefinition standard;
  for (const Case& c : {Case{&room, room.cameras[0], standard, 1}, Case{&room, room.cameras[0], standard, 16},
                        Case{&room, room.cameras[1], standard, 39}, Case{&room, room.cameras[1], near, 18},
                        Case{&masked, down, standard, 7}, Case{&masked, down, near, 48},
                        Case{&grazing, above, standard, 64}}) {
    const EmbreeScene es(*c.scene);
    const FrameContext frame = FrameContext::Make(c.camera, 40, 24);
    ReferenceImage packets;
    RenderAoReference(es, frame, c.def, c.spp, &packets);
    const ReferenceImage single = SingleRayAoImage(es, frame, c.def, c.spp);
    int occluded = 0;
    const std::string what = c.scene->name + ", " + std::to_string(c.spp) + " spp";
    for (int y = 0; y < frame.height; ++y) {
      EXPECT_EQ(std::memcmp(packets.value.row(y), single.value.row(y), frame.width * 4), 0) << what << ", row " << y;
      EXPECT_EQ(std::memcmp(packets.stderr.row(y), single.stderr.row(y), frame.width * 4), 0) << what << ", row " << y;
      for (int x = 0; x < frame.width; ++x) occluded += packets.value.at(x, y) < 0.95f && packets.coverage.at(x, y);
    }
    EXPECT_GT(occluded, 50) << what << ": too few occluded pixels for the comparison to mean anything";
  }
}

}  // namespace
}  // namespace gloam
