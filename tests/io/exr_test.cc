#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfTiledOutputFile.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Imath/half.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <filesystem>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>

#include "core/error.h"
#include "io/io.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

uint32_t Hash(uint32_t a) { return test::Hash32(a); }

// A G-buffer whose planes hold distinct values: finite floats of every magnitude, plus the special
// values a bit-exact format must keep (signed zero, denormal, infinities, NaN with a payload), ids
// above 2^24 (not exact as float) and kNoId.
GBuffer MakeTestGBuffer(int w, int h) {
  GBuffer g;
  g.Allocate(w, h);
  g.Clear();
  uint32_t plane = 0;
  for (Plane<float>* p : g.floatPlanes()) {
    ++plane;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const uint32_t bits = Hash(plane * 100003u + uint32_t(y * w + x));
        // Keep exponents away from all-ones except for the deliberate specials below.
        float v = std::bit_cast<float>((bits & 0x807FFFFFu) | ((bits % 250u + 2u) << 23));
        p->at(x, y) = v;
      }
  }
  g.depth.at(0, 0) = -0.0f;
  g.depth.at(1, 0) = std::numeric_limits<float>::denorm_min();
  g.normalX.at(2, 0) = std::numeric_limits<float>::infinity();
  g.normalY.at(3, 0) = -std::numeric_limits<float>::infinity();
  g.albedoR.at(4, 0) = std::bit_cast<float>(0x7FC12345u);  // quiet NaN with a payload
  uint32_t idPlane = 0;
  for (Plane<uint32_t>* p : g.idPlanes()) {
    ++idPlane;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) p->at(x, y) = Hash(idPlane * 7919u + uint32_t(y * w + x)) | 0x01000001u;
  }
  g.materialId.at(0, 0) = kNoId;
  g.instanceId.at(1, 1) = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) g.coverage.at(x, y) = uint8_t((x + y) % 3 != 0);
  return g;
}

bool SameBits(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }

std::vector<std::string> FilesIn(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string ErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("WRONG TYPE: ") + e.what();
  }
  return "NO ERROR";
}

const std::vector<std::string> kGBufferLayers = {
    "depth",    "normal.X",  "normal.Y",   "normal.Z",   "albedo.R",    "albedo.G",   "albedo.B",
    "roughness", "metalness", "materialId", "instanceId", "primitiveId", "coverage"};

// 21 x 7: the row stride (32 floats) differs from the width, so a writer ignoring the stride fails.
constexpr int kW = 21, kH = 7;

TEST(Exr, GBufferRoundTripIsBitExact) {
  const fs::path dir = test::ScratchDir("exr_roundtrip");
  const GBuffer g = MakeTestGBuffer(kW, kH);
  ASSERT_NE(g.depth.rowStride(), kW);
  const std::string path = (dir / "gbuffer.exr").string();
  WriteGBufferExr(path, g);
  EXPECT_EQ(FilesIn(dir), std::vector<std::string>{"gbuffer.exr"});  // no temp file left

  const ExrImage img = ReadExr(path);
  EXPECT_EQ(img.width, kW);
  EXPECT_EQ(img.height, kH);
  std::vector<std::string> names = img.names, expected = kGBufferLayers;
  std::sort(names.begin(), names.end());
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names, expected);

  GBuffer& gm = const_cast<GBuffer&>(g);
  const std::array<const char*, 9> floatNames = {"depth",    "normal.X", "normal.Y",  "normal.Z", "albedo.R",
                                                 "albedo.G", "albedo.B", "roughness", "metalness"};
  auto floatPlanes = gm.floatPlanes();
  for (size_t i = 0; i < floatNames.size(); ++i) {
    const Plane<float>* p = img.Find(floatNames[i]);
    ASSERT_NE(p, nullptr) << floatNames[i];
    int mismatches = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) mismatches += !SameBits(p->at(x, y), floatPlanes[i]->at(x, y));
    EXPECT_EQ(mismatches, 0) << floatNames[i];
  }
  EXPECT_TRUE(SameBits(img.Find("depth")->at(0, 0), -0.0f));
  EXPECT_EQ(std::bit_cast<uint32_t>(img.Find("albedo.R")->at(4, 0)), 0x7FC12345u);

  const std::array<const char*, 3> idNames = {"materialId", "instanceId", "primitiveId"};
  auto idPlanes = gm.idPlanes();
  for (size_t i = 0; i < idNames.size(); ++i) {
    const Plane<uint32_t> exact = ReadExrUint(path, idNames[i]);
    const Plane<float>* asFloat = img.Find(idNames[i]);
    ASSERT_NE(asFloat, nullptr);
    int mismatches = 0, floatMismatches = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        mismatches += exact.at(x, y) != idPlanes[i]->at(x, y);
        floatMismatches += asFloat->at(x, y) != float(idPlanes[i]->at(x, y));
      }
    EXPECT_EQ(mismatches, 0) << idNames[i];
    EXPECT_EQ(floatMismatches, 0) << idNames[i];
  }
  EXPECT_EQ(ReadExrUint(path, "materialId").at(0, 0), kNoId);

  const Plane<float>* cov = img.Find("coverage");
  ASSERT_NE(cov, nullptr);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) EXPECT_EQ(cov->at(x, y), (x + y) % 3 != 0 ? 1.0f : 0.0f);

  // What is in the file, seen by OpenEXR itself: scanline, ZIP, FLOAT / UINT channels.
  Imf::InputFile file(path.c_str());
  EXPECT_FALSE(file.header().hasTileDescription());
  EXPECT_EQ(file.header().compression(), Imf::ZIP_COMPRESSION);
  for (const std::string& n : kGBufferLayers) {
    const Imf::Channel* c = file.header().channels().findChannel(n);
    ASSERT_NE(c, nullptr) << n;
    const bool isId = n == "materialId" || n == "instanceId" || n == "primitiveId";
    EXPECT_EQ(c->type, isId ? Imf::UINT : Imf::FLOAT) << n;
  }
}

