// Scene loading. Every function throws InputError naming the file and what is wrong (a broken or
// truncated file, an index out of range, a non-finite or absurd position, a missing texture ...);
// none returns a partially loaded scene.
#pragma once
#include <string>

#include "scene/scene.h"

namespace gloam {

// Loads .gltf, .glb or .obj by extension, then adds the cameras (and sun) of a cameras.json in the
// same folder when there is one, then validates (ValidateScene).
Scene LoadScene(const std::string& path);

Scene LoadGltf(const std::string& path);  // tinygltf; node hierarchy, instancing, cameras
Scene LoadObj(const std::string& path);   // tinyobjloader; MTL materials (Kd, map_Kd, Ke, d)
// Appends the cameras of a cameras.json (format: ../shared/scenes/*/cameras.json) to scene, and
// sets scene.sun from its "sun" object when present.
void LoadCamerasJson(const std::string& path, Scene& scene);

}  // namespace gloam
