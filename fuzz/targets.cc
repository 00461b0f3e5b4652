// The fuzz targets (targets.h): the same code runs under libFuzzer (fuzz_main.cc) and in the
// corpus replay test (tests/fuzz/replay_test.cc).
#include "fuzz/targets.h"

// core/math.h configures GLM (GLM_FORCE_XYZW_ONLY), so it comes before any other GLM header.
#include "core/math.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/error.h"
#include "core/input_file.h"
#include "io/io.h"
#include "lighting/gi_file.h"
#include "lighting/gi_lookup.h"
#include "lighting/gi_manifest.h"
#include "scene/load.h"

namespace gloam::fuzz {
namespace {

namespace fs = std::filesystem;

void Init() {
  static const bool done = [] {
    GlobalInputPolicy().maxMemoryBytes = kFuzzMemoryBudget;
    return true;
  }();
  (void)done;
}

// The per-process scratch folder, removed when the process exits normally.
class ScratchRoot {
 public:
  ScratchRoot() {
    std::error_code ec;
    fs::path base = fs::temp_directory_path(ec);
    if (ec) base = "/tmp";
    root_ = base / ("gloam-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(root_, ec);
    if (ec) {
      std::fprintf(stderr, "gloam fuzz: cannot create %s: %s\n", root_.c_str(), ec.message().c_str());
      std::abort();
    }
  }
  ~ScratchRoot() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  const fs::path& path() const { return root_; }

 private:
  fs::path root_;
};

// One target's folder and the files it writes; Clear removes them all before each input.
class Scratch {
 public:
  Scratch(const char* target, std::vector<std::string> names) : names_(std::move(names)) {
    static ScratchRoot root;
    dir_ = (root.path() / target).string();
    std::error_code ec;
    fs::create_directories(dir_, ec);
  }
  void Clear() const {
    for (const std::string& n : names_) ::unlink((dir_ + "/" + n).c_str());
  }
  std::string Write(const std::string& name, std::string_view bytes) const {
    const std::string path = dir_ + "/" + name;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) FuzzFail(("cannot create the scratch file " + path).c_str());
    // An empty part has no data pointer, and fwrite's must not be null.
    const bool ok = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    if (std::fclose(f) != 0 || !ok) FuzzFail(("cannot write the scratch file " + path).c_str());
    return path;
  }

 private:
  std::string dir_;
  std::vector<std::string> names_;
};

// The input cut at kPartSeparator into at most `most` parts (the last keeps any later separator).
std::vector<std::string_view> Parts(const uint8_t* data, size_t size, size_t most) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  const std::string_view sep(kPartSeparator);
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < most) {
    const size_t at = rest.find(sep);
    if (at == std::string_view::npos) break;
    parts.push_back(rest.substr(0, at));
    rest.remove_prefix(at + sep.size());
  }
  parts.push_back(rest);
  return parts;
}

// Runs fn; InputError (the readers' refusal) is the expected outcome of most inputs.
template <class Fn>
void Refusable(Fn&& fn) {
  try {
    fn();
  } catch (const InputError&) {
  }
}

void Require(bool ok, const char* what) {
  if (!ok) FuzzFail(what);
}

// The copy of a cell input whose version is this reader's (so seeds of an earlier format version
// stay useful) and whose totalBytes and checksum match its size and bytes, in a buffer of
// exactly that size (64-byte aligned, as ReadCellFile's).
CellBuffer FixedUpCell(const uint8_t* data, size_t size) {
  CellBuffer b(size);
  if (size) std::memcpy(b.data(), data, size);
  if (size >= kGiChecksumStart) {
    const uint32_t version = kGiFormatVersion;
    std::memcpy(b.data() + offsetof(GiCellHeader, version), &version, sizeof version);
    const uint64_t total = size;
    std::memcpy(b.data() + offsetof(GiCellHeader, totalBytes), &total, sizeof total);
    const uint64_t sum = GloamHash64(b.data() + kGiChecksumStart, size - kGiChecksumStart);
    std::memcpy(b.data() + offsetof(GiCellHeader, checksum), &sum, sizeof sum);
  }
  return b;
}

volatile uint32_t gSink;  // keeps the payload reads

