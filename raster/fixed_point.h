// Fixed-point formats, precision budget and fill rule of the rasterizer.
//
// Screen space: x right, y down, in pixels; pixel (px, py) has its centre at (px + 0.5, py + 0.5).
// Vertices are snapped to 1/256 pixel (8 sub-pixel bits, as D3D11): X = floor(x * 256 + 0.5),
// int32. Pixel centres are at 256 px + 128.
//
// Budget. The image is at most kMaxImageSize = 8192 pixels wide and high, and the guard band
// lets vertices go kGuardBandPixels = 8000 beyond each side before a triangle is clipped against
// it, so |x|, |y| < 16384 px and |X|, |Y| < 2^22. Edge deltas dx = Xb - Xa are < 2^23.
// - Triangle area (2 x signed area, "det") and the edge constants need 23 + 23 + 1 = 47 bits:
//   int64.
// - The edge function of edge a->b at pixel centre P is
//     E(P) = dx * (PY - Ya) - dy * (PX - Xa) = 256 * (A px + B py) + K,
//   A = -dy, B = dx, K = dx (128 - Ya) - dy (128 - Xa)  (int64).
//   A pixel is inside when E > 0, or E = 0 on a top-left edge (see below). With bias = 0 for
//   top-left edges and 1 otherwise, "E - bias >= 0" is exactly "E' >= 0" for the integer
//     E'(px, py) = A px + B py + Q,   Q = floor((K - bias) / 256),
//   which is evaluated without error: in int64 at a block's corner, and in int32 lanes inside a
//   16x4 block only for edges that cross the block, where |E'| <= 15 |A| + 3 |B| < 2^28.
//
// Fill rule (top-left, D3D/GL convention). Triangles are oriented so that det > 0 (det is the
// cross product (v1 - v0) x (v2 - v0) in y-down screen space; every interior point then has E > 0
// on all three edges). A top edge is exactly horizontal with the interior below it (dy == 0,
// dx > 0); a left edge has the interior to its right (dy < 0). Pixel centres exactly on a shared
// edge belong to exactly one of the two triangles, so meshes are watertight with no double hits.
//
// Depth and attributes are float plane equations v(px, py) = (c + a * fx) + b * fy with
// fx = px - x0, fy = py - y0 relative to the triangle's bounding-box corner (x0, y0): exact
// integers converted to float, so every target evaluates the same operations on the same values.
#pragma once
#include <cstdint>

namespace gloam::raster {

constexpr int kSubpixelBits = 8;
constexpr int kSubpixelScale = 1 << kSubpixelBits;  // 256
constexpr int kMaxImageSize = 8192;
constexpr int kGuardBandPixels = 8000;

// Tiles are 64 x 64 pixels: one tile's G-buffer rows (12 four-byte planes) stay in L2, and tile
// edges fall on 64-byte boundaries of every float plane so two tiles never share a cache line.
constexpr int kTileSizeLog2 = 6;
constexpr int kTileSize = 1 << kTileSizeLog2;
// Inside a tile the kernel walks 16 x 4 pixel blocks (one AVX-512 vector per row).
constexpr int kBlockWidth = 16;
constexpr int kBlockHeight = 4;

// floor(v / 256): C++20 defines >> of a negative signed value as arithmetic (floor) shift.
inline int64_t FloorDiv256(int64_t v) { return v >> 8; }
inline int64_t CeilDiv256(int64_t v) { return (v + 255) >> 8; }

}  // namespace gloam::raster
