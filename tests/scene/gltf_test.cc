// glTF loader tests on documents the tests write themselves (ScratchDir): hierarchy and
// instancing, materials, cameras, strided and normalized accessors, textures and mips, and every
// kind of bad input the loader must reject with an InputError naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/color.h"
#include "core/error.h"
#include "scene/load.h"
#include "tests/scene/scene_test_files.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;
using test::Checker4x4;
using test::GltfBuilder;
using test::TexturedDoc;
using test::json;

void ExpectMatrixNear(const dmat4& a, const dmat4& b, double tol = 1e-12) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(a[c][r], b[c][r], tol) << "element [" << c << "][" << r << "]";
}

// The message of the InputError that loading `p` throws, or "" (and a test failure) if none.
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
  EXPECT_NE(what.find(p.filename().string()), std::string::npos) << what;
  EXPECT_NE(what.find(fragment), std::string::npos) << "expected \"" << fragment << "\" in: " << what;
}

const float kS45 = 0.70710678118654752f;

// Root "root" (translate (10,0,0), scale 2) with children "a" (translate (0,1,0)) and "b"
// (rotate 90 degrees about +Y), both using mesh 0, and "cam" (translate (0,0,5), scale 3).
// Mesh 0 has an indexed quad with normals and material 0, and a non-indexed triangle with no
// normals and no material. Node "unused" uses mesh 0 from scene 0, which is not the default.
GltfBuilder InstancedDoc() {
  GltfBuilder b;
  const int quadPos = b.AddFloats({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, "VEC3", 4);
  const int quadNrm = b.AddFloats({0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, "VEC3", 4);
  const int quadIdx = b.AddIndices16({0, 1, 2, 0, 2, 3});
  const int triPos = b.AddFloats({0, 0, 0, 0, 0, -1, 0, 1, 0}, "VEC3", 3);
  b.doc["meshes"].push_back(
      {{"name", "pair"},
       {"primitives",
        json::array({{{"attributes", {{"POSITION", quadPos}, {"NORMAL", quadNrm}}},
                      {"indices", quadIdx},
                      {"material", 0}},
                     {{"attributes", {{"POSITION", triPos}}}}})}});
  b.doc["materials"].push_back(
      {{"name", "paint"},
       {"pbrMetallicRoughness",
        {{"baseColorFactor", {0.2, 0.4, 0.6, 0.8}}, {"metallicFactor", 0.25},
         {"roughnessFactor", 0.75}}},
       {"emissiveFactor", {1.0, 0.5, 0.25}},
       {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 2.0}}}}},
       {"alphaMode", "MASK"},
       {"alphaCutoff", 0.3},
       {"doubleSided", true}});
  b.doc["extensionsUsed"] = {"KHR_materials_emissive_strength"};
  b.doc["nodes"] = json::array(
      {{{"name", "root"}, {"translation", {10, 0, 0}}, {"scale", {2, 2, 2}}, {"children", {1, 2, 3}}},
       {{"name", "a"}, {"mesh", 0}, {"translation", {0, 1, 0}}},
       {{"name", "b"}, {"mesh", 0}, {"rotation", {0, kS45, 0, kS45}}},
       {{"name", "cam"}, {"camera", 0}, {"translation", {0, 0, 5}}, {"scale", {3, 3, 3}}},
       {{"name", "unused"}, {"mesh", 0}}});
  b.doc["cameras"] = json::array(
      {{{"name", "persp"},
        {"type", "perspective"},
        {"perspective", {{"yfov", 0.8}, {"znear", 0.1}, {"aspectRatio", 1.5}}}}});
  b.doc["scenes"] = json::array({{{"nodes", {4}}}, {{"nodes", {0}}}});
  b.doc["scene"] = 1;
  return b;
}

