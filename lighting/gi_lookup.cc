#include "lighting/gi_lookup.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "lighting/gi_interp.h"
#include "lighting/half.h"

namespace gloam {
namespace {

constexpr int kShBase[3] = {0, 12, 12 + 12 * kGiMaxSunKeyframes};  // value offsets of the SH components

int FloorDiv(int a, int n) { return a >= 0 ? a / n : -((-a + n - 1) / n); }

void Fetch(const GiPointRef& ref, float* out) {
  for (int k = 0; k < kGiSampleValues; ++k) out[k] = 0;
  const CellView& cell = *ref.cell;
  for (int c = 0; c < 3; ++c) {
    const uint16_t* plane0 = cell.ShPlane(c, 0);
    if (!plane0) continue;
    const int planes = GiComponentPlanes(c, cell.sunKeyframes());
    for (int p = 0; p < planes; ++p) out[kShBase[c] + p] = HalfToFloat(plane0[size_t(p) * cell.planeStride() + ref.index]);
  }
}

}  // namespace

bool PointClearance(const GiPointRef& ref, float out[6]) {
  const uint16_t* plane0 = ref.cell->ClearancePlane(0);
  if (!plane0) return false;
  for (int k = 0; k < 6; ++k) out[k] = HalfToFloat(plane0[size_t(k) * ref.cell->planeStride() + uint32_t(ref.index)]);
  return true;
}

ivec3 CellKeyOf(vec3 p) { return ivec3(glm::floor(p * (1.0f / kGiCellSize))); }

ivec3 CellKeyOfLattice(int level, ivec3 w) {
  const int n = kGiCellVoxels[level];
  return ivec3(FloorDiv(w.x, n), FloorDiv(w.y, n), FloorDiv(w.z, n));
}

vec3 CellLocal(const CellView& cell, vec3 p) {
  vec3 local = p - cell.origin();
  if (CellKeyOf(p) == cell.key()) local = glm::clamp(local, vec3(0.0f), vec3(kGiMaxCellLocal));
  return local;
}

GiLookup Lookup(const CellView& cell, vec3 p) {
  const vec3 local = CellLocal(cell, p);
  const float y0 = float(cell.topLayer0()) * kGiLevelSize[0];
  const float y1 = y0 + float(cell.topDims().y) * kGiLevelSize[0];
  if (!(local.x >= 0 && local.x < kGiCellSize && local.z >= 0 && local.z < kGiCellSize && local.y >= y0 &&
        local.y < y1))
    return {};
  const ivec3 g(glm::floor(local * kGiLevelInvSize[0]));
  const ivec3 t = g - ivec3(0, cell.topLayer0(), 0);
  GiLookup r{0, t.x + cell.topDims().x * (t.y + cell.topDims().y * t.z)};
  for (int level = 1; level < kGiLevels; ++level) {
    const ivec3 c = ivec3(glm::floor(local * kGiLevelInvSize[level])) & 3;
    const VoxelNode n = cell.nodes()[r.index];
    const int s = ChildSlot(c.x, c.y, c.z);
    if (!HasChild(n, s)) return r;
    r = {level, int32_t(ChildIndex(n, s))};
    if (IsTerminal(n)) return r;
  }
  return r;
}

const CellView* SingleCellResolver::Home(vec3 p) const { return CellKeyOf(p) == cell_.key() ? &cell_ : nullptr; }

GiPointRef SingleCellResolver::Find(int level, ivec3 w) const {
  if (CellKeyOfLattice(level, w) != cell_.key()) return {};
  const int32_t i = cell_.Find(level, w - cell_.key() * kGiCellVoxels[level]);
  return i >= 0 ? GiPointRef{&cell_, i} : GiPointRef{};
}

CellListResolver::CellListResolver(std::vector<const CellView*> cells) : cells_(std::move(cells)) {
  for (size_t i = 0; i < cells_.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      if (cells_[i]->key() == cells_[j]->key()) throw std::invalid_argument("CellListResolver: two cells share a key");
      if (cells_[i]->components() != cells_[j]->components() ||
          cells_[i]->sunKeyframes() != cells_[j]->sunKeyframes())
        throw std::invalid_argument("CellListResolver: cells disagree on components or K_tod");
    }
}

const CellView* CellListResolver::CellAt(ivec3 key) const {
  for (const CellView* c : cells_)
    if (c->key() == key) return c;
  return nullptr;
}

const CellView* CellListResolver::Home(vec3 p) const { return CellAt(CellKeyOf(p)); }

GiPointRef CellListResolver::Find(int level, ivec3 w) const {
  return FindThrough([this](ivec3 key) { return CellAt(key); }, level, w);
}

GiSample Sample(const CellResolver& resolver, vec3 p, const vec3* normal, GiSampleDebug* debug) {
  GiSample out;
  const CellView* home = resolver.Home(p);
  if (!home) return out;
  float acc[kGiSampleValues];
  out.level = gi_detail::Interpolate<kGiSampleValues>(
      resolver, *home, p, normal, [](const GiPointRef& ref, float* v) { Fetch(ref, v); }, acc, debug);
  out.components = home->components();
  out.sunKeyframes = home->sunKeyframes();
  std::copy(acc + kShBase[0], acc + kShBase[0] + 12, out.localIrr);
  std::copy(acc + kShBase[1], acc + kShBase[1] + 12 * kGiMaxSunKeyframes, out.sunTransport);
  std::copy(acc + kShBase[2], acc + kShBase[2] + 48, out.skyTransport);
  return out;
}

}  // namespace gloam