TEST(Exr, WriteIsDeterministicAndOverwrites) {
  const fs::path dir = test::ScratchDir("exr_determinism");
  const GBuffer g = MakeTestGBuffer(kW, kH);
  const std::string a = (dir / "a.exr").string(), b = (dir / "b.exr").string();
  WriteGBufferExr(a, g);
  std::ofstream(b) << "old content";
  WriteGBufferExr(b, g);  // replaces the existing file
  auto bytes = [](const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(f), {});
  };
  EXPECT_EQ(bytes(a), bytes(b));
  EXPECT_GT(bytes(a).size(), 100u);
}

TEST(Exr, ReadsTiledHalfFilesWithOffsetWindow) {
  // ReadExr serves `gloam compare` on files from other tools: tiled, HALF, data window off the origin.
  const fs::path dir = test::ScratchDir("exr_tiled");
  const std::string path = (dir / "tiled.exr").string();
  const Imath::Box2i display({0, 0}, {19, 9}), data({3, 2}, {12, 6});  // 10 x 5 pixels
  Imf::Header header(display, data);
  header.channels().insert("Y", Imf::Channel(Imf::HALF));
  header.channels().insert("id", Imf::Channel(Imf::UINT));
  header.setTileDescription(Imf::TileDescription(4, 4, Imf::ONE_LEVEL));
  const int w = 10, h = 5;
  std::vector<Imath::half> y(w * h);
  std::vector<uint32_t> id(w * h);
  for (int i = 0; i < w * h; ++i) {
    y[i] = Imath::half(0.25f * float(i));  // multiples of 1/4 up to 12.25: exact in half
    id[i] = uint32_t(1000 + i);
  }
  {
    Imf::TiledOutputFile out(path.c_str(), header);
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice::Make(Imf::HALF, y.data(), data, sizeof(Imath::half), sizeof(Imath::half) * w));
    fb.insert("id", Imf::Slice::Make(Imf::UINT, id.data(), data, sizeof(uint32_t), sizeof(uint32_t) * w));
    out.setFrameBuffer(fb);
    out.writeTiles(0, out.numXTiles() - 1, 0, out.numYTiles() - 1);
  }
  const ExrImage img = ReadExr(path);
  ASSERT_EQ(img.width, w);
  ASSERT_EQ(img.height, h);
  ASSERT_NE(img.Find("Y"), nullptr);
  ASSERT_NE(img.Find("id"), nullptr);
  for (int yy = 0; yy < h; ++yy)
    for (int x = 0; x < w; ++x) {
      EXPECT_EQ(img.Find("Y")->at(x, yy), 0.25f * float(yy * w + x));
      EXPECT_EQ(img.Find("id")->at(x, yy), float(1000 + yy * w + x));
    }
  EXPECT_EQ(ReadExrUint(path, "id").at(9, 4), 1049u);
  EXPECT_NE(ErrorOf([&] { ReadExrUint(path, "Y"); }).find("not UINT"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadExrUint(path, "nope"); }).find("no channel nope"), std::string::npos);
}