void CheckInstancedScene(const Scene& s) {
  ASSERT_EQ(s.meshes.size(), 2u);  // one per (glTF mesh, primitive), shared by both nodes
  ASSERT_EQ(s.instances.size(), 4u);
  EXPECT_EQ(s.instances[0].mesh, 0u);
  EXPECT_EQ(s.instances[1].mesh, 1u);
  EXPECT_EQ(s.instances[2].mesh, 0u);
  EXPECT_EQ(s.instances[3].mesh, 1u);
  EXPECT_EQ(s.instances[0].name, "a");
  EXPECT_EQ(s.instances[2].name, "b");
  EXPECT_EQ(s.UniqueTriangleCount(), 3u);
  EXPECT_EQ(s.InstancedTriangleCount(), 6u);

  const dmat4 root = glm::scale(glm::translate(dmat4(1.0), dvec3(10, 0, 0)), dvec3(2.0));
  ExpectMatrixNear(s.instances[0].worldFromObject,
                   root * glm::translate(dmat4(1.0), dvec3(0, 1, 0)));
  ExpectMatrixNear(s.instances[1].worldFromObject, s.instances[0].worldFromObject, 0.0);
  // b: +X turns to -Z under a 90-degree rotation about +Y, then the parent's scale 2.
  const dmat4& wb = s.instances[2].worldFromObject;
  EXPECT_NEAR(wb[0][0], 0.0, 1e-7);
  EXPECT_NEAR(wb[0][2], -2.0, 1e-7);
  EXPECT_NEAR(wb[2][0], 2.0, 1e-7);
  EXPECT_NEAR(wb[1][1], 2.0, 1e-7);
  EXPECT_EQ(wb[3], glm::dvec4(10, 0, 0, 1));

  const Mesh& quad = s.meshes[0];
  EXPECT_EQ(quad.vertexCount(), 4u);
  EXPECT_EQ(quad.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(quad.nz, (std::vector<float>{1, 1, 1, 1}));
  EXPECT_EQ(quad.bounds.lo, vec3(0, 0, 0));
  EXPECT_EQ(quad.bounds.hi, vec3(1, 1, 0));
  EXPECT_TRUE(quad.u.empty());
  EXPECT_EQ(quad.material, 0u);

  const Mesh& tri = s.meshes[1];
  EXPECT_EQ(tri.indices, (std::vector<uint32_t>{0, 1, 2}));  // non-indexed: sequential
  ASSERT_EQ(tri.nx.size(), 3u);                              // generated
  for (size_t i = 0; i < 3; ++i) {
    // The triangle lies in the x = 0 plane; (0,0,0), (0,0,-1), (0,1,0) is counter-clockwise
    // seen from +X.
    EXPECT_FLOAT_EQ(tri.nx[i], 1.0f);
    EXPECT_FLOAT_EQ(tri.ny[i], 0.0f);
  }
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(tri.material, 1u);
  const Material& def = s.materials[1];
  EXPECT_EQ(def.baseColorFactor, vec4(1.0f));
  EXPECT_EQ(def.metallic, 1.0f);
  EXPECT_EQ(def.roughness, 1.0f);
  EXPECT_EQ(def.baseColorTexture, -1);

  const Material& m = s.materials[0];
  EXPECT_EQ(m.name, "paint");
  EXPECT_EQ(m.baseColorFactor, vec4(0.2f, 0.4f, 0.6f, 0.8f));
  EXPECT_EQ(m.metallic, 0.25f);
  EXPECT_EQ(m.roughness, 0.75f);
  EXPECT_EQ(m.emissive, vec3(2.0f, 1.0f, 0.5f));  // factor x KHR_materials_emissive_strength
  EXPECT_EQ(m.alphaMode, AlphaMode::Mask);
  EXPECT_FLOAT_EQ(m.alphaCutoff, 0.3f);
  EXPECT_TRUE(m.doubleSided);

  ASSERT_EQ(s.cameras.size(), 1u);
  const Camera& c = s.cameras[0];
  EXPECT_EQ(c.name, "cam");
  EXPECT_EQ(c.projection, Camera::Projection::Perspective);
  EXPECT_DOUBLE_EQ(c.vfovRadians, 0.8);
  EXPECT_DOUBLE_EQ(c.zNear, 0.1);
  EXPECT_DOUBLE_EQ(c.aspect, 1.5);
  // Scale 2 x 3 removed; translation (10,0,0) + 2 * (0,0,5).
  ExpectMatrixNear(c.worldFromView, glm::translate(dmat4(1.0), dvec3(10, 0, 10)));
}

TEST(GltfLoader, GlbInstancingHierarchyMaterialsCamera) {
  const fs::path dir = test::ScratchDir("gltf-instanced");
  test::WriteBytes(dir / "instanced.glb", InstancedDoc().Glb());
  const Scene s = LoadScene((dir / "instanced.glb").string());
  CheckInstancedScene(s);
  EXPECT_EQ(s.name, (dir / "instanced.glb").string());
  EXPECT_FALSE(s.sun.has_value());
}

TEST(GltfLoader, GltfWithDataUriAndWithBinAgree) {
  const fs::path dir = test::ScratchDir("gltf-text");
  GltfBuilder b = InstancedDoc();
  test::WriteText(dir / "embedded.gltf", b.GltfDataUri());
  test::WriteText(dir / "External.GLTF", b.GltfWithBin(dir / "external.bin"));
  CheckInstancedScene(LoadScene((dir / "embedded.gltf").string()));
  CheckInstancedScene(LoadScene((dir / "External.GLTF").string()));  // extension case-insensitive
}

TEST(GltfLoader, CamerasJsonBesideTheFileIsAdded) {
  const fs::path dir = test::ScratchDir("gltf-camjson");
  test::WriteBytes(dir / "s.glb", InstancedDoc().Glb());
  test::WriteText(dir / "cameras.json", R"({"cameras": [{"name": "extra", "position": [0, 1, 4],
      "target": [0, 1, 0], "up": [0, 1, 0], "vfov_deg": 60, "aspect": 2.0}],
      "sun": {"direction_to_sun": [0, 2, 0], "radiance_rgb": [10, 20, 30],
              "angular_diameter_deg": 1.0}})");
  const Scene s = LoadScene((dir / "s.glb").string());
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.cameras[0].name, "cam");
  EXPECT_EQ(s.cameras[1].name, "extra");
  EXPECT_DOUBLE_EQ(s.cameras[1].aspect, 2.0);
  EXPECT_NEAR(s.cameras[1].vfovRadians, 60.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(s.cameras[1].worldFromView[3], glm::dvec4(0, 1, 4, 1));
  ASSERT_TRUE(s.sun.has_value());
  EXPECT_EQ(s.sun->directionToSun, vec3(0, 1, 0));
  EXPECT_EQ(s.sun->radiance, vec3(10, 20, 30));
  EXPECT_NEAR(s.sun->angularDiameterRadians, std::numbers::pi / 180.0, 1e-7);
}

