#include "lighting/gi_atlas.h"

#include <algorithm>
#include <cmath>
#include <climits>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <tuple>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/input_file.h"
#include "lighting/gi_interp.h"
#include "lighting/gi_pass_kernels.h"

namespace gloam {
namespace {

// Distance from p to the cube of cell `key`, double.
double CellDistance(vec3 p, ivec3 key) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double lo = double(key[a]) * kGiCellSize, hi = lo + kGiCellSize, x = p[a];
    const double e = x < lo ? lo - x : x > hi ? x - hi : 0.0;
    d2 += e * e;
  }
  return std::sqrt(d2);
}

}  // namespace

struct GiAtlas::Resident {
  ivec3 key;
  CellBuffer buffer;
  CellView view;
};

std::string GiCellFileName(ivec3 key) {
  return "cell_" + std::to_string(key.x) + "_" + std::to_string(key.y) + "_" + std::to_string(key.z) + ".gloamgi";
}

CellFileName ParseGiCellFileName(const std::string& name, ivec3* key) {
  static const std::string kPrefix = "cell_", kSuffix = ".gloamgi";
  if (name.size() < kPrefix.size() + kSuffix.size() || name.compare(0, kPrefix.size(), kPrefix) != 0 ||
      name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0)
    return CellFileName::NotACell;
  const std::string middle = name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  long long c[3];
  size_t at = 0;
  for (int k = 0; k < 3; ++k) {
    const size_t end = k < 2 ? middle.find('_', at) : middle.size();
    if (end == std::string::npos) return CellFileName::Malformed;
    const std::string word = middle.substr(at, end - at);
    // At most 11 characters (-2147483648): longer is out of int's range, and strtoll's own
    // overflow is not needed.
    if (word.empty() || word.size() > 11 || word.find_first_not_of("-0123456789") != std::string::npos)
      return CellFileName::Malformed;
    c[k] = std::strtoll(word.c_str(), nullptr, 10);
    if (c[k] < INT32_MIN || c[k] > INT32_MAX) return CellFileName::Malformed;
    at = end + 1;
  }
  *key = ivec3(int(c[0]), int(c[1]), int(c[2]));
  return GiCellFileName(*key) == name ? CellFileName::Cell : CellFileName::Malformed;
}

bool CellWithin(ivec3 key, vec3 camera, float radius) { return CellDistance(camera, key) <= double(radius); }

GiAtlas::GiAtlas() { Rebuild(); }
GiAtlas::GiAtlas(std::string directory) : directory_(std::move(directory)) { Rebuild(); }
GiAtlas::~GiAtlas() = default;

