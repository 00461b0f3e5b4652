// The GI runtime: relighting against the formula, the sky projection, SampleIrradiance against
// Sample's payload, the SIMD sampler against the scalar one bit for bit on every target, the
// atlas's residency and missing neighbours, RenderGi's determinism and analytic fields.
#include <gtest/gtest.h>

#include <hwy/highway.h>
#include <hwy/targets.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <tuple>

#include "core/error.h"
#include "lighting/gi_atlas.h"
#include "lighting/gi_irradiance.h"
#include "lighting/gi_pass.h"
#include "lighting/gi_relight.h"
#include "raster/raster.h"
#include "simd/simd.h"
#include "scene/builtin.h"
#include "scene/load.h"
#include "tests/lighting/gi_test_util.h"

namespace gloam {
namespace {

vec3 RandomPoint(uint32_t k, vec3 lo, vec3 hi) {
  const vec3 r(float(test::Hash32(3 * k) % 65536u), float(test::Hash32(3 * k + 1) % 65536u),
               float(test::Hash32(3 * k + 2) % 65536u));
  return lo + (hi - lo) * (r / 65536.0f);
}
vec3 RandomNormal(uint32_t k) {
  return glm::normalize(RandomPoint(k * 7u + 5u, vec3(-1), vec3(1)) + vec3(0, 0.01f, 0));
}

GiLighting TestLighting(float time = 7.3f) {
  GiLighting l;
  l.time = time;
  l.sunIlluminance = vec3(3.0f, 2.5f, 2.0f);
  ProjectSkyToSh(vec3(0.3f, 0.5f, 1.0f), vec3(0.8f, 0.8f, 0.9f), vec3(0.2f, 0.15f, 0.1f), l.skySh);
  return l;
}

// Every test target, restoring normal dispatch afterwards.
template <class F>
void ForEachTarget(F f) {
  std::string names;
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    f(hwy::TargetName(target));
    names += std::string(" ") + hwy::TargetName(target);
  }
  static bool printed = false;
  if (!printed) std::printf("[ targets ]%s\n", names.c_str());
  printed = true;
  hwy::SetSupportedTargetsForTest(0);
}

// ------------------------------------------------------------------------------------------ relight

// The formula in double from the half payload: L = LocalIrr + (w0 T_k0 + w1 T_k1) I + T_sky s.
double DirectRelight(const CellView& v, const GiLighting& l, uint32_t i, int p) {
  const int r = p / 3, ch = p % 3;
  const uint32_t st = v.planeStride();
  double sum = 0;
  if (const uint16_t* a = v.ShPlane(0, 0)) sum += HalfToFloat(a[size_t(p) * st + i]);
  if (const uint16_t* a = v.ShPlane(1, 0)) {
    const GiSunKeys k = SunKeyframes(v, l.time);
    const double t0 = HalfToFloat(a[size_t(12 * k.k0 + p) * st + i]), t1 = HalfToFloat(a[size_t(12 * k.k1 + p) * st + i]);
    sum += (k.single ? t0 : double(k.w0) * t0 + double(k.w1) * t1) * double(l.sunIlluminance[ch]);
  }
  if (const uint16_t* a = v.ShPlane(2, 0))
    for (int c = 0; c < 4; ++c) sum += double(HalfToFloat(a[size_t(3 * (4 * r + c) + ch) * st + i])) * l.skySh[3 * c + ch];
  return sum;
}

TEST(GiRelight, EqualsTheFormulaAndSimdEqualsScalarOnEveryTarget) {
  const std::vector<vec3> soup = test::FloorScene();
  struct Case {
    uint32_t components;
    int ktod;
    float time;
  };
  const Case cases[] = {{test::kTestComponents, 2, 7.3f}, {test::kTestComponents, 2, 3.0f},
                        {test::kTestComponents, 2, 8.0f}, {test::kTestComponents, 1, 7.3f},
                        {kGiLocalIrr, 0, 0.0f},           {kGiSkyTransport, 0, 0.0f},
                        {kGiSunTransport, 3, 9.5f},       {0u, 0, 0.0f}};
  for (const Case& cs : cases) {
    const CellTree tree = BuildCellTree(soup, ivec3(0));
    const CellBuffer buf = LinearizeCell(tree, test::MakePayload(tree, cs.components, cs.ktod, test::HashValue));
    const CellView v(buf);
    const GiLighting l = TestLighting(cs.time);
    const size_t n = size_t(12) * v.planeStride();
    CellBuffer scalar(n * 4), simd(n * 4);
    RelightCellScalar(v, l, reinterpret_cast<float*>(scalar.data()));
    const float* s = reinterpret_cast<const float*>(scalar.data());
    double maxErr = 0;
    for (int p = 0; p < 12; ++p)
      for (uint32_t i = 0; i < v.numData(); ++i) {
        const double want = DirectRelight(v, l, i, p);
        maxErr = std::max(maxErr, std::abs(double(s[size_t(p) * v.planeStride() + i]) - want) / (1.0 + std::abs(want)));
      }
    // Float sums of at most 7 terms (magnitudes up to 10 x 3), relative to 1 + |L|: a few ulps.
    EXPECT_LT(maxErr, 1e-5) << "components " << cs.components << " K " << cs.ktod;
    ForEachTarget([&](const char* name) {
      RelightCell(v, l, reinterpret_cast<float*>(simd.data()));
      EXPECT_EQ(std::memcmp(scalar.data(), simd.data(), n * 4), 0) << name << " components " << cs.components;
    });
  }
}

TEST(GiRelight, SkyProjectionMatchesQuadratureAndAConstantSkyGivesPiTimesRadiance) {
  const vec3 z(0.3f, 0.5f, 1.0f), h(0.8f, 0.8f, 0.9f), g(0.2f, 0.15f, 0.1f);
  float sh[12];
  ProjectSkyToSh(z, h, g, sh);
  // Midpoint quadrature over (y, phi): dOmega = dy dphi.
  double q[12] = {};
  const int ny = 2000, nphi = 64;
  for (int a = 0; a < ny; ++a)
    for (int b = 0; b < nphi; ++b) {
      const double y = -1.0 + (a + 0.5) * 2.0 / ny, phi = (b + 0.5) * 2.0 * M_PI / nphi, r = std::sqrt(1 - y * y);
      const double x = r * std::cos(phi), zz = r * std::sin(phi), dw = (2.0 / ny) * (2.0 * M_PI / nphi);
      const double basis[4] = {0.282095, 0.488603 * y, 0.488603 * zz, 0.488603 * x};
      for (int ch = 0; ch < 3; ++ch) {
        const double L = y >= 0 ? h[ch] + (z[ch] - h[ch]) * y : g[ch];
        for (int c = 0; c < 4; ++c) q[3 * c + ch] += L * basis[c] * dw;
      }
    }
  for (int k = 0; k < 12; ++k) EXPECT_NEAR(sh[k], q[k], 2e-3) << k;  // the step at the horizon limits the quadrature
  float c[12], rgb[3];
  ProjectSkyToSh(vec3(0.7f), vec3(0.7f), vec3(0.7f), c);
  for (const vec3 n : {vec3(0, 1, 0), vec3(1, 0, 0), glm::normalize(vec3(1, -2, 3))}) {
    EvalIrradiance(c, n, rgb);
    for (float e : rgb) EXPECT_NEAR(e, M_PI * 0.7, 1e-5);
  }
}

// ---------------------------------------------------------------------------------- irradiance

// An atlas over in-memory cells.
struct World {
  std::vector<test::TestCell> cells;
  GiAtlas atlas;
};
void Fill(World& w, const GiLighting& l) {
  for (test::TestCell& c : w.cells) {
    CellBuffer copy(c.buffer.size());
    std::memcpy(copy.data(), c.buffer.data(), c.buffer.size());
    w.atlas.AddCell(std::move(copy));
  }
  w.atlas.Relight(l);
}

TEST(GiIrradiance, EqualsTheRelitPayloadOfSampleWithinFloatRounding) {
  World w;
  w.cells.push_back(test::MakeCell(test::BorderBoxScene(), ivec3(0), test::HashValue));
  w.cells.push_back(test::MakeCell(test::BorderBoxScene(), ivec3(1, 0, 0), test::HashValue));
  const GiLighting l = TestLighting();
  Fill(w, l);
  std::vector<const CellView*> views = {w.atlas.CellAt(ivec3(0)), w.atlas.CellAt(ivec3(1, 0, 0))};
  const CellListResolver list(views);
  double maxErr = 0, maxE = 0;
  for (uint32_t k = 0; k < 3000; ++k) {
    const vec3 p = RandomPoint(k, vec3(123, 10, 57), vec3(133, 17, 64));
    const vec3 n = RandomNormal(k);
    for (const vec3* np : {static_cast<const vec3*>(nullptr), &n}) {
      const GiSample s = Sample(list, p, np);
      const GiIrradiance e = SampleIrradiance(w.atlas, w.atlas, p, np);
      ASSERT_EQ(s.level, e.level);
      const GiSunKeys keys = SunKeyframes(*views[0], l.time);
      for (int pl = 0; pl < 12; ++pl) {
        const int r = pl / 3, ch = pl % 3;
        double want = s.localIrr[pl] + (double(keys.w0) * s.sunTransport[12 * keys.k0 + pl] +
                                        double(keys.w1) * s.sunTransport[12 * keys.k1 + pl]) * l.sunIlluminance[ch];
        for (int c = 0; c < 4; ++c) want += double(s.skyTransport[3 * (4 * r + c) + ch]) * l.skySh[3 * c + ch];
        maxErr = std::max(maxErr, std::abs(e.sh[pl] - want));
        maxE = std::max(maxE, std::abs(want));
      }
    }
  }
  std::printf("[ relit vs payload ] max |error| %.3g for values up to %.3g\n", maxErr, maxE);
  // Interpolation (8 corners, fills of 8) and relighting reordered: ~ 64 ulps of the largest value.
  EXPECT_LT(maxErr, 64 * maxE * 6e-8);
}

// Query points (SoA) with random unit normals, and the SIMD samplers run on them.
struct Queries {
  size_t n = 0;
  std::vector<float> px, py, pz, nx, ny, nz;
  // Random unit normals, or `normals` when given (one per point).
  explicit Queries(const std::vector<vec3>& points, const std::vector<vec3>& normals = {})
      : n(points.size()), px(n), py(n), pz(n), nx(n), ny(n), nz(n) {
    for (size_t i = 0; i < n; ++i) {
      const vec3 nn = normals.empty() ? RandomNormal(uint32_t(i)) : normals[i];
      px[i] = points[i].x, py[i] = points[i].y, pz[i] = points[i].z, nx[i] = nn.x, ny[i] = nn.y, nz[i] = nn.z;
    }
  }
  static std::vector<vec3> Random(size_t n, vec3 lo, vec3 hi) {
    std::vector<vec3> p;
    for (size_t i = 0; i < n; ++i) p.push_back(RandomPoint(uint32_t(i), lo, hi));
    return p;
  }
  vec3 P(size_t i) const { return {px[i], py[i], pz[i]}; }
  vec3 N(size_t i) const { return {nx[i], ny[i], nz[i]}; }
  std::vector<float> Irradiance(const GiFlatWorld& w) const {  // channel-major, 3 n
    std::vector<float> e(3 * n, -1.0f);
    SampleIrradianceBatch(w, n, px.data(), py.data(), pz.data(), nx.data(), ny.data(), nz.data(), e.data(),
                          e.data() + n, e.data() + 2 * n);
    return e;
  }
  std::vector<float> Sh(const GiFlatWorld& w) const {  // plane-major, 12 n
    std::vector<float> sh(12 * n, -1.0f);
    float* outs[12];
    for (int c = 0; c < 12; ++c) outs[c] = sh.data() + c * n;
    SampleShBatch(w, n, px.data(), py.data(), pz.data(), outs);
    return sh;
  }
};

// The SIMD sampler against the scalar one on `points`, with and without normals, every target.
// Returns how many points took QB's fallback (with their normal).
int ExpectSimdEqualsScalar(const GiAtlas& atlas, const std::vector<vec3>& points, const char* name,
                           const std::vector<vec3>& normals = {}) {
  const Queries q(points, normals);
  const size_t n = q.n;
  std::vector<float> want(n * 3), wantSh(n * 12);
  int levels[4] = {}, fallbacks = 0;
  for (size_t i = 0; i < n; ++i) {
    const vec3 nn = q.N(i);
    GiSampleDebug debug;
    const GiIrradiance e = SampleIrradiance(atlas, atlas, q.P(i), &nn, &debug);
    fallbacks += debug.fallback;
    for (int c = 0; c < 3; ++c) want[c * n + i] = e.rgb[c];
    const GiIrradiance a = SampleIrradiance(atlas, atlas, q.P(i), nullptr);
    for (int c = 0; c < 12; ++c) wantSh[c * n + i] = a.sh[c];
    ++levels[a.level + 1];
  }
  ForEachTarget([&](const char* target) {
    const std::vector<float> got = q.Irradiance(atlas.flat()), gotSh = q.Sh(atlas.flat());
    EXPECT_EQ(std::memcmp(got.data(), want.data(), want.size() * 4), 0) << name << " " << target << " (with normals)";
    EXPECT_EQ(std::memcmp(gotSh.data(), wantSh.data(), wantSh.size() * 4), 0)
        << name << " " << target << " (without normals)";
  });
  std::printf("[ %s ] %zu points: none %d, L0 %d, L1 %d, L2 %d; %d fallbacks\n", name, n, levels[0], levels[1],
              levels[2], levels[3], fallbacks);
  return fallbacks;
}

// Every SIMD-against-scalar test runs without and with Clearance (hash clearances hide about a
// third of the corners); points on lattice planes with axis normals make QB's fallback run.
constexpr uint32_t kWithClearance = test::kTestComponents | kGiClearance;
std::string Tag(uint32_t components) { return components & kGiClearance ? ", clearance" : ""; }

TEST(GiIrradiance, SimdEqualsScalarBitForBitOnEveryTarget) {
  for (uint32_t comps : {test::kTestComponents, kWithClearance}) {
  const GiLighting l = TestLighting();
  const std::string tag = Tag(comps);
  auto cell = [comps](const std::vector<vec3>& soup, ivec3 key) {
    return test::MakeCell(soup, key, test::HashValue, TreeBuildSettings{}, comps);
  };
  {
    World w;
    w.cells.push_back(cell(test::FloorScene(), ivec3(0)));
    Fill(w, l);
    std::vector<vec3> pts;
    for (uint32_t k = 0; k < 3001; ++k) pts.push_back(RandomPoint(k, vec3(15, 5, 15), vec3(50, 16, 50)));
    for (uint32_t k = 0; k < 200; ++k) pts.push_back(RandomPoint(k + 9000, vec3(-20, -30, -20), vec3(150, 140, 150)));
    ExpectSimdEqualsScalar(w.atlas, pts, (std::string("floor") + tag).c_str());
    // QB's fallback: one coordinate on a 0.5 m lattice plane and the normal along that axis, so
    // the corners in the plane have g = 0 and the others t = 0.
    std::vector<vec3> onPlanes, axisNormals;
    for (uint32_t k = 0; k < 4000; ++k) {
      vec3 q = RandomPoint(k + 777u, vec3(21, 9.6f, 21), vec3(43, 11.0f, 43));
      const int a = int(test::Hash32(k) % 3u);
      q[a] = std::floor(q[a] * 2.0f) * 0.5f + 0.25f;
      vec3 nrm(0.0f);
      nrm[a] = test::Hash32(k + 99u) % 2u ? 1.0f : -1.0f;
      onPlanes.push_back(q);
      axisNormals.push_back(nrm);
    }
    EXPECT_GT(ExpectSimdEqualsScalar(w.atlas, onPlanes, (std::string("floor, lattice planes") + tag).c_str(),
                                     axisNormals),
              400);
  }
  {
    World w;
    w.cells.push_back(cell(test::TiltedWallScene(), ivec3(0)));
    Fill(w, l);
    std::vector<vec3> pts;
    for (uint32_t k = 0; k < 3000; ++k) pts.push_back(RandomPoint(k, vec3(57, 9, 37), vec3(70, 25, 59)));
    ExpectSimdEqualsScalar(w.atlas, pts, (std::string("tilted wall") + tag).c_str());
  }
  std::vector<vec3> border;
  for (uint32_t k = 0; k < 3000; ++k) border.push_back(RandomPoint(k, vec3(123, 10, 57), vec3(133, 17, 64)));
  {
    World w;  // both cells: fills cross the border
    w.cells.push_back(cell(test::BorderBoxScene(), ivec3(0)));
    w.cells.push_back(cell(test::BorderBoxScene(), ivec3(1, 0, 0)));
    Fill(w, l);
    ExpectSimdEqualsScalar(w.atlas, border, (std::string("border box, 2 cells") + tag).c_str());
  }
  {
    World w;  // one cell: deep fills and clamps at the missing neighbour
    w.cells.push_back(cell(test::BorderBoxScene(), ivec3(0)));
    Fill(w, l);
    ExpectSimdEqualsScalar(w.atlas, border, (std::string("border box, 1 cell") + tag).c_str());
  }
}
}

// A floor on the cell border y = 0: points a hair below it (p.y = -1e-6 lies in cell y = -1,
// but p.y + 128 rounds to 128) stay in their cell's finest level instead of leaving the cell
// and falling back to 8 m voxels, which blended in data points far from the floor (the built-in
// room's floor showed a bright staircase). SIMD and scalar agree there too.
TEST(GiIrradiance, PointsAHairBelowACellBorderKeepTheirLevel) {
  std::vector<vec3> soup;
  test::AddQuad(soup, {4, 0, 4}, {20, 0, 4}, {20, 0, 20}, {4, 0, 20});
  World w;
  w.cells.push_back(test::MakeCell(soup, ivec3(0, -1, 0), test::HashValue));
  w.cells.push_back(test::MakeCell(soup, ivec3(0, 0, 0), test::HashValue));
  Fill(w, TestLighting());
  std::vector<vec3> pts;
  for (float dy : {-7e-6f, -3e-6f, -1e-6f, -1e-7f, -1e-30f, 0.0f, 1e-6f})
    for (uint32_t k = 0; k < 50; ++k) {
      const vec3 q = RandomPoint(k, vec3(6, 0, 6), vec3(18, 0, 18));
      pts.push_back(vec3(q.x, dy, q.z));
    }
  const vec3 up(0, 1, 0);
  for (const vec3& q : pts) EXPECT_EQ(SampleIrradiance(w.atlas, w.atlas, q, &up).level, 2) << q.y;
  ExpectSimdEqualsScalar(w.atlas, pts, "floor on a cell border");
}

// Dense grids (11 cm steps: consecutive lanes mostly share a stencil, sometimes split across
// trilinear cells, levels, bricks and cells) and a coherent walk, so the sampler's broadcast,
// group and gather paths all run; then a second lighting, so stale bricks would show.
TEST(GiIrradiance, SimdEqualsScalarOnDenseGridsAndAfterRelighting) {
  std::vector<vec3> grid;
  for (float z = 58.0f; z < 63.0f; z += 0.11f)
    for (float y = 11.0f; y < 14.0f; y += 0.11f)
      for (float x = 124.0f; x < 132.0f; x += 0.11f) grid.push_back(vec3(x, y, z));
  std::vector<vec3> walk;
  vec3 p(126, 12, 60);
  for (uint32_t k = 0; k < 20000; ++k) {
    p = glm::clamp(p + 0.04f * RandomNormal(k + 31337u), vec3(123.5f, 10.5f, 57.5f), vec3(132.5f, 16.5f, 63.5f));
    walk.push_back(p);
  }
  for (uint32_t comps : {test::kTestComponents, kWithClearance})
  for (int cells : {1, 2}) {
    World w;
    w.cells.push_back(test::MakeCell(test::BorderBoxScene(), ivec3(0), test::HashValue, TreeBuildSettings{}, comps));
    if (cells == 2)
      w.cells.push_back(test::MakeCell(test::BorderBoxScene(), ivec3(1, 0, 0), test::HashValue, TreeBuildSettings{}, comps));
    Fill(w, TestLighting());
    const std::string name = "border box, " + std::to_string(cells) + " cell(s)" + Tag(comps);
    ExpectSimdEqualsScalar(w.atlas, grid, (name + ", grid").c_str());
    ExpectSimdEqualsScalar(w.atlas, walk, (name + ", walk").c_str());
    GiLighting other = TestLighting(11.0f);
    other.sunIlluminance = vec3(0.5f, 1.5f, 4.0f);
    w.atlas.Relight(other);
    ExpectSimdEqualsScalar(w.atlas, walk, (name + ", walk, relit").c_str());
  }
}

TEST(GiIrradiance, SimdEqualsScalarOnSanMiguel) {
  const std::string shared = test::SharedDir();
  const std::string path = shared + "/scenes/san-miguel/san-miguel.glb";
  if (shared.empty() || !std::filesystem::is_regular_file(path)) GTEST_SKIP() << "../shared not found";
  Bounds3 bounds;
  const std::vector<vec3> soup = test::SceneSoup(LoadScene(path), &bounds);
  GiAtlas atlas;
  for (CellBuffer& b : test::BuildWorldCells(soup, bounds, kWithClearance, test::kTestKtod,
                                             [](int plane, vec3 c) { return test::HashValue(plane, 0, ivec3(c * 2.0f)); }))
    atlas.AddCell(std::move(b));
  atlas.Relight(TestLighting());
  std::vector<vec3> pts;
  for (uint32_t k = 0; k < 20000; ++k) pts.push_back(RandomPoint(k, bounds.lo - 1.0f, bounds.hi + 1.0f));
  for (uint32_t k = 0; k < 20000; ++k) {  // near the surfaces
    const size_t t = test::Hash32(k + 123456u) % (soup.size() / 3);
    pts.push_back(soup[3 * t] + RandomPoint(k, vec3(-0.3f), vec3(0.3f)));
  }
  ExpectSimdEqualsScalar(atlas, pts, "San Miguel, clearance");
}

// ------------------------------------------------------------------------------------------ atlas

TEST(GiAtlas, LoadsAndDropsExactlyTheCellsWithinTheRadius) {
  EXPECT_EQ(GiCellFileName(ivec3(-1, 0, 12)), "cell_-1_0_12.gloamgi");
  const std::filesystem::path dir = test::ScratchDir("gi_atlas");
  // Files for a 5 x 2 x 3 block of keys minus two holes; each a top-grid-only tree.
  std::set<std::tuple<int, int, int>> files;
  for (int z = -1; z <= 1; ++z)
    for (int y = 0; y <= 1; ++y)
      for (int x = -2; x <= 2; ++x) {
        if ((x == 1 && y == 0 && z == 0) || (x == -2 && y == 1 && z == 1)) continue;
        const CellTree tree = BuildCellTree({}, ivec3(x, y, z));
        WriteCellFile((dir / GiCellFileName(ivec3(x, y, z))).string(),
                      LinearizeCell(tree, test::MakePayload(tree, kGiLocalIrr, 0, test::HashValue)));
        files.insert({x, y, z});
      }
  auto expected = [&](vec3 cam, float r) {
    std::set<std::tuple<int, int, int>> s;
    for (const auto& [x, y, z] : files) {
      double d2 = 0;
      const int k[3] = {x, y, z};
      for (int a = 0; a < 3; ++a) {
        const double lo = 128.0 * k[a], hi = lo + 128.0;
        const double e = std::max({lo - cam[a], 0.0, cam[a] - hi});
        d2 += e * e;
      }
      if (d2 <= double(r) * r) s.insert({x, y, z});
    }
    return s;
  };
  auto asSet = [](const std::vector<ivec3>& v) {
    std::set<std::tuple<int, int, int>> s;
    for (ivec3 k : v) s.insert({k.x, k.y, k.z});
    return s;
  };
  GiAtlas atlas(dir.string());
  std::set<std::tuple<int, int, int>> resident;
  const struct {
    vec3 cam;
    float r;
  } steps[] = {{{10, 20, 10}, 50}, {{10, 20, 10}, 200}, {{130, 140, 5}, 90}, {{-200, 30, -100}, 130}, {{0, 0, 0}, 1000}, {{5000, 0, 0}, 10}};
  for (const auto& s : steps) {
    const auto want = expected(s.cam, s.r);
    const GiAtlas::UpdateResult r = atlas.Update(s.cam, s.r);
    std::set<std::tuple<int, int, int>> loaded, dropped;
    for (const auto& k : want)
      if (!resident.count(k)) loaded.insert(k);
    for (const auto& k : resident)
      if (!want.count(k)) dropped.insert(k);
    EXPECT_EQ(asSet(r.loaded), loaded);
    EXPECT_EQ(asSet(r.dropped), dropped);
    EXPECT_EQ(asSet(atlas.ResidentKeys()), want);
    resident = want;
  }
  // An invalid file: InputError naming it.
  const std::string bad = (dir / GiCellFileName(ivec3(1, 0, 0))).string();
  std::ofstream(bad) << "not a cell";
  try {
    atlas.Update(vec3(150, 10, 10), 10);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

TEST(GiAtlas, AMissingNeighbourNeverGivesBlack) {
  // A positive field: L00 in [0.5, 1.5], L1 coefficients small; LocalIrr only.
  auto positive = [](int plane, int level, ivec3 v) {
    const float h = test::HashValue(plane, level, v) / 20.0f;  // [-0.5, 0.5]
    return plane < 3 ? 1.0f + h : 0.1f * h;
  };
  World w;
  w.cells.push_back(test::MakeCell(test::BorderBoxScene(), ivec3(0), positive));
  GiLighting l;  // no sun, no sky: L = LocalIrr
  Fill(w, l);
  const size_t n = 4000;
  const std::vector<float> e = Queries(Queries::Random(n, vec3(124, 10, 57), vec3(127.999f, 17, 64))).Irradiance(w.atlas.flat());
  float lo = 1e30f;
  for (float v : e) {
    ASSERT_TRUE(std::isfinite(v));
    lo = std::min(lo, v);
  }
  std::printf("[ missing neighbour ] min E %.3f over %zu points next to the absent cell\n", lo, n);
  EXPECT_GT(lo, 0.0f);
}

// ---------------------------------------------------------------------------------- analytic

TEST(GiIrradiance, ConstantAndLinearFieldsGiveTheKnownIrradiance) {
  // Constant: L00 = (0.9, 0.6, 0.3) everywhere, L1 = 0 -> E = kGiE0 L00 for every normal.
  auto constant = [](int plane, int, ivec3) { return plane < 3 ? 0.9f - 0.3f * float(plane) : 0.0f; };
  // Linear in position (LocalIrr only): plane p = 1 + (a_p . x) / 1000 at the data point centre.
  auto linear = [](int plane, int level, ivec3 v) {
    const vec3 x = (vec3(v) + 0.5f) * kGiLevelSize[level];
    return 1.0f + (float(1 + plane % 3) * x.x + 2.0f * x.y + float(3 - plane % 4) * x.z) / 1000.0f;
  };
  GiLighting l;
  World a, b;
  a.cells.push_back(test::MakeCell(test::TiltedWallScene(), ivec3(0), constant));
  b.cells.push_back(test::MakeCell(test::TiltedWallScene(), ivec3(0), linear));
  // MakeCell writes every component; keep only LocalIrr's effect with zero sun and sky.
  Fill(a, l);
  Fill(b, l);
  const Queries q(Queries::Random(5000, vec3(57, 9, 37), vec3(70, 25, 59)));
  const size_t n = q.n;
  const std::vector<float> e = q.Irradiance(a.atlas.flat()), sh = q.Sh(b.atlas.flat());
  float maxC = 0;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) maxC = std::max(maxC, std::abs(e[c * n + i] - kGiE0 * HalfToFloat(FloatToHalf(0.9f - 0.3f * float(c)))));
  float maxL = 0;
  for (size_t i = 0; i < n; ++i)
    for (int pl = 0; pl < 12; ++pl) {
      const float want = 1.0f + (float(1 + pl % 3) * q.px[i] + 2.0f * q.py[i] + float(3 - pl % 4) * q.pz[i]) / 1000.0f;
      maxL = std::max(maxL, std::abs(sh[pl * n + i] - want));
    }
  std::printf("[ analytic ] constant field: max |E - kE0 L00| %.3g; linear field: max |L - linear| %.3g\n", maxC, maxL);
  EXPECT_LT(maxC, 2e-6f);
  EXPECT_LT(maxL, 2e-3f);  // binary16 steps of 2^-10 on values in [1, 2)
}

// ------------------------------------------------------------------------------------------ pass

TEST(GiPass, RenderGiIsDeterministicAcrossThreadsAndTargetsAndEqualsTheReference) {
  const Scene room = MakeBuiltinRoom();
  Bounds3 bounds;
  const std::vector<vec3> soup = test::SceneSoup(room, &bounds);
  auto smooth = [](int plane, vec3 c) {
    return 0.5f + 0.3f * std::sin(0.7f * c.x + 0.3f * float(plane)) * std::cos(0.5f * c.z) + 0.05f * c.y;
  };
  for (uint32_t comps : {test::kTestComponents, kWithClearance}) {
  GiAtlas atlas;
  for (CellBuffer& b : test::BuildWorldCells(soup, bounds, comps, test::kTestKtod, smooth))
    atlas.AddCell(std::move(b));
  atlas.Relight(TestLighting());
  EXPECT_EQ(atlas.residentCount(), 8u);
  for (const ivec2 size : {ivec2(192, 108), ivec2(97, 59)}) {  // the second: partial tiles and bands
    const FrameContext frame = FrameContext::Make(room.cameras[0], size.x, size.y);
    GBuffer gb;
    Rasterizer().Render(room, frame, {}, gb);
    Plane<float> ref[3];
    GiPassStats st;
    RenderGi(atlas, gb, frame, ref, &st, true);
    long coveredPixels = 0;
    for (int y = 0; y < gb.height; ++y)
      for (int x = 0; x < gb.width; ++x) coveredPixels += gb.coverage.at(x, y) != 0;
    EXPECT_GT(coveredPixels, size.x * size.y / 2);
    EXPECT_EQ(st.covered, coveredPixels);
    double sum = 0;
    for (int y = 0; y < gb.height; ++y)
      for (int x = 0; x < gb.width; ++x) {
        for (int c = 0; c < 3; ++c) {
          EXPECT_TRUE(std::isfinite(ref[c].at(x, y)));
          if (!gb.coverage.at(x, y)) {
            EXPECT_EQ(ref[c].at(x, y), 0.0f);
          }
          sum += ref[c].at(x, y);
        }
      }
    EXPECT_GT(sum, 0.0);
    auto same = [&](Plane<float>* out, const std::string& what) {
      int bad = 0;
      for (int c = 0; c < 3; ++c)
        for (int y = 0; y < gb.height; ++y)
          bad += std::memcmp(out[c].row(y), ref[c].row(y), size_t(gb.width) * 4) != 0;
      EXPECT_EQ(bad, 0) << what;
    };
    for (int threads : {1, 2}) {
      tbb::task_arena arena(threads);
      arena.execute([&] {
        ForEachTarget([&](const char* target) {
          Plane<float> out[3];
          GiPassStats targetStats;
          RenderGi(atlas, gb, frame, out, &targetStats);
          same(out, std::string(target) + ", " + std::to_string(threads) + " threads" + Tag(comps));
          EXPECT_EQ(targetStats.covered, coveredPixels) << target;
        });
        Plane<float> out[3];
        RenderGi(atlas, gb, frame, out, nullptr, true);
        same(out, "reference, " + std::to_string(threads) + " threads" + Tag(comps));
      });
    }
  }
  }
}

}  // namespace
}  // namespace gloam
