// The GI cell file: one relocatable, read-only, offset-based POD buffer per 128 m world cell
// holding its voxel tree (voxel_tree.h) and the payload planes (technique.md §2.1, §2.3). The
// file is the buffer byte for byte; a reader validates it once (ValidateCell) and then reads it
// in place through a CellView. Modelled on NanoVDB's linear grid buffer.
//
// Layout (all integers little-endian; every array starts on a 64-byte boundary; pad bytes 0)
//
//   0    GiCellHeader (256 B, fields below)
//   256  nodes       VoxelNode[numNodes]            12 B each, breadth-first (voxel_tree.h)
//        pad to 64
//   A    LocalIrr     12 planes         binary16  | each present component: its planes back to
//   B    SunTransport 12 K_tod planes   binary16  | back, plane p at offset + p * planeStride * bytes;
//   C    SkyTransport 48 planes         binary16  | an absent component has offset 0 and no bytes
//   D    ProbeVis     8 planes          uint8     | (A <= B <= C <= D <= E, each 64-byte aligned)
//   E    Clearance    6 planes          binary16  |
//   totalBytes
//
//   Each plane holds one value for every data index [0, numData) (numData = numNodes +
//   numLeaves), padded to planeStride = numData rounded up to 64 elements, so a plane is a whole
//   number of 64-byte lines and a 16-lane gather reads one plane. Plane order:
//     LocalIrr     p = 3 coef + channel                    (coef: L1 SH 0..3, channel R, G, B)
//     SunTransport p = 12 keyframe + 3 coef + channel      (keyframe 0..K_tod-1)
//     SkyTransport p = 3 (4 row + col) + channel            (4x4 matrix from sky SH col to local SH row)
//     ProbeVis     p = k (probe index k = 0..3), 4 + k (its weight)
//     Clearance    p = 2 axis + side (axis x, y, z; side 0 towards -axis, 1 towards +axis)
//   SH values are IEEE binary16 (half.h), round to nearest even.
//   Clearance (gi_lookup.h "Clearance"): per data point and axis direction, the distance in metres
//   from the lattice centre to the first surface along that direction, capped at the level's
//   voxel size; binary16, finite and >= 0.
//
// Checksum: GloamHash64 (below) of bytes [32, totalBytes): everything after the checksum field.
// Validation (ValidateCell) checks everything a reader relies on: magic, version, header size,
// totalBytes against the buffer length, checksum, the fixed geometry (cell and level sizes,
// origin = key * 128), the top grid (16 x Gy x 16 inside the cell, all explicit non-terminal
// nodes), every node's child block (canonical breadth-first offsets: each block starts where the
// previous one ended, so indices only grow, no block overlaps another and there is no cycle),
// L1 nodes terminal with their leaves in [numNodes, numNodes + numLeaves), popcount totals equal
// to numNodes - G and numLeaves, offsets aligned, in range and in canonical order, reserved bytes
// zero, K_tod and the keyframe times, finite SH values and finite clearances >= 0 (-0 allowed;
// values above the cap are accepted: the lookup treats them as the cap). After it passes, no lookup can read
// out of bounds.
// Thread safety: buffers and views are read-only after construction; share them freely.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include "lighting/voxel_tree.h"

namespace gloam {

// The order of cell keys wherever cells are listed (the atlas's slots, the bake manifest): z,
// then y, then x.
inline bool CellKeyLess(ivec3 a, ivec3 b) { return std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x); }

enum GiComponent : uint32_t {
  kGiLocalIrr = 1u << 0,      // L1 SH x RGB, 12 values
  kGiSunTransport = 1u << 1,  // K_tod keyframes x 12 values
  kGiSkyTransport = 1u << 2,  // 4x4 x RGB, 48 values
  kGiProbeVis = 1u << 3,      // reserved: 4 x (uint8 probe index, uint8 weight)
  kGiClearance = 1u << 4,     // 6 distances to the first surface along +-x, +-y, +-z (leak test)
};
constexpr uint32_t kGiAllComponents = 0x1Fu;
constexpr int kGiComponentCount = 5;
constexpr int kGiClearanceBit = 4;
constexpr int kGiMaxSunKeyframes = 8;
// Version 2 added Clearance (and a fifth componentOffset in the header's reserved bytes);
// version 3 the bake key (what the cell was baked from), so a re-run bake keeps current cells and
// the renderer sees cells of different bakes.
constexpr uint32_t kGiFormatVersion = 3;
constexpr char kGiMagic[8] = {'G', 'L', 'O', 'A', 'M', 'G', 'I', '\0'};

