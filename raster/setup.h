// Internal to raster/: the per-frame draw list, vertex arrays, and the per-triangle setup shared
// by the binned SIMD rasterizer and the scalar reference (clipping, snapping, culling, edge and
// plane equations, per-triangle shading constants). Scalar code; runs once per triangle.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "raster/fixed_point.h"
#include "scene/scene.h"

namespace gloam::raster {

// Clip-space outcode bits: a vertex is outside a plane when its bit is set.
enum : uint8_t {
  kOutNear = 1,   // z > w, or w <= 0 (depth > 1: in front of the near plane)
  kOutFar = 2,    // z < 0 (depth < 0)
  kOutRight = 4,  // x > gx w   (guard band, gx = 1 + 2 kGuardBandPixels / width)
  kOutLeft = 8,   // x < -gx w
  kOutTop = 16,   // y > gy w
  kOutBottom = 32 // y < -gy w
};

struct Viewport {
  int width = 0, height = 0;
  float fw = 0, fh = 0;          // width, height as float
  float guardX = 0, guardY = 0;  // gx, gy above
  static Viewport Make(int width, int height);
};

// A texture as the kernels read it: all mip levels in one texel array.
struct TexView {
  const uint32_t* texels = nullptr;  // RGBA8, level l starts at offset[l]
  int levels = 0;
  int32_t offset[16] = {}, width[16] = {}, height[16] = {};
  float widthF[16] = {}, heightF[16] = {};
  bool srgb = true;
  WrapMode wrapS = WrapMode::Repeat, wrapT = WrapMode::Repeat;
};

// Texture coordinate u wrapped into [0, 1] by the sampler's mode (glTF wrap modes).
float WrapCoord(float u, WrapMode mode);
// Bilinear filter of level `level` at wrapped coordinates (su, sv), texel centres at
// (i + 0.5) / size; RGB decoded to linear when the texture is sRGB. The scalar twin of the SIMD
// kernel's fetch, shared by the scalar reference rasterizer and the ray-traced reference.
void Bilinear(const TexView& t, int level, float su, float sv, float rgba[4]);

// What is the same for every triangle of a draw.
struct ShadeMaterial {
  bool hasUv = false, hasColor = false, alphaMask = false;
  float base[4];  // base colour factor
  float roughness, metalness, alphaCutoff;
  const TexView* tex = nullptr;
  uint32_t materialId, instanceId;
};
// One visible instance of the frame.
struct DrawInfo {
  uint32_t instance = 0, materialIndex = 0;
  const Mesh* mesh = nullptr;
  const Material* material = nullptr;
  const TexView* baseColor = nullptr;  // nullptr: no texture
  float clipFromObject[16];            // column-major
  float worldNormalFromObject[9];      // column-major inverse transpose of worldFromObject's 3x3
  bool mirrored = false;               // det(worldFromObject) < 0: winding flips
  bool cullBackFaces = true;
  bool alphaTest = false;              // alpha-mask material with a texture and uvs
  uint32_t vertexOffset = 0;           // first vertex in FrameVertices
  ShadeMaterial shade;                 // the material as the shading formulas read it
};

// X of a vertex outside a clip plane (outcode != 0), so the SIMD setup can tell from one gather.
constexpr int32_t kOutsideX = INT32_MIN;

// Transformed vertices of every draw, SoA: only what triangle setup reads for every triangle
// (17 bytes a vertex; San Miguel transforms ~5 M vertices a frame, so every byte here is
// bandwidth). X/Y/depth/invW are valid where outcode == 0 (else X = kOutsideX, Y = 0). Clip
// coordinates (for clipping) and world normals (for triangles that are set up) are recomputed
// from the mesh with the same scalar twins, TransformPoint and TransformNormal.
struct FrameVertices {
  std::vector<float> depth, invW;
  std::vector<int32_t> X, Y;
  std::vector<uint8_t> outcode;
  void Resize(size_t n);
};

// A vertex in clip space with its barycentric coordinates in the original triangle.
struct ClipVertex {
  float x, y, z, w, b1, b2;
};
// A snapped screen-space vertex.
struct ScreenVertex {
  int32_t X, Y;
  float depth, invW, b1, b2;
};

// Scalar twin of the transform kernel's projection (same operations, same order).
uint8_t Outcode(float x, float y, float z, float w, const Viewport& vp);
ScreenVertex ProjectToScreen(const ClipVertex& v, const Viewport& vp);
// Scalar twin of the transform kernel: clip = clipFromObject * (x, y, z, 1).
void TransformPoint(const float* m, float x, float y, float z, float out[4]);
// Scalar twin of the transform kernel for vertex i of draw.mesh, written at draw.vertexOffset + i
// (vertices outside a clip plane are not projected: X = kOutsideX).
void TransformVertex(const DrawInfo& draw, uint32_t i, const Viewport& vp, FrameVertices& out);
// Sizes `out` for every draw's vertices and transforms them all with TransformVertex.
void TransformAllVertices(const std::vector<DrawInfo>& draws, const Viewport& vp, FrameVertices& out);

// Scalar twin of the kernel's normal transform: n = normalize(worldNormalFromObject * n_object).
void TransformNormal(const float* m, float x, float y, float z, float out[3]);

enum : uint32_t { kTriBackFace = 1, kTriAlphaTest = 2 };

// A set-up (sub-)triangle, oriented det > 0. Planes: depth, W = 1/w, P1 = b1/w, P2 = b2/w, each
// {c, a, b} with v = (c + a fx) + b fy, fx = px - x0, fy = py - y0 (fixed_point.h).
struct TriSetup {
  // Deliberately leaves the fields uninitialised: setup writes every one, and zeroing the record
  // per triangle in emplace_back/resize cost a quarter of the setup time on mesh:1000000.
  TriSetup() {}
  // Read by the visibility pass (the first two cache lines).
  int32_t A[3], B[3];  // edge i is opposite vertex i; E'_i = A px + B py + Q
  int64_t Q[3];
  int16_t x0, y0, x1, y1;  // inclusive pixel bounding box, inside the viewport (<= 8192)
  float plane[4][3];       // depth first
  uint32_t draw, prim, flags;
  // Read when shading. The original triangle's vertex attributes (world normals, uvs) are copied
  // here during setup, where the vertices are read in order anyway, so shading never chases
  // mesh indices.
  float n[3][3];
  float uv[3][2];
};
// Binning copies every record once per tile it touches: its size is memory traffic.
static_assert(sizeof(TriSetup) == 176, "TriSetup layout changed: check the binning traffic");
enum { kPlaneDepth = 0, kPlaneW = 1, kPlaneP1 = 2, kPlaneP2 = 3 };

// Clipped polygons hold at most kMaxClipVertices vertices. In exact arithmetic a triangle clipped
// by six planes has at most 9; rounding can make the polygon slightly non-convex and add more, so
// there is room for 16, and a polygon that would exceed it is dropped (setup.cc).
constexpr int kMaxClipVertices = 16;
constexpr size_t kMaxTrianglesPerClippedTriangle = kMaxClipVertices - 2;

struct SetupCounters {
  uint64_t clipped = 0, setUp = 0;
};

// Sets up triangles [primBegin, primEnd) of draw `drawIndex` in order: the SIMD kernel (in
// kernels.cc) for triangles entirely inside the clip volume, SetupTriangle for the others. Same
// output as calling SetupTriangle for each.
void SetupTriangles(const FrameVertices& verts, const DrawInfo& draw, uint32_t drawIndex, uint32_t primBegin,
                    uint32_t primEnd, const Viewport& vp, std::vector<TriSetup>& out, SetupCounters& counters);

// The snapped, oriented vertices of a set-up triangle (fixed_point.h), for the reference
// rasterizer and the tests: the binned records do not carry them.
struct SnappedTriangle {
  int32_t X[3], Y[3];
};

// Sets up triangle `prim` of draw `drawIndex` (vertex indices i0..i2 into `verts`, relative to
// the draw's vertexOffset already added), clipping when needed, and appends 0..7 TriSetups to
// `out` in order; with `snapped`, also their vertices, one entry per TriSetup.
void SetupTriangle(const FrameVertices& verts, uint32_t i0, uint32_t i1, uint32_t i2,
                   const DrawInfo& draw, uint32_t drawIndex, uint32_t prim, const Viewport& vp,
                   std::vector<TriSetup>& out, SetupCounters& counters,
                   std::vector<SnappedTriangle>* snapped = nullptr);

// The definition of coverage (fixed_point.h), straight from the snapped vertices in int64: the
// reference rasterizer uses it, and tests check the SIMD kernel's E' = A px + B py + Q form
// against it.
bool CoversPixel(const SnappedTriangle& t, int px, int py);

// Per-triangle constants of the shading formulas (normals, uvs, colours, material), shared by
// the SIMD kernel and the reference. Attribute k is interpolated as (a0 + b1 d1) + b2 d2 with the
// perspective-correct barycentrics b1 = P1 / W, b2 = P2 / W of the original triangle.
// ShadeTri holds what varies per triangle, all 4-byte fields, so the kernel can gather them for
// 16 lanes of 16 different triangles (offsets in floats: ShadeField).
struct ShadeTri {
  float n0[3], nd1[3], nd2[3];
  float uv0[2], uvd1[2], uvd2[2];
  float c0[3], cd1[3], cd2[3];
  // Screen-space derivatives of U = u W and V = v W (linear in screen space), for texture LOD:
  // du/dx = (dUdx - u dWdx) / W.
  float dUdx, dUdy, dVdx, dVdy, dWdx, dWdy;
  float planeW[3], planeP1[3], planeP2[3];  // copies of TriSetup's
  int32_t x0, y0;                           // the planes' origin pixel
  float normalSign;                         // -1 on back faces (double-sided materials), else 1
  uint32_t draw, primitiveId;
};
struct ShadeConst {
  ShadeTri tri;
  const ShadeMaterial* mat;  // the draw's
};
static_assert(offsetof(ShadeConst, tri) == 0, "the resolve gathers ShadeTri fields from ShadeConst's address");
#define GLOAM_SHADE_FIELD(member) (offsetof(::gloam::raster::ShadeTri, member) / sizeof(float))
void ComputeShadeConst(const TriSetup& t, const DrawInfo& draw, ShadeConst* s);

// Builds the draw list for a frame: frustum-culls instances, composes matrices, assigns vertex
// offsets. `texViews` must outlive the draws (one per scene texture).
// cullBackFaces = false draws both sides of every material. ndcRect (x0, y0, x1, y1), when given,
// narrows the frustum's x and y to that NDC rectangle for culling. skipInstance is not drawn.
void BuildDraws(const Scene& scene, const FrameContext& frame, const std::vector<TexView>& texViews,
                std::vector<DrawInfo>& draws, uint64_t* culled, bool cullBackFaces = true, const double* ndcRect = nullptr,
                uint32_t skipInstance = UINT32_MAX);
void BuildTexViews(const Scene& scene, std::vector<TexView>& views,
                   std::vector<std::vector<uint32_t>>& storage);

}  // namespace gloam::raster