GiAtlas::UpdateResult GiAtlas::Update(vec3 camera, float radius) {
  UpdateResult r;
  std::vector<std::unique_ptr<Resident>> keep;
  for (auto& c : cells_) {
    if (CellDistance(camera, c->key) <= double(radius))
      keep.push_back(std::move(c));
    else
      r.dropped.push_back(c->key);
  }
  cells_ = std::move(keep);
  if (!directory_.empty()) {
    // The cells the folder holds (one listing; probing every key of the radius's box would take
    // (2 r / 128)^3 file lookups: a large radius would hang), in key order.
    std::vector<ivec3> present;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(directory_, ec)) {
      const std::string name = entry.path().filename().string();
      ivec3 key;
      const CellFileName kind = ParseGiCellFileName(name, &key);
      if (kind == CellFileName::Malformed)
        throw InputError((std::filesystem::path(directory_) / name).string(),
                         "is named like a GI cell and is not one (cell_<x>_<y>_<z>.gloamgi, 32-bit decimal integers)");
      if (kind == CellFileName::Cell) present.push_back(key);
    }
    std::sort(present.begin(), present.end(), CellKeyLess);
    // The kept cells' keys (the slot table still describes the cells before the drop, so CellAt
    // must not be asked until Rebuild).
    std::vector<ivec3> kept;
    for (const auto& c : cells_) kept.push_back(c->key);
    std::sort(kept.begin(), kept.end(), CellKeyLess);
    for (const ivec3& key : present) {
      if (CellDistance(camera, key) > double(radius) || std::binary_search(kept.begin(), kept.end(), key, CellKeyLess)) continue;
      // The listing found the name: a folder, FIFO or link out of the folder in its place is an
      // error (core/input_file.h's rules), not an absent cell.
      const std::string path = ResolveInside(directory_, GiCellFileName(key), directory_, "a GI cell");
      auto res = std::make_unique<Resident>();
      res->key = key;
      res->buffer = ReadCellFile(path);
      res->view = CellView(res->buffer);
      if (res->view.key() != key)
        throw InputError(path, "holds cell (" + std::to_string(res->view.key().x) + "," +
                                   std::to_string(res->view.key().y) + "," + std::to_string(res->view.key().z) +
                                   "), not the cell its name says");
      cells_.push_back(std::move(res));
      r.loaded.push_back(key);
    }
  }
  std::sort(cells_.begin(), cells_.end(), [](const auto& a, const auto& b) { return CellKeyLess(a->key, b->key); });
  std::sort(r.loaded.begin(), r.loaded.end(), CellKeyLess);
  std::sort(r.dropped.begin(), r.dropped.end(), CellKeyLess);
  if (!r.loaded.empty() || !r.dropped.empty()) Rebuild();
  return r;
}

void GiAtlas::AddCell(CellBuffer buffer, const std::string& where) {
  if (std::string problem = ValidateCell(buffer.data(), buffer.size()); !problem.empty())
    throw InputError(where, problem);
  auto res = std::make_unique<Resident>();
  res->buffer = std::move(buffer);
  res->view = CellView(res->buffer);
  res->key = res->view.key();
  RemoveCell(res->key);
  cells_.push_back(std::move(res));
  std::sort(cells_.begin(), cells_.end(), [](const auto& a, const auto& b) { return CellKeyLess(a->key, b->key); });
  Rebuild();
}

void GiAtlas::RemoveCell(ivec3 key) {
  const auto it = std::find_if(cells_.begin(), cells_.end(), [&](const auto& c) { return c->key == key; });
  if (it == cells_.end()) return;
  cells_.erase(it);
  Rebuild();
}

