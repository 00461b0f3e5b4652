// OBJ loader tests on files written into ScratchDir(): an OBJ + MTL cube (groups per material,
// MTL factors, generated normals), a textured quad with its MTL and texture in a subfolder
// (uv flip, welding, mips), and the bad inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "scene/load.h"
#include "tests/scene/scene_test_files.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

std::string LoadError(const fs::path& p) {
  try {
    LoadScene(p.string());
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return "";
  }
  ADD_FAILURE() << p << " loaded without error";
  return "";
}

void ExpectLoadError(const fs::path& p, const std::string& fragment) {
  const std::string what = LoadError(p);
  EXPECT_NE(what.find(fragment), std::string::npos) << "expected \"" << fragment << "\" in: " << what;
}

// Vertex i of the unit cube centred on the origin: bit 0 = x, bit 1 = y, bit 2 = z.
const char* kCubeObj = R"(# unit cube, faces counter-clockwise seen from outside
mtllib cube.mtl
o cube
v -0.5 -0.5 -0.5
v  0.5 -0.5 -0.5
v -0.5  0.5 -0.5
v  0.5  0.5 -0.5
v -0.5 -0.5  0.5
v  0.5 -0.5  0.5
v -0.5  0.5  0.5
v  0.5  0.5  0.5
usemtl red
f 1 3 4 2
f 5 6 8 7
f 1 5 7 3
usemtl blue
f 2 4 8 6
f 1 2 6 5
f 3 7 8 4
)";

const char* kCubeMtl = R"(newmtl red
Kd 0.8 0.1 0.1
Ke 0 0 0
Ns 10
d 0.5
newmtl blue
Kd 0.1 0.1 0.8
Ke 1 2 3
Ns 0
)";

TEST(ObjLoader, CubeWithMaterials) {
  const fs::path dir = test::ScratchDir("obj-cube");
  test::WriteText(dir / "cube.obj", kCubeObj);
  test::WriteText(dir / "cube.mtl", kCubeMtl);
  const Scene s = LoadScene((dir / "cube.obj").string());
  ASSERT_EQ(s.meshes.size(), 2u);  // one per (shape, material)
  ASSERT_EQ(s.instances.size(), 2u);
  EXPECT_EQ(s.UniqueTriangleCount(), 12u);
  EXPECT_EQ(s.InstancedTriangleCount(), 12u);
  EXPECT_TRUE(s.cameras.empty());
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(s.instances[i].mesh, i);
    EXPECT_EQ(s.instances[i].worldFromObject, dmat4(1.0));
  }
  ASSERT_EQ(s.materials.size(), 2u);
  const Material& red = s.materials[s.meshes[0].material];
  const Material& blue = s.materials[s.meshes[1].material];
  EXPECT_EQ(red.name, "red");
  EXPECT_EQ(red.baseColorFactor, vec4(0.8f, 0.1f, 0.1f, 1.0f));
  EXPECT_EQ(red.emissive, vec3(0.0f));
  EXPECT_FLOAT_EQ(red.roughness, std::sqrt(2.0f / 12.0f));
  EXPECT_EQ(red.metallic, 0.0f);
  EXPECT_FALSE(red.doubleSided);
  EXPECT_EQ(red.alphaMode, AlphaMode::Opaque);  // d 0.5 is ignored
  EXPECT_EQ(red.baseColorTexture, -1);
  EXPECT_EQ(blue.baseColorFactor, vec4(0.1f, 0.1f, 0.8f, 1.0f));
  EXPECT_EQ(blue.emissive, vec3(1, 2, 3));
  EXPECT_EQ(blue.roughness, 1.0f);
  for (const Mesh& m : s.meshes) {
    EXPECT_EQ(m.triangleCount(), 6u);
    EXPECT_EQ(m.vertexCount(), 8u);  // the 3 faces of each group touch all 8 corners once
    EXPECT_TRUE(m.u.empty());
    EXPECT_EQ(m.bounds.lo, vec3(-0.5f));
    EXPECT_EQ(m.bounds.hi, vec3(0.5f));
    ASSERT_EQ(m.nx.size(), 8u);
    for (size_t i = 0; i < 8; ++i) {
      const vec3 n(m.nx[i], m.ny[i], m.nz[i]), p(m.px[i], m.py[i], m.pz[i]);
      EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
      EXPECT_GT(glm::dot(n, glm::normalize(p)), 0.5f) << "normal points inwards";
    }
    // Every triangle faces outwards: its geometric normal agrees with the vertex normals.
    for (size_t t = 0; t < m.indices.size(); t += 3) {
      const uint32_t a = m.indices[t], b = m.indices[t + 1], c = m.indices[t + 2];
      const vec3 pa(m.px[a], m.py[a], m.pz[a]), pb(m.px[b], m.py[b], m.pz[b]),
          pc(m.px[c], m.py[c], m.pz[c]);
      const vec3 face = glm::cross(pb - pa, pc - pa);
      EXPECT_GT(glm::dot(face, (pa + pb + pc) / 3.0f), 0.0f);
    }
  }
}

std::vector<uint32_t> Gradient4x4() {
  std::vector<uint32_t> t;
  for (int i = 0; i < 16; ++i) t.push_back(uint32_t(i * 16) | uint32_t(255 - i * 8) << 8 | 0xFF800000u);
  return t;
}

