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
  if (fs::exists(cameras, ec) || fs::is_symlink(cameras, ec)) {
    // Inside the scene's folder like every file it names (a link out of it is refused).
    const std::string folder = p.parent_path().empty() ? "." : p.parent_path().string();
    LoadCamerasJson(ResolveInside(folder, "cameras.json", path, "the cameras.json beside it"), scene);  // a FIFO or folder is an error
  }

  ValidateScene(scene, path);
  // Nothing to draw is an error, not an empty frame: random bytes or a UTF-16 file read as OBJ
  // parse to nothing, and an exported scene whose meshes went missing renders black.
  uint64_t triangles = 0, vertices = 0;
  for (const Instance& in : scene.instances) {
    triangles += scene.meshes[in.mesh].triangleCount();
    vertices += scene.meshes[in.mesh].vertexCount();
  }
  // Instancing multiplies what a frame holds: the rasterizer transforms every instance's vertices
  // into per-frame arrays (raster/setup.h FrameVertices, 20 bytes a vertex), so a few MB of glTF
  // with 20,000 instances of a large mesh would need tens of GB.
  CheckAllocation(double(vertices) * 20.0, path,
                  std::to_string(vertices) + " instanced vertices (" + std::to_string(triangles) +
                      " instanced triangles) transformed per frame");
  if (!GlobalInputPolicy().allowEmptyScene) {
    if (triangles == 0)
      throw InputError(path, "has nothing to draw (no triangle in any instance); --allow-empty renders it anyway");
    // Triangles that all collapse (a zero scale, positions without data) draw nothing either.
    if (!HasDrawableTriangle(scene))
      throw InputError(path, "has nothing to draw: all " + std::to_string(triangles) +
                                 " instanced triangles have zero area in world space; --allow-empty renders it anyway");
  }
  return scene;
}

}  // namespace gloam
