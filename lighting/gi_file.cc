#include "lighting/gi_file.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <new>
#include <stdexcept>
#include <utility>

#include "core/error.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "lighting/half.h"

static_assert(std::endian::native == std::endian::little, "the GI cell format is little-endian");

namespace gloam {
namespace {

constexpr uint64_t kP1 = 0x9E3779B97F4A7C15ull, kP2 = 0xC2B2AE3D27D4EB4Full, kS0 = 0x243F6A8885A308D3ull;
constexpr const char* kComponentNames[kGiComponentCount] = {"LocalIrr", "SunTransport", "SkyTransport",
                                                             "ProbeVis", "Clearance"};

uint64_t Align64(uint64_t x) { return (x + 63) & ~uint64_t(63); }

// Byte offsets of every array for a header's counts: the one layout a valid file has.
struct Layout {
  uint64_t nodes = 0, component[kGiComponentCount] = {}, componentBytes[kGiComponentCount] = {}, total = 0;
};
Layout ComputeLayout(uint64_t numNodes, uint64_t numData, uint32_t components, int sunKeyframes) {
  Layout l;
  l.nodes = sizeof(GiCellHeader);
  uint64_t off = Align64(l.nodes + numNodes * sizeof(VoxelNode));
  const uint64_t stride = GiPlaneStride(uint32_t(numData));
  for (int c = 0; c < kGiComponentCount; ++c) {
    if (!(components >> c & 1)) continue;
    l.component[c] = off;
    l.componentBytes[c] = uint64_t(GiComponentPlanes(c, sunKeyframes)) * stride * GiComponentElementBytes(c);
    off += l.componentBytes[c];
  }
  l.total = off;
  return l;
}

std::string Num(uint64_t v) { return std::to_string(v); }

}  // namespace

uint64_t GloamHash64(const uint8_t* data, size_t size) {
  uint64_t lane[4] = {kS0, kS0 + kP1, kS0 + 2 * kP1, kS0 + 3 * kP1};
  const size_t words = (size + 7) / 8;
  for (size_t i = 0; i < words; ++i) {
    uint64_t w = 0;
    std::memcpy(&w, data + 8 * i, std::min<size_t>(8, size - 8 * i));
    uint64_t& s = lane[i & 3];
    s = (s ^ w) * kP1;
    s ^= s >> 31;
  }
  uint64_t h = uint64_t(size) * kP2;
  for (uint64_t s : lane) {
    h = (h ^ s) * kP1;
    h ^= h >> 29;
  }
  h ^= h >> 32;
  h *= kP2;
  h ^= h >> 29;
  return h;
}

CellBuffer::CellBuffer(size_t size) : size_(size) {
  data_ = static_cast<uint8_t*>(::operator new(std::max<size_t>(size, 1), std::align_val_t(64)));
  std::memset(data_, 0, size);
}
CellBuffer::CellBuffer(CellBuffer&& o) noexcept
    : data_(std::exchange(o.data_, nullptr)), size_(std::exchange(o.size_, 0)) {}
CellBuffer& CellBuffer::operator=(CellBuffer&& o) noexcept {
  if (this != &o) {
    this->~CellBuffer();
    data_ = std::exchange(o.data_, nullptr);
    size_ = std::exchange(o.size_, 0);
  }
  return *this;
}
CellBuffer::~CellBuffer() {
  if (data_) ::operator delete(data_, std::align_val_t(64));
  data_ = nullptr;
}

void CellPayload::Allocate(uint32_t numData, uint32_t comps, int keyframes) {
  components = comps;
  sunKeyframes = (comps & kGiSunTransport) ? keyframes : 0;
  for (int c = 0; c < 3; ++c)
    sh[c].assign((comps >> c & 1) ? size_t(GiComponentPlanes(c, sunKeyframes)) * numData : 0, 0);
  probeVis.assign((comps & kGiProbeVis) ? size_t(8) * numData : 0, 0);
  clearance.assign((comps & kGiClearance) ? size_t(6) * numData : 0, 0);
}

void CellPayload::Set(int c, int p, uint32_t i, float value) {
  std::vector<uint16_t>& planes = c == kGiClearanceBit ? clearance : sh[c];
  const size_t numData = planes.size() / size_t(GiComponentPlanes(c, sunKeyframes));
  planes[size_t(p) * numData + i] = FloatToHalf(value);
}

CellBuffer LinearizeCell(const CellTree& tree, const CellPayload& payload) {
  const uint32_t numData = tree.numData();
  const uint32_t comps = payload.components;
  if (comps & ~kGiAllComponents) throw std::invalid_argument("LinearizeCell: unknown component bits");
  const bool sun = comps & kGiSunTransport;
  if (sun ? (payload.sunKeyframes < 1 || payload.sunKeyframes > kGiMaxSunKeyframes) : payload.sunKeyframes != 0)
    throw std::invalid_argument("LinearizeCell: K_tod must be 1..8 with SunTransport, 0 without");
  auto bytesOf = [&payload](int c) -> const uint8_t* {
    return c < 3 ? reinterpret_cast<const uint8_t*>(payload.sh[c].data())
           : c == 3 ? payload.probeVis.data()
                    : reinterpret_cast<const uint8_t*>(payload.clearance.data());
  };
  for (int c = 0; c < kGiComponentCount; ++c) {
    const size_t want = (comps >> c & 1) ? size_t(GiComponentPlanes(c, payload.sunKeyframes)) * numData : 0;
    const size_t have = c < 3 ? payload.sh[c].size() : c == 3 ? payload.probeVis.size() : payload.clearance.size();
    if (have != want)
      throw std::invalid_argument(std::string("LinearizeCell: ") + kComponentNames[c] + " holds " + Num(have) +
                                  " values, the tree needs " + Num(want));
  }
  if (uint64_t(numData) > kGiMaxIndex) throw std::invalid_argument("LinearizeCell: more than 2^31 - 1 data points");

  const Layout l = ComputeLayout(tree.numNodes(), numData, comps, payload.sunKeyframes);
  CellBuffer buf(l.total);
  GiCellHeader h{};
  std::memcpy(h.magic, kGiMagic, 8);
  h.version = kGiFormatVersion;
  h.headerBytes = sizeof(GiCellHeader);
  h.totalBytes = l.total;
  const vec3 origin = tree.origin();
  for (int a = 0; a < 3; ++a) {
    h.cellKey[a] = tree.key[a];
    h.origin[a] = origin[a];
    h.levelSize[a] = kGiLevelSize[a];
    h.topDims[a] = tree.topDims[a];
  }
  h.cellSize = kGiCellSize;
  h.topOrigin[1] = tree.topLayer0;
  h.numNodes = tree.numNodes();
  h.numLeaves = tree.numLeaves;
  h.componentMask = comps;
  h.sunKeyframes = uint32_t(payload.sunKeyframes);
  h.planeStride = GiPlaneStride(numData);
  h.flags = (tree.droppedSubdivisions ? kGiFlagCoarsened : 0) | (tree.budgetMet ? 0 : kGiFlagOverBudget) |
            (payload.flags & kGiFlagAreaLightsApart);
  h.bakeKey = payload.bakeKey;
  h.delta1 = tree.delta1;
  h.delta2 = tree.delta2;
  h.budget = tree.budget;
  h.droppedSubdivisions = tree.droppedSubdivisions;
  for (int k = 0; k < payload.sunKeyframes; ++k) h.sunTimes[k] = payload.sunTimes[k];
  h.nodesOffset = l.nodes;
  for (int c = 0; c < kGiComponentCount; ++c) h.componentOffset[c] = l.component[c];

  uint8_t* out = buf.data();
  if (!tree.nodes.empty()) std::memcpy(out + l.nodes, tree.nodes.data(), tree.nodes.size() * sizeof(VoxelNode));
  for (int c = 0; c < kGiComponentCount; ++c) {
    if (!(comps >> c & 1)) continue;
    const int planes = GiComponentPlanes(c, payload.sunKeyframes), bytes = GiComponentElementBytes(c);
    const uint8_t* src = bytesOf(c);
    for (int p = 0; p < planes; ++p)
      std::memcpy(out + l.component[c] + size_t(p) * h.planeStride * bytes, src + size_t(p) * numData * bytes,
                  size_t(numData) * bytes);
  }
  std::memcpy(out, &h, sizeof h);
  h.checksum = GloamHash64(out + kGiChecksumStart, l.total - kGiChecksumStart);
  std::memcpy(out + offsetof(GiCellHeader, checksum), &h.checksum, sizeof h.checksum);
  return buf;
}

std::string ValidateCell(const uint8_t* data, size_t size) {
  if (size < sizeof(GiCellHeader))
    return "truncated: " + Num(size) + " bytes, less than the " + Num(sizeof(GiCellHeader)) + "-byte header";
  GiCellHeader h;
  std::memcpy(&h, data, sizeof h);
  if (std::memcmp(h.magic, kGiMagic, 8) != 0) return "bad magic: not a Gloam GI cell file";
  if (h.version != kGiFormatVersion)
    return "format version " + Num(h.version) + ", this reader reads version " + Num(kGiFormatVersion);
  if (h.headerBytes != sizeof(GiCellHeader))
    return "header size " + Num(h.headerBytes) + ", expected " + Num(sizeof(GiCellHeader));
  if (h.totalBytes > size)
    return "truncated: the file has " + Num(size) + " bytes, its header says " + Num(h.totalBytes);
  if (h.totalBytes < size)
    return "the file has " + Num(size) + " bytes, its header says " + Num(h.totalBytes) + " (trailing bytes)";
  const uint64_t sum = GloamHash64(data + kGiChecksumStart, size - kGiChecksumStart);
  if (sum != h.checksum) return "checksum mismatch (stored " + Num(h.checksum) + ", computed " + Num(sum) + "): corrupt";

  // Fixed geometry.
  if (h.cellSize != kGiCellSize) return "cell size " + std::to_string(h.cellSize) + " m, expected 128";
  for (int a = 0; a < 3; ++a) {
    if (h.levelSize[a] != kGiLevelSize[a]) return "level " + Num(a) + " size is not " + std::to_string(kGiLevelSize[a]);
    if (h.origin[a] != float(h.cellKey[a]) * kGiCellSize) return "origin is not cell key * 128 m";
    if (std::abs(double(h.cellKey[a])) > double(1 << 22)) return "cell key out of range (|key| > 2^22)";
  }
  const int32_t gy = h.topDims[1], y0 = h.topOrigin[1];
  if (h.topDims[0] != 16 || h.topDims[2] != 16 || h.topOrigin[0] != 0 || h.topOrigin[2] != 0 || gy < 1 || y0 < 0 ||
      y0 > 16 - gy)
    return "top grid " + Num(uint32_t(h.topDims[0])) + "x" + std::to_string(gy) + "x" + Num(uint32_t(h.topDims[2])) +
           " at layer " + std::to_string(y0) + " does not fit the cell (16 x 1..16 x 16 inside 16 layers)";
  const uint64_t top = uint64_t(16) * 16 * uint32_t(gy);
  const uint64_t numNodes = h.numNodes, numLeaves = h.numLeaves, numData = numNodes + numLeaves;
  if (numNodes < top) return "numNodes " + Num(numNodes) + " is less than the top grid's " + Num(top) + " nodes";
  if (numData > kGiMaxIndex) return "numNodes + numLeaves " + Num(numData) + " exceeds 2^31 - 1";

  // Payload description.
  const uint32_t comps = h.componentMask;
  if (comps & ~kGiAllComponents) return "unknown component bits in mask " + Num(comps);
  const bool sun = comps & kGiSunTransport;
  if (sun ? (h.sunKeyframes < 1 || h.sunKeyframes > kGiMaxSunKeyframes) : h.sunKeyframes != 0)
    return "sunKeyframes " + Num(h.sunKeyframes) + " (1..8 with SunTransport, 0 without)";
  for (uint32_t k = 0; k < kGiMaxSunKeyframes; ++k) {
    const float t = h.sunTimes[k];
    if (k >= h.sunKeyframes ? t != 0 : (!std::isfinite(t) || (k > 0 && !(t > h.sunTimes[k - 1]))))
      return "sun keyframe time " + Num(k) + " is not finite and increasing (or an unused entry is not 0)";
  }
  if (h.planeStride != GiPlaneStride(uint32_t(numData)))
    return "planeStride " + Num(h.planeStride) + ", expected " + Num(GiPlaneStride(uint32_t(numData)));
  if (h.flags & ~(kGiFlagCoarsened | kGiFlagOverBudget | kGiFlagAreaLightsApart)) return "unknown flag bits " + Num(h.flags);
  for (uint8_t b : h.reserved)
    if (b) return "reserved header bytes are not zero";

  // Array offsets: aligned, in range, then exactly the canonical layout.
  const Layout l = ComputeLayout(numNodes, numData, comps, int(h.sunKeyframes));
  auto checkArray = [&](const std::string& name, uint64_t off, uint64_t bytes, uint64_t want) -> std::string {
    if (off % 64) return name + " offset " + Num(off) + " is not 64-byte aligned";
    if (off > size || bytes > size - off)
      return name + " offset " + Num(off) + " + " + Num(bytes) + " bytes is out of range (file has " + Num(size) +
             " bytes)";
    if (off != want) return name + " offset " + Num(off) + ", expected " + Num(want) + " (arrays overlap or gap)";
    return "";
  };
  if (std::string e = checkArray("nodes", h.nodesOffset, numNodes * sizeof(VoxelNode), l.nodes); !e.empty()) return e;
  for (int c = 0; c < kGiComponentCount; ++c) {
    const std::string name = std::string("component ") + kComponentNames[c];
    if (!(comps >> c & 1)) {
      if (h.componentOffset[c] != 0) return name + " is absent but its offset is " + Num(h.componentOffset[c]);
      continue;
    }
    if (std::string e = checkArray(name, h.componentOffset[c], l.componentBytes[c], l.component[c]); !e.empty())
      return e;
  }
  if (l.total != size) return "arrays end at " + Num(l.total) + ", the file has " + Num(size) + " bytes";

  // Nodes: canonical breadth-first blocks. The top grid's children fill [top, numNodes) and the
  // L1 nodes' leaves fill [numNodes, numData), each block starting where the previous one ended.
  const uint8_t* nodeBytes = data + h.nodesOffset;
  auto checkBlocks = [&](uint64_t first, uint64_t end, uint64_t childBegin, uint64_t childEnd, bool terminal,
                         const char* what) -> std::string {
    uint64_t next = childBegin;
    for (uint64_t i = first; i < end; ++i) {
      VoxelNode n;
      std::memcpy(&n, nodeBytes + i * sizeof(VoxelNode), sizeof n);
      if (IsTerminal(n) != terminal)
        return std::string(what) + " node " + Num(i) + (terminal ? " is not terminal" : " is terminal");
      if (ChildOffset(n) != next)
        return "node " + Num(i) + " child block offset " + Num(ChildOffset(n)) + ", expected " + Num(next) +
               " (not breadth-first)";
      next += uint64_t(std::popcount(n.childMask));
      if (next > childEnd)
        return "node " + Num(i) + " child block ends at " + Num(next) + ", beyond the end of its range " + Num(childEnd);
    }
    if (next != childEnd)
      return std::string(what) + " nodes' children count " + Num(next - childBegin) + ", the header's counts say " +
             Num(childEnd - childBegin);
    return "";
  };
  if (std::string e = checkBlocks(0, top, top, numNodes, false, "top-grid"); !e.empty()) return e;
  if (std::string e = checkBlocks(top, numNodes, numNodes, numData, true, "L1"); !e.empty()) return e;

  // Payload values: finite (clearances also >= 0).
  for (int c = 0; c < kGiComponentCount; ++c) {
    if (!(comps >> c & 1) || c == 3) continue;
    const int planes = GiComponentPlanes(c, int(h.sunKeyframes));
    for (int p = 0; p < planes; ++p) {
      const uint8_t* plane = data + h.componentOffset[c] + uint64_t(p) * h.planeStride * 2;
      for (uint64_t i = 0; i < numData; ++i) {
        uint16_t v;
        std::memcpy(&v, plane + 2 * i, 2);
        if ((v & 0x7C00u) == 0x7C00u)
          return std::string(kComponentNames[c]) + " plane " + Num(uint64_t(p)) + " data index " + Num(i) +
                 " is not finite";
        if (c == kGiClearanceBit && (v & 0x8000u) && v != 0x8000u)
          return std::string(kComponentNames[c]) + " plane " + Num(uint64_t(p)) + " data index " + Num(i) +
                 " is negative";
      }
    }
  }
  return "";
}

void WriteCellFile(const std::string& path, const CellBuffer& buffer) {
  WriteAtomically(path, [&](const std::string& temp) {
    std::FILE* f = std::fopen(temp.c_str(), "wb");
    if (!f) throw InputError(path, "cannot create " + temp + ": " + ErrnoText(errno));
    const bool wrote = std::fwrite(buffer.data(), 1, buffer.size(), f) == buffer.size();
    const bool closed = std::fclose(f) == 0;
    if (!wrote || !closed) throw InputError(path, "write failed: " + ErrnoText(errno));
  });
}

CellBuffer ReadCellFile(const std::string& path) {
  const uint64_t size = CheckRegularFile(path);  // core/input_file.h
  if (size > kGiMaxCellFileBytes)
    throw InputError(path, std::to_string(size) + " bytes: larger than any cell file (at most " +
                               std::to_string(kGiMaxCellFileBytes >> 20) + " MiB; 65,536 data points take about 22 MB)");
  CheckAllocation(double(size), path, "the cell file");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError(path, "cannot open: " + ErrnoText(errno));
  CellBuffer buf(size);
  const bool read = std::fread(buf.data(), 1, size, f) == size;
  std::fclose(f);
  if (!read) throw InputError(path, "read failed");
  if (std::string problem = ValidateCell(buf.data(), buf.size()); !problem.empty()) throw InputError(path, problem);
  return buf;
}

CellView::CellView(const uint8_t* data) {
  header_ = reinterpret_cast<const GiCellHeader*>(data);
  nodes_ = reinterpret_cast<const VoxelNode*>(data + header_->nodesOffset);
  for (int a = 0; a < 3; ++a) {
    key_[a] = header_->cellKey[a];
    origin_[a] = header_->origin[a];
    topDims_[a] = header_->topDims[a];
  }
  topLayer0_ = header_->topOrigin[1];
}

const uint16_t* CellView::ShPlane(int c, int p) const {
  if (!(header_->componentMask >> c & 1)) return nullptr;
  const uint8_t* base = reinterpret_cast<const uint8_t*>(header_);
  return reinterpret_cast<const uint16_t*>(base + header_->componentOffset[c] + size_t(p) * header_->planeStride * 2);
}

const uint8_t* CellView::ProbePlane(int p) const {
  if (!(header_->componentMask & kGiProbeVis)) return nullptr;
  const uint8_t* base = reinterpret_cast<const uint8_t*>(header_);
  return base + header_->componentOffset[3] + size_t(p) * header_->planeStride;
}

const uint16_t* CellView::ClearancePlane(int p) const {
  if (!(header_->componentMask & kGiClearance)) return nullptr;
  const uint8_t* base = reinterpret_cast<const uint8_t*>(header_);
  return reinterpret_cast<const uint16_t*>(base + header_->componentOffset[kGiClearanceBit] +
                                           size_t(p) * header_->planeStride * 2);
}

int32_t CellView::Find(int level, ivec3 v) const {
  if (glm::any(glm::lessThan(v, ivec3(0)))) return -1;
  const int shift = 2 * level;
  const ivec3 t = (v >> shift) - ivec3(0, topLayer0_, 0);
  if (glm::any(glm::greaterThanEqual(t, topDims_)) || t.y < 0) return -1;
  uint32_t index = uint32_t(t.x + topDims_.x * (t.y + topDims_.y * t.z));
  for (int d = 1; d <= level; ++d) {
    const ivec3 c = (v >> (shift - 2 * d)) & 3;
    const VoxelNode n = nodes_[index];
    const int s = ChildSlot(c.x, c.y, c.z);
    if (!HasChild(n, s) || (IsTerminal(n) && d < level)) return -1;
    index = ChildIndex(n, s);
  }
  return int32_t(index);
}

}  // namespace gloam
