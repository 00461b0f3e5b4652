// LoadScene: picks the loader by extension, adds the cameras.json beside the file, validates.
// Nothing half-loaded escapes: every step throws InputError before the scene is returned.
#include "scene/load.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <system_error>

#include "core/error.h"
#include "core/input_file.h"

namespace gloam {

Scene LoadScene(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".gltf" && ext != ".glb" && ext != ".obj")
    throw InputError(path, "unknown scene file extension \"" + p.extension().string() +
                               "\" (expected .gltf, .glb or .obj)");
  std::error_code ec;
  CheckRegularFile(path);

  Scene scene = ext == ".obj" ? LoadObj(path) : LoadGltf(path);
  scene.name = path;

  const fs::path cameras = p.parent_path() / "cameras.json";
  if (fs::exists(cameras, ec)) LoadCamerasJson(cameras.string(), scene);  // a FIFO or folder is an error

  ValidateScene(scene, path);
  // Nothing to draw is an error, not an empty frame: random bytes or a UTF-16 file read as OBJ
  // parse to nothing, and an exported scene whose meshes went missing renders black.
  uint64_t triangles = 0;
  for (const Instance& in : scene.instances) triangles += scene.meshes[in.mesh].triangleCount();
  if (triangles == 0 && !GlobalInputPolicy().allowEmptyScene)
    throw InputError(path, "has nothing to draw (no triangle in any instance); --allow-empty renders it anyway");
  return scene;
}

}  // namespace gloam
