// Scenes made in code, no files: the built-in room and the parametric test scenes of
// ../shared/design/performance.md section 2.
#pragma once
#include <cstdint>
#include <string>

#include "scene/scene.h"

namespace gloam {

// A 6 x 3 x 8 m room with a window in one wall and a skylight in the ceiling through which a sun
// shines, boxes and a sphere on a glossy floor, and a dim interior corner. Cameras: "overview"
// (default), "corner", "floor".
Scene MakeBuiltinRoom();

// A unit sphere (radius 1 m, 48 x 24 segments) resting on a 20 x 20 m plane, one camera.
Scene MakeSphereOnPlane();

// performance.md section 2. All use a Matrix camera ("identity") whose clip space is the scene's
// space with z mapped to the reversed convention (z_clip = 0.5 - 0.5 z), so GL's LESS test on z
// is Gloam's GREATER test on depth. Materials are double-sided (no culling), white, roughness 0.5.
Scene MakeMeshGrid(uint32_t triangles);                  // "mesh N"
Scene MakeSoup(uint32_t triangles, float areaPixels, int width, int height);  // "soup N A"
Scene MakeQuads(uint32_t layers, bool backToFront);      // "quads K" / "quadsb K"

// Building blocks, also used by tests. Boxes have 24 vertices (flat faces, outward normals,
// uv in metres along each face); spheres are UV spheres with smooth normals and shared seams
// (vertices at the poles and on the seam are shared, so the mesh is closed: watertight tests use
// it); grids are flat z = 0 squares in [-1, 1]^2 with cells x cells quads.
Mesh MakeBoxMesh(vec3 halfExtents, uint32_t material);
Mesh MakeSphereMesh(float radius, int segments, int rings, uint32_t material);
Mesh MakeGridMesh(int cells, uint32_t material);

// Resolves a scene argument: "room" (also the empty string), "sphere-on-plane", "mesh:N",
// "soup:N:A", "quads:K", "quadsb:K" are built in; anything else is a file for LoadScene.
// width/height are the image size (soup depends on it). Throws InputError for a bad spec.
Scene MakeOrLoadScene(const std::string& spec, int width, int height);
bool IsBuiltinSceneName(const std::string& spec);

}  // namespace gloam
