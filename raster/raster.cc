// Frame orchestration: draws -> vertex transform -> setup + binning per chunk -> tiles.
// Work is split into units whose boundaries do not depend on the thread count (draw vertex
// ranges, fixed-size triangle chunks, tiles), and every output has one writer, so the G-buffer is
// identical for any number of threads.
#include "raster/raster.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>

#include "core/trace.h"
#include "raster/kernels.h"

namespace gloam {
using namespace raster;

namespace {
constexpr uint32_t kChunkTriangles = 1024;  // 1024 x 176 B of setup scratch stays in L2
constexpr uint32_t kTransformBatch = 16384;
}  // namespace

struct Rasterizer::Impl {
  std::vector<TexView> texViews;
  std::vector<std::vector<uint32_t>> texStorage;
  uint64_t texVersion = 0;  // Scene::textureVersion the views were built from (0: none)
  std::vector<DrawInfo> draws;
  FrameVertices verts;
  std::vector<ChunkBins> chunks;
  std::vector<uint64_t> tileFragments;
  tbb::enumerable_thread_specific<TileScratch> scratch;
  tbb::enumerable_thread_specific<std::vector<TriSetup>> setupScratch;
  tbb::enumerable_thread_specific<std::vector<uint32_t>> tileCountScratch;
  std::vector<uint32_t> tileRunStart;  // per tile: its runs are tileRuns[start[t], start[t + 1])
  std::vector<ChunkRun> tileRuns;