TEST(Exr, WriteIntoMissingFolderFailsNamingThePath) {
  const fs::path dir = test::ScratchDir("exr_missing_folder");
  const GBuffer g = MakeTestGBuffer(4, 3);
  const std::string path = (dir / "no-such-folder" / "out.exr").string();
  const std::string err = ErrorOf([&] { WriteGBufferExr(path, g); });
  EXPECT_EQ(err.rfind(path + ": ", 0), 0u) << err;
  EXPECT_TRUE(FilesIn(dir).empty());
  // A "folder" that is a regular file: fails the same way even for root.
  std::ofstream(dir / "file") << "x";
  const std::string underFile = (dir / "file" / "out.exr").string();
  const std::string err2 = ErrorOf([&] { WriteGBufferExr(underFile, g); });
  EXPECT_EQ(err2.rfind(underFile + ": ", 0), 0u) << err2;
  EXPECT_EQ(FilesIn(dir), std::vector<std::string>{"file"});
}

TEST(Exr, WriteIntoUnwritableFolderFails) {
  const fs::path dir = test::ScratchDir("exr_readonly");
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  const GBuffer g = MakeTestGBuffer(4, 3);
  const std::string path = (dir / "out.exr").string();
  const bool isRoot = ::geteuid() == 0;  // root ignores the permission bits
  const std::string err = ErrorOf([&] { WriteGBufferExr(path, g); });
  fs::permissions(dir, fs::perms::owner_all);
  if (isRoot) GTEST_SKIP() << "running as root: folder permissions are not enforced";
  EXPECT_EQ(err.rfind(path + ": ", 0), 0u) << err;
  EXPECT_TRUE(FilesIn(dir).empty());
}

TEST(Exr, FailedRenameLeavesNoTempFile) {
  // The target is an existing non-empty folder: the temp file is complete but cannot be renamed
  // over it. The error must name the path and the temp file must be gone.
  const fs::path dir = test::ScratchDir("exr_rename_fails");
  fs::create_directories(dir / "out.exr" / "inside");
  const GBuffer g = MakeTestGBuffer(4, 3);
  const std::string path = (dir / "out.exr").string();
  const std::string err = ErrorOf([&] { WriteGBufferExr(path, g); });
  EXPECT_EQ(err.rfind(path + ": ", 0), 0u) << err;
  EXPECT_EQ(FilesIn(dir), std::vector<std::string>{"out.exr"});
  EXPECT_TRUE(fs::is_directory(dir / "out.exr" / "inside"));
}

TEST(Exr, MismatchedPlaneSizesFail) {
  const fs::path dir = test::ScratchDir("exr_mismatch");
  Plane<float> a(8, 4), b(8, 5);
  Plane<uint32_t> c(7, 4);
  const std::string path = (dir / "x.exr").string();
  std::string err = ErrorOf([&] { WriteExr(path, {{"a", &a}, {"b", &b}}); });
  EXPECT_EQ(err.rfind(path + ": ", 0), 0u) << err;
  EXPECT_NE(err.find("8 x 5"), std::string::npos) << err;
  err = ErrorOf([&] { WriteExr(path, {{"a", &a}, {"c", nullptr, &c}}); });
  EXPECT_NE(err.find("7 x 4"), std::string::npos) << err;
  EXPECT_NE(ErrorOf([&] { WriteExr(path, {{"a", &a}, {"a", &a}}); }).find("duplicate"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { WriteExr(path, {{"a", &a, &c}}); }).find("exactly one"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { WriteExr(path, {}); }).find("no channels"), std::string::npos);
  EXPECT_TRUE(FilesIn(dir).empty());
}