// Reads every payload value of data index i (each present component's every plane).
uint32_t TouchPayload(const CellView& v, uint32_t i) {
  uint32_t acc = 0;
  for (int c = 0; c < 3; ++c)
    if (v.components() >> c & 1)
      for (int p = 0; p < GiComponentPlanes(c, v.sunKeyframes()); ++p) acc += v.ShPlane(c, p)[i];
  if (v.components() & kGiProbeVis)
    for (int p = 0; p < 8; ++p) acc += v.ProbePlane(p)[i];
  if (v.components() & kGiClearance)
    for (int p = 0; p < 6; ++p) acc += v.ClearancePlane(p)[i];
  return acc;
}

// What ValidateCell promises for a valid cell: every node is reached through Find at the index
// the breadth-first layout gives, payload reads stay inside the buffer, lookups give finite values.
void ExerciseValidCell(const CellBuffer& b) {
  const CellView v(b);
  const ivec3 dims = v.topDims();
  const uint32_t top = v.numTop(), numNodes = v.numNodes(), numData = v.numData();
  Require(top <= numNodes && numNodes <= numData, "node counts out of order");
  uint32_t acc = 0;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const ivec3 v0(x, y + v.topLayer0(), z);
        const int32_t i = v.Find(0, v0);
        Require(i == x + dims.x * (y + dims.y * z), "Find(0) does not give the top-grid index");
        acc += TouchPayload(v, uint32_t(i));
        const VoxelNode n0 = v.nodes()[i];
        for (int s = 0; s < 64; ++s) {
          if (!HasChild(n0, s)) continue;
          const ivec3 v1 = v0 * 4 + ivec3(s & 3, (s >> 2) & 3, s >> 4);
          const int32_t j = v.Find(1, v1);
          Require(j >= int32_t(top) && uint32_t(j) < numNodes, "Find(1) of a present child is not an L1 node");
          acc += TouchPayload(v, uint32_t(j));
          const VoxelNode n1 = v.nodes()[j];
          for (int t = 0; t < 64; ++t) {
            if (!HasChild(n1, t)) continue;
            const int32_t k = v.Find(2, v1 * 4 + ivec3(t & 3, (t >> 2) & 3, t >> 4));
            Require(k >= int32_t(numNodes) && uint32_t(k) < numData, "Find(2) of a present leaf is not a leaf index");
            acc += TouchPayload(v, uint32_t(k));
          }
        }
      }
  // Lookup and Sample at fixed points in and around the cell, with and without a normal.
  const SingleCellResolver resolver(v);
  const vec3 origin = v.origin();
  const vec3 normals[3] = {vec3(0, 1, 0), glm::normalize(vec3(1, -2, 3)), vec3(-1, 0, 0)};
  for (int k = 0; k < 64; ++k) {
    const vec3 f(float(k % 4) * 0.34f - 0.01f, float((k / 4) % 4) * 0.33f + 0.003f, float(k / 16) * 0.333f + 0.0001f);
    const vec3 p = origin + f * kGiCellSize;
    const GiLookup l = Lookup(v, p);
    Require(l.level < 0 || (l.index >= 0 && uint32_t(l.index) < numData), "Lookup gave an index out of range");
    const GiSample s = Sample(resolver, p, k % 4 == 3 ? nullptr : &normals[k % 3]);
    for (float x : s.localIrr) Require(std::isfinite(x), "Sample gave a non-finite LocalIrr value");
    for (float x : s.sunTransport) Require(std::isfinite(x), "Sample gave a non-finite SunTransport value");
    for (float x : s.skyTransport) Require(std::isfinite(x), "Sample gave a non-finite SkyTransport value");
  }
  gSink = acc;
}

}  // namespace

void FuzzFail(const char* what) {
  std::fprintf(stderr, "gloam fuzz: invariant broken: %s\n", what);
  std::abort();
}

void FuzzGltf(const uint8_t* data, size_t size) {
  Init();
  static const Scratch scratch("gltf", {"scene.gltf", "scene.glb", "b.bin", "t.png"});
  scratch.Clear();
  const std::vector<std::string_view> parts = Parts(data, size, 3);
  const std::string_view main = parts[0];
  bool glb = main.size() >= 4 && main.substr(0, 4) == "glTF";
  if (!glb && !main.empty()) {
    const unsigned char c = static_cast<unsigned char>(main[0]);
    glb = c != '{' && c != ' ' && c != '\t' && c != '\r' && c != '\n' && (c & 1);
  }
  const std::string path = scratch.Write(glb ? "scene.glb" : "scene.gltf", main);
  if (parts.size() > 1) scratch.Write("b.bin", parts[1]);
  if (parts.size() > 2) scratch.Write("t.png", parts[2]);
  Refusable([&] { LoadGltf(path); });
}