TEST(GltfLoader, OrthographicCameraAndMatrixNode) {
  const fs::path dir = test::ScratchDir("gltf-ortho");
  GltfBuilder b = InstancedDoc();
  // A node matrix (column-major): translate (1, 2, 3).
  b.doc["nodes"][3] = {{"name", ""}, {"camera", 0},
                       {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 2, 3, 1}}};
  b.doc["nodes"][0]["translation"] = {0, 0, 0};
  b.doc["nodes"][0]["scale"] = {1, 1, 1};
  b.doc["cameras"][0] = {{"name", "orthocam"},
                         {"type", "orthographic"},
                         {"orthographic", {{"xmag", 4.0}, {"ymag", 2.0}, {"znear", 0.5}, {"zfar", 50.0}}}};
  test::WriteBytes(dir / "ortho.glb", b.Glb());
  const Scene s = LoadScene((dir / "ortho.glb").string());
  ASSERT_EQ(s.cameras.size(), 1u);
  const Camera& c = s.cameras[0];
  EXPECT_EQ(c.name, "orthocam");  // the node has no name
  EXPECT_EQ(c.projection, Camera::Projection::Orthographic);
  EXPECT_EQ(c.xmag, 4.0);
  EXPECT_EQ(c.ymag, 2.0);
  EXPECT_EQ(c.zNear, 0.5);
  EXPECT_EQ(c.zFar, 50.0);
  EXPECT_EQ(c.aspect, 2.0);
  ExpectMatrixNear(c.worldFromView, glm::translate(dmat4(1.0), dvec3(1, 2, 3)));
}