  // The flattened mip chains are rebuilt when the scene's texture version changes (scene.h).
  void UpdateTextures(const Scene& scene) {
    if (texVersion == scene.textureVersion && texViews.size() == scene.textures.size()) return;
    BuildTexViews(scene, texViews, texStorage);
    texVersion = scene.textureVersion;
  }
};

Rasterizer::Rasterizer() : impl_(std::make_unique<Impl>()) {}
Rasterizer::~Rasterizer() = default;

// Where the tiles write: a G-buffer, or a depth target (gb.depth alone, the rest null).
struct Rasterizer::Target {
  GBufferView gb;
  bool depthOnly = false;
};

void Rasterizer::Render(const Scene& scene, const FrameContext& frame, const RasterOptions& options,
                        GBuffer& gbuffer, RasterStats* statsOut, PassTimes* times) {
  GLOAM_CHECK(frame.width > 0 && frame.height > 0 && frame.width <= kMaxImageSize && frame.height <= kMaxImageSize);
  {
    // No clear pass: every tile writes all of its pixels of every plane.
    ScopedPassTimer timer(times, "raster.allocate");
    if (gbuffer.width != frame.width || gbuffer.height != frame.height) gbuffer.Allocate(frame.width, frame.height);
  }
  Target t;
  GBufferView& gv = t.gb;
  gv.width = gbuffer.width;
  gv.height = gbuffer.height;
  gv.strideF = gbuffer.depth.rowStride();
  gv.strideU = gbuffer.materialId.rowStride();
  gv.depth = gbuffer.depth.data();
  gv.nx = gbuffer.normalX.data();
  gv.ny = gbuffer.normalY.data();
  gv.nz = gbuffer.normalZ.data();
  gv.ar = gbuffer.albedoR.data();
  gv.ag = gbuffer.albedoG.data();
  gv.ab = gbuffer.albedoB.data();
  gv.rough = gbuffer.roughness.data();
  gv.metal = gbuffer.metalness.data();
  gv.mat = gbuffer.materialId.data();
  gv.inst = gbuffer.instanceId.data();
  gv.prim = gbuffer.primitiveId.data();
  gv.coverage = gbuffer.coverage.data();
  gv.strideB = gbuffer.coverage.rowStride();
  t.depthOnly = options.depthOnly;
  RenderTo(scene, frame, options, t, statsOut, times, "raster");
}

void Rasterizer::RenderDepth(const Scene& scene, const FrameContext& frame, const RasterOptions& options,
                             DepthTarget& target, RasterStats* statsOut, PassTimes* times, const char* timerPrefix) {
  GLOAM_CHECK(frame.width > 0 && frame.height > 0 && frame.width <= kMaxImageSize && frame.height <= kMaxImageSize);
  if (target.width != frame.width || target.height != frame.height) target.Allocate(frame.width, frame.height);
  RenderDepth(scene, frame, options, target.View(), statsOut, times, timerPrefix);
}

void Rasterizer::RenderDepth(const Scene& scene, const FrameContext& frame, const RasterOptions& options,
                             DepthView target, RasterStats* statsOut, PassTimes* times, const char* timerPrefix) {
  GLOAM_CHECK(frame.width > 0 && frame.height > 0 && frame.width <= kMaxImageSize && frame.height <= kMaxImageSize);
  GLOAM_CHECK(target.depth && target.width == frame.width && target.height == frame.height);
  GLOAM_CHECK(target.stride % kPlaneRowPadElements == 0 && target.stride >= (frame.width + 15) / 16 * 16);
  Target t;
  t.gb.width = target.width;
  t.gb.height = target.height;
  t.gb.strideF = target.stride;
  t.gb.depth = target.depth;
  t.depthOnly = true;
  RenderTo(scene, frame, options, t, statsOut, times, timerPrefix);
}

void Rasterizer::RenderTo(const Scene& scene, const FrameContext& frame, const RasterOptions& options,
                          const Target& target, RasterStats* statsOut, PassTimes* times, const std::string& prefix) {
  Impl& m = *impl_;
  RasterStats stats;
  const Viewport vp = Viewport::Make(frame.width, frame.height);
  {
    ScopedPassTimer timer(times, prefix + ".transform");
    m.UpdateTextures(scene);
    double ndcRect[4];
    const bool scissored = options.scissor.x1 > options.scissor.x0 && options.scissor.y1 > options.scissor.y0;
    if (scissored) {
      // Pixel x maps to NDC (x + 0.5) 2 / W - 1, so pixel edges x0 and x1 to x 2 / W - 1; y flips.
      ndcRect[0] = 2.0 * options.scissor.x0 / frame.width - 1.0;
      ndcRect[2] = 2.0 * options.scissor.x1 / frame.width - 1.0;
      ndcRect[1] = 1.0 - 2.0 * options.scissor.y1 / frame.height;
      ndcRect[3] = 1.0 - 2.0 * options.scissor.y0 / frame.height;
    }
    BuildDraws(scene, frame, m.texViews, m.draws, &stats.instancesCulled, options.cullBackFaces, scissored ? ndcRect : nullptr,
               options.skipInstance);
    stats.instancesDrawn = m.draws.size();
    size_t vertexCount = 0;
    struct Batch {
      uint32_t draw, begin, end;
    };
    std::vector<Batch> batches;
    for (uint32_t d = 0; d < m.draws.size(); ++d) {
      const uint32_t n = m.draws[d].mesh->vertexCount();
      for (uint32_t b = 0; b < n; b += kTransformBatch) batches.push_back({d, b, std::min(n, b + kTransformBatch)});
      vertexCount += n;
      stats.trianglesIn += m.draws[d].mesh->triangleCount();
    }
    m.verts.Resize(vertexCount);
    tbb::parallel_for(size_t(0), batches.size(), [&](size_t i) {
      TraceTask task("raster.transform");
      const Batch& b = batches[i];
      const DrawInfo& d = m.draws[b.draw];
      TransformVertices(d, b.begin, b.end, vp, m.verts);
    });
  }
  const int tilesX = (frame.width + kTileSize - 1) / kTileSize;
  const int tilesY = (frame.height + kTileSize - 1) / kTileSize;
  const int tileCount = tilesX * tilesY;
  // The tiles the scissor touches (all without one).
  int tx0 = 0, ty0 = 0, tx1 = tilesX - 1, ty1 = tilesY - 1;
  if (options.scissor.x1 > options.scissor.x0 && options.scissor.y1 > options.scissor.y0) {
    tx0 = std::max(0, options.scissor.x0 >> kTileSizeLog2);
    ty0 = std::max(0, options.scissor.y0 >> kTileSizeLog2);
    tx1 = std::min(tilesX - 1, (options.scissor.x1 - 1) >> kTileSizeLog2);
    ty1 = std::min(tilesY - 1, (options.scissor.y1 - 1) >> kTileSizeLog2);
  }
  {
    ScopedPassTimer timer(times, prefix + ".setup+bin");
    // Chunks: fixed ranges of the global triangle sequence (draw order, then triangle order).
    std::vector<uint64_t> drawFirstTri(m.draws.size() + 1, 0);
    for (size_t d = 0; d < m.draws.size(); ++d)
      drawFirstTri[d + 1] = drawFirstTri[d] + m.draws[d].mesh->triangleCount();
    const uint64_t totalTris = drawFirstTri.back();
    const size_t chunkCount = size_t((totalTris + kChunkTriangles - 1) / kChunkTriangles);
    if (m.chunks.size() < chunkCount) m.chunks.resize(chunkCount);
    tbb::parallel_for(size_t(0), chunkCount, [&](size_t c) {
      TraceTask task("raster.chunk");
      ChunkBins& bins = m.chunks[c];
      bins.counters = {};
      // Set up into a per-thread array (one chunk, under 1 MB: stays in L2), then copy into the
      // chunk's tile-sorted bins.
      // Reserved for the worst case (clipping splits a triangle into at most 7), so the setup
      // kernel never allocates.
      std::vector<TriSetup>& tris = m.setupScratch.local();
      tris.clear();
      tris.reserve(size_t(kChunkTriangles) * kMaxTrianglesPerClippedTriangle);
      const uint64_t first = uint64_t(c) * kChunkTriangles, last = std::min(totalTris, first + kChunkTriangles);
      size_t d = size_t(std::upper_bound(drawFirstTri.begin(), drawFirstTri.end(), first) - drawFirstTri.begin()) - 1;
      for (uint64_t g = first; g < last;) {
        while (drawFirstTri[d + 1] <= g) ++d;
        const uint64_t end = std::min(last, drawFirstTri[d + 1]);
        SetupTriangles(m.verts, m.draws[d], uint32_t(d), uint32_t(g - drawFirstTri[d]), uint32_t(end - drawFirstTri[d]),
                       vp, tris, bins.counters);
        g = end;
      }
      // Counting sort of (triangle, tile) pairs by tile, keeping triangle order within a tile,
      // over the tiles this chunk touches only (in order of first touch). `count` is a
      // per-thread array over all tiles, all zero between chunks.
      std::vector<uint32_t>& count = m.tileCountScratch.local();
      if (count.size() < size_t(tileCount)) count.assign(size_t(tileCount), 0);
      bins.runs.clear();
      for (const TriSetup& t : tris)
        for (int ty = std::max(ty0, t.y0 >> kTileSizeLog2); ty <= std::min(ty1, t.y1 >> kTileSizeLog2); ++ty)
          for (int tx = std::max(tx0, t.x0 >> kTileSizeLog2); tx <= std::min(tx1, t.x1 >> kTileSizeLog2); ++tx) {
            const uint32_t tile = uint32_t(ty * tilesX + tx);
            if (count[tile]++ == 0) bins.runs.push_back({tile, 0, 0});
          }
      uint32_t offset = 0;
      for (TileRun& r : bins.runs) {
        r.begin = r.end = offset;  // `end` is the fill cursor until the copy is done
        offset += count[r.tile];
        count[r.tile] = uint32_t(&r - bins.runs.data());  // tile -> its run, while filling
      }
      bins.binned.resize(offset);
      for (const TriSetup& t : tris)
        for (int ty = std::max(ty0, t.y0 >> kTileSizeLog2); ty <= std::min(ty1, t.y1 >> kTileSizeLog2); ++ty)
          for (int tx = std::max(tx0, t.x0 >> kTileSizeLog2); tx <= std::min(tx1, t.x1 >> kTileSizeLog2); ++tx)
            bins.binned[bins.runs[count[ty * tilesX + tx]].end++] = t;
      for (const TileRun& r : bins.runs) count[r.tile] = 0;
    });
    // Transpose: each tile's runs in chunk order (a serial pass over the runs, which number
    // about the tiles each chunk touches).
    m.tileRunStart.assign(size_t(tileCount) + 1, 0);
    for (size_t c = 0; c < chunkCount; ++c)
      for (const TileRun& r : m.chunks[c].runs) ++m.tileRunStart[r.tile + 1];
    for (int t = 0; t < tileCount; ++t) m.tileRunStart[t + 1] += m.tileRunStart[t];
    m.tileRuns.resize(m.tileRunStart[tileCount]);
    std::vector<uint32_t> cursor(m.tileRunStart.begin(), m.tileRunStart.end() - 1);
    for (size_t c = 0; c < chunkCount; ++c)
      for (const TileRun& r : m.chunks[c].runs)
        m.tileRuns[cursor[r.tile]++] = {m.chunks[c].binned.data() + r.begin, r.end - r.begin};
    for (size_t c = 0; c < chunkCount; ++c) {
      stats.trianglesClipped += m.chunks[c].counters.clipped;
      stats.trianglesSetUp += m.chunks[c].counters.setUp;
      stats.binEntries += m.chunks[c].binned.size();
    }
    m.chunks.resize(chunkCount);
  }
  {
    ScopedPassTimer timer(times, prefix + (target.depthOnly ? ".tiles(depth)" : ".tiles"));
    const GBufferView& gv = target.gb;
    m.tileFragments.assign(size_t(tileCount), 0);
    tbb::parallel_for(0, tileCount, [&](int tile) {
      const int tileX = tile % tilesX, tileY = tile / tilesX;
      if (tileX < tx0 || tileX > tx1 || tileY < ty0 || tileY > ty1) return;  // outside the scissor
      TraceTask task("raster.tile");
      TileJob job;
      job.tileIndex = tile;
      job.x0 = (tile % tilesX) * kTileSize;
      job.y0 = (tile / tilesX) * kTileSize;
      job.x1 = std::min(frame.width, job.x0 + kTileSize);
      job.y1 = std::min(frame.height, job.y0 + kTileSize);
      job.draws = m.draws.data();
      // The tile's triangle count sizes the kernel's scratch here, outside the kernel.
      const ChunkRun* runs = m.tileRuns.data() + m.tileRunStart[tile];
      const size_t runCount = m.tileRunStart[tile + 1] - m.tileRunStart[tile];
      job.runs = runs;
      job.runCount = runCount;
      size_t tileTriangles = 0;
      for (size_t i = 0; i < runCount; ++i) tileTriangles += runs[i].count;
      TileScratch& scratch = m.scratch.local();
      if (scratch.tris.capacity() < tileTriangles) {
        scratch.tris.reserve(tileTriangles);
        scratch.shadeReady.reserve(tileTriangles);
      }
      if (scratch.shade.size() < tileTriangles) scratch.shade.resize(tileTriangles);
      job.scratch = &scratch;
      job.gb = gv;
      job.depthOnly = target.depthOnly;
      m.tileFragments[tile] = RasterizeTile(job);
    });
    for (uint64_t f : m.tileFragments) stats.fragmentsPassed += f;
  }
  if (statsOut) *statsOut = stats;
}

}  // namespace gloam