void GiAtlas::Rebuild() {
  const size_t n = cells_.size();
  ivec3 lo(0), hi(-1);
  for (size_t i = 0; i < n; ++i) {
    lo = i == 0 ? cells_[i]->key : glm::min(lo, cells_[i]->key);
    hi = i == 0 ? cells_[i]->key : glm::max(hi, cells_[i]->key);
  }
  const ivec3 dims = n ? hi - lo + 1 : ivec3(0);
  // Limits, checked before anything is allocated: the key table is dense over the resident
  // cells' bounding box, and the sampler's indices are 32-bit (values are read at id * 12).
  {
    const std::string where = directory_.empty() ? "GI atlas" : directory_;
    const size_t box = size_t(dims.x) * size_t(dims.y) * size_t(dims.z);
    if (box > (size_t(1) << 24))
      throw InputError(where, "the resident cells span " + std::to_string(dims.x) + " x " + std::to_string(dims.y) +
                                  " x " + std::to_string(dims.z) + " cells, more than 2^24: use a smaller radius");
    size_t relit = 0, nodes = 0, values = 0;
    for (size_t i = 0; i < n; ++i) {
      const CellView& v = cells_[i]->view;
      relit += size_t(12) * v.planeStride();
      nodes += v.numNodes();
      size_t bricks = 0;
      for (uint32_t t = 0; t < v.numNodes(); ++t) bricks += v.nodes()[t].childMask != 0;
      values += v.numData() + size_t(kGiL0BrickPoints) + bricks * size_t(kGiBrickPoints);  // fills <= brick points
    }
    const size_t kMax = size_t(INT32_MAX);
    if (relit > kMax || nodes * 4 > kMax || values * 12 > kMax)
      throw InputError(where, "the " + std::to_string(n) + " resident cells need more than 2^31 table entries: use a smaller radius");
  }
  // Every table keeps at least one entry: the sampler gathers entry 0 for lanes it masks out.
  slotOfKey_.assign(std::max<size_t>(1, size_t(dims.x) * dims.y * dims.z), -1);
  const size_t slots = std::max<size_t>(1, n);
  nodeBase_.assign(slots, 0);
  topLayer0_.assign(slots, 0);
  topDimsY_.assign(slots, 0);
  relitBase_.assign(slots, 0);
  planeStride_.assign(slots, 0);
  size_t nodeCount = 0;
  size_t relitFloats = 0;
  for (size_t i = 0; i < n; ++i) {
    const CellView& v = cells_[i]->view;
    const ivec3 r = v.key() - lo;
    slotOfKey_[size_t(r.x) + size_t(dims.x) * (size_t(r.y) + size_t(dims.y) * size_t(r.z))] = int32_t(i);
    nodeBase_[i] = int32_t(nodeCount);
    topLayer0_[i] = v.topLayer0();
    topDimsY_[i] = v.topDims().y;
    relitBase_[i] = int32_t(relitFloats);
    planeStride_[i] = int32_t(v.planeStride());
    nodeCount += v.numNodes();
    relitFloats += size_t(12) * v.planeStride();
  }
  // Bricks: the L0 brick of each cell, then L1 bricks of its top nodes with children and L2
  // bricks of its L1 nodes with leaves, in node order.
  bricks_.clear();
  cellEntry_.assign(slots * kGiCellEntryWords, 0);
  nodeQuads_.assign(std::max<size_t>(4, nodeCount * 4), 0);
  int32_t points = 0;
  for (size_t i = 0; i < n; ++i) {
    const CellView& v = cells_[i]->view;
    int32_t* e = &cellEntry_[i * kGiCellEntryWords];
    e[0] = v.topLayer0();
    e[1] = v.topDims().y;
    e[2] = nodeBase_[i];
    e[3] = points;
    bricks_.push_back({int32_t(i), 0, points, ivec3(-1)});
    points += kGiL0BrickPoints;
    const uint32_t top = v.numTop();
    std::vector<ivec3> coord(v.numNodes());  // cell-local lattice coordinates of each node
    for (uint32_t t = 0; t < v.numNodes(); ++t) {
      if (t < top) {
        const int gx = v.topDims().x, gy = v.topDims().y;
        coord[t] = ivec3(int(t) % gx, v.topLayer0() + (int(t) / gx) % gy, int(t) / (gx * gy));
      }
      const VoxelNode nd = v.nodes()[t];
      uint32_t* q = &nodeQuads_[(size_t(nodeBase_[i]) + t) * 4];
      q[0] = uint32_t(nd.childMask);
      q[1] = uint32_t(nd.childMask >> 32);
      q[2] = nd.offsetTerminal;
      if (nd.childMask == 0) continue;
      const int level = v.LevelOf(t) + 1;  // of its children
      if (!IsTerminal(nd))
        for (int s = 0; s < 64; ++s)
          if (HasChild(nd, s)) coord[ChildIndex(nd, s)] = 4 * coord[t] + ivec3(s & 3, (s >> 2) & 3, s >> 4);
      q[3] = uint32_t(points);
      bricks_.push_back({int32_t(i), level, points, 4 * coord[t] - 1});
      points += kGiBrickPoints;
    }
  }
  if (n == 0) points = kGiL0BrickPoints;  // lanes without a cell read point 0 + offsets safely
  relitBuffer_ = CellBuffer(std::max<size_t>(64, relitFloats) * sizeof(float));
  flat_.keyLo = lo;
  flat_.keyDims = dims;
  flat_.slotOfKey = slotOfKey_.data();
  flat_.nodeBase = nodeBase_.data();
  flat_.topLayer0 = topLayer0_.data();
  flat_.topDimsY = topDimsY_.data();
  flat_.relitBase = relitBase_.data();
  flat_.planeStride = planeStride_.data();
  flat_.relit = reinterpret_cast<const float*>(relitBuffer_.data());
  flat_.nodeQuads = nodeQuads_.data();
  flat_.cellEntry = cellEntry_.data();
  // Value ids of the brick points: the data points of every cell first (point j of slot i is
  // dataBase_[i] + j), then one fill per home cell, level and missing lattice point a brick (or
  // an L2 fill, the deep fill) needs. A point's id is what gi_lookup.h's PointValue reads with
  // the brick's cell as home: the point when it exists, the clamp at L0, else the fill.
  dataBase_.assign(slots, 0);
  int32_t numData = 0;
  for (size_t i = 0; i < n; ++i) {
    dataBase_[i] = numData;
    numData += int32_t(cells_[i]->view.numData());
  }
  struct Fill {
    int level;
    float t[8];
    int32_t src[8];
  };
  std::vector<Fill> fills;
  std::unordered_map<uint64_t, int32_t> fillOf;
  // The clearances of a data point's id (false for a fill, or a cell without Clearance).
  auto clearanceOf = [&](int32_t id, float out[6]) {
    if (id >= numData) return false;
    const size_t slot = size_t(std::upper_bound(dataBase_.begin(), dataBase_.begin() + ptrdiff_t(n), id) - dataBase_.begin()) - 1;
    return PointClearance(GiPointRef{&cells_[slot]->view, id - dataBase_[slot]}, out);
  };
  auto pointId = [&](auto& self, int32_t slot, int level, ivec3 v) -> int32_t {
    const CellView& home = cells_[size_t(slot)]->view;
    GiPointRef ref = Find(level, v + home.key() * kGiCellVoxels[level]);
    if (ref.index < 0 && level == 0) {  // gi_lookup.h: clamp to the home top grid
      const ivec3 lo(0, home.topLayer0(), 0), hi = lo + home.topDims() - 1;
      ref = GiPointRef{&home, home.Find(0, glm::clamp(v, lo, hi))};
    }
    if (ref.index >= 0) return dataBase_[size_t(SlotOf(ref.cell->key()))] + ref.index;
    const uint64_t key = (uint64_t(uint32_t(slot)) << 34) | (uint64_t(level) << 32) | (uint64_t(uint32_t(v.x + 512) & 1023) << 20) |
                         (uint64_t(uint32_t(v.y + 512) & 1023) << 10) | uint64_t(uint32_t(v.z + 512) & 1023);
    if (const auto it = fillOf.find(key); it != fillOf.end()) return numData + it->second;
    // Interpolator::FillPlain(level - 1, x): its lattice and weights, operation for operation.
    Fill f{level, {}, {}};
    const vec3 x = (vec3(v) + 0.5f) * kGiLevelSize[level];
    const vec3 u = x * kGiLevelInvSize[level - 1] - 0.5f;
    const vec3 fl = glm::floor(u);
    const ivec3 i0(fl);
    const vec3 fr = u - fl;
    float visibility[8];
    for (int j = 0; j < 8; ++j) {
      const ivec3 b(j & 1, (j >> 1) & 1, j >> 2);
      const float tx = b.x ? fr.x : 1.0f - fr.x, ty = b.y ? fr.y : 1.0f - fr.y, tz = b.z ? fr.z : 1.0f - fr.z;
      f.t[j] = (tx * ty) * tz;
      f.src[j] = self(self, slot, level - 1, i0 + b);
      float clear[6];
      visibility[j] = clearanceOf(f.src[j], clear) ? gi_detail::ClearanceVisibility(fr, j, clear, level - 1) : 1.0f;
    }
    gi_detail::FillWeights(f.t, visibility);
    const int32_t id = int32_t(fills.size());
    fills.push_back(f);
    fillOf.emplace(key, id);
    return numData + id;
  };
  brickIds_.assign(size_t(points), 0);
  for (const Brick& br : bricks_) {
    const int dim = br.level == 0 ? kGiL0BrickDim : kGiBrickDim;
    for (int c = 0; c < dim; ++c)
      for (int bb = 0; bb < dim; ++bb)
        for (int a = 0; a < dim; ++a)
          brickIds_[size_t(br.first + a + dim * (bb + dim * c))] = pointId(pointId, br.slot, br.level, br.origin + ivec3(a, bb, c));
  }
  // Renumber the fills: L1 fills first, so each level is one range computed after the one below.
  std::vector<int32_t> order(fills.size());
  numL1Fills_ = 0;
  for (const Fill& f : fills) numL1Fills_ += f.level == 1;
  {
    size_t next1 = 0, next2 = numL1Fills_;
    for (size_t f = 0; f < fills.size(); ++f) order[f] = int32_t(fills[f].level == 1 ? next1++ : next2++);
  }
  auto renumber = [&](int32_t id) { return id >= numData && !order.empty() ? numData + order[size_t(id - numData)] : id; };
  for (int32_t& id : brickIds_) id = renumber(id);
  numFills_ = fills.size();
  fillWeights_.assign(std::max<size_t>(1, numFills_) * 8, 0.0f);
  fillSrc_.assign(std::max<size_t>(1, numFills_) * 8, 0);
  for (size_t f = 0; f < fills.size(); ++f)
    for (int j = 0; j < 8; ++j) {
      fillWeights_[size_t(order[f]) * 8 + size_t(j)] = fills[f].t[j];
      fillSrc_[size_t(order[f]) * 8 + size_t(j)] = renumber(fills[f].src[j]);
    }
  numData_ = numData;
  // One value of slack: the fill kernel loads whole vectors from the last value.
  brickValues_ = CellBuffer((size_t(numData) + numFills_ + 2) * 12 * sizeof(float));
  flat_.brickIds = brickIds_.data();
  flat_.numDataIds = numData;
  flat_.brickValues = reinterpret_cast<const float*>(brickValues_.data());
  // Clearances of the ids (they do not change with the lighting): data points' from their
  // cells as GiFlatWorld::brickClearance's sides, +inf for the fills and for cells without
  // Clearance.
  clearance_.clear();
  flat_.brickClearance = nullptr;
  bool anyClearance = false;
  for (size_t i = 0; i < n; ++i) anyClearance |= (cells_[i]->view.components() & kGiClearance) != 0;
  if (anyClearance) {
    clearance_.assign((size_t(numData) + numFills_ + 1) * 6, std::numeric_limits<float>::infinity());
    for (size_t i = 0; i < n; ++i) {
      const CellView& v = cells_[i]->view;
      if (!(v.components() & kGiClearance)) continue;
      for (uint32_t j = 0; j < v.numData(); ++j) {
        float* out = &clearance_[(size_t(dataBase_[i]) + j) * 6];
        PointClearance(GiPointRef{&v, int32_t(j)}, out);
        const int level = v.LevelOf(j);
        for (int k = 0; k < 6; ++k) out[k] = (out[k] * kGiLevelInvSize[level] + kGiClearanceRamp) * kGiClearanceInvRamp;
      }
    }
    flat_.brickClearance = clearance_.data();
  }
  relit_ = false;
  if (haveLighting_) Relight(lighting_, relitReference_);
}