// Interleaved vertices (stride 20: float position, normalized u16 uv, normalized u8 RGBA), a
// triangle strip with u8 indices, and a POINTS primitive that is skipped.
TEST(GltfLoader, StridedNormalizedAccessorsAndStrip) {
  const fs::path dir = test::ScratchDir("gltf-strided");
  GltfBuilder b;
  struct Vertex {
    float p[3];
    uint16_t uv[2];
    uint8_t rgba[4];
  };
  static_assert(sizeof(Vertex) == 20);
  const Vertex verts[4] = {{{0, 0, 0}, {0, 0}, {255, 0, 0, 255}},
                           {{1, 0, 0}, {65535, 0}, {0, 255, 0, 255}},
                           {{0, 1, 0}, {0, 65535}, {0, 0, 255, 255}},
                           {{1, 1, 0}, {32768, 65535}, {128, 128, 128, 0}}};
  const int view = b.AddView(verts, sizeof(verts), sizeof(Vertex));
  const int pos = b.AddAccessor(view, 5126, 4, "VEC3");
  const int uv = b.AddAccessor(view, 5123, 4, "VEC2", 12, true);
  const int col = b.AddAccessor(view, 5121, 4, "VEC4", 16, true);
  const uint8_t strip[4] = {0, 1, 2, 3};
  const int idx = b.AddAccessor(b.AddView(strip, 4), 5121, 4, "SCALAR");
  b.doc["meshes"].push_back(
      {{"primitives",
        json::array({{{"attributes", {{"POSITION", pos}, {"TEXCOORD_0", uv}, {"COLOR_0", col}}},
                      {"indices", idx},
                      {"mode", 5}},
                     {{"attributes", {{"POSITION", pos}}}, {"mode", 0}}})}});
  b.doc["nodes"].push_back({{"mesh", 0}});
  b.doc["scenes"] = json::array({{{"nodes", {0}}}});
  test::WriteText(dir / "strided.gltf", b.GltfDataUri());
  const Scene s = LoadScene((dir / "strided.gltf").string());
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.instances.size(), 1u);
  const Mesh& m = s.meshes[0];
  EXPECT_EQ(m.px, (std::vector<float>{0, 1, 0, 1}));
  EXPECT_EQ(m.py, (std::vector<float>{0, 0, 1, 1}));
  // Strip triangles (0,1,2), (1,3,2): both counter-clockwise seen from +Z.
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 1, 3, 2}));
  EXPECT_EQ(m.u, (std::vector<float>{0, 1, 0, 32768.0f / 65535.0f}));
  EXPECT_EQ(m.v, (std::vector<float>{0, 0, 1, 1}));
  EXPECT_EQ(m.cr, (std::vector<float>{1, 0, 0, 128.0f / 255.0f}));
  EXPECT_EQ(m.cg, (std::vector<float>{0, 1, 0, 128.0f / 255.0f}));
  EXPECT_EQ(m.cb, (std::vector<float>{0, 0, 1, 128.0f / 255.0f}));
  for (size_t i = 0; i < 4; ++i) EXPECT_FLOAT_EQ(m.nz[i], 1.0f);
}


void CheckCheckerTexture(const Scene& s, bool srgb) {
  ASSERT_EQ(s.textures.size(), 1u);
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].baseColorTexture, 0);
  const Texture& t = s.textures[0];
  EXPECT_EQ(t.srgb, srgb);
  EXPECT_EQ(t.wrapS, WrapMode::ClampToEdge);
  EXPECT_EQ(t.wrapT, WrapMode::MirroredRepeat);
  ASSERT_EQ(t.mips.size(), 3u);
  EXPECT_EQ(t.mips[0].width, 4);
  EXPECT_EQ(t.mips[0].height, 4);
  EXPECT_EQ(t.mips[0].texels, Checker4x4());  // PNG is lossless
  EXPECT_EQ(t.mips[1].width, 2);
  EXPECT_EQ(t.mips[2].width, 1);
  EXPECT_EQ(t.mips[2].height, 1);
  // Level-1 texel (0, 1): base texels x 0..1, y 2..3: red 20, 80; green 150, 220; alpha 255.
  const uint32_t texel = t.mips[1].texels[2];
  const auto avg = [&](uint8_t a, uint8_t b, uint8_t c, uint8_t d) {
    if (!srgb) return uint32_t(std::floor(((a + b) + (c + d)) / 4.0 + 0.5));
    return uint32_t(LinearToSrgb(((SrgbToLinear(a) + SrgbToLinear(b)) +
                                  (SrgbToLinear(c) + SrgbToLinear(d))) * 0.25f));
  };
  EXPECT_EQ(texel & 255, avg(20, 80, 20, 80));
  EXPECT_EQ((texel >> 8) & 255, avg(150, 150, 220, 220));
  EXPECT_EQ((texel >> 16) & 255, 200u);
  EXPECT_EQ(texel >> 24, 255u);
  // Level-1 texel (1, 0): alpha 51 (linear, 0.2) everywhere.
  EXPECT_EQ(t.mips[1].texels[1] >> 24, 51u);
  const Mesh& m = s.meshes[0];
  EXPECT_EQ(m.u, (std::vector<float>{0, 1, 1, 0}));
  EXPECT_EQ(m.v, (std::vector<float>{1, 1, 0, 0}));
}

TEST(GltfLoader, ExternalTextureAndMips) {
  const fs::path dir = test::ScratchDir("gltf-texture");
  test::WriteBytes(dir / "tex" / "checker.png", test::EncodePng(4, 4, Checker4x4()));
  test::WriteText(dir / "quad.gltf", TexturedDoc({{"uri", "tex/checker.png"}}).GltfDataUri());
  const Scene s = LoadScene((dir / "quad.gltf").string());
  CheckCheckerTexture(s, /*srgb=*/true);
  EXPECT_NE(s.textures[0].name.find("checker.png"), std::string::npos);
}

