// Internal to raster/: the SIMD kernels (raster/kernels.cc, compiled for every target) and the
// data they read. Dispatch happens once per stage in raster.cc.
#pragma once
#include <cstdint>
#include <vector>

#include "raster/setup.h"

namespace gloam::raster {

// Bins of one triangle chunk: copies of its set-up triangles sorted by tile, so a tile reads
// its triangles of this chunk as one contiguous run, in submission order. (Indices into a
// per-chunk array made every tile chase scattered records: on soup:100000:32 a third of the
// tile time was that cache miss.) Only the tiles the chunk touches have a run: no per-chunk
// array over all tiles, which cost tiles x chunks work at 4K.
struct TileRun {
  uint32_t tile, begin, end;  // binned[begin, end) touch `tile`
};
struct ChunkBins {
  std::vector<TriSetup> binned;
  std::vector<TileRun> runs;
  SetupCounters counters;
};
// One chunk's run for one tile, as the tile kernel reads it; a tile's runs are in chunk order.
struct ChunkRun {
  const TriSetup* tris;
  uint32_t count;
};

// Raw plane pointers of the G-buffer, shared by all tiles (each writes only its own rect).
struct GBufferView {
  int width = 0, height = 0;
  int strideF = 0, strideU = 0, strideB = 0;  // row strides of float, uint32, uint8 planes, in elements
  float *depth = nullptr, *nx = nullptr, *ny = nullptr, *nz = nullptr, *ar = nullptr, *ag = nullptr, *ab = nullptr,
        *rough = nullptr, *metal = nullptr;
  uint32_t *mat = nullptr, *inst = nullptr, *prim = nullptr;
  uint8_t* coverage = nullptr;  // null: a depth target (depth only)
};

// Per-worker scratch of the tile kernel, reset by every tile: the tile's visibility buffer (depth
// and an index into `tris` per pixel, 64 x 64, row stride 64) and the shading constants of the
// tile's triangles, computed when a triangle first wins a pixel (shadeReady).
struct TileScratch {
  alignas(64) float depth[kTileSize * kTileSize];
  alignas(64) uint32_t id[kTileSize * kTileSize];
  // Sized by the caller for the frame's busiest tile, so the kernel never allocates.
  std::vector<const TriSetup*> tris;  // the tile's triangles in submission order
  std::vector<ShadeConst> shade;
  std::vector<uint8_t> shadeReady;
};

struct TileJob {
  int tileIndex = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixel rect [x0, x1) x [y0, y1)
  const ChunkRun* runs = nullptr;  // this tile's runs, in chunk (= submission) order
  size_t runCount = 0;
  const DrawInfo* draws = nullptr;
  TileScratch* scratch = nullptr;
  GBufferView gb;
  bool depthOnly = false;
};

// Transforms vertices [begin, end) of draw.mesh by clipFromObject into out at vertexOffset + i.
// Also transforms the normals to world space (unit length).
void TransformVertices(const DrawInfo& draw, uint32_t begin, uint32_t end, const Viewport& vp,
                       FrameVertices& out);
// Rasterizes every binned triangle touching the tile; returns the fragments that passed.
uint64_t RasterizeTile(const TileJob& job);

}  // namespace gloam::raster
