// The world atlas (technique.md §2.1 "World atlas"): the GI cells resident around the camera,
// streamed from a directory of cell files, with each resident cell's relit planes.
//
// Conventions
// - Files: one per world cell, named GiCellFileName(key) = "cell_<x>_<y>_<z>.gloamgi" with the
//   cell key's integers in decimal, a leading '-' for negative ones (e.g. cell_-1_0_2.gloamgi),
//   directly in the atlas directory. The bake writes exactly this scheme. A file's header key
//   must equal the key of its name; a name like a cell's that is not one is an error.
// - Residency: Update(camera, radius) wants every cell whose 128 m cube lies within `radius`
//   metres of the camera (Euclidean distance from the camera to the cube's nearest point, in
//   double, <= radius). It loads wanted cells that are not resident and whose file exists (a
//   missing file means the cell is absent: its points are missing, which gi_lookup.h fills from
//   the parent level or clamps to the home top grid, never black) and drops resident cells that
//   are no longer wanted. Every file is validated on load (ReadCellFile); an unreadable or
//   invalid one throws InputError naming the file.
// - Slots: resident cells are kept sorted by key (z, then y, then x), so slot numbers, tables
//   and results do not depend on load order.
// - Relit planes: after Relight(lighting) each resident cell holds its 12 relit float planes
//   (gi_relight.h), 64-byte aligned, with the cell's file planeStride, all in one buffer. Update
//   re-lights with the last lighting when it changes the resident set.
// - The atlas is a CellResolver (Sample, SampleIrradiance) and a RelitResolver, and exposes the
//   flat tables of the SIMD sampler (flat()): a dense key table over the bounding box of the
//   resident keys, every cell's nodes copied into one word array, per-slot entries.
// - Bricks (the lookup stencils of the SIMD sampler, gi_irradiance.h): every corner value a
//   query can need, precomputed at Relight so a lookup never fills. Each value is exactly what
//   gi_lookup.h's rules give for that lattice point with the brick's cell as home (present point,
//   fill from level L - 1 incl. deep fills, L0 clamp), with the same float operations in the
//   same order. A brick point holds a value id; values are 12 floats (relit plane order) per
//   id: every resident data point, then every distinct fill (home cell, level, lattice point).
//   Kinds of brick, each a dense box of points:
//     L0 brick of a cell: L0 lattice points (-1..16)^3, cell-local (18^3 points);
//     L1 brick of a top node with children: L1 points 4 v0 - 1 + (0..5)^3 (v0 the node's L0 coordinates);
//     L2 brick of an L1 node with leaves: L2 points 4 v1 - 1 + (0..5)^3.
//   Together they cover every trilinear neighbourhood of a query whose level is that node's
//   child level (or L0 anywhere in the cell). The 4th word of a node in nodeQuads is the first
//   point of its brick (0 when it has none). Bricks, ids and fills (each fill's 8 source ids)
//   are laid out at Rebuild (resident set changes: the only allocation); Relight computes the
//   values: the relit points, then the L1 fills, then the L2 fills. Rebuild also gathers each
//   id's clearance (gi_lookup.h "Clearance"; +inf for fills) when a resident cell has them.
// - Cells may differ in components and K_tod for SampleIrradiance (relighting reads each cell's
//   own); Sample's payload interpolation needs them to agree (gi_lookup.h).
// Thread safety: Update, AddCell, RemoveCell and Relight are not thread-safe; everything else is
// read-only and may run concurrently (between those calls).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "lighting/gi_irradiance.h"
#include "lighting/gi_manifest.h"

namespace gloam {

std::string GiCellFileName(ivec3 key);
// What a file name in an atlas directory is: not a cell's (anything not of the form
// cell_*.gloamgi: the manifest, temporary files), a cell's (GiCellFileName(*key) == name), or
// one that looks like a cell's and is not (cell_4294967296_0_0.gloamgi, cell_01_2_3.gloamgi):
// the atlas refuses those rather than ignore a cell the folder seems to hold.
enum class CellFileName { NotACell, Cell, Malformed };
CellFileName ParseGiCellFileName(const std::string& name, ivec3* key);

// The cube of cell `key` lies within `radius` metres of `camera` (the atlas's residency test).
bool CellWithin(ivec3 key, vec3 camera, float radius);

class GiAtlas final : public CellResolver, public RelitResolver {
 public:
  GiAtlas();  // no directory: cells come from AddCell only
  explicit GiAtlas(std::string directory);
  ~GiAtlas() override;
  GiAtlas(const GiAtlas&) = delete;
  GiAtlas& operator=(const GiAtlas&) = delete;

  struct UpdateResult {
    std::vector<ivec3> loaded, dropped;  // sorted (z, y, x)
  };
  UpdateResult Update(vec3 cameraWorldPos, float radius);
  // Makes a validated buffer resident (tests, tools); replaces a resident cell of the same key.
  // Throws InputError(where, ...) when the buffer is not a valid cell.
  void AddCell(CellBuffer buffer, const std::string& where = "<memory>");
  void RemoveCell(ivec3 key);

  // Relights every resident cell (RelightCell; `reference`: RelightCellScalar, same bits).
  void Relight(const GiLighting& lighting, bool reference = false);
  bool relit() const { return relit_; }

  std::vector<ivec3> ResidentKeys() const;  // sorted (z, y, x)
  size_t residentCount() const { return cells_.size(); }
  const CellView* CellAt(ivec3 key) const;
  const GiFlatWorld& flat() const { return flat_; }
  const std::string& directory() const { return directory_; }
  // Bytes held: cell buffers, node copy, relit planes, tables (bricks included).
  size_t bytes() const;
  struct BrickStats {
    size_t bricks = 0, points = 0, fills = 0, bytes = 0;  // bytes: ids, values, fills, node quads
  };
  BrickStats brickStats() const;

  const CellView* Home(vec3 p) const override;
  GiPointRef Find(int level, ivec3 w) const override;
  GiRelitCell Relit(const CellView& cell) const override;

 private:
  struct Resident;
  void Rebuild();
  void FillBricks();
  int32_t SlotOf(ivec3 key) const;

  std::string directory_;
  std::vector<std::unique_ptr<Resident>> cells_;  // sorted by key
  std::vector<int32_t> slotOfKey_, nodeBase_, topLayer0_, topDimsY_, relitBase_, planeStride_;
  std::vector<uint32_t> nodeQuads_;
  std::vector<int32_t> cellEntry_;
  struct Brick {
    int32_t slot, level, first;
    ivec3 origin;  // cell-local lattice coordinates of point (0, 0, 0)
  };
  std::vector<Brick> bricks_;
  std::vector<int32_t> brickIds_, dataBase_;
  // Fill f (value id numData_ + f): FillPlain's 8 weights and the 8 value ids they weigh; L1
  // fills [0, numL1Fills_) first, then the L2 fills.
  std::vector<float> fillWeights_;
  std::vector<int32_t> fillSrc_;
  size_t numFills_ = 0, numL1Fills_ = 0;
  int32_t numData_ = 0;
  CellBuffer brickValues_;
  std::vector<float> clearance_;  // GiFlatWorld::brickClearance
  CellBuffer relitBuffer_;
  GiFlatWorld flat_;
  GiLighting lighting_;
  bool haveLighting_ = false, relit_ = false, relitReference_ = false;
};

}  // namespace gloam
