// The GI bake (bake.h).
#include "lighting/bake/bake.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <tuple>

#include "core/error.h"
#include "core/hash.h"
#include "lighting/gi_lookup.h"
#include "reference/reference.h"
#include "reference/transport.h"

namespace gloam {

namespace {
constexpr double kPi = 3.14159265358979323846;

// A point's key: its level and world lattice coordinates.
uint64_t PointKey(int level, ivec3 w) {
  uint64_t h = Mix64(uint64_t(level) + 0x51ED27ull);
  h = Mix64(h ^ uint64_t(uint32_t(w.x)));
  h = Mix64(h ^ uint64_t(uint32_t(w.y)));
  return Mix64(h ^ uint64_t(uint32_t(w.z)));
}

float Uniform(uint64_t key, uint64_t i, uint64_t dim) {
  return float(Mix64(key ^ Mix64(i * 0x9E3779B97F4A7C15ull + dim)) >> 40) * (1.0f / 16777216.0f);
}

// Direction i of n over the sphere: a spherical Fibonacci set (stratified in y, the up axis, so
// horizons and floors integrate smoothly), turned about y and shifted in y by the point's hash.
vec3 SphereDirection(uint64_t key, int i, int n) {
  const float y = 1.0f - (2.0f * float(i) + 2.0f * Uniform(key, 0, 1)) / float(n);
  const float r = std::sqrt(std::max(0.0f, 1.0f - y * y));
  const double turns = double(i) * 0.6180339887498949 + double(Uniform(key, 0, 2));
  const float phi = float(2.0 * kPi * (turns - std::floor(turns)));
  return vec3(r * std::cos(phi), y, r * std::sin(phi));
}

// The 26 neighbour directions in a fixed order (faces, edges, corners).
std::vector<ivec3> NeighbourOffsets() {
  std::vector<ivec3> out;
  for (int kind = 1; kind <= 3; ++kind)
    for (int z = -1; z <= 1; ++z)
      for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x)
          if (std::abs(x) + std::abs(y) + std::abs(z) == kind) out.push_back(ivec3(x, y, z));
  return out;
}

// Planes a point holds: LocalIrr 12, SunTransport 12 (one keyframe), SkyTransport 48.
struct PointValues {
  float local[12] = {}, sun[12] = {}, sky[48] = {};
};
}  // namespace

std::vector<vec3> SceneTriangleSoup(const Scene& scene) {
  std::vector<vec3> soup;
  soup.reserve(size_t(scene.InstancedTriangleCount()) * 3);
  for (const Instance& inst : scene.instances) {
    const Mesh& m = scene.meshes[inst.mesh];
    for (uint32_t i : m.indices) soup.push_back(vec3(inst.worldFromObject * glm::dvec4(m.px[i], m.py[i], m.pz[i], 1.0)));
  }
  return soup;
}

std::vector<ivec3> SceneCells(const std::vector<vec3>& soup, const std::string& sceneName) {
  // The keys within 2.25 m of each triangle's bounds (not the scene's bounding box: a sparse
  // scene would bake every empty cell between its parts).
  // A triangle's box is counted before its cells are listed: one triangle 14,000 km wide (inside
  // the 1e7 m coordinate limit) spans 1e10 cells, which took 11 GB and never finished. The list
  // is made unique whenever it grows past 2 kMaxBakeCells entries, so it never holds more than
  // about 3 kMaxBakeCells (millions of small triangles share their cells).
  auto zyx = [](const ivec3& u, const ivec3& v) { return std::tie(u.z, u.y, u.x) < std::tie(v.z, v.y, v.x); };
  std::vector<ivec3> keys;
  auto compact = [&](size_t t) {
    std::sort(keys.begin(), keys.end(), zyx);
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    if (keys.size() > size_t(kMaxBakeCells))
      throw InputError(sceneName, "spans more than " + std::to_string(kMaxBakeCells) + " GI cells of " +
                                      std::to_string(int(kGiCellSize)) + " m (" + std::to_string(keys.size()) +
                                      " by its first " + std::to_string(t) + " triangles): too large a volume to bake");
  };
  for (size_t t = 0; t + 2 < soup.size(); t += 3) {
    const vec3 lo = glm::min(glm::min(soup[t], soup[t + 1]), soup[t + 2]) - 2.25f;
    const vec3 hi = glm::max(glm::max(soup[t], soup[t + 1]), soup[t + 2]) + 2.25f;
    const ivec3 a = CellKeyOf(lo), b = CellKeyOf(hi);
    const double boxCells = double(b.x - a.x + 1) * double(b.y - a.y + 1) * double(b.z - a.z + 1);
    if (boxCells > double(kMaxBakeCells))
      throw InputError(sceneName, "spans more than " + std::to_string(kMaxBakeCells) + " GI cells of " +
                                      std::to_string(int(kGiCellSize)) + " m (triangle " + std::to_string(t / 3) +
                                      " alone reaches from (" + std::to_string(lo.x) + ", " + std::to_string(lo.y) + ", " +
                                      std::to_string(lo.z) + ") to (" + std::to_string(hi.x) + ", " + std::to_string(hi.y) +
                                      ", " + std::to_string(hi.z) + ")): too large a volume to bake");
    for (int z = a.z; z <= b.z; ++z)
      for (int y = a.y; y <= b.y; ++y)
        for (int x = a.x; x <= b.x; ++x)
          if (keys.empty() || keys.back() != ivec3(x, y, z)) keys.push_back(ivec3(x, y, z));
    if (keys.size() > 2 * size_t(kMaxBakeCells)) compact(t / 3 + 1);
  }
  compact(soup.size() / 3);
  return keys;
}