TEST(GltfLoader, EmbeddedGlbTextureAndLinearExtras) {
  const fs::path dir = test::ScratchDir("gltf-texture-glb");
  GltfBuilder b = TexturedDoc(json::object());
  const std::vector<uint8_t> png = test::EncodePng(4, 4, Checker4x4());
  const int view = b.AddView(png.data(), png.size());
  b.doc["images"][0] = {{"bufferView", view}, {"mimeType", "image/png"}, {"name", "checker"}};
  test::WriteBytes(dir / "embedded.glb", b.Glb());
  CheckCheckerTexture(LoadScene((dir / "embedded.glb").string()), true);
  // The San Miguel convention: texels are linear reflectance.
  b.doc["materials"][0]["extras"] = {{"baseColorTexture_pbrt_linear", true}};
  test::WriteBytes(dir / "linear.glb", b.Glb());
  CheckCheckerTexture(LoadScene((dir / "linear.glb").string()), false);
}

// --- Bad input ------------------------------------------------------------------------------

TEST(GltfLoaderErrors, MissingFileAndUnknownExtension) {
  const fs::path dir = test::ScratchDir("gltf-err-file");
  ExpectLoadError(dir / "absent.glb", "not found");
  ExpectLoadError(dir / "absent.obj", "not found");
  test::WriteText(dir / "scene.fbx", "whatever");
  ExpectLoadError(dir / "scene.fbx", "unknown scene file extension");
  test::WriteText(dir / "noext", "whatever");
  ExpectLoadError(dir / "noext", "unknown scene file extension");
  test::WriteText(dir / "text.glb", "{\"asset\": {\"version\": \"2.0\"}}");
  ExpectLoadError(dir / "text.glb", "bad magic");
}

TEST(GltfLoaderErrors, TruncatedGlb) {
  const fs::path dir = test::ScratchDir("gltf-err-truncated");
  const std::vector<uint8_t> full = InstancedDoc().Glb();
  for (size_t keep : {size_t(0), size_t(8), size_t(19), size_t(40), full.size() / 2,
                      full.size() - 4, full.size() - 1}) {
    const fs::path p = dir / ("cut" + std::to_string(keep) + ".glb");
    test::WriteBytes(p, std::vector<uint8_t>(full.begin(), full.begin() + long(keep)));
    ExpectLoadError(p, "truncated");
  }
}

// Every prefix of a .glb is an error, never a crash; neither is any single corrupted byte
// (which may load, when it only changes a value).
TEST(GltfLoaderErrors, TruncationAndCorruptionSweep) {
  const fs::path dir = test::ScratchDir("gltf-err-sweep");
  const std::vector<uint8_t> full = InstancedDoc().Glb();
  const fs::path p = dir / "sweep.glb";
  for (size_t keep = 0; keep < full.size(); keep += 3) {
    test::WriteBytes(p, std::vector<uint8_t>(full.begin(), full.begin() + long(keep)));
    EXPECT_THROW(LoadScene(p.string()), InputError) << "prefix of " << keep << " bytes";
  }
  int loaded = 0, rejected = 0;
  for (size_t at = 0; at < full.size(); at += 5) {
    for (uint8_t value : {uint8_t(0x00), uint8_t(0xFF), uint8_t(0x7F), uint8_t('9')}) {
      std::vector<uint8_t> bad = full;
      bad[at] = value;
      test::WriteBytes(p, bad);
      try {
        LoadScene(p.string());
        ++loaded;
      } catch (const InputError&) {
        ++rejected;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "byte " << at << " = " << int(value) << ": " << e.what();
      }
    }
  }
  EXPECT_GT(rejected, 0);
  EXPECT_GT(loaded, 0);
}

TEST(GltfLoaderErrors, BrokenJson) {
  const fs::path dir = test::ScratchDir("gltf-err-json");
  test::WriteText(dir / "broken.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [");
  ExpectLoadError(dir / "broken.gltf", "invalid glTF");
  test::WriteText(dir / "empty.gltf", "");
  ExpectLoadError(dir / "empty.gltf", "invalid glTF");
}