TEST(ObjLoader, TexturedQuadRelativeToMtlFolderAndWelding) {
  const fs::path dir = test::ScratchDir("obj-textured");
  test::WriteText(dir / "quad.obj", R"(mtllib mat/quad.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 2
usemtl tex
f 1/1/1 2/2/1 3/3/1 4/4/1
f 1/1/1 3/3/1 4/4/1
f 1/2/1 2/2/1 3/2/1
)");
  test::WriteText(dir / "mat" / "quad.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd checker.png\n");
  test::WriteBytes(dir / "mat" / "checker.png", test::EncodePng(4, 4, Gradient4x4()));
  const Scene s = LoadScene((dir / "quad.obj").string());
  ASSERT_EQ(s.meshes.size(), 1u);
  const Mesh& m = s.meshes[0];
  EXPECT_EQ(m.triangleCount(), 4u);
  // 4 distinct (v, vt, vn) corners, the repeated ones welded, plus (1/2) and (3/2).
  EXPECT_EQ(m.vertexCount(), 6u);
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 2, 3, 4, 1, 5}));
  // OBJ v = 0 is the image's bottom row; Mesh::v follows glTF (0 = top).
  EXPECT_EQ(m.u, (std::vector<float>{0, 1, 1, 0, 1, 1}));
  EXPECT_EQ(m.v, (std::vector<float>{1, 1, 0, 0, 1, 1}));
  for (size_t i = 0; i < m.vertexCount(); ++i) EXPECT_EQ(m.nz[i], 1.0f);  // given, normalized
  ASSERT_EQ(s.textures.size(), 1u);
  const Texture& t = s.textures[0];
  EXPECT_EQ(s.materials[m.material].baseColorTexture, 0);
  EXPECT_TRUE(t.srgb);
  EXPECT_NE(t.name.find("checker.png"), std::string::npos);
  ASSERT_EQ(t.mips.size(), 3u);
  EXPECT_EQ(t.mips[0].texels, Gradient4x4());
  EXPECT_EQ(t.mips[1].width, 2);
  EXPECT_EQ(t.mips[2].width, 1);
  EXPECT_EQ(t.mips[2].texels.size(), 1u);
}

TEST(ObjLoader, NoMtlGivesDefaultMaterial) {
  const fs::path dir = test::ScratchDir("obj-nomtl");
  test::WriteText(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const Scene s = LoadScene((dir / "tri.obj").string());
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].baseColorFactor, vec4(1.0f));
  EXPECT_EQ(s.materials[0].metallic, 0.0f);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].nz, (std::vector<float>{1, 1, 1}));
}

TEST(ObjLoaderErrors, BadIndices) {
  const fs::path dir = test::ScratchDir("obj-err-index");
  test::WriteText(dir / "big.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  ExpectLoadError(dir / "big.obj", "vertex index 9 out of range (3 vertices)");
  ExpectLoadError(dir / "big.obj", "big.obj");
  test::WriteText(dir / "rel.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -9\n");
  ExpectLoadError(dir / "rel.obj", "out of range");
  test::WriteText(dir / "zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
  ExpectLoadError(dir / "zero.obj", "zero.obj");
  test::WriteText(dir / "normal.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//4\n");
  ExpectLoadError(dir / "normal.obj", "normal index 4 out of range");
  // A pentagon with a bad index: tinyobjloader's own triangulation would read out of bounds.
  test::WriteText(dir / "pentagon.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4 99\n");
  ExpectLoadError(dir / "pentagon.obj", "vertex index 99 out of range");
}

TEST(ObjLoaderErrors, AbsurdPosition) {
  const fs::path dir = test::ScratchDir("obj-err-far");
  test::WriteText(dir / "far.obj", "v 0 0 0\nv 1e8 0 0\nv 0 1 0\nf 1 2 3\n");
  ExpectLoadError(dir / "far.obj", "limit 1e7 m");
  ExpectLoadError(dir / "far.obj", "far.obj");
}

TEST(ObjLoaderErrors, MissingMtlAndTexture) {
  const fs::path dir = test::ScratchDir("obj-err-missing");
  test::WriteText(dir / "nomtl.obj", "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  ExpectLoadError(dir / "nomtl.obj", "nothere.mtl");
  ExpectLoadError(dir / "nomtl.obj", "nomtl.obj");
  test::WriteText(dir / "notex.obj", "mtllib notex.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  test::WriteText(dir / "notex.mtl", "newmtl m\nKd 1 1 1\nmap_Kd textures/missing.png\n");
  ExpectLoadError(dir / "notex.obj", "missing.png");
  ExpectLoadError(dir / "notex.obj", "not found");
  test::WriteText(dir / "textures" / "broken.png", "not a png at all");
  test::WriteText(dir / "notex.mtl", "newmtl m\nKd 1 1 1\nmap_Kd textures/broken.png\n");
  ExpectLoadError(dir / "notex.obj", "broken.png");
}

TEST(ObjLoaderErrors, MissingFile) {
  const fs::path dir = test::ScratchDir("obj-err-file");
  EXPECT_THROW(LoadObj((dir / "gone.obj").string()), InputError);
  ExpectLoadError(dir / "gone.obj", "gone.obj");
}

}  // namespace
}  // namespace gloam
