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
