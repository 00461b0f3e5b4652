// Internal to screenspace/: what LSAO's gather kernel reads, as raw arrays, and its two
// implementations: GatherRowScalar (lsao.cc, the reference) and GatherRow (lsao_kernels.cc,
// Highway, dispatched per call), which give the same bits: the same operations in the same
// order (simd/simd.h's rules), lanes being pixels x = r, r + 3, r + 6, ... of one row, so every
// lane of a vector gathers the same slices.
#pragma once
#include "core/pixel.h"
#include <cstdint>

#include "screenspace/lsao_scalar.h"

namespace gloam::lsao {

// One sweep direction's screen geometry, shared by the sweep and the gather. Coordinates along
// its major axis (the step's larger component) and minor axis. Every line sample lies on a pixel
// centre, as in ezEngine's LSAO ("all directions are aligned so that we always hit pixels"):
// line l starts at the integer point (major0_l, minor0_l) = lineStart[2 (firstLine + l) + 0, 1]
// and sample j lies at start + j (stepMajorI, stepMinorI). Its start is the point of the regular
// line minor = interceptMin + l spacing + slope major at major0_l = majorStart + the line's
// jitter (a whole number of pixels below one step), rounded to a pixel: lines run up to half a
// pixel beside their regular place.
struct GatherDirection {
  int32_t stepX, stepY;          // the integer step, pixels
  int32_t stepMajorI, stepMinorI;  // the same along the major and minor axes
  float stepMajor, slope, interceptMin, spacing, majorStart, dirX, dirY;  // dir: unit screen direction
  float minAhead;  // line samples closer than this (in samples) along the line are skipped
  int32_t majorX, lines, samplesPerLine;
  uint32_t firstLine;  // index of its line 0 in lineStart (pairs)
  uint32_t offset;     // of its line 0 in occluders
};

// The pixel of sample j of the line starting at `start` (major0, minor0; may lie off screen).
// SamplePixelV is its twin.
inline void SamplePixel(const GatherDirection& d, const int32_t* start, int j, int* x, int* y) {
  const int major = start[0] + j * d.stepMajorI, minor = start[1] + j * d.stepMinorI;
  *x = d.majorX ? major : minor;
  *y = d.majorX ? minor : major;
}

// The view-space point of pixel centre (ndcX, ndcY) at view depth z, for projections whose clip
// x and y depend on view x and y alone and whose clip w on view z alone (perspective and
// orthographic ones, centred or not; Lsao checks): x = z (ndcX rx[0] + rx[1]) + (ndcX rx[2] +
// rx[3]), y likewise with ry. The set-up writes its positions so, and the sweep and the gather
// rebuild a pixel's point from its z alone: one plane read instead of three.
inline Vec3f PixelPoint(const float* rx, const float* ry, float ndcX, float ndcY, float z) {
  return {z * (ndcX * rx[0] + rx[1]) + (ndcX * rx[2] + rx[3]), z * (ndcY * ry[0] + ry[1]) + (ndcY * ry[2] + ry[3]), z};
}
using gloam::PixelNdcX;  // core/pixel.h
using gloam::PixelNdcY;

// The set-up stage: view-space positions and normals of the G-buffer, and its depth with 0
// where there is no geometry.
struct SetupContext {
  int width = 0, height = 0;
  int strideF = 0, strideB = 0;  // of the float planes (inputs and outputs alike) and of coverage
  const float *depth = nullptr, *normalX = nullptr, *normalY = nullptr, *normalZ = nullptr;
  const uint8_t* coverage = nullptr;
  const float* viewFromClip = nullptr;  // 16 floats, column-major
  float viewFromWorld[9] = {};          // its rotation, column-major
  float rayX[4] = {}, rayY[4] = {};     // PixelPoint's
  float *posX = nullptr, *posY = nullptr, *posZ = nullptr, *nrmX = nullptr, *nrmY = nullptr, *nrmZ = nullptr;
  float* validDepth = nullptr;
};
void SetupPixel(const SetupContext& c, int x, int y);
void SetupRowScalar(const SetupContext& c, int y);
void SetupRow(const SetupContext& c, int y);

struct GatherContext {
  int width = 0, height = 0, stride = 0;  // stride: of every plane, in floats
  int slices = 0;
  bool interleave = true, falloffLerp = false, perspective = true;
  float nearField = 2, invRadius2 = 0;
  Vec3f orthoView{0, 0, 1}, txy{0, 0, 0};
  const float* viewFromClip = nullptr;  // 16 floats, column-major
  float rayX[4] = {}, rayY[4] = {};     // PixelPoint's
  const float *posX = nullptr, *posY = nullptr, *posZ = nullptr;
  const float *nrmX = nullptr, *nrmY = nullptr, *nrmZ = nullptr;
  const float* depth = nullptr;          // reversed-Z depth, 0 where there is no geometry
  const uint16_t* occluders = nullptr;   // padded by 2 entries (read 4 bytes at a time)
  uint16_t* occluderOut = nullptr;       // the same array, written by the sweep
  float bias = 0.85f;                    // the sweep's fixed tangent
  int stackSize = 16;                    // the sweep's ring stack: 4, 8, 16, 32 or 64 entries
  const int32_t* lineStart = nullptr;    // per line of every direction: major0, minor0
  const GatherDirection* dirs = nullptr;
  const Vec3f* towards = nullptr;        // per direction: the view-space step towards its occluders
  const float* span = nullptr;           // per slice
  float *partial = nullptr, *unoccluded = nullptr;
  // The screen-space diffuse's occluders (null: not wanted; interleave only): per pixel i = y
  // stride + x, kWinnerSlots entries from i kWinnerSlots, one per gathered side (slot 2 g + side
  // for the g-th gathered slice): the winning occluder's pixel (y stride + x; -1: none) and the
  // side's slice weight times the part of the side it occludes (OccludedPart).
  int32_t* winner = nullptr;
  float* winnerWeight = nullptr;
  bool filter = true;
  float* ao = nullptr;  // the filter's output, same layout
};

constexpr int kWinnerSlots = 4;  // 2 slices x 2 sides: the 3x3 interleave of 18 slices

// The sweep of lines [l0, l1) of direction di: each line sample's occluder (lsao.h).
void SweepLinesScalar(const GatherContext& c, int di, int l0, int l1);
void SweepLines(const GatherContext& c, int di, int l0, int l1);
// Pixels [x0, x1) of row y (x0 a multiple of 3, so the interleave pattern of a lane follows
// from x mod 3).
void GatherRowScalar(const GatherContext& c, int y, int x0, int x1);

// Plain horizon marching (RenderHorizonAo): `gc`'s positions, normals, depth and frame, and
// per direction (2 slices) its screen direction and view-space step towards the occluders.
struct HorizonContext {
  const GatherContext* gc = nullptr;
  int slices = 0, steps = 0;   // steps 0: every pixel (the brute force)
  float span = 0;              // pi / slices
  float radiusPx = 0;          // radius x pixels per metre (at unit distance in perspective)
  bool falloff = true;
  const float *dirX = nullptr, *dirY = nullptr;
  const Vec3f* towards = nullptr;
  float* ao = nullptr;         // same layout as the planes
};
void HorizonRowScalar(const HorizonContext& c, int y);
void HorizonRow(const HorizonContext& c, int y);  // steps > 0 only
void GatherRow(const GatherContext& c, int y, int x0, int x1);
// The ratio of partial to unoccluded visibility, through the 3x3 filter when c.filter, clamped
// to [0.03, 1]; 1 without geometry. FilterRow runs the SIMD twin on interior pixels and
// FilterPixel on the first column and the row's tail.
float FilterPixel(const GatherContext& c, int x, int y);
void FilterRowScalar(const GatherContext& c, int y);
void FilterRow(const GatherContext& c, int y);

// The screen-space diffuse resolve (Lsao::ResolveDiffuse): the raw sums per pixel, then two
// passes of a depth- and normal-aware 3x3 filter with AO's weights, the second with taps 3 pixels
// apart (a trous): it averages 9 of the interleave's 3x3 blocks, 9 independent sets of the 36
// directions, over a 9 x 9 footprint. Planes share `stride` (floats); winners as GatherContext's.
//   pass 1 (step 1): sum[k] = Sum w raw[k] (k < 3), sum[3] = Sum w unoccluded
//   pass 2 (step 3): out[k] = pi Sum w sum[k] / Sum w sum[3] (0 when that is not > 0)
// w = 1 at the centre, else [valid] [|n . (q - p)| < 0.02 |z_p| step] max(0, n . n_q)^4; without
// the filter, pass 1 keeps the centre alone and pass 2 is skipped (its ratio at the centre).
struct DiffuseContext {
  int width = 0, height = 0, stride = 0;
  const float *posX = nullptr, *posY = nullptr, *posZ = nullptr;
  const float *nrmX = nullptr, *nrmY = nullptr, *nrmZ = nullptr;
  const float* unoccluded = nullptr;
  const int32_t* winner = nullptr;
  const float* winnerWeight = nullptr;
  const uint32_t* lit = nullptr;  // RGBE words (simd/math_scalar.h), the same stride
  float* raw[3] = {};
  float* sum[4] = {};  // pass 1's output
  bool filter = true, facing = false;
  float maxLit = 0;  // > 0: a winner's colour is scaled so its largest channel is at most this
  float* out[3] = {};
};
void DiffuseRawRowScalar(const DiffuseContext& c, int y);
void DiffuseRawRow(const DiffuseContext& c, int y);
// Pass 1 (`second` false) or 2 of pixel (x, y) / of row y.
void DiffuseFilterPixel(const DiffuseContext& c, int x, int y, bool second);
void DiffuseFilterRowScalar(const DiffuseContext& c, int y, bool second);
void DiffuseFilterRow(const DiffuseContext& c, int y, bool second);

// The half-resolution run's upsample (LsaoSettings::halfResolution): full-resolution pixel (x, y)
// lies at half-resolution (x / 2 - 1/4, y / 2 - 1/4); its 4 bilinear neighbours (clamped to the
// half image) weigh b_k [q_k has geometry] [|n . (q_k - p)| < 0.04 |z_p|] max(0, n . n_k)^4
// (p, n the full pixel's view-space point and normal, q_k, n_k the neighbour's); out = Sum w v /
// Sum w. Where every weight is 0, the neighbour with geometry nearest p's plane; where none has
// geometry, or p has none, `fallback`. Planes: full ones share `stride`, half ones `strideHalf`.
struct UpsampleContext {
  int width = 0, height = 0, stride = 0;           // full resolution
  int halfWidth = 0, halfHeight = 0, strideHalf = 0;
  const float *posX = nullptr, *posY = nullptr, *posZ = nullptr, *nrmX = nullptr, *nrmY = nullptr, *nrmZ = nullptr;
  const float *hPosX = nullptr, *hPosY = nullptr, *hPosZ = nullptr, *hNrmX = nullptr, *hNrmY = nullptr, *hNrmZ = nullptr;
  int channels = 1;
  const float* in[3] = {};
  float* out[3] = {};
  float fallback = 1.0f;
};
void UpsamplePixel(const UpsampleContext& c, int x, int y);
void UpsampleRowScalar(const UpsampleContext& c, int y);
void UpsampleRow(const UpsampleContext& c, int y);

// The half-resolution run's inputs (LsaoSettings::halfResolution): half pixel (X, Y) from the
// full pixels 2X + (0, 1), 2Y + (0, 1): depth and normal averaged when all 4 have geometry and
// d00 + d11 = d01 + d10 to 1e-4 of the nearest (a plane), else the nearest valid pixel's (the
// largest reversed-Z depth; ties: the first in row order); coverage when any has geometry. The
// lit buffer: the mean of the 4 decoded colours, encoded again (DownsampleLit).
struct DownsampleContext {
  int halfWidth = 0, halfHeight = 0;
  int stride = 0, strideB = 0, strideHalf = 0, strideHalfB = 0;  // floats / bytes a row
  const float *depth = nullptr, *nx = nullptr, *ny = nullptr, *nz = nullptr;
  const uint8_t* coverage = nullptr;
  float *outDepth = nullptr, *outNx = nullptr, *outNy = nullptr, *outNz = nullptr;
  uint8_t* outCoverage = nullptr;
};
void DownsamplePixel(const DownsampleContext& c, int X, int Y);
void DownsampleRowScalar(const DownsampleContext& c, int Y);
void DownsampleRow(const DownsampleContext& c, int Y);
uint32_t DownsampleLit(const uint32_t* row0, const uint32_t* row1, int X);
void DownsampleLitRowScalar(const uint32_t* row0, const uint32_t* row1, uint32_t* out, int halfWidth);
void DownsampleLitRow(const uint32_t* row0, const uint32_t* row1, uint32_t* out, int halfWidth);

}  // namespace gloam::lsao