void GiAtlas::Relight(const GiLighting& lighting, bool reference) {
  lighting_ = lighting;
  haveLighting_ = true;
  relitReference_ = reference;
  float* base = reinterpret_cast<float*>(relitBuffer_.data());
  tbb::parallel_for(size_t(0), cells_.size(), [&](size_t i) {
    float* out = base + relitBase_[i];
    if (reference)
      RelightCellScalar(cells_[i]->view, lighting, out);
    else
      RelightCell(cells_[i]->view, lighting, out);
  });
  FillBricks();
  relit_ = true;
}

// The values of the ids: each cell's relit points, then the fills, L1 fills (of L0 points)
// before L2 fills (of L1 points, some of them L1 fills): FillPlain's weights (from Rebuild) and
// its sum from 0 in its order, so the same bits.
void GiAtlas::FillBricks() {
  float* values = reinterpret_cast<float*>(brickValues_.data());
  const float* relit = reinterpret_cast<const float*>(relitBuffer_.data());
  tbb::parallel_for(size_t(0), cells_.size(), [&](size_t i) {
    const size_t stride = planeStride_[i], n = cells_[i]->view.numData();
    const float* in = relit + relitBase_[i];
    float* out = values + size_t(dataBase_[i]) * 12;
    for (size_t j = 0; j < n; ++j)
      for (int k = 0; k < 12; ++k) out[j * 12 + size_t(k)] = in[size_t(k) * stride + j];
  });
  const size_t ranges[2][2] = {{0, numL1Fills_}, {numL1Fills_, numFills_}};
  for (const auto& range : ranges)
    tbb::parallel_for(tbb::blocked_range<size_t>(range[0], range[1], 256), [&](const tbb::blocked_range<size_t>& r) {
      gi_detail::EvalFills(fillWeights_.data() + r.begin() * 8, fillSrc_.data() + r.begin() * 8, r.size(), values,
                           values + (size_t(numData_) + r.begin()) * 12);
    });
}