// A one-triangle document whose parts the error tests break.
GltfBuilder Triangle(std::vector<float> positions, std::vector<uint16_t> indices) {
  GltfBuilder b;
  const int pos = b.AddFloats(positions, "VEC3", positions.size() / 3);
  const int idx = b.AddIndices16(indices);
  b.doc["meshes"].push_back(
      {{"primitives", json::array({{{"attributes", {{"POSITION", pos}}}, {"indices", idx}}})}});
  b.doc["nodes"].push_back({{"mesh", 0}});
  b.doc["scenes"] = json::array({{{"nodes", {0}}}});
  return b;
}

TEST(GltfLoaderErrors, IndexOutOfRange) {
  const fs::path dir = test::ScratchDir("gltf-err-index");
  test::WriteBytes(dir / "index.glb", Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 7}).Glb());
  ExpectLoadError(dir / "index.glb", "index 2 = 7 >= vertex count 3");
}

TEST(GltfLoaderErrors, NonFiniteAndAbsurdPositions) {
  const fs::path dir = test::ScratchDir("gltf-err-position");
  const float nan = std::nanf("");
  test::WriteBytes(dir / "nan.glb", Triangle({0, 0, 0, nan, 0, 0, 0, 1, 0}, {0, 1, 2}).Glb());
  ExpectLoadError(dir / "nan.glb", "vertex 1 has a non-finite position");
  const float inf = std::numeric_limits<float>::infinity();
  test::WriteBytes(dir / "inf.glb", Triangle({0, 0, 0, 1, 0, 0, 0, inf, 0}, {0, 1, 2}).Glb());
  ExpectLoadError(dir / "inf.glb", "non-finite position");
  test::WriteBytes(dir / "far.glb", Triangle({0, 0, 0, 1e8f, 0, 0, 0, 1, 0}, {0, 1, 2}).Glb());
  ExpectLoadError(dir / "far.glb", "limit 1e7 m");
  // Far only in world space: 1e4 m scaled by 1e4.
  GltfBuilder b = Triangle({0, 0, 0, 1e4f, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.doc["nodes"][0]["scale"] = {1e4, 1e4, 1e4};
  test::WriteBytes(dir / "farworld.glb", b.Glb());
  ExpectLoadError(dir / "farworld.glb", "world space");
}

TEST(GltfLoaderErrors, AccessorOutOfBufferAndCountMismatch) {
  const fs::path dir = test::ScratchDir("gltf-err-accessor");
  GltfBuilder b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.doc["accessors"][0]["count"] = 100;
  test::WriteBytes(dir / "bounds.glb", b.Glb());
  ExpectLoadError(dir / "bounds.glb", "run past the end of buffer view");
  b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.doc["bufferViews"][0]["byteLength"] = 1000000;
  test::WriteBytes(dir / "view.glb", b.Glb());
  ExpectLoadError(dir / "view.glb", "outside its buffer");
  b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.doc["bufferViews"][0]["byteStride"] = 8;
  test::WriteBytes(dir / "stride.glb", b.Glb());
  EXPECT_THROW(LoadScene((dir / "stride.glb").string()), InputError);
  b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  const int nrm = b.AddFloats({0, 0, 1, 0, 0, 1}, "VEC3", 2);
  b.doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = nrm;
  test::WriteBytes(dir / "mismatch.glb", b.Glb());
  ExpectLoadError(dir / "mismatch.glb", "NORMAL has 2 elements but POSITION has 3");
}

TEST(GltfLoaderErrors, SparseAccessorRejected) {
  const fs::path dir = test::ScratchDir("gltf-err-sparse");
  GltfBuilder b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  const uint16_t sparseIdx[1] = {1};
  const float sparseVal[3] = {2, 0, 0};
  const int iv = b.AddView(sparseIdx, 2);
  const int vv = b.AddView(sparseVal, 12);
  b.doc["accessors"][0]["sparse"] = {{"count", 1},
                                     {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                     {"values", {{"bufferView", vv}}}};
  test::WriteBytes(dir / "sparse.glb", b.Glb());
  ExpectLoadError(dir / "sparse.glb", "sparse");
}

TEST(GltfLoaderErrors, MissingAndUndecodableTexture) {
  const fs::path dir = test::ScratchDir("gltf-err-texture");
  test::WriteText(dir / "missing.gltf", TexturedDoc({{"uri", "nothere.png"}}).GltfDataUri());
  ExpectLoadError(dir / "missing.gltf", "nothere.png");
  test::WriteText(dir / "garbage.png", "this is not a png");
  test::WriteText(dir / "undecodable.gltf", TexturedDoc({{"uri", "garbage.png"}}).GltfDataUri());
  ExpectLoadError(dir / "undecodable.gltf", "garbage.png");
  // An embedded image whose buffer view lies outside the buffer.
  GltfBuilder b = TexturedDoc(json::object());
  const int view = b.AddView("x", 1);
  b.doc["bufferViews"][size_t(view)]["byteLength"] = 1 << 20;
  b.doc["images"][0] = {{"bufferView", view}, {"mimeType", "image/png"}};
  test::WriteBytes(dir / "outside.glb", b.Glb());
  ExpectLoadError(dir / "outside.glb", "outside its buffer");
}

TEST(GltfLoaderErrors, NodeCycleAndBadReferences) {
  const fs::path dir = test::ScratchDir("gltf-err-nodes");
  GltfBuilder b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.doc["nodes"] = json::array({{{"children", {1}}}, {{"children", {0}}, {"mesh", 0}}});
  test::WriteBytes(dir / "cycle.glb", b.Glb());
  ExpectLoadError(dir / "cycle.glb", "reached twice");
  b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.doc["meshes"][0]["primitives"][0]["material"] = 5;
  test::WriteBytes(dir / "material.glb", b.Glb());
  EXPECT_THROW(LoadScene((dir / "material.glb").string()), InputError);
  b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  b.doc["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  test::WriteBytes(dir / "draco.glb", b.Glb());
  ExpectLoadError(dir / "draco.glb", "KHR_draco_mesh_compression");
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {

// A triangle plus the given KHR_lights_punctual lights, each on its own node with `nodes[i]`'s
// properties (translation, rotation, scale) and "extensions": {"KHR_lights_punctual": {"light": i}}.
GltfBuilder WithLights(const json& lights, const std::vector<json>& nodes, bool required = false) {
  GltfBuilder b = Triangle({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  b.doc["extensions"] = {{"KHR_lights_punctual", {{"lights", lights}}}};
  b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  if (required) b.doc["extensionsRequired"] = {"KHR_lights_punctual"};
  for (size_t i = 0; i < nodes.size(); ++i) {
    json n = nodes[i];
    if (!n.contains("extensions")) n["extensions"] = {{"KHR_lights_punctual", {{"light", i}}}};
    b.doc["nodes"].push_back(n);
    b.doc["scenes"][0]["nodes"].push_back(b.doc["nodes"].size() - 1);
  }
  return b;
}

TEST(GltfLights, PointSpotAndDirectional) {
  const fs::path dir = test::ScratchDir("gltf-lights");
  const json lights = json::array(
      {{{"type", "point"}, {"name", "bulb"}, {"color", {1.0, 0.5, 0.25}}, {"intensity", 40.0}, {"range", 12.0}},
       {{"type", "spot"}, {"intensity", 100.0}, {"spot", {{"innerConeAngle", 0.2}, {"outerConeAngle", 0.6}}}},
       {{"type", "directional"}, {"intensity", 3.0}}});
  // The spot is rotated -90 degrees about X: its -Z axis points down (-Y). The directional
  // light uses the default orientation: it shines along -Z, so the sun lies towards +Z.
  const double s = std::sqrt(0.5);
  GltfBuilder b = WithLights(lights, {{{"translation", {1.0, 2.0, 3.0}}},
                                      {{"translation", {0.0, 4.0, 0.0}}, {"rotation", {-s, 0.0, 0.0, s}}},
                                      json::object()},
                             /*required=*/true);
  test::WriteBytes(dir / "lights.glb", b.Glb());
  const Scene scene = LoadScene((dir / "lights.glb").string());
  ASSERT_EQ(scene.lights.size(), 2u);
  const PunctualLight& p = scene.lights[0];
  EXPECT_EQ(p.type, PunctualType::Point);
  EXPECT_EQ(p.name, "bulb");
  EXPECT_EQ(p.position, vec3(1, 2, 3));
  EXPECT_EQ(p.intensity, vec3(40, 20, 10));
  EXPECT_FLOAT_EQ(p.range, 12.0f);
  const PunctualLight& sp = scene.lights[1];
  EXPECT_EQ(sp.type, PunctualType::Spot);
  EXPECT_NEAR(sp.direction.x, 0.0f, 1e-6f);
  EXPECT_NEAR(sp.direction.y, -1.0f, 1e-6f);
  EXPECT_NEAR(sp.direction.z, 0.0f, 1e-6f);
  EXPECT_FLOAT_EQ(sp.innerConeAngle, 0.2f);
  EXPECT_FLOAT_EQ(sp.outerConeAngle, 0.6f);
  EXPECT_EQ(sp.range, 0.0f);  // infinite
  ASSERT_TRUE(scene.sun.has_value());
  EXPECT_NEAR(scene.sun->directionToSun.z, 1.0f, 1e-6f);
  // Its illuminance on a surface facing it is the light's intensity in lux.
  const vec3 e = SunIlluminance(*scene.sun);
  EXPECT_NEAR(e.x, 3.0f, 3e-6f);
  // LightSetup reads the same lights.
  const LightSetup setup = LightSetup::FromScene(scene);
  EXPECT_EQ(setup.punctual.size(), 2u);
  EXPECT_TRUE(setup.sun.has_value());
}

TEST(GltfLights, RecommendedWindows) {
  PunctualLight spot;
  spot.type = PunctualType::Spot;
  spot.innerConeAngle = 0.2f;
  spot.outerConeAngle = 0.6f;
  const SpotConstants c = MakeSpotConstants(spot);
  EXPECT_EQ(SpotFalloff(std::cos(0.1f), c), 1.0f);   // inside the inner cone
  EXPECT_EQ(SpotFalloff(std::cos(0.7f), c), 0.0f);   // outside the outer cone
  const float mid = std::cos(0.4f);
  const float t = (mid - std::cos(0.6f)) / (std::cos(0.2f) - std::cos(0.6f));
  EXPECT_NEAR(SpotFalloff(mid, c), t * t, 1e-6f);
  PunctualLight point;
  point.range = 10.0f;
  EXPECT_EQ(RangeWindow(0.0f, InvRange2(point)), 1.0f);
  EXPECT_NEAR(RangeWindow(25.0f, InvRange2(point)), 1.0f - 0.0625f, 1e-6f);  // d = 5: 1 - (5/10)^4
  EXPECT_EQ(RangeWindow(100.0f, InvRange2(point)), 0.0f);
  EXPECT_EQ(RangeWindow(1e12f, 0.0f), 1.0f);  // infinite range
}

TEST(GltfLightsErrors, BadLightsAreNamed) {
  const fs::path dir = test::ScratchDir("gltf-lights-err");
  struct Case {
    const char* file;
    json light;
    json node;
    const char* fragment;
  } cases[] = {
      {"negative.glb", {{"type", "point"}, {"intensity", -1.0}}, json::object(), "intensity must be finite and >= 0"},
      {"color.glb", {{"type", "point"}, {"color", {1.0, -2.0, 0.0}}}, json::object(), "color must be finite and >= 0"},
      {"order.glb", {{"type", "spot"}, {"spot", {{"innerConeAngle", 0.5}, {"outerConeAngle", 0.4}}}}, json::object(),
       "outerConeAngle must be greater than innerConeAngle"},
      {"wide.glb", {{"type", "spot"}, {"spot", {{"outerConeAngle", 2.0}}}}, json::object(), "at most pi / 2"},
      {"inner.glb", {{"type", "spot"}, {"spot", {{"innerConeAngle", -0.1}, {"outerConeAngle", 0.4}}}}, json::object(),
       "innerConeAngle must be >= 0"},
      {"scale.glb", {{"type", "spot"}, {"spot", json::object()}}, {{"scale", {1.0, 1.0, 0.0}}}, "degenerate"},
      {"type.glb", {{"type", "area"}}, json::object(), "unknown type \"area\""},
      {"far.glb", {{"type", "point"}}, {{"translation", {1e9, 0.0, 0.0}}}, "within 1e7 m"},
  };
  for (const Case& c : cases) {
    test::WriteBytes(dir / c.file, WithLights(json::array({c.light}), {c.node}).Glb());
    const std::string what = LoadError(dir / c.file);
    EXPECT_NE(what.find("light 0"), std::string::npos) << c.file << ": " << what;
    EXPECT_NE(what.find(c.fragment), std::string::npos) << c.file << ": expected \"" << c.fragment << "\" in: " << what;
  }
  // A node naming a light that does not exist, and two directional lights.
  test::WriteBytes(dir / "missing.glb",
                   WithLights(json::array({{{"type", "point"}}}),
                              {{{"extensions", {{"KHR_lights_punctual", {{"light", 3}}}}}}})
                       .Glb());
  ExpectLoadError(dir / "missing.glb", "light 3 does not exist");
  test::WriteBytes(dir / "two-suns.glb", WithLights(json::array({{{"type", "directional"}}, {{"type", "directional"}}}),
                                                    {json::object(), json::object()})
                                             .Glb());
  ExpectLoadError(dir / "two-suns.glb", "only one directional light");
}

}  // namespace
}  // namespace gloam
