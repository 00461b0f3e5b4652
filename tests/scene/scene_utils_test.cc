// Unit tests of scene/scene.cc: triangle counts, BuildMipChain, GenerateMissingNormals,
// ComputeBounds and ValidateScene.
#include <gtest/gtest.h>

#include <cmath>

#include "core/color.h"
#include "core/error.h"
#include "scene/scene.h"

namespace gloam {
namespace {

uint32_t Rgba(uint32_t r, uint32_t g, uint32_t b, uint32_t a) {
  return r | g << 8 | b << 16 | a << 24;
}
uint32_t Channel(uint32_t t, int c) { return (t >> (8 * c)) & 255; }

Texture MakeTexture(int w, int h, bool srgb) {
  Texture t;
  t.srgb = srgb;
  TextureMip m;
  m.width = w;
  m.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.texels.push_back(Rgba(uint32_t(x * 40 + 10), uint32_t(y * 50 + 5),
                              uint32_t((x + y) * 20), uint32_t(255 - x * 30)));
  t.mips.push_back(m);
  return t;
}

// A unit cube centred on the origin, 8 shared vertices, 12 counter-clockwise triangles seen
// from outside.
Mesh Cube() {
  Mesh m;
  for (int i = 0; i < 8; ++i) {
    m.px.push_back((i & 1) ? 0.5f : -0.5f);
    m.py.push_back((i & 2) ? 0.5f : -0.5f);
    m.pz.push_back((i & 4) ? 0.5f : -0.5f);
  }
  m.indices = {0, 2, 3, 0, 3, 1,  // -z
               4, 5, 7, 4, 7, 6,  // +z
               0, 4, 6, 0, 6, 2,  // -x
               1, 3, 7, 1, 7, 5,  // +x
               0, 1, 5, 0, 5, 4,  // -y
               2, 6, 7, 2, 7, 3};  // +y
  return m;
}

Scene OneMeshScene() {
  Scene s;
  Mesh m = Cube();
  GenerateMissingNormals(m);
  ComputeBounds(m);
  s.meshes.push_back(m);
  s.materials.push_back(Material{});
  s.instances.push_back(Instance{});
  return s;
}

TEST(SceneCounts, UniqueAndInstanced) {
  Scene s = OneMeshScene();
  Mesh tri;
  tri.px = {0, 1, 0};
  tri.py = {0, 0, 1};
  tri.pz = {0, 0, 0};
  tri.indices = {0, 1, 2};
  s.meshes.push_back(tri);
  s.instances.push_back(Instance{1});
  s.instances.push_back(Instance{1});
  s.instances.push_back(Instance{0});
  EXPECT_EQ(s.UniqueTriangleCount(), 13u);
  EXPECT_EQ(s.InstancedTriangleCount(), 12u + 1u + 1u + 12u);
}

TEST(BuildMipChain, SrgbBoxFilterInLinearSpace) {
  Texture t = MakeTexture(4, 4, /*srgb=*/true);
  BuildMipChain(t);
  ASSERT_EQ(t.mips.size(), 3u);
  EXPECT_EQ(t.mips[1].width, 2);
  EXPECT_EQ(t.mips[1].height, 2);
  EXPECT_EQ(t.mips[2].width, 1);
  EXPECT_EQ(t.mips[2].height, 1);
  ASSERT_EQ(t.mips[1].texels.size(), 4u);
  ASSERT_EQ(t.mips[2].texels.size(), 1u);
  const auto& base = t.mips[0].texels;
  // Texel (1, 0) of level 1 averages base texels (2,0), (3,0), (2,1), (3,1).
  const uint32_t q[4] = {base[2], base[3], base[6], base[7]};
  for (int c = 0; c < 3; ++c) {
    const float lin = ((SrgbToLinear(uint8_t(Channel(q[0], c))) +
                        SrgbToLinear(uint8_t(Channel(q[1], c)))) +
                       (SrgbToLinear(uint8_t(Channel(q[2], c))) +
                        SrgbToLinear(uint8_t(Channel(q[3], c))))) *
                      0.25f;
    EXPECT_EQ(Channel(t.mips[1].texels[1], c), LinearToSrgb(lin)) << "channel " << c;
  }
  // Alpha is linear: (255-60 + 255-90 + 255-60 + 255-90) / 4 = 180.
  EXPECT_EQ(Channel(t.mips[1].texels[1], 3), 180u);
  // A concrete value: red of texels 90, 130 (x = 2, 3) in both rows.
  const float red = ((SrgbToLinear(90) + SrgbToLinear(130)) + (SrgbToLinear(90) + SrgbToLinear(130))) * 0.25f;
  EXPECT_EQ(Channel(t.mips[1].texels[1], 0), LinearToSrgb(red));
  // Averaging in linear space is brighter than averaging the codes (110).
  EXPECT_EQ(Channel(t.mips[1].texels[1], 0), 112u);
}

TEST(BuildMipChain, LinearTextureAveragesCodes) {
  Texture t;
  t.srgb = false;
  t.mips.push_back({2, 2, {Rgba(0, 10, 255, 0), Rgba(255, 20, 255, 255), Rgba(0, 30, 0, 0),
                           Rgba(255, 40, 0, 255)}});
  BuildMipChain(t);
  ASSERT_EQ(t.mips.size(), 2u);
  EXPECT_EQ(Channel(t.mips[1].texels[0], 0), 128u);  // 127.5 rounds up
  EXPECT_EQ(Channel(t.mips[1].texels[0], 1), 25u);
  EXPECT_EQ(Channel(t.mips[1].texels[0], 2), 128u);
  EXPECT_EQ(Channel(t.mips[1].texels[0], 3), 128u);
}

TEST(BuildMipChain, OddSizesRoundDownToOneByOne) {
  Texture t = MakeTexture(5, 3, true);
  BuildMipChain(t);
  ASSERT_EQ(t.mips.size(), 3u);
  EXPECT_EQ(t.mips[1].width, 2);
  EXPECT_EQ(t.mips[1].height, 1);
  EXPECT_EQ(t.mips[2].width, 1);
  EXPECT_EQ(t.mips[2].height, 1);
  // Level 1 texel (0, 0) uses base (0..1, 0..1); column 4 and row 2 are dropped.
  Texture one = MakeTexture(1, 4, false);
  BuildMipChain(one);
  ASSERT_EQ(one.mips.size(), 3u);
  EXPECT_EQ(one.mips[1].width, 1);
  EXPECT_EQ(one.mips[1].height, 2);
  // A dimension of 1 stays 1: level 1 texel 0 averages rows 0 and 1 of the single column.
  EXPECT_EQ(Channel(one.mips[1].texels[0], 1), 30u);  // (5 + 55) / 2
  EXPECT_EQ(Channel(one.mips[2].texels[0], 1), 80u);  // (5 + 55 + 105 + 155) / 4
  Texture single = MakeTexture(1, 1, true);
  BuildMipChain(single);
  EXPECT_EQ(single.mips.size(), 1u);
}

TEST(BuildMipChain, RebuildIsIdentical) {
  Texture a = MakeTexture(7, 6, true);
  BuildMipChain(a);
  Texture b = a;
  BuildMipChain(b);  // mips[1..] are replaced, not appended
  ASSERT_EQ(a.mips.size(), b.mips.size());
  for (size_t l = 0; l < a.mips.size(); ++l) EXPECT_EQ(a.mips[l].texels, b.mips[l].texels);
}

TEST(GenerateMissingNormals, CubeNormalsAreUnitAndOutward) {
  Mesh m = Cube();
  GenerateMissingNormals(m);
  ASSERT_EQ(m.nx.size(), 8u);
  // Vertex 0 is in both triangles of its three faces: exactly the diagonal.
  EXPECT_NEAR(m.nx[0], -1.0f / std::sqrt(3.0f), 1e-6f);
  EXPECT_NEAR(m.ny[0], -1.0f / std::sqrt(3.0f), 1e-6f);
  EXPECT_NEAR(m.nz[0], -1.0f / std::sqrt(3.0f), 1e-6f);
  for (size_t i = 0; i < 8; ++i) {
    const vec3 n(m.nx[i], m.ny[i], m.nz[i]), p(m.px[i], m.py[i], m.pz[i]);
    EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
    // Outward: within 26 degrees of the corner's diagonal (triangles, not faces, are weighted,
    // so corners on a face's split diagonal lean towards that face).
    EXPECT_GT(glm::dot(n, glm::normalize(p)), 0.9f) << "vertex " << i;
  }
}

TEST(GenerateMissingNormals, AreaWeightedAndKeepsExisting) {
  // Two triangles sharing vertex 0: a large one facing +z and a small one facing +x.
  Mesh m;
  m.px = {0, 2, 0, 0, 0};
  m.py = {0, 0, 2, 0.1f, 0};
  m.pz = {0, 0, 0, 0, 0.1f};
  m.indices = {0, 1, 2, 0, 3, 4};
  GenerateMissingNormals(m);
  const vec3 n0(m.nx[0], m.ny[0], m.nz[0]);
  // Areas 2 and 0.005: n0 = normalize(0.01, 0, 4) (the cross products are twice the areas).
  EXPECT_NEAR(n0.x, 0.01f / std::sqrt(16.0001f), 1e-6f);
  EXPECT_NEAR(n0.z, 4.0f / std::sqrt(16.0001f), 1e-6f);
  Mesh keep = m;
  keep.nx[1] = 0.0f;  // already has normals: left alone
  GenerateMissingNormals(keep);
  EXPECT_EQ(keep.nx[1], 0.0f);
  // An unused vertex still gets a unit normal.
  Mesh unused = Cube();
  unused.px.push_back(3);
  unused.py.push_back(3);
  unused.pz.push_back(3);
  GenerateMissingNormals(unused);
  EXPECT_NEAR(std::hypot(unused.nx[8], unused.ny[8], unused.nz[8]), 1.0f, 1e-6f);
}

TEST(ComputeBounds, Positions) {
  Mesh m = Cube();
  m.px[3] = 4.0f;
  ComputeBounds(m);
  EXPECT_EQ(m.bounds.lo, vec3(-0.5f));
  EXPECT_EQ(m.bounds.hi, vec3(4.0f, 0.5f, 0.5f));
  Mesh empty;
  ComputeBounds(empty);
  EXPECT_TRUE(empty.bounds.Empty());
}

void ExpectInvalid(const Scene& s, const std::string& fragment) {
  try {
    ValidateScene(s, "where.glb");
    ADD_FAILURE() << "no error; expected one mentioning \"" << fragment << "\"";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("where.glb"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(ValidateScene, AcceptsAValidScene) {
  Scene s = OneMeshScene();
  Texture t = MakeTexture(3, 2, true);
  BuildMipChain(t);
  s.textures.push_back(t);
  s.materials[0].baseColorTexture = 0;
  s.cameras.push_back(Camera::LookAt("c", dvec3(0, 0, 5), dvec3(0), dvec3(0, 1, 0), 45));
  s.sun = Sun{};
  EXPECT_NO_THROW(ValidateScene(s, "ok"));
}

TEST(ValidateScene, RejectsEachProblem) {
  {
    Scene s = OneMeshScene();
    s.meshes[0].indices[4] = 8;
    ExpectInvalid(s, "index 4 = 8 >= vertex count 8");
  }
  {
    Scene s = OneMeshScene();
    s.meshes[0].py[2] = std::nanf("");
    ExpectInvalid(s, "non-finite position");
  }
  {
    Scene s = OneMeshScene();
    s.meshes[0].px[5] = std::numeric_limits<float>::infinity();
    ExpectInvalid(s, "non-finite position");
  }
  {
    Scene s = OneMeshScene();
    s.meshes[0].px[1] = 1e8f;
    ExpectInvalid(s, "from the origin");
  }
  {
    // 1e4 m in object space, scaled by 1e4 into world space: 1e8 m.
    Scene s = OneMeshScene();
    s.meshes[0].px[1] = 1e4f;
    EXPECT_NO_THROW(ValidateScene(s, "ok"));
    s.instances[0].worldFromObject = glm::scale(dmat4(1.0), dvec3(1e4));
    ExpectInvalid(s, "from the origin in world space");
  }
  {
    Scene s = OneMeshScene();
    s.instances[0].worldFromObject = glm::translate(dmat4(1.0), dvec3(0, 9.9e6, 0));
    EXPECT_NO_THROW(ValidateScene(s, "ok"));
    s.instances[0].worldFromObject = glm::translate(dmat4(1.0), dvec3(0, 1.1e7, 0));
    ExpectInvalid(s, "limit 1e7 m");
  }
  {
    Scene s = OneMeshScene();
    s.meshes[0].nx[0] = 2.0f;
    ExpectInvalid(s, "must be unit");
  }
  {
    Scene s = OneMeshScene();
    s.meshes[0].nx.clear();
    ExpectInvalid(s, "normal streams");
  }
  {
    Scene s = OneMeshScene();
    s.meshes[0].material = 3;
    ExpectInvalid(s, "material 3 does not exist");
  }
  {
    Scene s = OneMeshScene();
    s.materials[0].baseColorTexture = 0;
    ExpectInvalid(s, "texture 0 does not exist");
  }
  {
    Scene s = OneMeshScene();
    s.textures.push_back(MakeTexture(4, 4, true));  // no mip chain
    ExpectInvalid(s, "1x1");
  }
  {
    Scene s = OneMeshScene();
    s.instances[0].mesh = 1;
    ExpectInvalid(s, "mesh 1 does not exist");
  }
  {
    Scene s = OneMeshScene();
    s.meshes[0].indices.pop_back();
    ExpectInvalid(s, "not a multiple of 3");
  }
  {
    Scene s = OneMeshScene();
    s.meshes[0].u = {0, 1};
    s.meshes[0].v = {0, 1};
    ExpectInvalid(s, "uv streams");
  }
  {
    Scene s = OneMeshScene();
    Camera c;
    c.name = "bad";
    c.vfovRadians = 0;
    s.cameras.push_back(c);
    ExpectInvalid(s, "camera \"bad\"");
  }
}

}  // namespace
}  // namespace gloam