TEST(Exr, ReadErrorsNameTheFile) {
  const fs::path dir = test::ScratchDir("exr_read_errors");
  const GBuffer g = MakeTestGBuffer(64, 40);
  const std::string good = (dir / "good.exr").string();
  WriteGBufferExr(good, g);
  std::ifstream in(good, std::ios::binary);
  const std::vector<char> bytes(std::istreambuf_iterator<char>(in), {});
  ASSERT_GT(bytes.size(), 2000u);

  auto writeBytes = [&](const std::string& name, size_t n) {
    const std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(n));
    return p;
  };
  // Cut inside the pixel data (header intact), inside the header, and right after the magic.
  for (const auto& [name, n] : std::map<std::string, size_t>{
           {"half.exr", bytes.size() / 2}, {"last-byte.exr", bytes.size() - 1}, {"header.exr", 40}, {"magic.exr", 4}}) {
    const std::string p = writeBytes(name, n);
    const std::string err = ErrorOf([&] { ReadExr(p); });
    EXPECT_EQ(err.rfind(p + ": ", 0), 0u) << name << ": " << err;
    const std::string errU = ErrorOf([&] { ReadExrUint(p, "materialId"); });
    EXPECT_EQ(errU.rfind(p + ": ", 0), 0u) << name << ": " << errU;
  }
  const std::string garbage = (dir / "garbage.exr").string();
  std::ofstream(garbage) << "this is not an EXR file at all, just some text";
  EXPECT_EQ(ErrorOf([&] { ReadExr(garbage); }).rfind(garbage + ": ", 0), 0u);

  const std::string missing = (dir / "missing.exr").string();
  EXPECT_EQ(ErrorOf([&] { ReadExr(missing); }), missing + ": file not found");
  EXPECT_EQ(ErrorOf([&] { ReadExr(dir.string()); }), dir.string() + ": is a folder, not a file");
}

// A header's sizes are checked before OpenEXR trusts them: an attribute claiming more bytes than
// the file has (OpenEXR allocated and filled them: a fuzz finding, seconds per 1 KB file), a data
// window beyond the reader's limit, and one whose chunk offset table cannot be in the file.
TEST(Exr, HeaderSizesAreCheckedBeforeOpenExrReadsThem) {
  const fs::path dir = test::ScratchDir("exr_header_sizes");
  const GBuffer g = MakeTestGBuffer(16, 8);
  const std::string good = (dir / "good.exr").string();
  WriteGBufferExr(good, g);
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto edited = [&](const std::string& name, const std::string& attribute, size_t offset, int32_t value) {
    std::string b = bytes;
    const size_t at = b.find(attribute);
    EXPECT_NE(at, std::string::npos) << attribute;
    std::memcpy(&b[at + attribute.size() + offset], &value, 4);
    const std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary) << b;
    return p;
  };
  const std::string compressionKey("compression\0compression\0", 24), windowKey("dataWindow\0box2i\0", 17);
  const std::string huge = edited("huge-attribute.exr", compressionKey, 0, 0x70000000);
  std::string e = ErrorOf([&] { ReadExr(huge); });
  EXPECT_EQ(e.rfind(huge + ": not a readable EXR: attribute \"compression\" claims 1879048192 bytes", 0), 0u) << e;
  // A known type's value whose declared size is not the type's (OpenEXR read the next
  // attributes from inside it: a 1.7 GB "string", a fuzz finding).
  const std::string lineOrderKey("lineOrder\0lineOrder\0", 20);
  const std::string sized = edited("sized.exr", lineOrderKey, 0, 257);
  e = ErrorOf([&] { ReadExr(sized); });
  EXPECT_EQ(e, sized + ": not a readable EXR: attribute \"lineOrder\" of type lineOrder has 257 bytes, not 1") << e;
  const std::string tall = edited("tall.exr", windowKey, 4 + 12, 1 << 30);  // max.y
  e = ErrorOf([&] { ReadExrUint(tall, "materialId"); });
  EXPECT_EQ(e, tall + ": unsupported data window 16 x 1073741825") << e;
  const std::string table = edited("table.exr", windowKey, 4 + 12, 60000);
  e = ErrorOf([&] { ReadExr(table); });
  EXPECT_NE(e.find("chunks need an offset table of"), std::string::npos) << e;
  EXPECT_EQ(ReadExr(good).width, 16);

  // Tiles far larger than the image (OpenEXR allocated 8388672 x 64 texels per tile read for an
  // 8 x 8 image: 2 GB and 5 s, a fuzz finding).
  const std::string tiled = (dir / "tiled.exr").string();
  {
    Imf::Header header(8, 8);
    header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
    header.setTileDescription(Imf::TileDescription(4, 4, Imf::ONE_LEVEL));
    std::vector<float> y(64, 0.5f);
    Imf::TiledOutputFile out(tiled.c_str(), header);
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(y.data()), 4, 32));
    out.setFrameBuffer(fb);
    out.writeTiles(0, out.numXTiles() - 1, 0, out.numYTiles() - 1);
  }
  ASSERT_EQ(ReadExr(tiled).width, 8);
  std::ifstream tin(tiled, std::ios::binary);
  std::string tbytes((std::istreambuf_iterator<char>(tin)), std::istreambuf_iterator<char>());
  const std::string tilesKey("tiles\0tiledesc\0", 15);
  const size_t at = tbytes.find(tilesKey);
  ASSERT_NE(at, std::string::npos);
  const uint32_t wide = 8388672;
  std::memcpy(&tbytes[at + tilesKey.size() + 4], &wide, 4);
  const std::string wideTiles = (dir / "wide-tiles.exr").string();
  std::ofstream(wideTiles, std::ios::binary) << tbytes;
  e = ErrorOf([&] { ReadExr(wideTiles); });
  EXPECT_EQ(e, wideTiles + ": not a readable EXR: tiles of 8388672 x 4 for an image of 8 x 8") << e;
}

