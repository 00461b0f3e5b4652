// core/input_file.h's rules as the loaders apply them, on hostile files the tests write: URIs
// that leave the scene's folder (.., absolute, a link), files that are not regular (a FIFO that
// would block forever, a folder), JSON nested deep enough to overflow a recursive parser, and
// files that ask for more memory than the budget (an accessor of 2^30 elements with no data, a
// small PNG of 16000 x 16000 texels); and no silent wrong output: OBJ and MTL numbers read
// strictly, a scene with nothing to draw, a field of view that cannot render.
#include <gtest/gtest.h>

#include <cstring>
#include <sys/stat.h>
#include <zlib.h>

#include <filesystem>
#include <functional>

#include "core/error.h"
#include "core/input_file.h"
#include "scene/load.h"
#include "tests/scene/scene_test_files.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;
using test::GltfBuilder;
using test::json;
using test::TexturedDoc;

// Sets the process-wide policy for one test and restores the default after.
struct PolicyScope {
  explicit PolicyScope(InputPolicy p) { GlobalInputPolicy() = p; }
  ~PolicyScope() { GlobalInputPolicy() = InputPolicy{}; }
};

std::string LoadError(const fs::path& p) {
  try {
    LoadScene(p.string());
  } catch (const InputError& e) {
    return e.what();
  }
  return "(loaded)";
}

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(InputRules, GltfUrisStayInTheSceneFolder) {
  const fs::path dir = test::ScratchDir("rules-gltf-uris");
  fs::create_directories(dir / "scene");
  test::WriteBytes(dir / "secret.png", test::EncodePng(4, 4, test::Checker4x4()));
  const fs::path inside = dir / "scene";

  test::WriteText(inside / "up.gltf", TexturedDoc({{"uri", "../secret.png"}}).GltfDataUri());
  std::string e = LoadError(inside / "up.gltf");
  EXPECT_TRUE(Contains(e, "up.gltf") && Contains(e, "../secret.png") && Contains(e, "outside the scene's folder")) << e;

  test::WriteText(inside / "absolute.gltf", TexturedDoc({{"uri", (dir / "secret.png").string()}}).GltfDataUri());
  e = LoadError(inside / "absolute.gltf");
  EXPECT_TRUE(Contains(e, "absolute.gltf") && (Contains(e, "outside") || Contains(e, "absolute"))) << e;

  fs::create_symlink(dir / "secret.png", inside / "link.png");
  test::WriteText(inside / "link.gltf", TexturedDoc({{"uri", "link.png"}}).GltfDataUri());
  e = LoadError(inside / "link.gltf");
  EXPECT_TRUE(Contains(e, "link.gltf") && Contains(e, "outside the scene's folder")) << e;

  // A buffer beside the folder, named with "..".
  GltfBuilder b = TexturedDoc({{"uri", "tex.png"}});
  test::WriteBytes(inside / "tex.png", test::EncodePng(4, 4, test::Checker4x4()));
  json doc = json::parse(b.GltfWithBin(dir / "data.bin"));
  doc["buffers"][0]["uri"] = "../data.bin";
  test::WriteText(inside / "buffer.gltf", doc.dump());
  e = LoadError(inside / "buffer.gltf");
  EXPECT_TRUE(Contains(e, "buffer.gltf") && Contains(e, "../data.bin")) << e;

  // With --allow-outside-paths they load (the texture is the outside file's).
  PolicyScope allow({true, 0});
  for (const char* name : {"up.gltf", "link.gltf", "buffer.gltf"}) {
    const Scene s = LoadScene((inside / name).string());
    EXPECT_EQ(s.textures.size(), 1u) << name;
  }
}