CellBuffer BakeCell(const EmbreeScene& scene, const std::vector<vec3>& soup, const LightSetup& lights, ivec3 key,
                    const BakeSettings& settings, BakeCellStats* stats, const std::function<void(double)>& progress,
                    uint64_t bakeKey) {
  using Clock = std::chrono::steady_clock;
  BakeCellStats st;
  st.key = key;
  const auto t0 = Clock::now();
  TreeBuildStats treeStats;
  const CellTree tree = BuildCellTree(soup, key, settings.tree, &treeStats);
  const std::vector<DataPoint> points = ListDataPoints(tree);
  const auto t1 = Clock::now();
  st.nodes = tree.numNodes();
  st.leaves = tree.numLeaves;

  const IncidentTracer tracer(scene, lights, settings.path);
  // Local light: emissive surfaces (with lights.emission) and reflector lights.
  const bool hasLocal = tracer.HasLocal(), hasSun = tracer.HasSun(), hasSky = tracer.HasSky();
  // One tracer per sun keyframe whose direction is not the scene's (that one is `tracer`).
  std::vector<std::pair<float, vec3>> keys = settings.sunKeyframes;
  if (hasSun && keys.empty()) keys.push_back({0.0f, lights.sun->directionToSun});
  if (keys.size() > size_t(kGiMaxSunKeyframes)) throw std::invalid_argument("at most 8 sun keyframes");
  for (size_t k = 1; k < keys.size(); ++k)
    if (!(keys[k].first > keys[k - 1].first)) throw std::invalid_argument("sun keyframe times must increase");
  std::vector<std::unique_ptr<IncidentTracer>> keyTracers;
  std::unique_ptr<IncidentTracer> firstKey;
  if (hasSun) {
    for (size_t k = 0; k < keys.size(); ++k) {
      // The same lights but the sun's direction, so the paths draw the same random numbers
      // (their sun part is all that is kept).
      LightSetup l = lights;
      l.sun->directionToSun = glm::normalize(keys[k].second);
      if (k == 0 && keys[0].second == lights.sun->directionToSun) {
        keyTracers.push_back(nullptr);  // the main tracer's sun is keyframe 0's
        continue;
      }
      keyTracers.push_back(std::make_unique<IncidentTracer>(scene, l, settings.path));
    }
  }
  const int keyCount = hasSun ? int(keys.size()) : 0;
  uint32_t components = 0;
  if (hasLocal) components |= kGiLocalIrr;
  if (hasSun) components |= kGiSunTransport;
  if (hasSky) components |= kGiSkyTransport;
  if (settings.clearance) components |= kGiClearance;
  st.components = components;

  // A lookup view of the topology (zero payload), for the fill's neighbour search.
  CellPayload empty;
  empty.Allocate(tree.numData(), 0, 0);
  const CellBuffer topology = LinearizeCell(tree, empty);
  const CellView topoView(topology);

  const size_t n = points.size();
  std::vector<PointValues> values(n);
  std::vector<float> sunKeys(size_t(n) * size_t(std::max(0, keyCount - 1)) * 12, 0.0f);  // keyframes 1..
  std::vector<uint8_t> inside(n, 0);
  std::vector<float> clearance(settings.clearance ? n * 6 : 0, 0.0f);
  const std::vector<ivec3> offsets = NeighbourOffsets();
  std::atomic<uint64_t> rays{0};
  std::atomic<size_t> done{0};
  std::mutex progressMutex;
  const float weight = float(4.0 * kPi / settings.directions);

  // Stops as soon as the answer is known: more than the fraction of back faces already, or too
  // few rays left to get there (the same answer as tracing them all).
  const int backNeeded = int(std::floor(settings.insideFraction * float(settings.insideRays))) + 1;
  auto isInside = [&](vec3 x, uint64_t pointKey, uint64_t* traced) {
    int back = 0;
    for (int r = 0; r < settings.insideRays; ++r) {
      if (back >= backNeeded || back + (settings.insideRays - r) < backNeeded) break;
      ++*traced;
      if (tracer.FirstHitSide(x, SphereDirection(pointKey ^ 0x1D5EDull, r, settings.insideRays)) == 2) ++back;
    }
    return back >= backNeeded;
  };

  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16), [&](const tbb::blocked_range<size_t>& range) {
    IncidentTracer::PrepareThread();
    uint64_t localRays = 0;
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const DataPoint& dp = points[i];
      const ivec3 world = dp.v + key * kGiCellVoxels[dp.level];
      const uint64_t pointKey = PointKey(dp.level, world);
      vec3 x = DataPointCentre(key, dp);
      const bool insideGeometry = isInside(x, pointKey, &localRays);
      if (settings.clearance && !insideGeometry) {
        // From the lattice centre (where the lookup measures from). A point inside geometry
        // keeps 0 on every axis (below).
        const float cap = kGiLevelSize[dp.level];
        for (int k = 0; k < 6; ++k) {
          vec3 dir(0.0f);
          dir[k / 2] = k % 2 ? 1.0f : -1.0f;
          clearance[i * 6 + size_t(k)] = tracer.FirstHitDistance(x, dir, cap);
        }
        localRays += 6;
      }
      if (insideGeometry) {
        bool moved = false;
        for (float frac : {0.25f, 0.5f}) {
          for (const ivec3& o : offsets) {
            const vec3 candidate = x + vec3(o) * (frac * kGiLevelSize[dp.level]);
            if (!isInside(candidate, pointKey, &localRays)) {
              x = candidate;
              moved = true;
              break;
            }
          }
          if (moved) break;
        }
        inside[i] = moved ? 1 : 2;
        // Its value stands for a point beside the solid (or is filled): a lookup must not reach
        // it from across the solid, so its clearance stays 0 on every axis (seen only within the
        // fade distance of its centre).
        if (!moved) continue;
      }
      double local[12] = {}, sun[12] = {}, sky[48] = {};
      const float emitDirect = settings.emissiveDirect ? 1.0f : 0.0f;
      std::vector<double> keySun(size_t(std::max(0, keyCount - 1)) * 12, 0.0);
      for (int d = 0; d < settings.directions; ++d) {
        const vec3 w = SphereDirection(pointKey, d, settings.directions);
        IncidentSample s = tracer.Trace(x, w, pointKey, uint32_t(d), &localRays);
        if (keyCount > 0 && keyTracers[0]) s.sunIndirect = keyTracers[0]->Trace(x, w, pointKey, uint32_t(d), &localRays).sunIndirect;
        float y[4];
        for (int j = 0; j < 4; ++j) y[j] = GiShBasis(j, w);
        for (int j = 0; j < 4; ++j)
          for (int c = 0; c < 3; ++c) {
            local[3 * j + c] += double((s.localIndirect[c] + s.reflectorIndirect[c] + emitDirect * s.localDirect[c]) * y[j]);
            sun[3 * j + c] += double(s.sunIndirect[c] * y[j]);
            for (int k = 0; k < 4; ++k) sky[3 * (4 * j + k) + c] += double(s.skyBasis[k][c] * y[j]);
          }
        for (int k = 1; k < keyCount; ++k) {
          const vec3 sk = keyTracers[size_t(k)]->Trace(x, w, pointKey, uint32_t(d), &localRays).sunIndirect;
          for (int j = 0; j < 4; ++j)
            for (int c = 0; c < 3; ++c) keySun[size_t(k - 1) * 12 + size_t(3 * j + c)] += double(sk[c] * y[j]);
        }
      }
      PointValues& v = values[i];
      for (int p = 0; p < 12; ++p) v.local[p] = float(local[p]) * weight, v.sun[p] = float(sun[p]) * weight;
      if (hasLocal) tracer.ReflectorDirectSh(x, v.local, &localRays);  // exact, not sampled
      for (int p = 0; p < 48; ++p) v.sky[p] = float(sky[p]) * weight;
      for (size_t q = 0; q < keySun.size(); ++q) sunKeys[i * keySun.size() + q] = float(keySun[q]) * weight;
    }
    rays.fetch_add(localRays, std::memory_order_relaxed);
    const size_t now = done.fetch_add(range.size()) + range.size();
    if (progress) {
      std::lock_guard<std::mutex> lock(progressMutex);
      progress(double(now) / double(n));
    }
  });
  const auto t2 = Clock::now();

  // Fill the points that stayed inside geometry, coarse levels first, in data-index order.
  for (int level = 0; level < kGiLevels; ++level)
    for (size_t i = 0; i < n; ++i) {
      if (points[i].level != level || inside[i] != 2) continue;
      PointValues sum;
      const size_t keyed = size_t(std::max(0, keyCount - 1)) * 12;
      std::vector<float> keySum(keyed, 0.0f);
      int count = 0;
      auto addFrom = [&](size_t j) {
        for (int p = 0; p < 12; ++p) sum.local[p] += values[j].local[p], sum.sun[p] += values[j].sun[p];
        for (int p = 0; p < 48; ++p) sum.sky[p] += values[j].sky[p];
        for (size_t q = 0; q < keyed; ++q) keySum[q] += sunKeys[j * keyed + q];
        ++count;
      };
      for (const ivec3& o : offsets) {
        const int32_t j = topoView.Find(level, points[i].v + o);
        if (j < 0 || inside[size_t(j)] == 2) continue;
        addFrom(size_t(j));
      }
      if (count == 0 && level > 0) {
        const int32_t parent = topoView.Find(level - 1, points[i].v / 4);
        if (parent >= 0) addFrom(size_t(parent));
      }
      if (count > 0) {
        const float inv = 1.0f / float(count);
        for (int p = 0; p < 12; ++p) sum.local[p] *= inv, sum.sun[p] *= inv;
        for (int p = 0; p < 48; ++p) sum.sky[p] *= inv;
        for (float& k : keySum) k *= inv;
      }
      values[i] = sum;
      for (size_t q = 0; q < keyed; ++q) sunKeys[i * keyed + q] = keySum[q];
      inside[i] = 3;  // filled: a valid source for finer levels and later neighbours
      ++st.filled;
    }
  for (uint8_t f : inside) st.moved += f == 1 ? 1 : 0;

  // binary16 holds at most 65504: larger values (very bright emitters in physical units) are
  // clamped and counted, so the file stays valid; the CLI reports them.
  CellPayload payload;
  auto set = [&](int c, int p, uint32_t di, float v) {
    const float clamped = std::min(std::max(v, -65504.0f), 65504.0f);
    if (clamped != v) ++st.clamped;
    payload.Set(c, p, di, clamped);
  };
  payload.Allocate(tree.numData(), components, keyCount);
  for (int k = 0; k < keyCount; ++k) payload.sunTimes[k] = keys[size_t(k)].first;
  // The tracer routes the area lights' emission to areaDirect (LightSetup::areaLights), which
  // LocalIrr leaves out.
  if (!settings.emissiveDirect || !lights.emission || lights.areaLights) payload.flags = kGiFlagAreaLightsApart;
  payload.bakeKey = bakeKey;
  const size_t perPoint = size_t(std::max(0, keyCount - 1)) * 12;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t di = uint32_t(i);
    for (int p = 0; p < 12; ++p) {
      if (hasLocal) set(0, p, di, values[i].local[p]);
      if (hasSun) set(1, p, di, values[i].sun[p]);
    }
    for (int k = 1; k < keyCount; ++k)
      for (int p = 0; p < 12; ++p) set(1, 12 * k + p, di, sunKeys[i * perPoint + size_t(k - 1) * 12 + size_t(p)]);
    if (hasSky)
      for (int p = 0; p < 48; ++p) set(2, p, di, values[i].sky[p]);
    if (settings.clearance)
      for (int p = 0; p < 6; ++p) payload.Set(kGiClearanceBit, p, di, clearance[i * 6 + size_t(p)]);
  }
  CellBuffer buffer = LinearizeCell(tree, payload);
  st.rays = rays.load();
  st.treeMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
  st.traceMs = std::chrono::duration<double, std::milli>(t2 - t1).count();
  st.bytes = buffer.size();
  if (stats) *stats = st;
  return buffer;
}

}  // namespace gloam
