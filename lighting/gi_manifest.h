// The bake's manifest of a GI folder (lighting/gi_atlas.h): which bake made the folder's cells and
// whether it finished. Read by the renderer before it loads cells, written by `gloam bake`.
//
// Conventions
// - Text, ASCII, one field per line (below); any other content is an InputError naming the file.
// - At most 2^20 cells; coordinates are the cells' integer keys (lighting/gi_file.h).
// Thread safety: the functions are independent; two writers of one folder race (last wins).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "lighting/voxel_tree.h"  // ivec3 cell keys

namespace gloam {

// The bake's manifest, DIR/bake.manifest: what `gloam bake` made the folder from and which cells
// it is made of. Written (atomically) when a bake starts, with complete 0, and again when it
// ends; text:
//   gloam-gi-bake 2
//   key <16 hex digits>      (every cell of the bake carries it: GiCellHeader::bakeKey)
//   scene <16 hex digits>    (SceneGeometryKey of the scene baked; version 1 has no such line)
//   complete <0 or 1>
//   cells <N>
//   <x> <y> <z>              (N lines, sorted z, y, x)
// Rule (FrameRenderer, frame/frame.cc): a folder with a manifest must be complete, every
// listed cell within the radius must be there, and every resident cell must be listed and
// carry the key, and the scene's geometry must be the one baked (scene key); anything else is an
// error naming the folder and the cells. A folder without a
// manifest (an older bake, or cells made by hand) is read as it is, with a note.
struct GiBakeManifest {
  uint64_t key = 0;
  uint64_t sceneKey = 0;  // 0: not recorded (a version 1 manifest)
  bool complete = false;
  std::vector<ivec3> cells;  // sorted (z, y, x)
};
constexpr const char* kGiManifestName = "bake.manifest";
void WriteGiManifest(const std::string& directory, const GiBakeManifest& manifest);
// The folder's manifest, or none; throws InputError naming the file when it is malformed.
bool ReadGiManifest(const std::string& directory, GiBakeManifest* manifest);

}  // namespace gloam