TEST(InputRules, OnlyRegularFilesAreRead) {
  const fs::path dir = test::ScratchDir("rules-regular");
  ASSERT_EQ(mkfifo((dir / "pipe.png").c_str(), 0600), 0);
  test::WriteText(dir / "fifo.gltf", TexturedDoc({{"uri", "pipe.png"}}).GltfDataUri());
  std::string e = LoadError(dir / "fifo.gltf");  // used to block forever in open()
  EXPECT_TRUE(Contains(e, "pipe.png") && Contains(e, "not a regular file")) << e;

  fs::create_directories(dir / "folder.png");
  test::WriteText(dir / "folder.gltf", TexturedDoc({{"uri", "folder.png"}}).GltfDataUri());
  e = LoadError(dir / "folder.gltf");
  EXPECT_TRUE(Contains(e, "folder.png") && Contains(e, "folder")) << e;

  // An OBJ's map_Kd naming a folder (it gave "std::bad_alloc").
  test::WriteText(dir / "folder.mtl", "newmtl m\nKd 1 1 1\nmap_Kd folder.png\n");
  test::WriteText(dir / "folder.obj", "mtllib folder.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n");
  e = LoadError(dir / "folder.obj");
  EXPECT_TRUE(Contains(e, "folder.png: is a folder, not a file")) << e;

  ASSERT_EQ(mkfifo((dir / "scene.gltf").c_str(), 0600), 0);
  e = LoadError(dir / "scene.gltf");
  EXPECT_TRUE(Contains(e, "scene.gltf") && Contains(e, "not a regular file")) << e;
}

TEST(InputRules, DeeplyNestedJsonIsRefusedBeforeParsing) {
  const fs::path dir = test::ScratchDir("rules-nesting");
  GltfBuilder b = TexturedDoc({{"uri", "tex.png"}});
  std::string text = b.GltfDataUri();
  // 15,000 nested arrays in the asset's extras overflowed tinygltf's recursive conversion.
  const std::string deep = std::string(15000, '[') + std::string(15000, ']');
  const size_t at = text.find("\"asset\"");
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "\"extras\": " + deep + ", ");
  test::WriteText(dir / "deep.gltf", text);
  const std::string e = LoadError(dir / "deep.gltf");
  EXPECT_TRUE(Contains(e, "deep.gltf") && Contains(e, "nests")) << e;
  EXPECT_EQ(JsonNestingDepth("[[\"[[[\"]]", 9, 10), 2);  // brackets inside strings do not count
  EXPECT_EQ(JsonNestingDepth("{\"a\":[{}]}", 10, 10), 3);
}

TEST(InputRules, ObjFilesStayInTheirFolder) {
  const fs::path dir = test::ScratchDir("rules-obj");
  fs::create_directories(dir / "scene");
  test::WriteText(dir / "outside.mtl", "newmtl m\nKd 1 0 0\n");
  test::WriteBytes(dir / "secret.png", test::EncodePng(4, 4, test::Checker4x4()));
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n";
  test::WriteText(dir / "scene" / "up.obj", "mtllib ../outside.mtl\n" + tri);
  std::string e = LoadError(dir / "scene" / "up.obj");
  EXPECT_TRUE(Contains(e, "up.obj") && Contains(e, "mtllib") && Contains(e, "outside")) << e;
  test::WriteText(dir / "scene" / "abs.obj", "mtllib " + (dir / "outside.mtl").string() + "\n" + tri);
  e = LoadError(dir / "scene" / "abs.obj");
  EXPECT_TRUE(Contains(e, "abs.obj") && Contains(e, "mtllib")) << e;
  test::WriteText(dir / "scene" / "tex.mtl", "newmtl m\nKd 1 1 1\nmap_Kd ../secret.png\n");
  test::WriteText(dir / "scene" / "tex.obj", "mtllib tex.mtl\n" + tri);
  e = LoadError(dir / "scene" / "tex.obj");
  EXPECT_TRUE(Contains(e, "tex.mtl") && Contains(e, "map_Kd") && Contains(e, "outside")) << e;
}

