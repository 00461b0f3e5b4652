#include "lighting/gi_lookup.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "lighting/half.h"

namespace gloam {
namespace {

constexpr int kShBase[3] = {0, 12, 12 + 12 * kGiMaxSunKeyframes};  // value offsets of the SH components

int FloorDiv(int a, int n) { return a >= 0 ? a / n : -((-a + n - 1) / n); }

struct Values {
  float v[kGiSampleValues];
};

void Fetch(const GiPointRef& ref, Values& out) {
  for (float& x : out.v) x = 0;
  const CellView& cell = *ref.cell;
  for (int c = 0; c < 3; ++c) {
    const uint16_t* plane0 = cell.ShPlane(c, 0);
    if (!plane0) continue;
    const int planes = GiComponentPlanes(c, cell.sunKeyframes());
    for (int p = 0; p < planes; ++p) out.v[kShBase[c] + p] = HalfToFloat(plane0[size_t(p) * cell.planeStride() + ref.index]);
  }
}

struct Sampler {
  const CellResolver& resolver;
  const CellView& home;
  GiSampleDebug* debug;

  GiPointRef Resolve(int level, ivec3 v) const {
    return resolver.Find(level, v + home.key() * kGiCellVoxels[level]);
  }

  // Value of home-local lattice point v of `level` with home-local centre x; `inFill` when it is
  // a point of a fill.
  void PointValue(int level, ivec3 v, vec3 x, bool inFill, Values& out) const {
    GiPointRef ref = Resolve(level, v);
    if (ref.index >= 0) return Fetch(ref, out);
    if (level == 0) {
      const ivec3 lo(0, home.topLayer0(), 0), hi = lo + home.topDims() - 1;
      if (debug) ++debug->clamps;
      return Fetch({&home, home.Find(0, glm::clamp(v, lo, hi))}, out);
    }
    if (debug) ++(inFill ? debug->deepFills : debug->fills);
    FillPlain(level - 1, x, out);
  }

  // Plain trilinear interpolation of `level` at home-local position x.
  void FillPlain(int level, vec3 x, Values& out) const {
    const float s = kGiLevelSize[level];
    const vec3 u = x * kGiLevelInvSize[level] - 0.5f;
    const vec3 fl = glm::floor(u);
    const ivec3 i0(fl);
    const vec3 f = u - fl;
    for (float& a : out.v) a = 0;
    Values val;
    for (int j = 0; j < 8; ++j) {
      const ivec3 b(j & 1, (j >> 1) & 1, j >> 2);
      const float tx = b.x ? f.x : 1.0f - f.x, ty = b.y ? f.y : 1.0f - f.y, tz = b.z ? f.z : 1.0f - f.z;
      const float t = (tx * ty) * tz;
      const ivec3 v = i0 + b;
      PointValue(level, v, (vec3(v) + 0.5f) * s, true, val);
      for (int k = 0; k < kGiSampleValues; ++k) out.v[k] += t * val.v[k];
    }
  }
};

}  // namespace

ivec3 CellKeyOf(vec3 p) { return ivec3(glm::floor(p * (1.0f / kGiCellSize))); }

ivec3 CellKeyOfLattice(int level, ivec3 w) {
  const int n = kGiCellVoxels[level];
  return ivec3(FloorDiv(w.x, n), FloorDiv(w.y, n), FloorDiv(w.z, n));
}

GiLookup Lookup(const CellView& cell, vec3 p) {
  const vec3 local = p - cell.origin();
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
  const ivec3 key = CellKeyOfLattice(level, w);
  const CellView* c = CellAt(key);
  if (!c) return {};
  const int32_t i = c->Find(level, w - key * kGiCellVoxels[level]);
  return i >= 0 ? GiPointRef{c, i} : GiPointRef{};
}

GiSample Sample(const CellResolver& resolver, vec3 p, const vec3* normal, GiSampleDebug* debug) {
  GiSample out;
  const CellView* home = resolver.Home(p);
  if (!home) return out;
  if (debug) *debug = GiSampleDebug{};
  const Sampler sampler{resolver, *home, debug};
  const int level = std::max(Lookup(*home, p).level, 0);
  out.level = level;
  out.components = home->components();
  out.sunKeyframes = home->sunKeyframes();

  const float s = kGiLevelSize[level];
  const vec3 local = p - home->origin();
  const vec3 u = local * kGiLevelInvSize[level] - 0.5f;
  const vec3 fl = glm::floor(u);
  const ivec3 i0(fl);
  const vec3 f = u - fl;
  Values corner[8];
  float t[8], w[8];
  for (int c = 0; c < 8; ++c) {
    const ivec3 b(c & 1, (c >> 1) & 1, c >> 2);
    const ivec3 v = i0 + b;
    const vec3 xc = (vec3(v) + 0.5f) * s;
    const float tx = b.x ? f.x : 1.0f - f.x, ty = b.y ? f.y : 1.0f - f.y, tz = b.z ? f.z : 1.0f - f.z;
    t[c] = (tx * ty) * tz;
    float g = 1.0f;
    if (normal) {
      const vec3 d = xc - local;
      const float len = std::sqrt((d.x * d.x + d.y * d.y) + d.z * d.z);
      if (len >= 1e-4f) g = std::max(0.0f, ((normal->x * d.x + normal->y * d.y) + normal->z * d.z) / len);
    }
    w[c] = t[c] * g;
    if (debug) {
      debug->corner[c] = home->origin() + xc;
      debug->trilinear[c] = t[c];
      debug->present[c] = sampler.Resolve(level, v).index >= 0;
    }
    sampler.PointValue(level, v, xc, false, corner[c]);
  }
  float sum = 0;
  for (int c = 0; c < 8; ++c) sum += w[c];
  if (sum < 1e-4f) {
    sum = 0;
    for (int c = 0; c < 8; ++c) {
      w[c] = t[c];
      sum += w[c];
    }
    if (debug) debug->fallback = true;
  }
  for (int c = 0; c < 8; ++c) w[c] = w[c] / sum;
  if (debug)
    for (int c = 0; c < 8; ++c) debug->weight[c] = w[c];

  Values acc;
  for (int k = 0; k < kGiSampleValues; ++k) {
    float a = 0;
    for (int c = 0; c < 8; ++c) a += w[c] * corner[c].v[k];
    acc.v[k] = a;
  }
  std::copy(acc.v + kShBase[0], acc.v + kShBase[0] + 12, out.localIrr);
  std::copy(acc.v + kShBase[1], acc.v + kShBase[1] + 12 * kGiMaxSunKeyframes, out.sunTransport);
  std::copy(acc.v + kShBase[2], acc.v + kShBase[2] + 48, out.skyTransport);
  return out;
}

}  // namespace gloam