// Planes of component bit index c (0..4) for K_tod sun keyframes.
constexpr int GiComponentPlanes(int c, int sunKeyframes) {
  return c == 0 ? 12 : c == 1 ? 12 * sunKeyframes : c == 2 ? 48 : c == 3 ? 8 : 6;
}
constexpr int GiComponentElementBytes(int c) { return c == 3 ? 1 : 2; }
constexpr uint32_t GiPlaneStride(uint32_t numData) { return (numData + 63u) & ~63u; }

struct GiCellHeader {
  char magic[8];                 //   0  kGiMagic
  uint32_t version;              //   8  kGiFormatVersion
  uint32_t headerBytes;          //  12  sizeof(GiCellHeader)
  uint64_t totalBytes;           //  16  the whole buffer
  uint64_t checksum;             //  24  GloamHash64 of bytes [32, totalBytes)
  int32_t cellKey[3];            //  32
  float cellSize;                //  44  128 m
  float origin[3];               //  48  world position of the cell's corner = key * 128
  float levelSize[3];            //  60  8, 2, 0.5 m
  int32_t topOrigin[3];          //  72  cell-local L0 coordinates of the top grid's first voxel (0, layer0, 0)
  int32_t topDims[3];            //  84  16, Gy, 16
  uint32_t numNodes;             //  96
  uint32_t numLeaves;            // 100
  uint32_t componentMask;        // 104  GiComponent bits
  uint32_t sunKeyframes;         // 108  K_tod, 0 without SunTransport
  uint32_t planeStride;          // 112  elements a plane holds
  uint32_t flags;                // 116  kGiFlag* bits
  float delta1;                  // 120  build margins, metres (informative)
  float delta2;                  // 124
  uint32_t budget;               // 128  data-point budget the build used (informative)
  uint32_t droppedSubdivisions;  // 132  L1 refinements the budget removed
  float sunTimes[kGiMaxSunKeyframes];  // 136  keyframe times (increasing; unused entries 0)
  uint64_t nodesOffset;          // 168  256
  uint64_t componentOffset[kGiComponentCount];  // 176  by component bit index, 0 when absent
  uint64_t bakeKey;              // 216  hash of the scene, lights and bake settings (0: unknown)
  uint8_t reserved[32];          // 224  zero
};
static_assert(sizeof(GiCellHeader) == 256);
static_assert(offsetof(GiCellHeader, checksum) == 24);
static_assert(offsetof(GiCellHeader, cellKey) == 32);
static_assert(offsetof(GiCellHeader, topDims) == 84);
static_assert(offsetof(GiCellHeader, sunTimes) == 136);
static_assert(offsetof(GiCellHeader, nodesOffset) == 168);
static_assert(offsetof(GiCellHeader, componentOffset) == 176);
static_assert(offsetof(GiCellHeader, bakeKey) == 216);
static_assert(offsetof(GiCellHeader, reserved) == 224);
constexpr uint32_t kGiFlagCoarsened = 1u << 0;      // the budget removed refinements
constexpr uint32_t kGiFlagOverBudget = 1u << 1;     // still over budget after coarsening
// LocalIrr leaves out the direct light of the emitters scene/lights.h's IsAreaLight picks: the
// frame draws them (LightSetup::areaLights). Files without it hold every emitter's direct light.
constexpr uint32_t kGiFlagAreaLightsApart = 1u << 2;
constexpr size_t kGiChecksumStart = 32;
// ReadCellFile refuses larger files before reading them.
constexpr uint64_t kGiMaxCellFileBytes = uint64_t(1) << 30;

// GloamHash64: a word-wise multiply-xorshift hash. The bytes are read as little-endian 64-bit
// words w_0..w_{m-1} (the last one zero-padded); word i goes to lane i mod 4:
//   lane = (lane ^ w) * P1;  lane ^= lane >> 31
// with lanes seeded S0..S3. Then h = size * P2 and for each lane in order
//   h = (h ^ lane) * P1;  h ^= h >> 29,  finally h ^= h >> 32; h *= P2; h ^= h >> 29.
// Every step is a bijection of the lane state, so changing any single word (any byte flip)
// always changes the result. P1 = 0x9E3779B97F4A7C15, P2 = 0xC2B2AE3D27D4EB4F,
// S_k = 0x243F6A8885A308D3 + k * P1. About 2-3 GB/s on one core.
uint64_t GloamHash64(const uint8_t* data, size_t size);