// A PNG of w x h grey texels, all 0, deflated row by row (a 16000 x 16000 one is under 1 MB).
std::vector<uint8_t> ZeroPng(uint32_t w, uint32_t h) {
  std::vector<uint8_t> idat(compressBound(uLong(w + 1) * 64) + 1024);
  std::vector<uint8_t> out;
  z_stream z{};
  deflateInit(&z, 1);
  const std::vector<uint8_t> row(w + 1, 0);  // filter byte 0, then the texels
  std::vector<uint8_t> compressed;
  for (uint32_t y = 0; y < h; ++y) {
    z.next_in = const_cast<Bytef*>(row.data());
    z.avail_in = uInt(row.size());
    do {
      z.next_out = idat.data();
      z.avail_out = uInt(idat.size());
      deflate(&z, y + 1 == h ? Z_FINISH : Z_NO_FLUSH);
      compressed.insert(compressed.end(), idat.data(), idat.data() + (idat.size() - z.avail_out));
    } while (z.avail_out == 0 || (y + 1 == h && z.avail_in > 0));
  }
  deflateEnd(&z);
  auto be32 = [&](std::vector<uint8_t>& v, uint32_t x) {
    for (int i = 3; i >= 0; --i) v.push_back(uint8_t(x >> (8 * i)));
  };
  auto chunk = [&](const char* type, const std::vector<uint8_t>& data) {
    be32(out, uint32_t(data.size()));
    std::vector<uint8_t> body(type, type + 4);
    body.insert(body.end(), data.begin(), data.end());
    out.insert(out.end(), body.begin(), body.end());
    be32(out, uint32_t(crc32(0, body.data(), uInt(body.size()))));
  };
  const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  out.assign(sig, sig + 8);
  std::vector<uint8_t> ihdr;
  be32(ihdr, w);
  be32(ihdr, h);
  ihdr.insert(ihdr.end(), {8, 0, 0, 0, 0});  // 8-bit grey
  chunk("IHDR", ihdr);
  chunk("IDAT", compressed);
  chunk("IEND", {});
  return out;
}

TEST(InputRules, MemoryBudgetIsCheckedBeforeAllocating) {
  const fs::path dir = test::ScratchDir("rules-memory");
  PolicyScope budget({false, uint64_t(1) << 30});  // 1 GiB, whatever the machine has
  // An 11 KB-sized document: POSITION of 2^30 elements and no buffer view (all zeros, legal).
  GltfBuilder b;
  const uint32_t word = 0;
  b.AddView(&word, 4);  // a buffer to hold, unused
  b.doc["accessors"].push_back({{"componentType", 5126}, {"count", 1u << 30}, {"type", "VEC3"}});
  b.doc["meshes"].push_back({{"primitives", json::array({{{"attributes", {{"POSITION", 0}}}}})}});
  b.doc["nodes"].push_back({{"mesh", 0}});
  b.doc["scenes"] = json::array({{{"nodes", {0}}}});
  test::WriteText(dir / "huge.gltf", b.GltfDataUri());
  std::string e = LoadError(dir / "huge.gltf");
  EXPECT_TRUE(Contains(e, "huge.gltf") && Contains(e, "POSITION") && Contains(e, "memory budget")) << e;

  // A PNG well under 1 MB that decodes to 16000 x 16000 texels (1 GB of RGBA8, 3.4 GB with copies).
  test::WriteBytes(dir / "zeros.png", ZeroPng(16000, 16000));
  EXPECT_LT(fs::file_size(dir / "zeros.png"), 2u << 20);
  test::WriteText(dir / "bigtex.gltf", TexturedDoc({{"uri", "zeros.png"}}).GltfDataUri());
  e = LoadError(dir / "bigtex.gltf");
  EXPECT_TRUE(Contains(e, "bigtex.gltf") && Contains(e, "16000 x 16000") && Contains(e, "memory budget")) << e;
  test::WriteText(dir / "bigtex.mtl", "newmtl m\nKd 1 1 1\nmap_Kd zeros.png\n");
  test::WriteText(dir / "bigtex.obj", "mtllib bigtex.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n");
  e = LoadError(dir / "bigtex.obj");
  EXPECT_TRUE(Contains(e, "zeros.png") && Contains(e, "16000 x 16000") && Contains(e, "memory budget")) << e;

  // A thin texture well inside the budget but taller than any GPU samples (a fuzz finding: a
  // 300-byte PNG that claimed 4 x 655364 texels took 4 s to decode).
  test::WriteBytes(dir / "tall.png", ZeroPng(4, 20000));
  test::WriteText(dir / "tall.gltf", TexturedDoc({{"uri", "tall.png"}}).GltfDataUri());
  e = LoadError(dir / "tall.gltf");
  EXPECT_TRUE(Contains(e, "tall.gltf") && Contains(e, "4 x 20000 texels, more than 16384 on a side")) << e;
  test::WriteText(dir / "tall.mtl", "newmtl m\nKd 1 1 1\nmap_Kd tall.png\n");
  test::WriteText(dir / "tall.obj", "mtllib tall.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n");
  e = LoadError(dir / "tall.obj");
  EXPECT_TRUE(Contains(e, "tall.png") && Contains(e, "4 x 20000 texels, more than 16384 on a side")) << e;
}

