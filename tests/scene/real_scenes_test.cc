// The real scenes of ../shared/scenes, with the counts and bounds their READMEs state. Skipped
// when ../shared is absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>

#include "scene/load.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

std::string ScenePath(const std::string& relative) {
  const std::string shared = test::SharedDir();
  return shared.empty() ? "" : shared + "/scenes/" + relative;
}

#define SKIP_WITHOUT_SHARED(path)                     \
  do {                                                \
    if ((path).empty()) {                             \
      GTEST_SKIP() << "../shared not found";          \
    }                                                 \
    if (!std::filesystem::exists(path)) {             \
      GTEST_SKIP() << (path) << " not found";         \
    }                                                 \
  } while (0)

// World-space bounds of every instanced vertex, in double.
void WorldBounds(const Scene& s, dvec3& lo, dvec3& hi) {
  lo = dvec3(1e300);
  hi = dvec3(-1e300);
  for (const Instance& inst : s.instances) {
    const Mesh& m = s.meshes[inst.mesh];
    for (size_t i = 0; i < m.px.size(); ++i) {
      const glm::dvec4 p = inst.worldFromObject * glm::dvec4(m.px[i], m.py[i], m.pz[i], 1.0);
      lo = glm::min(lo, dvec3(p));
      hi = glm::max(hi, dvec3(p));
    }
  }
}

void ExpectBounds(const Scene& s, dvec3 lo, dvec3 hi, double tol) {
  dvec3 l, h;
  WorldBounds(s, l, h);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(l[a], lo[a], tol) << "axis " << a;
    EXPECT_NEAR(h[a], hi[a], tol) << "axis " << a;
  }
}

const Camera* FindCamera(const Scene& s, const std::string& name) {
  for (const Camera& c : s.cameras)
    if (c.name == name) return &c;
  return nullptr;
}

const Material* FindMaterial(const Scene& s, const std::string& name) {
  for (const Material& m : s.materials)
    if (m.name == name) return &m;
  return nullptr;
}

TEST(RealScenes, CornellBoxObj) {
  const std::string path = ScenePath("cornell-box/CornellBox-Original.obj");
  SKIP_WITHOUT_SHARED(path);
  const Scene s = LoadScene(path);
  EXPECT_EQ(s.UniqueTriangleCount(), 36u);  // 18 quads, including the 4 duplicate box faces
  EXPECT_EQ(s.InstancedTriangleCount(), 36u);
  EXPECT_EQ(s.meshes.size(), 8u);  // one group per material
  EXPECT_EQ(s.materials.size(), 8u);
  ASSERT_EQ(s.cameras.size(), 2u);  // from cameras.json
  EXPECT_EQ(s.cameras[0].name, "cornell-classic");
  EXPECT_EQ(s.cameras[1].name, "cornell-bitterli");
  EXPECT_FALSE(s.sun.has_value());
  ExpectBounds(s, dvec3(-1.02, 0, -1.04), dvec3(1.00, 1.99, 0.99), 1e-6);
  const Material* light = FindMaterial(s, "light");
  ASSERT_NE(light, nullptr);
  EXPECT_EQ(light->emissive, vec3(17, 12, 4));
  const Material* left = FindMaterial(s, "leftWall");
  ASSERT_NE(left, nullptr);
  EXPECT_EQ(left->baseColorFactor, vec4(0.63f, 0.065f, 0.05f, 1.0f));
  // The floor faces up: its generated normals are +Y.
  for (const Mesh& m : s.meshes) {
    if (s.materials[m.material].name != "floor") continue;
    for (size_t i = 0; i < m.vertexCount(); ++i) EXPECT_NEAR(m.ny[i], 1.0f, 1e-4f);
  }
}

TEST(RealScenes, CornellBoxGlb) {
  const std::string path = ScenePath("cornell-box/cornell-box.glb");
  SKIP_WITHOUT_SHARED(path);
  const Scene s = LoadScene(path);
  EXPECT_EQ(s.UniqueTriangleCount(), 36u);
  EXPECT_EQ(s.InstancedTriangleCount(), 36u);
  EXPECT_EQ(s.meshes.size(), 8u);
  EXPECT_EQ(s.materials.size(), 8u);
  EXPECT_EQ(s.instances.size(), 8u);
  ASSERT_EQ(s.cameras.size(), 4u);  // 2 camera nodes + 2 from cameras.json
  ExpectBounds(s, dvec3(-1.02, 0, -1.04), dvec3(1.00, 1.99, 0.99), 1e-6);
  const Material* light = FindMaterial(s, "light");
  ASSERT_NE(light, nullptr);
  // emissiveFactor (1, 0.70588, 0.23529) x KHR_materials_emissive_strength 17.
  EXPECT_NEAR(light->emissive.x, 17.0f, 1e-3f);
  EXPECT_NEAR(light->emissive.y, 12.0f, 1e-3f);
  EXPECT_NEAR(light->emissive.z, 4.0f, 1e-3f);
  // The glb's camera node and the cameras.json camera are the same pose.
  const Camera* node = FindCamera(s, "camera:cornell-classic");
  const Camera* json = FindCamera(s, "cornell-classic");
  ASSERT_NE(node, nullptr);
  ASSERT_NE(json, nullptr);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(node->worldFromView[c][r], json->worldFromView[c][r], 1e-6);
  EXPECT_NEAR(node->vfovRadians, json->vfovRadians, 1e-5);
}