std::vector<ivec3> GiAtlas::ResidentKeys() const {
  std::vector<ivec3> keys;
  for (const auto& c : cells_) keys.push_back(c->key);
  return keys;
}

int32_t GiAtlas::SlotOf(ivec3 key) const {
  const ivec3 r = key - flat_.keyLo;
  if (glm::any(glm::lessThan(r, ivec3(0))) || glm::any(glm::greaterThanEqual(r, flat_.keyDims))) return -1;
  return slotOfKey_[size_t(r.x) + size_t(flat_.keyDims.x) * (size_t(r.y) + size_t(flat_.keyDims.y) * size_t(r.z))];
}

const CellView* GiAtlas::CellAt(ivec3 key) const {
  const int32_t s = SlotOf(key);
  return s >= 0 ? &cells_[size_t(s)]->view : nullptr;
}

size_t GiAtlas::bytes() const {
  size_t b = relitBuffer_.size() + slotOfKey_.size() * 4 + 5 * nodeBase_.size() * 4 +
             nodeQuads_.size() * 4 + cellEntry_.size() * 4 + brickValues_.size() + bricks_.size() * sizeof(Brick) +
             brickIds_.size() * 4 + fillWeights_.size() * 4 + fillSrc_.size() * 4 + dataBase_.size() * 4 +
             clearance_.size() * 4;
  for (const auto& c : cells_) b += c->buffer.size();
  return b;
}

GiAtlas::BrickStats GiAtlas::brickStats() const {
  return {bricks_.size(), brickIds_.size(), numFills_,
          brickIds_.size() * 4 + brickValues_.size() + fillWeights_.size() * 4 + fillSrc_.size() * 4 +
              nodeQuads_.size() * 4 + bricks_.size() * sizeof(Brick) + clearance_.size() * 4};
}

const CellView* GiAtlas::Home(vec3 p) const { return CellAt(CellKeyOf(p)); }

GiPointRef GiAtlas::Find(int level, ivec3 w) const {
  return FindThrough([this](ivec3 key) { return CellAt(key); }, level, w);
}

GiRelitCell GiAtlas::Relit(const CellView& cell) const {
  const int32_t s = SlotOf(cell.key());
  return {reinterpret_cast<const float*>(relitBuffer_.data()) + relitBase_[size_t(s)], cell.planeStride()};
}

}  // namespace gloam