void FuzzObj(const uint8_t* data, size_t size) {
  Init();
  static const Scratch scratch("obj", {"scene.obj", "m.mtl", "t.png"});
  scratch.Clear();
  const std::vector<std::string_view> parts = Parts(data, size, 3);
  const std::string path = scratch.Write("scene.obj", parts[0]);
  if (parts.size() > 1) scratch.Write("m.mtl", parts[1]);
  if (parts.size() > 2) scratch.Write("t.png", parts[2]);
  Refusable([&] { LoadObj(path); });
}

void FuzzCameras(const uint8_t* data, size_t size) {
  Init();
  static const Scratch scratch("cameras", {"cameras.json"});
  scratch.Clear();
  const std::string path = scratch.Write("cameras.json", std::string_view(reinterpret_cast<const char*>(data), size));
  Refusable([&] {
    Scene scene;
    LoadCamerasJson(path, scene);
  });
}

void FuzzGiCell(const uint8_t* data, size_t size) {
  Init();
  {
    CellBuffer raw(size);  // exactly the input's bytes, so ASan sees any read past them
    if (size) std::memcpy(raw.data(), data, size);
    (void)ValidateCell(raw.data(), raw.size());
  }
  const CellBuffer fixed = FixedUpCell(data, size);
  if (ValidateCell(fixed.data(), fixed.size()).empty()) ExerciseValidCell(fixed);
}

void FuzzGiFile(const uint8_t* data, size_t size) {
  Init();
  static const Scratch scratch("gi_file", {"cell_0_0_0.gloamgi"});
  scratch.Clear();
  const CellBuffer fixed = FixedUpCell(data, size);
  const std::string path =
      scratch.Write("cell_0_0_0.gloamgi", std::string_view(reinterpret_cast<const char*>(fixed.data()), fixed.size()));
  const bool valid = ValidateCell(fixed.data(), fixed.size()).empty();
  bool read = false;
  Refusable([&] {
    const CellBuffer b = ReadCellFile(path);
    Require(b.size() == size && std::memcmp(b.data(), fixed.data(), size) == 0, "ReadCellFile changed the bytes");
    read = true;
  });
  Require(read == valid, "ReadCellFile and ValidateCell disagree");
}

void FuzzGiManifest(const uint8_t* data, size_t size) {
  Init();
  static const Scratch scratch("gi_manifest", {kGiManifestName});
  scratch.Clear();
  const std::string path = scratch.Write(kGiManifestName, std::string_view(reinterpret_cast<const char*>(data), size));
  const std::string dir = fs::path(path).parent_path().string();
  GiBakeManifest first;
  bool read = false;
  Refusable([&] { read = ReadGiManifest(dir, &first); });
  if (!read) return;
  WriteGiManifest(dir, first);
  GiBakeManifest again;
  Require(ReadGiManifest(dir, &again), "a written manifest is not found again");
  Require(again.key == first.key && again.complete == first.complete && again.cells == first.cells,
          "a manifest written back reads differently");
}

void FuzzExr(const uint8_t* data, size_t size) {
  Init();
  static const Scratch scratch("exr", {"image.exr"});
  scratch.Clear();
  const std::string path = scratch.Write("image.exr", std::string_view(reinterpret_cast<const char*>(data), size));
  Refusable([&] {
    const ExrImage image = ReadExr(path);
    Require(image.width > 0 && image.height > 0, "ReadExr gave an empty image");
    Require(!image.names.empty() && image.names.size() == image.planes.size(), "ReadExr's names and planes differ");
    for (const Plane<float>& p : image.planes)
      Require(p.width() == image.width && p.height() == image.height, "ReadExr gave a plane of another size");
    const Plane<uint32_t> ids = ReadExrUint(path, image.names.front());
    Require(ids.width() == image.width && ids.height() == image.height, "ReadExrUint gave a plane of another size");
  });
}

}  // namespace gloam::fuzz
