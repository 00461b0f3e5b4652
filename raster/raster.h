// The rasterizer: scene + frame -> G-buffer.
//
// Pipeline: per-instance frustum culling; SIMD vertex transform to clip space (SoA); per triangle
// chunk (a fixed 1024 triangles of the draw sequence, independent of the thread count) triangle setup
// (homogeneous clipping against near/far and a guard band, snapping, culling, edge and plane
// equations) and binning into 64x64 tiles, bins indexed [tile][chunk]; then per tile (one owner)
// the SIMD kernel walks the chunks' bins in chunk order: 16x4 blocks with trivial accept/reject,
// early depth test, perspective-correct attributes, trilinear textures, alpha cut-out, G-buffer
// writes. Output bits do not depend on the thread count or the SIMD target.
//
// Conventions: see core/gbuffer.h (planes, depth), core/camera.h (clip space),
// raster/fixed_point.h (precision, fill rule). Thread safety: one Rasterizer per frame in flight;
// Render uses oneTBB inside the calling thread's task arena.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "core/camera.h"
#include "core/gbuffer.h"
#include "core/timing.h"
#include "scene/scene.h"

namespace gloam {

struct RasterOptions {
  // Write depth and coverage only; the other planes keep what they held. Alpha cut-outs are
  // tested as in the full mode (a leaf's shadow has its holes).
  bool depthOnly = false;
  // false: both sides of every triangle are drawn, whatever the material says (shadow maps: a
  // shadow ray is stopped by either side, as the ray-traced references' are).
  bool cullBackFaces = true;
  // Only the pixels [x0, x1) x [y0, y1) are needed (a shadow map's texels that receivers read):
  // whole 64 x 64 tiles outside it are neither binned nor written (they keep what they held),
  // and instances whose bounds lie outside it are culled. Empty (x0 >= x1): the whole image.
  struct Rect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  } scissor;
  // An instance left out (an area light's own shadow maps: a light does not shadow itself).
  uint32_t skipInstance = UINT32_MAX;
};

// Where a depth-only render goes: width x height floats at `depth`, rows `stride` floats apart
// (a multiple of 16, at least width rounded up to 16: the tiles write whole vectors), e.g. one
// map of a shadow atlas. Reversed-Z depth, 0 where nothing was drawn (core/gbuffer.h).
struct DepthView {
  float* depth = nullptr;
  int width = 0, height = 0, stride = 0;
};
// A depth-only render target of its own (shadow maps, depth pre-passes): 4 bytes a pixel.
struct DepthTarget {
  int width = 0, height = 0;
  Plane<float> depth;
  void Allocate(int w, int h) {
    width = w;
    height = h;
    depth.Allocate(w, h);
  }
  DepthView View() { return {depth.data(), width, height, depth.rowStride()}; }
};

// Counts that prove what work was done; identical for any thread count and target.
struct RasterStats {
  // Culled: outside the frustum, or a masked material whose constant alpha is below its cutoff.
  uint64_t instancesDrawn = 0, instancesCulled = 0;
  uint64_t trianglesIn = 0;       // triangles of the drawn instances
  uint64_t trianglesClipped = 0;  // triangles that needed homogeneous clipping
  uint64_t trianglesSetUp = 0;    // (sub-)triangles binned after culling
  uint64_t binEntries = 0;        // (triangle, tile) pairs
  uint64_t fragmentsPassed = 0;   // pixel writes that passed the depth (and alpha) test
};

class Rasterizer {
 public:
  Rasterizer();
  ~Rasterizer();
  // Renders `scene` into `gbuffer` (allocated at frame.width x frame.height if needed): every
  // plane of every pixel is written, cleared where no triangle covers it (depth-only mode:
  // depth and coverage only).
  // `times`, when given, receives the time of each stage. The scene must be valid (ValidateScene).
  void Render(const Scene& scene, const FrameContext& frame, const RasterOptions& options,
              GBuffer& gbuffer, RasterStats* stats = nullptr, PassTimes* times = nullptr);
  // Depth only into `target` (allocated at frame.width x frame.height if needed): the same depth
  // bits as Render's depth plane with options.depthOnly. Timer names carry `timerPrefix`
  // ("shadow.c0" gives "shadow.c0.transform", ...).
  void RenderDepth(const Scene& scene, const FrameContext& frame, const RasterOptions& options, DepthTarget& target,
                   RasterStats* stats = nullptr, PassTimes* times = nullptr, const char* timerPrefix = "raster");
  // The same into a view of frame.width x frame.height floats.
  void RenderDepth(const Scene& scene, const FrameContext& frame, const RasterOptions& options, DepthView target,
                   RasterStats* stats = nullptr, PassTimes* times = nullptr, const char* timerPrefix = "raster");

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  struct Target;
  void RenderTo(const Scene& scene, const FrameContext& frame, const RasterOptions& options, const Target& target,
                RasterStats* stats, PassTimes* times, const std::string& prefix);
};

// The slow, obviously correct scalar reference: every triangle in order, every pixel of its
// bounding box, the int64 edge function E(P) > 0 or top-left == 0 test of fixed_point.h, the same
// shading formulas written as plain scalar code. Single-threaded. Shares with Rasterizer only the
// per-triangle setup (clipping, snapping, plane equations), which tests check on their own.
void RasterizeReference(const Scene& scene, const FrameContext& frame, const RasterOptions& options,
                        GBuffer& gbuffer, RasterStats* stats = nullptr);

}  // namespace gloam