TEST(StrictInput, ObjAndMtlNumbersAreReadStrictly) {
  const fs::path dir = test::ScratchDir("strict-obj");
  const struct {
    const char* obj;
    const char* mention;
  } cases[] = {
      {"v nan nan nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1"},  // tinyobjloader made it 0
      {"v 0 0 0\nv 1 0 0\nv 0 1 x\nf 1 2 3\n", "line 3"},
      {"v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", "line 2"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 inf\nf 1//1 2//1 3//1\n", "line 4"},
      {"v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n", "line 2"},
      // Indices as written, never wrapped (tinyobjloader made 4294967299 index 3).
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967299\n", "line 4: \"f\" index \"4294967299\" is not an index"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -2147483649\n", "index \"-2147483649\""},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", "index \"99999999999999999999\""},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/x 3/1\n", "index \"x\""},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 0 3\n", "index \"0\""},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3.5\n", "index \"3.5\""},
      // Lone carriage returns end lines, for tinyobjloader and for these checks alike.
      {"v 0 0 0\rv nan 0 0\rv 0 1 0\rf 1 2 3\r", "line 2: \"v\" component \"nan\""},
  };
  int k = 0;
  for (const auto& c : cases) {
    const fs::path p = dir / ("bad" + std::to_string(k++) + ".obj");
    test::WriteText(p, c.obj);
    const std::string e = LoadError(p);
    EXPECT_TRUE(Contains(e, p.filename().string()) && Contains(e, c.mention)) << c.obj << " -> " << e;
  }
  test::WriteText(dir / "bad.mtl", "newmtl m\nKd 1 nan 0\n");
  test::WriteText(dir / "mtl.obj", "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
  const std::string e = LoadError(dir / "mtl.obj");
  EXPECT_TRUE(Contains(e, "bad.mtl") && Contains(e, "line 2") && Contains(e, "Kd")) << e;
  // Comments, w, vertex colours, relative and slashed indices are fine.
  test::WriteText(dir / "good.obj", "# c\nv 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\nv 0 1 0 # end\nvt 0.5\nvn 0 0 1\n"
                                    "f 1 2 3\nf -3 -2 -1\nf 1//1 2//1 3//1\nf 1/1/1 2/1/1 3/1/1\n"
                                    "vw 1 1e380 0.5\n");  // skin weights: ignored (tinyobjloader's cast was UB)
  EXPECT_EQ(LoadScene((dir / "good.obj").string()).meshes.size(), 1u);
  // A file that fails gets Gloam's one line, not the parser's warnings before it.
  test::WriteText(dir / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 5\n");
  testing::internal::CaptureStderr();
  const std::string range = LoadError(dir / "range.obj");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_TRUE(Contains(range, "range.obj") && Contains(range, "vertex index")) << range;
}

TEST(StrictInput, NothingToDrawIsAnErrorUnlessAllowed) {
  const fs::path dir = test::ScratchDir("strict-empty");
  std::vector<uint8_t> noise(4096);
  uint32_t x = 12345;
  for (uint8_t& b : noise) b = uint8_t((x = x * 1664525u + 1013904223u) >> 24);
  test::WriteBytes(dir / "noise.obj", noise);
  test::WriteText(dir / "empty.obj", "");
  // "v 0 0 0 ..." in UTF-16: every other byte is 0, and no line starts with a keyword.
  const std::string ascii = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  std::vector<uint8_t> utf16 = {0xFF, 0xFE};
  for (char c : ascii) utf16.insert(utf16.end(), {uint8_t(c), 0});
  test::WriteBytes(dir / "utf16.obj", utf16);
  GltfBuilder b;
  const uint32_t word = 0;
  b.AddView(&word, 4);
  b.doc["nodes"].push_back({{"name", "nothing"}});
  b.doc["scenes"] = json::array({{{"nodes", {0}}}});
  test::WriteText(dir / "nodes.gltf", b.GltfDataUri());
  for (const char* name : {"empty.obj", "nodes.gltf"}) {
    const std::string e = LoadError(dir / name);
    EXPECT_TRUE(Contains(e, name) && Contains(e, "nothing to draw")) << name << ": " << e;
  }
  // Binary bytes are not a text OBJ at all (a NUL byte), whatever --allow-empty says.
  for (const char* name : {"noise.obj", "utf16.obj"}) {
    const std::string e = LoadError(dir / name);
    EXPECT_TRUE(Contains(e, name) && Contains(e, "a NUL byte: binary data, not a text OBJ file")) << name << ": " << e;
  }
  InputPolicy p;
  p.allowEmptyScene = true;
  PolicyScope allow(p);
  EXPECT_EQ(LoadScene((dir / "empty.obj").string()).instances.size(), 0u);
}

TEST(StrictInput, FieldOfViewMustRender) {
  const fs::path dir = test::ScratchDir("strict-fov");
  for (const double yfov : {1e-11, 3.1415})  // 1e-9 degrees rendered nothing; 179.99 degrees
  {
    GltfBuilder b = TexturedDoc({{"uri", "tex.png"}});
    test::WriteBytes(dir / "tex.png", test::EncodePng(4, 4, test::Checker4x4()));
    b.doc["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", yfov}, {"znear", 0.1}}}}});
    b.doc["nodes"].push_back({{"camera", 0}});
    b.doc["scenes"][0]["nodes"].push_back(1);
    test::WriteText(dir / "cam.gltf", b.GltfDataUri());
    const std::string e = LoadError(dir / "cam.gltf");
    EXPECT_TRUE(Contains(e, "cam.gltf") && Contains(e, "field of view")) << yfov << ": " << e;
  }
}