// A chunk offset table or chunk header that lies: OpenEXR either rebuilds the table from the
// chunks themselves (its reader does when an offset is out of order, outside the file or not at
// a chunk) and reads the true pixels, or fails; compare never sees other pixels than the file's.
TEST(Exr, LyingChunkTablesGiveTheTruePixelsOrAnError) {
  const fs::path dir = test::ScratchDir("exr_chunk_lies");
  const GBuffer g = MakeTestGBuffer(40, 100);  // ZIP: 16 lines a chunk, 7 chunks
  const std::string good = (dir / "good.exr").string();
  WriteGBufferExr(good, g);
  const ExrImage truth = ReadExr(good);
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // The offset table follows the header's terminating NUL (the byte after the last attribute).
  size_t p = 8;
  while (bytes[p] != 0) {
    p = bytes.find('\0', p) + 1;  // name
    p = bytes.find('\0', p) + 1;  // type
    int32_t size;
    std::memcpy(&size, &bytes[p], 4);
    p += 4 + size_t(size);
  }
  const size_t table = p + 1;
  constexpr int kChunks = 7;
  uint64_t offsets[kChunks];
  std::memcpy(offsets, &bytes[table], sizeof offsets);
  ASSERT_LT(offsets[kChunks - 1], bytes.size());
  auto setOffset = [&](std::string& b, int i, uint64_t v) { std::memcpy(&b[table + 8 * size_t(i)], &v, 8); };
  auto setWord = [&](std::string& b, size_t at, int32_t v) { std::memcpy(&b[at], &v, 4); };
  int32_t chunkBytes;
  std::memcpy(&chunkBytes, &bytes[offsets[1] + 4], 4);
  const struct {
    const char* name;
    std::function<void(std::string&)> lie;
  } lies[] = {
      {"swapped", [&](std::string& b) { setOffset(b, 1, offsets[2]), setOffset(b, 2, offsets[1]); }},
      {"all-first", [&](std::string& b) { for (int i = 0; i < kChunks; ++i) setOffset(b, i, offsets[0]); }},
      {"beyond", [&](std::string& b) { setOffset(b, 3, bytes.size() + 100); }},
      {"zero", [&](std::string& b) { setOffset(b, 3, 0); }},
      {"mid-chunk", [&](std::string& b) { setOffset(b, 1, offsets[1] + 17); }},
      {"larger-size", [&](std::string& b) { setWord(b, offsets[1] + 4, chunkBytes + 1000); }},
      {"smaller-size", [&](std::string& b) { setWord(b, offsets[1] + 4, chunkBytes / 2); }},
      {"negative-size", [&](std::string& b) { setWord(b, offsets[1] + 4, -5); }},
      {"other-y", [&](std::string& b) { setWord(b, offsets[1], 0); }},
  };
  int read = 0, refused = 0;
  for (const auto& l : lies) {
    std::string b = bytes;
    l.lie(b);
    const std::string path = (dir / (std::string(l.name) + ".exr")).string();
    std::ofstream(path, std::ios::binary) << b;
    ExrImage img;
    const std::string e = ErrorOf([&] { img = ReadExr(path); });
    if (e != "NO ERROR") {
      EXPECT_EQ(e.rfind(path + ": ", 0), 0u) << l.name << ": " << e;
      ++refused;
      continue;
    }
    ++read;
    ASSERT_EQ(img.names, truth.names) << l.name;
    for (size_t c = 0; c < truth.planes.size(); ++c)
      for (int y = 0; y < truth.height; ++y)
        for (int x = 0; x < truth.width; ++x)
          ASSERT_TRUE(SameBits(img.planes[c].at(x, y), truth.planes[c].at(x, y)))
              << l.name << ": " << truth.names[c] << " at " << x << "," << y;
  }
  // Both kinds happen (measured: the table lies are rebuilt, the chunk header lies refused).
  EXPECT_GT(read, 0);
  EXPECT_GT(refused, 0);
}

}  // namespace
}  // namespace gloam