// Move-only, 64-byte-aligned bytes.
class CellBuffer {
 public:
  CellBuffer() = default;
  explicit CellBuffer(size_t size);  // zero-filled
  CellBuffer(CellBuffer&& o) noexcept;
  CellBuffer& operator=(CellBuffer&& o) noexcept;
  CellBuffer(const CellBuffer&) = delete;
  CellBuffer& operator=(const CellBuffer&) = delete;
  ~CellBuffer();
  uint8_t* data() { return data_; }
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

// Payload values for a tree, before linearisation. Each present component holds
// planes * numData values, plane-major (value of plane p, data index i at p * numData + i).
struct CellPayload {
  uint32_t components = 0;  // GiComponent bits
  int sunKeyframes = 0;     // K_tod in [1, 8] with SunTransport, else 0
  float sunTimes[kGiMaxSunKeyframes] = {};
  uint32_t flags = 0;  // kGiFlagAreaLightsApart or 0 (the build sets the others)
  uint64_t bakeKey = 0;
  std::vector<uint16_t> sh[3];  // binary16 planes of LocalIrr, SunTransport, SkyTransport
  std::vector<uint8_t> probeVis;
  std::vector<uint16_t> clearance;  // binary16 planes of Clearance

  // Sizes every present component for numData points (values 0).
  void Allocate(uint32_t numData, uint32_t components, int sunKeyframes);
  // Sets plane p of binary16 component c (bit index 0..2 or 4) at data index i (rounded to
  // binary16).
  void Set(int c, int p, uint32_t i, float value);
};

// The buffer of a tree and its payload. Throws std::invalid_argument when the payload does not
// match the tree (sizes, K_tod, component mask).
CellBuffer LinearizeCell(const CellTree& tree, const CellPayload& payload);

// "" when `data` (size bytes) is a valid cell buffer, else what is wrong (one sentence naming the
// field or array and the values).
std::string ValidateCell(const uint8_t* data, size_t size);

// Writes the buffer to `path` (temp file + rename). Throws InputError(path, ...).
void WriteCellFile(const std::string& path, const CellBuffer& buffer);
// Reads and validates a cell file. Throws InputError(path, problem) for anything unreadable or
// invalid; never reads out of bounds.
CellBuffer ReadCellFile(const std::string& path);

// Reads a validated buffer in place. The buffer must outlive the view; `data` must be 4-byte
// aligned (64 for SIMD gathers of the planes); the caller validated it.
class CellView {
 public:
  CellView() = default;
  explicit CellView(const uint8_t* data);
  explicit CellView(const CellBuffer& b) : CellView(b.data()) {}

  const GiCellHeader& header() const { return *header_; }
  const VoxelNode* nodes() const { return nodes_; }
  ivec3 key() const { return key_; }
  vec3 origin() const { return origin_; }
  ivec3 topDims() const { return topDims_; }
  int topLayer0() const { return topLayer0_; }
  uint32_t numNodes() const { return header_->numNodes; }
  uint32_t numLeaves() const { return header_->numLeaves; }
  uint32_t numData() const { return header_->numNodes + header_->numLeaves; }
  // Number of top-grid (L0) nodes; data indices run over them, then the L1 nodes, then the L2
  // leaves, so LevelOf(i) is i's level.
  uint32_t numTop() const { return uint32_t(topDims_.x * topDims_.y * topDims_.z); }
  int LevelOf(uint32_t index) const { return index < numTop() ? 0 : index < numNodes() ? 1 : 2; }
  uint32_t components() const { return header_->componentMask; }
  uint32_t flags() const { return header_->flags; }
  uint64_t bakeKey() const { return header_->bakeKey; }
  int sunKeyframes() const { return int(header_->sunKeyframes); }
  uint32_t planeStride() const { return header_->planeStride; }
  // Plane p of SH component c (bit index 0..2), or nullptr when the component is absent.
  const uint16_t* ShPlane(int c, int p) const;
  // Plane p (0..7) of ProbeVis, or nullptr.
  const uint8_t* ProbePlane(int p) const;
  // Plane p (0..5, gi_file.h's order) of Clearance, or nullptr.
  const uint16_t* ClearancePlane(int p) const;

  // Data index of the lattice point with cell-local coordinates v at `level`, or -1 when it has
  // none (outside the top grid, or a slot not present). L0 is every top-grid point.
  int32_t Find(int level, ivec3 v) const;

 private:
  const GiCellHeader* header_ = nullptr;
  const VoxelNode* nodes_ = nullptr;
  ivec3 key_{0}, topDims_{0};
  vec3 origin_{0};
  int topLayer0_ = 0;
};

}  // namespace gloam