// tinygltf drops a negative or fractional offset, stride or count (the field keeps its default):
// Gloam refuses them, naming the field.
TEST(StrictInput, GltfIntegerFieldsTinygltfDrops) {
  const fs::path dir = test::ScratchDir("strict-gltf-ints");
  test::WriteBytes(dir / "tex.png", test::EncodePng(4, 4, test::Checker4x4()));
  const struct {
    const char* array;
    const char* field;
    json value;
  } cases[] = {{"bufferViews", "byteOffset", -4}, {"bufferViews", "byteStride", 12.5},
               {"accessors", "byteOffset", -12}, {"accessors", "count", 3.5}};
  for (const auto& c : cases) {
    json doc = json::parse(TexturedDoc({{"uri", "tex.png"}}).GltfDataUri());
    doc[c.array][0][c.field] = c.value;
    test::WriteText(dir / "bad.gltf", doc.dump());
    const std::string e = LoadError(dir / "bad.gltf");
    EXPECT_TRUE(Contains(e, "bad.gltf") && Contains(e, std::string(c.array) + "[0]." + c.field) &&
                Contains(e, "non-negative integer"))
        << c.field << ": " << e;
  }
  // Indices into the document (the probe: a node, camera or texture was silently dropped).
  const struct {
    std::function<void(json&)> edit;
    const char* mention;
  } indices[] = {
      {[](json& d) { d["scenes"][0]["nodes"] = {0, 1.5}; }, "scenes[0].nodes[1]"},
      {[](json& d) { d["nodes"][0]["mesh"] = 0.5; }, "nodes[0].mesh"},
      {[](json& d) { d["nodes"][0]["children"] = {-1}; }, "nodes[0].children[0]"},
      {[](json& d) { d["scene"] = -2; }, "scene is -2"},
      {[](json& d) { d["scene"] = 1e23; }, "scene is"},
      {[](json& d) { d["textures"][0]["source"] = 0.5; }, "textures[0].source"},
      {[](json& d) { d["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = 0.5; },
       "materials[0].pbrMetallicRoughness.baseColorTexture.index"},
  };
  for (const auto& c : indices) {
    json doc = json::parse(TexturedDoc({{"uri", "tex.png"}}).GltfDataUri());
    c.edit(doc);
    test::WriteText(dir / "index.gltf", doc.dump());
    const std::string e = LoadError(dir / "index.gltf");
    EXPECT_TRUE(Contains(e, "index.gltf") && Contains(e, c.mention) && Contains(e, "non-negative integer"))
        << c.mention << ": " << e;
  }
}

// Cases of the hostile-input probe of 2026-12-18 (each loaded silently wrong or without bound).
TEST(InputRules, ProbeFindingsAreErrors) {
  const fs::path dir = test::ScratchDir("rules-probe");
  // Instancing: 1,000 nodes of a 100,000-vertex mesh need 2 GB of per-frame vertices.
  {
    PolicyScope budget({false, uint64_t(1) << 30});
    GltfBuilder b;
    std::vector<float> pos(3 * 100000);
    for (size_t i = 0; i < pos.size(); ++i) pos[i] = float(i % 977) * 0.001f;
    std::vector<uint32_t> idx(3 * 33333);
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = uint32_t(i);
    const int p = b.AddFloats(pos, "VEC3", 100000), ix = b.AddIndices32(idx);
    b.doc["meshes"].push_back({{"primitives", json::array({{{"attributes", {{"POSITION", p}}}, {"indices", ix}}})}});
    json roots = json::array();
    for (int i = 0; i < 1000; ++i) {
      b.doc["nodes"].push_back({{"mesh", 0}, {"translation", {float(i), 0.0f, 0.0f}}});
      roots.push_back(i);
    }
    b.doc["scenes"] = json::array({{{"nodes", roots}}});
    test::WriteText(dir / "instances.gltf", b.GltfWithBin(dir / "instances.bin"));
    const std::string e = LoadError(dir / "instances.gltf");
    EXPECT_TRUE(Contains(e, "instances.gltf") && Contains(e, "100000000 instanced vertices") &&
                Contains(e, "memory budget")) << e;
  }
  // OBJ: hexadecimal numbers (tinyobjloader read them as 0) and NUL bytes (it dropped the rest
  // of the line).
  test::WriteText(dir / "hex.obj", "v 0 0x2 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  std::string e = LoadError(dir / "hex.obj");
  EXPECT_TRUE(Contains(e, "hex.obj") && Contains(e, "line 1") && Contains(e, "\"0x2\" is not a finite number")) << e;
  test::WriteBytes(dir / "nul.obj", std::vector<uint8_t>{'v', ' ', '0', ' ', '2', 0, ' ', '5', '\n'});
  e = LoadError(dir / "nul.obj");
  EXPECT_TRUE(Contains(e, "nul.obj: line 1: a NUL byte")) << e;
  // A 19-byte PNM named .png (stb_image decoded 16384 x 16384 texels from nothing).
  test::WriteText(dir / "pnm.png", "P6\n16384 16384\n255\n");
  test::WriteText(dir / "pnm.gltf", TexturedDoc({{"uri", "pnm.png"}}).GltfDataUri());
  e = LoadError(dir / "pnm.gltf");
  EXPECT_TRUE(Contains(e, "pnm.gltf") && Contains(e, "not a PNG or JPEG image")) << e;
  test::WriteText(dir / "pnm.mtl", "newmtl m\nKd 1 1 1\nmap_Kd pnm.png\n");
  test::WriteText(dir / "pnm.obj", "mtllib pnm.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n");
  e = LoadError(dir / "pnm.obj");
  EXPECT_TRUE(Contains(e, "pnm.png: not a PNG, JPEG, BMP or TGA image")) << e;
  // A PNG chunk claiming 1.6 GB in a tiny file (stb_image allocated it before reading: a fuzz
  // finding, 6 s under ASan).
  {
    std::vector<uint8_t> png = test::EncodePng(4, 4, test::Checker4x4());
    const uint32_t claim = 1651318811u;
    const uint8_t be[4] = {uint8_t(claim >> 24), uint8_t(claim >> 16), uint8_t(claim >> 8), uint8_t(claim)};
    std::copy(be, be + 4, png.begin() + 33);  // the chunk after IHDR (8 + 25 bytes)
    test::WriteBytes(dir / "claims.png", png);
    test::WriteText(dir / "claims.gltf", TexturedDoc({{"uri", "claims.png"}}).GltfDataUri());
    e = LoadError(dir / "claims.gltf");
    EXPECT_TRUE(Contains(e, "claims.gltf") && Contains(e, "PNG chunk 1 claims 1651318811 bytes")) << e;
    test::WriteText(dir / "claims.mtl", "newmtl m\nKd 1 1 1\nmap_Kd claims.png\n");
    test::WriteText(dir / "claims.obj", "mtllib claims.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n");
    e = LoadError(dir / "claims.obj");
    EXPECT_TRUE(Contains(e, "claims.png: PNG chunk 1 claims 1651318811 bytes")) << e;
  }
  // A cameras.json that links out of the scene's folder.
  fs::create_directories(dir / "linked");
  test::WriteText(dir / "outside-cameras.json", "{\"cameras\": []}");
  {
    GltfBuilder t;
    const int p = t.AddFloats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    t.doc["meshes"].push_back({{"primitives", json::array({{{"attributes", {{"POSITION", p}}}}})}});
    t.doc["nodes"].push_back({{"mesh", 0}});
    t.doc["scenes"] = json::array({{{"nodes", {0}}}});
    test::WriteText(dir / "linked" / "quad.gltf", t.GltfDataUri());
  }
  fs::create_symlink(fs::absolute(dir / "outside-cameras.json"), dir / "linked" / "cameras.json");
  e = LoadError(dir / "linked" / "quad.gltf");
  EXPECT_TRUE(Contains(e, "cameras.json") && Contains(e, "outside the scene's folder")) << e;
}

// Values that loaded and rendered wrong (the probe of 2026-12-18): material factors outside
// glTF's ranges, light values that overflow float in the passes (a 3e38 emitter gave NaN pixels),
// cameras that render nothing (a near plane of 1e-300 m, a position 1e30 m away, orthographic
// extents of 1e-30 m), projective node matrices, triangles that all collapse, a glTF 1.0 file,
// an unknown primitive mode and a light range that rounds to "infinite".
TEST(StrictInput, ValuesOutsideTheirRangesAreErrors) {
  const fs::path dir = test::ScratchDir("strict-ranges");
  test::WriteBytes(dir / "tex.png", test::EncodePng(4, 4, test::Checker4x4()));
  const struct {
    const char* name;
    std::function<void(json&)> edit;
    const char* mention;
  } cases[] = {
      {"base", [](json& d) { d["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = {-0.5, 1, 1, 1}; },
       "baseColorFactor -0.5"},
      {"metallic", [](json& d) { d["materials"][0]["pbrMetallicRoughness"]["metallicFactor"] = 5; }, "metallicFactor 5"},
      {"rough", [](json& d) { d["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = -3; }, "roughnessFactor -3"},
      {"cutoff", [](json& d) { d["materials"][0]["alphaCutoff"] = -1; }, "alphaCutoff -1"},
      {"emissive", [](json& d) { d["materials"][0]["emissiveFactor"] = {3e38, 0, 0}; }, "emissiveFactor"},
      {"strength",
       [](json& d) {
         d["materials"][0]["emissiveFactor"] = {1, 1, 1};
         d["materials"][0]["extensions"] = {{"KHR_materials_emissive_strength", {{"emissiveStrength", 3e38}}}};
       },
       "emissiveStrength"},
      {"znear-tiny",
       [](json& d) {
         d["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 1e-300}}}}});
         d["nodes"].push_back({{"camera", 0}});
         d["scenes"][0]["nodes"].push_back(1);
       },
       "zNear"},
      {"znear-huge",
       [](json& d) {
         d["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 1e300}}}}});
         d["nodes"].push_back({{"camera", 0}});
         d["scenes"][0]["nodes"].push_back(1);
       },
       "zNear"},
      {"far-camera",
       [](json& d) {
         d["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}}}}});
         d["nodes"].push_back({{"camera", 0}, {"translation", {1e30, 0, 0}}});
         d["scenes"][0]["nodes"].push_back(1);
       },
       "limit 1e7 m"},
      {"ortho",
       [](json& d) {
         d["cameras"] = json::array(
             {{{"type", "orthographic"}, {"orthographic", {{"xmag", 1e-30}, {"ymag", 1}, {"znear", 0}, {"zfar", 10}}}}});
         d["nodes"].push_back({{"camera", 0}});
         d["scenes"][0]["nodes"].push_back(1);
       },
       "orthographic extent"},
      {"projective", [](json& d) { d["nodes"][0]["matrix"] = {1, 0, 0, 0.5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; },
       "not affine"},
      {"zero-scale", [](json& d) { d["nodes"][0]["scale"] = {0, 1, 1}; }, "nothing to draw: all 2 instanced triangles have zero area"},
      {"no-data",
       [](json& d) {
         d["accessors"][0].erase("bufferView");
       },
       "nothing to draw"},
      {"version", [](json& d) { d["asset"]["version"] = "1.0"; }, "asset.version is \"1.0\""},
      {"mode", [](json& d) { d["meshes"][0]["primitives"][0]["mode"] = 99; }, "mode 99 is not a glTF primitive mode"},
      {"range",
       [](json& d) {
         d["extensionsUsed"] = {"KHR_lights_punctual"};
         d["extensions"] = {{"KHR_lights_punctual", {{"lights", json::array({{{"type", "point"}, {"range", 1e-50}}})}}}};
         d["nodes"].push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
         d["scenes"][0]["nodes"].push_back(1);
       },
       "is below 1e-6 m"},
  };
  for (const auto& c : cases) {
    json doc = json::parse(TexturedDoc({{"uri", "tex.png"}}).GltfDataUri());
    c.edit(doc);
    const std::string file = std::string(c.name) + ".gltf";
    test::WriteText(dir / file, doc.dump());
    const std::string e = LoadError(dir / file);
    EXPECT_TRUE(Contains(e, file) && Contains(e, c.mention)) << c.name << ": " << e;
  }
  // The limits themselves load.
  {
    json doc = json::parse(TexturedDoc({{"uri", "tex.png"}}).GltfDataUri());
    doc["materials"][0]["emissiveFactor"] = {1, 1, 1};
    doc["materials"][0]["extensions"] = {{"KHR_materials_emissive_strength", {{"emissiveStrength", 1e12}}}};
    test::WriteText(dir / "limit.gltf", doc.dump());
    EXPECT_EQ(LoadError(dir / "limit.gltf"), "(loaded)");
  }
  // OBJ and MTL: the same ranges, naming the line.
  test::WriteText(dir / "kd.mtl", "newmtl m\nKd -1 0.5 0.5\n");
  test::WriteText(dir / "kd.obj", "mtllib kd.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
  std::string e = LoadError(dir / "kd.obj");
  EXPECT_TRUE(Contains(e, "kd.mtl: line 2: \"Kd\" component -1 is outside [0, 1]")) << e;
  test::WriteText(dir / "ke.mtl", "newmtl m\nKd 1 1 1\nKe 3e38 0 0\n");
  test::WriteText(dir / "ke.obj", "mtllib ke.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
  e = LoadError(dir / "ke.obj");
  EXPECT_TRUE(Contains(e, "ke.mtl: line 3: \"Ke\" component 3e38 is outside [0, 1e12]")) << e;
  test::WriteText(dir / "colour.obj", "v 0 0 0 -5 0 0\nv 1 0 0 1 1 1\nv 0 1 0 1 1 1\nf 1 2 3\n");
  e = LoadError(dir / "colour.obj");
  EXPECT_TRUE(Contains(e, "colour.obj") && Contains(e, "vertex 0 has the colour component -5")) << e;
  test::WriteText(dir / "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  e = LoadError(dir / "flat.obj");
  EXPECT_TRUE(Contains(e, "flat.obj: has nothing to draw: all 1 instanced triangles have zero area")) << e;
}

// The glTF spec: a loader ignores chunks of unknown types (tinygltf took the chunk after JSON as
// BIN whatever its type, so a valid file failed).
TEST(InputRules, GlbChunksOfUnknownTypesAreIgnored) {
  const fs::path dir = test::ScratchDir("rules-glb-chunks");
  GltfBuilder b;
  const int p = b.AddFloats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  b.doc["meshes"].push_back({{"primitives", json::array({{{"attributes", {{"POSITION", p}}}}})}});
  b.doc["nodes"].push_back({{"mesh", 0}});
  b.doc["scenes"] = json::array({{{"nodes", {0}}}});
  std::vector<uint8_t> glb = b.Glb();
  uint32_t jsonLength;
  std::memcpy(&jsonLength, &glb[12], 4);
  const size_t binAt = 20 + jsonLength;
  const std::vector<uint8_t> extra = {8, 0, 0, 0, 'X', 'T', 'R', 'A', 1, 2, 3, 4, 5, 6, 7, 8};
  glb.insert(glb.begin() + long(binAt), extra.begin(), extra.end());
  const uint32_t total = uint32_t(glb.size());
  std::memcpy(&glb[8], &total, 4);
  test::WriteBytes(dir / "extra.glb", glb);
  const Scene scene = LoadScene((dir / "extra.glb").string());
  ASSERT_EQ(scene.meshes.size(), 1u);
  EXPECT_EQ(scene.meshes[0].px[1], 1.0f);
}

}  // namespace
}  // namespace gloam
