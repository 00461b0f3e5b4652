// Helpers for the scene tests: small glTF documents built in code (JSON + one binary buffer),
// written as .gltf (buffer as a data URI or a .bin) or .glb, and tiny PNG files. The tests write
// every file they load into test_support.h's ScratchDir().
#pragma once
#include <stb/stb_image_write.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gloam::test {

using nlohmann::json;

inline void WriteText(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

inline void WriteBytes(const std::filesystem::path& p, const std::vector<uint8_t>& b) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()),
                                           std::streamsize(b.size()));
}

inline std::vector<uint8_t> ReadBytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

// RGBA8 texels (R in the lowest byte), rows top to bottom.
inline std::vector<uint8_t> EncodePng(int w, int h, const std::vector<uint32_t>& texels) {
  std::vector<uint8_t> out;
  stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        auto* o = static_cast<std::vector<uint8_t>*>(ctx);
        o->insert(o->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
      },
      &out, w, h, 4, texels.data(), w * 4);
  return out;
}

inline std::string Base64(const std::vector<uint8_t>& b) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string s;
  size_t i = 0;
  for (; i + 2 < b.size(); i += 3) {
    const uint32_t v = uint32_t(b[i]) << 16 | uint32_t(b[i + 1]) << 8 | b[i + 2];
    s += k[v >> 18];
    s += k[(v >> 12) & 63];
    s += k[(v >> 6) & 63];
    s += k[v & 63];
  }
  if (i + 1 == b.size()) {
    const uint32_t v = uint32_t(b[i]) << 16;
    s += k[v >> 18];
    s += k[(v >> 12) & 63];
    s += "==";
  } else if (i + 2 == b.size()) {
    const uint32_t v = uint32_t(b[i]) << 16 | uint32_t(b[i + 1]) << 8;
    s += k[v >> 18];
    s += k[(v >> 12) & 63];
    s += k[(v >> 6) & 63];
    s += '=';
  }
  return s;
}

// A glTF document with a single buffer that grows as views are added.
class GltfBuilder {
 public:
  GltfBuilder() {
    doc["asset"] = {{"version", "2.0"}};
    for (const char* k : {"bufferViews", "accessors", "meshes", "nodes", "materials"})
      doc[k] = json::array();
  }

  // Appends raw bytes (4-byte aligned) as a buffer view; returns its index.
  int AddView(const void* data, size_t bytes, size_t stride = 0) {
    while (bin.size() % 4) bin.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (stride) v["byteStride"] = stride;
    bin.insert(bin.end(), static_cast<const uint8_t*>(data),
               static_cast<const uint8_t*>(data) + bytes);
    doc["bufferViews"].push_back(v);
    return int(doc["bufferViews"].size() - 1);
  }
  int AddAccessor(int view, int componentType, size_t count, const std::string& type,
                  size_t byteOffset = 0, bool normalized = false) {
    json a = {{"bufferView", view}, {"componentType", componentType}, {"count", count},
              {"type", type}};
    if (byteOffset) a["byteOffset"] = byteOffset;
    if (normalized) a["normalized"] = true;
    doc["accessors"].push_back(a);
    return int(doc["accessors"].size() - 1);
  }
  int AddFloats(const std::vector<float>& f, const std::string& type, size_t count) {
    const int view = AddView(f.data(), f.size() * 4);
    json& a = doc["accessors"][size_t(AddAccessor(view, 5126, count, type))];
    if (type == "VEC3") {  // glTF requires min/max on POSITION; harmless elsewhere
      json mn = json::array(), mx = json::array();
      for (int c = 0; c < 3; ++c) {
        float lo = 1e30f, hi = -1e30f;
        for (size_t i = 0; i < count; ++i) {
          lo = std::min(lo, f[3 * i + size_t(c)]);
          hi = std::max(hi, f[3 * i + size_t(c)]);
        }
        mn.push_back(lo);
        mx.push_back(hi);
      }
      a["min"] = mn;
      a["max"] = mx;
    }
    return int(doc["accessors"].size() - 1);
  }
  int AddIndices16(const std::vector<uint16_t>& idx) {
    const int view = AddView(idx.data(), idx.size() * 2);
    return AddAccessor(view, 5123, idx.size(), "SCALAR");
  }
  int AddIndices32(const std::vector<uint32_t>& idx) {
    const int view = AddView(idx.data(), idx.size() * 4);
    return AddAccessor(view, 5125, idx.size(), "SCALAR");
  }

  // The buffer, set as the .glb's BIN chunk (no uri), a data URI, or a sibling .bin file.
  std::vector<uint8_t> Glb() {
    json d = doc;
    d["buffers"] = json::array({{{"byteLength", bin.size()}}});
    std::string text = d.dump();
    while (text.size() % 4) text += ' ';
    std::vector<uint8_t> b(bin);
    while (b.size() % 4) b.push_back(0);
    std::vector<uint8_t> out;
    auto u32 = [&](uint32_t v) {
      for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
    };
    u32(0x46546C67u);  // "glTF"
    u32(2);
    u32(uint32_t(12 + 8 + text.size() + 8 + b.size()));
    u32(uint32_t(text.size()));
    u32(0x4E4F534Au);
    out.insert(out.end(), text.begin(), text.end());
    u32(uint32_t(b.size()));
    u32(0x004E4942u);
    out.insert(out.end(), b.begin(), b.end());
    return out;
  }
  std::string GltfDataUri() {
    json d = doc;
    d["buffers"] = json::array(
        {{{"byteLength", bin.size()},
          {"uri", "data:application/octet-stream;base64," + Base64(bin)}}});
    return d.dump(1);
  }
  std::string GltfWithBin(const std::filesystem::path& binPath) {
    WriteBytes(binPath, bin);
    json d = doc;
    d["buffers"] =
        json::array({{{"byteLength", bin.size()}, {"uri", binPath.filename().string()}}});
    return d.dump(1);
  }

  json doc;
  std::vector<uint8_t> bin;
};

// A 4 x 4 RGBA checker (two columns half transparent).
inline std::vector<uint32_t> Checker4x4() {
  std::vector<uint32_t> t;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x)
      t.push_back(uint32_t(x * 60 + 20) | uint32_t(y * 70 + 10) << 8 | uint32_t(200) << 16 |
                  uint32_t(x < 2 ? 255 : 51) << 24);
  return t;
}

// A textured quad; `image` is the glTF image object.
inline GltfBuilder TexturedDoc(const json& image) {
  GltfBuilder b;
  const int pos = b.AddFloats({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, "VEC3", 4);
  const int uv = b.AddFloats({0, 1, 1, 1, 1, 0, 0, 0}, "VEC2", 4);
  const int idx = b.AddIndices32({0, 1, 2, 0, 2, 3});
  b.doc["meshes"].push_back(
      {{"primitives", json::array({{{"attributes", {{"POSITION", pos}, {"TEXCOORD_0", uv}}},
                                    {"indices", idx},
                                    {"material", 0}}})}});
  b.doc["materials"].push_back(
      {{"name", "textured"},
       {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0.0}}}});
  b.doc["images"] = json::array({image});
  b.doc["samplers"] = json::array({{{"wrapS", 33071}, {"wrapT", 33648}}});
  b.doc["textures"] = json::array({{{"source", 0}, {"sampler", 0}}});
  b.doc["nodes"].push_back({{"mesh", 0}});
  b.doc["scenes"] = json::array({{{"nodes", {0}}}});
  return b;
}

}  // namespace gloam::test
