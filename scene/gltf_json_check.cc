#include "scene/gltf_json_check.h"

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace gloam {

void CheckGltfIntegerFields(const char* text, size_t size, const std::string& path) {
  nlohmann::json doc = nlohmann::json::parse(text, text + size, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) return;
  auto check = [&](const nlohmann::json& value, const std::string& where) {
    if (!(value.is_number_unsigned() || (value.is_number_integer() && value.get<int64_t>() >= 0)))
      throw InputError(path, where + " is " + value.dump() + ": it must be a non-negative integer");
  };
  auto fields = [&](const char* array, std::initializer_list<const char*> names) {
    const auto it = doc.find(array);
    if (it == doc.end() || !it->is_array()) return;
    for (size_t i = 0; i < it->size(); ++i) {
      const nlohmann::json& o = (*it)[i];
      if (!o.is_object()) continue;
      for (const char* name : names)
        if (const auto f = o.find(name); f != o.end()) check(*f, std::string(array) + "[" + std::to_string(i) + "]." + name);
    }
  };
  fields("buffers", {"byteLength"});
  fields("bufferViews", {"buffer", "byteOffset", "byteLength", "byteStride"});
  fields("accessors", {"bufferView", "byteOffset", "count"});
  fields("images", {"bufferView"});
  // Indices into the document: tinygltf drops a fractional or negative one, or reads a wrong
  // type as absent (a node, camera or texture silently lost; the probe of 2026-12-18).
  if (const auto scene = doc.find("scene"); scene != doc.end()) check(*scene, "scene");
  fields("nodes", {"camera", "mesh", "skin"});
  fields("textures", {"source", "sampler"});
  auto elements = [&](const char* array, const char* name) {
    const auto it = doc.find(array);
    if (it == doc.end() || !it->is_array()) return;
    for (size_t i = 0; i < it->size(); ++i) {
      const nlohmann::json& o = (*it)[i];
      const auto f = o.is_object() ? o.find(name) : o.end();
      if (!o.is_object() || f == o.end()) continue;
      const std::string where = std::string(array) + "[" + std::to_string(i) + "]." + name;
      if (!f->is_array()) throw InputError(path, where + " is " + f->dump().substr(0, 100) + ": it must be an array");
      for (size_t k = 0; k < f->size(); ++k) check((*f)[k], where + "[" + std::to_string(k) + "]");
    }
  };
  elements("nodes", "children");
  elements("scenes", "nodes");
  if (const auto materials = doc.find("materials"); materials != doc.end() && materials->is_array())
    for (size_t m = 0; m < materials->size(); ++m) {
      const nlohmann::json& mat = (*materials)[m];
      if (!mat.is_object()) continue;
      auto textureInfo = [&](const nlohmann::json& parent, const char* name, const std::string& where) {
        const auto t = parent.find(name);
        if (t == parent.end() || !t->is_object()) return;
        for (const char* field : {"index", "texCoord"})
          if (const auto f = t->find(field); f != t->end()) check(*f, where + name + "." + field);
      };
      const std::string where = "materials[" + std::to_string(m) + "].";
      for (const char* name : {"normalTexture", "occlusionTexture", "emissiveTexture"}) textureInfo(mat, name, where);
      if (const auto pbr = mat.find("pbrMetallicRoughness"); pbr != mat.end() && pbr->is_object())
        for (const char* name : {"baseColorTexture", "metallicRoughnessTexture"})
          textureInfo(*pbr, name, where + "pbrMetallicRoughness.");
    }
  if (const auto meshes = doc.find("meshes"); meshes != doc.end() && meshes->is_array())
    for (size_t m = 0; m < meshes->size(); ++m) {
      const nlohmann::json& mesh = (*meshes)[m];
      const auto prims = mesh.is_object() ? mesh.find("primitives") : mesh.end();
      if (!mesh.is_object() || prims == mesh.end() || !prims->is_array()) continue;
      for (size_t p = 0; p < prims->size(); ++p) {
        const nlohmann::json& prim = (*prims)[p];
        if (!prim.is_object()) continue;
        const std::string where = "meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) + "]";
        for (const char* name : {"indices", "material"})
          if (const auto f = prim.find(name); f != prim.end()) check(*f, where + "." + name);
        if (const auto a = prim.find("attributes"); a != prim.end() && a->is_object())
          for (auto it = a->begin(); it != a->end(); ++it) check(it.value(), where + ".attributes." + it.key());
      }
    }
}

}  // namespace gloam