TEST(RealScenes, BunnyObj) {
  const std::string path = ScenePath("bunny/stanford-bunny.obj");
  SKIP_WITHOUT_SHARED(path);
  const Scene s = LoadScene(path);
  EXPECT_EQ(s.UniqueTriangleCount(), 69451u);
  EXPECT_EQ(s.InstancedTriangleCount(), 69451u);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].vertexCount(), 34834u);  // the 1,113 unused OBJ vertices are dropped
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_EQ(s.cameras[0].name, "bunny-front");
  EXPECT_NEAR(s.cameras[0].aspect, 16.0 / 9.0, 1e-6);
  ExpectBounds(s, dvec3(-0.0947, 0.0330, -0.0619), dvec3(0.0610, 0.1873, 0.0588), 1e-4);
}

TEST(RealScenes, BunnyGlb) {
  const std::string path = ScenePath("bunny/stanford-bunny.glb");
  SKIP_WITHOUT_SHARED(path);
  const Scene s = LoadScene(path);
  EXPECT_EQ(s.UniqueTriangleCount(), 69451u);
  EXPECT_EQ(s.InstancedTriangleCount(), 69451u);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].vertexCount(), 34834u);
  EXPECT_EQ(s.cameras.size(), 2u);  // camera node + cameras.json
  ExpectBounds(s, dvec3(-0.0947, 0.0330, -0.0619), dvec3(0.0610, 0.1873, 0.0588), 1e-4);
  const Material& m = s.materials[s.meshes[0].material];
  EXPECT_EQ(m.name, "bunny");
  EXPECT_NEAR(m.baseColorFactor.x, 0.8f, 1e-6f);
  EXPECT_EQ(m.metallic, 0.0f);
}

void CheckSanMiguel(const Scene& s) {
  EXPECT_EQ(s.UniqueTriangleCount(), 650724u);
  EXPECT_EQ(s.InstancedTriangleCount(), 6892490u);
  EXPECT_EQ(s.meshes.size(), 377u);
  EXPECT_EQ(s.materials.size(), 153u);
  EXPECT_EQ(s.instances.size(), 8310u);  // 191 shapes + 8,119 object instances
  ASSERT_EQ(s.cameras.size(), 18u);      // 9 camera nodes + 9 from cameras.json
  EXPECT_NE(FindCamera(s, "sanmiguel_cam25 (Camera25)"), nullptr);
  ASSERT_TRUE(s.sun.has_value());
  EXPECT_NEAR(s.sun->directionToSun.x, 0.354886f, 1e-5f);
  EXPECT_NEAR(s.sun->directionToSun.y, 0.843353f, 1e-5f);
  EXPECT_NEAR(s.sun->radiance.x, 4000.0f, 1e-2f);
  EXPECT_NEAR(s.sun->angularDiameterRadians, 2.09114089 * std::numbers::pi / 180.0, 1e-6);
  ExpectBounds(s, dvec3(-37.97, -0.38, -36.95), dvec3(46.77, 53.52, 36.94), 0.006);
  // 661 instances are mirrored (negative determinant); the loader keeps them as they are.
  const auto mirrored = std::count_if(s.instances.begin(), s.instances.end(), [](const Instance& i) {
    return glm::determinant(i.worldFromObject) < 0.0;
  });
  EXPECT_EQ(mirrored, 661);
}

TEST(RealScenes, SanMiguel) {
  const std::string path = ScenePath("san-miguel/san-miguel.glb");
  SKIP_WITHOUT_SHARED(path);
  const Scene s = LoadScene(path);
  CheckSanMiguel(s);
  EXPECT_TRUE(s.textures.empty());
}

TEST(RealScenes, SanMiguelTextured) {
  const std::string path = ScenePath("san-miguel/san-miguel-textured.glb");
  SKIP_WITHOUT_SHARED(path);
  const Scene s = LoadScene(path);
  CheckSanMiguel(s);
  EXPECT_EQ(s.textures.size(), 109u);
  const auto textured = std::count_if(s.materials.begin(), s.materials.end(),
                                      [](const Material& m) { return m.baseColorTexture >= 0; });
  EXPECT_EQ(textured, 129);
  for (const Texture& t : s.textures) {
    EXPECT_FALSE(t.srgb) << t.name << ": stored linear (extras.baseColorTexture_pbrt_linear)";
    EXPECT_EQ(t.wrapS, WrapMode::Repeat);
    ASSERT_FALSE(t.mips.empty());
    EXPECT_LE(std::max(t.mips[0].width, t.mips[0].height), 1024);
    EXPECT_EQ(t.mips.back().width, 1);
    EXPECT_EQ(t.mips.back().height, 1);
  }
  // The leaf cards are alpha-masked with the pbrt cut-off.
  const Material* leaf = FindMaterial(s, "Hoja Seca 2A (alpha-masked)");
  ASSERT_NE(leaf, nullptr);
  EXPECT_EQ(leaf->alphaMode, AlphaMode::Mask);
  EXPECT_NEAR(leaf->alphaCutoff, 0.002f, 1e-7f);
}

}  // namespace
}  // namespace gloam
