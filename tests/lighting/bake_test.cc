// The GI bake (lighting/bake): the sky transport of an open point above a black floor against its
// analytic value, components only for the lights a scene has, points inside geometry moved out
// or filled, and byte-identical files for any thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "lighting/bake/bake.h"
#include "lighting/gi_atlas.h"
#include "lighting/gi_relight.h"
#include "lighting/gi_file.h"
#include "lighting/half.h"
#include "reference/reference.h"
#include "scene/builtin.h"
#include "scene/load.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

// A square floor of half-size `half` metres at y = 0 facing +y, of base colour `albedo`.
Scene Floor(float half, float albedo) {
  Scene s;
  Material m;
  m.baseColorFactor = vec4(albedo, albedo, albedo, 1.0f);
  m.roughness = 1.0f;
  m.metallic = 0.0f;
  s.materials.push_back(m);
  s.meshes.push_back(MakeGridMesh(4, 0));
  const dmat4 worldFromObject = glm::rotate(glm::scale(dmat4(1.0), dvec3(half)), -0.5 * 3.14159265358979323846, dvec3(1, 0, 0));
  s.instances.push_back(Instance{0, worldFromObject, "floor"});
  return s;
}

// An emissive box (radiance `emission`, half-size `half`) at `at`, of the floor's material.
void AddLamp(Scene* s, float emission, float half, dvec3 at) {
  Material glow = s->materials[0];
  glow.emissive = vec3(emission);
  s->materials.push_back(glow);
  s->meshes.push_back(MakeBoxMesh(vec3(half), uint32_t(s->materials.size() - 1)));
  s->instances.push_back(Instance{uint32_t(s->meshes.size() - 1), glm::translate(dmat4(1.0), at), "lamp"});
}

float SkyT(const CellView& v, int32_t i, int row, int col, int channel) {
  return HalfToFloat(v.ShPlane(2, 3 * (4 * row + col) + channel)[i]);
}

// A point at height h above the middle of a black floor sees the upper hemisphere of the sky and
// nothing else, so its transport matrix is T_jk = integral over y > 0 of Y_j Y_k:
// T_00 = T_yy = T_xx = T_zz = 1/2, T_0y = T_y0 = sqrt(3)/4, every other entry 0. The floor (20 m
// half-size, points at 0.25 m) hides all but 0.02 sr of the lower hemisphere, which adds at most
// 0.02 Y_j Y_k <= 0.005. Bound: 0.02 with 256 directions.
TEST(GiBake, OpenPointAboveABlackFloorSeesTheUpperHemisphere) {
  Scene s = Floor(20.0f, 0.0f);
  s.sky = Sky{vec3(1.0f), vec3(1.0f), vec3(1.0f)};
  const EmbreeScene es(s);
  LightSetup lights = LightSetup::FromScene(s);
  BakeSettings settings;
  settings.path.lambert = true;  // black means black: no dielectric specular off the floor
  BakeCellStats st;
  const std::vector<vec3> soup = SceneTriangleSoup(s);
  const CellBuffer buffer = BakeCell(es, soup, lights, ivec3(0, 0, 0), settings, &st);
  ASSERT_EQ(ValidateCell(buffer.data(), buffer.size()), "");
  EXPECT_EQ(st.components, uint32_t(kGiSkyTransport | kGiClearance));  // only the sky: no sun, no emitters
  const CellView v(buffer);
  const float kY0yHalf = float(std::sqrt(3.0) / 4.0);
  const float expected[4][4] = {{0.5f, kY0yHalf, 0, 0}, {kY0yHalf, 0.5f, 0, 0}, {0, 0, 0.5f, 0}, {0, 0, 0, 0.5f}};
  int checked = 0;
  for (int z = 0; z < 4; ++z)
    for (int x = 0; x < 4; ++x) {
      const int32_t i = v.Find(2, ivec3(x, 0, z));  // leaves with centres (0.25 + 0.5 x, 0.25, 0.25 + 0.5 z)
      ASSERT_GE(i, 0);
      for (int row = 0; row < 4; ++row)
        for (int col = 0; col < 4; ++col)
          for (int c = 0; c < 3; ++c) EXPECT_NEAR(SkyT(v, i, row, col, c), expected[row][col], 0.02f) << row << "," << col;
      // Clearance: the floor 0.25 m below, nothing within the 0.5 m cap elsewhere.
      for (int p = 0; p < 6; ++p)
        EXPECT_EQ(HalfToFloat(v.ClearancePlane(p)[i]), p == 2 ? 0.25f : 0.5f) << p;
      ++checked;
    }
  EXPECT_EQ(checked, 16);
}

// Components follow the lights: a sun alone stores only SunTransport; an emitter alone only
// LocalIrr.
TEST(GiBake, StoresOnlyTheComponentsOfTheScenesLights) {
  Scene sunny = Floor(4.0f, 0.5f);
  sunny.sun = Sun{glm::normalize(vec3(0.3f, 1.0f, 0.2f)), vec3(10.0f), 0.0093f};
  const EmbreeScene es1(sunny);
  BakeSettings settings;
  settings.directions = 32;
  BakeCellStats st;
  BakeCell(es1, SceneTriangleSoup(sunny), LightSetup::FromScene(sunny), ivec3(0), settings, &st);
  EXPECT_EQ(st.components, uint32_t(kGiSunTransport | kGiClearance));
  BakeSettings noClearance = settings;
  noClearance.clearance = false;
  BakeCell(es1, SceneTriangleSoup(sunny), LightSetup::FromScene(sunny), ivec3(0), noClearance, &st);
  EXPECT_EQ(st.components, uint32_t(kGiSunTransport));

  Scene lamp = Floor(4.0f, 0.5f);
  AddLamp(&lamp, 5.0f, 0.2f, dvec3(0.5, 1.0, 0.5));
  const EmbreeScene es2(lamp);
  const CellBuffer b = BakeCell(es2, SceneTriangleSoup(lamp), LightSetup::FromScene(lamp), ivec3(0), settings, &st);
  EXPECT_EQ(st.components, uint32_t(kGiLocalIrr | kGiClearance));
  EXPECT_EQ(st.clamped, 0u);
  // Light bounced off the floor reaches a point above it: its L00 is positive.
  const CellView v(b);
  const int32_t i = v.Find(2, ivec3(2, 0, 2));
  ASSERT_GE(i, 0);
  EXPECT_GT(HalfToFloat(v.ShPlane(0, 0)[i]), 0.01f);
}

// Reflector lights (technique.md §2.3): a bake-only point light above a black floor. An open data
// point at distance r holds exactly the projection of a delta, LocalIrr_j = I / r^2 Y_j(w), w
// towards the light (binary16 rounding: 2^-11 relative); a point the box hides holds 0; over a
// white floor the light also arrives bounced (a larger L00 under the light than the direct part).
TEST(GiBake, ReflectorLightsAreBakedInFull) {
  Scene s = Floor(8.0f, 0.0f);
  s.materials.push_back(s.materials[0]);
  s.meshes.push_back(MakeBoxMesh(vec3(0.3f), 0));
  s.instances.push_back(Instance{1, glm::translate(dmat4(1.0), dvec3(4.0, 1.5, 4.0)), "blocker"});
  const ReflectorLight light{vec3(2.1f, 3.0f, 2.2f), vec3(4.0f, 8.0f, 12.0f)};
  LightSetup lights;
  lights.reflectors.push_back(light);
  BakeSettings settings;
  settings.directions = 16;
  settings.path.lambert = true;
  BakeCellStats st;
  const EmbreeScene es(s);
  const CellBuffer b = BakeCell(es, SceneTriangleSoup(s), lights, ivec3(0), settings, &st);
  ASSERT_EQ(ValidateCell(b.data(), b.size()), "");
  EXPECT_EQ(st.components, uint32_t(kGiLocalIrr | kGiClearance));  // a reflector light alone: LocalIrr
  const CellView v(b);
  int open = 0, shadowed = 0;
  for (int z = 0; z < 16; ++z)
    for (int x = 0; x < 16; ++x) {
      const int32_t i = v.Find(2, ivec3(x, 0, z));
      if (i < 0) continue;
      const vec3 c(0.25f + 0.5f * float(x), 0.25f, 0.25f + 0.5f * float(z));
      const vec3 d = light.position - c;
      const float r2 = glm::dot(d, d);
      const vec3 w = d / std::sqrt(r2);
      // How deep the segment to the light passes inside the box (3.7..4.3, 1.2..1.8, 3.7..4.3):
      // the largest min(0.3 - |q.x - 4|, 0.3 - |q.z - 4|) over its part at y in [1.2, 1.8].
      const float t0 = (1.2f - c.y) / d.y, t1 = (1.8f - c.y) / d.y;
      float depth = -1e9f;
      for (int k = 0; k <= 256; ++k) {
        const vec3 q = c + d * (t0 + (t1 - t0) * float(k) / 256.0f);
        depth = std::max(depth, std::min(0.3f - std::abs(q.x - 4.0f), 0.3f - std::abs(q.z - 4.0f)));
      }
      if (std::abs(depth) < 0.02f) continue;  // near the shadow's edge: not asserted either way
      const bool hidden = depth > 0;
      const float y[4] = {0.282095f, 0.488603f * w.y, 0.488603f * w.z, 0.488603f * w.x};
      for (int j = 0; j < 4; ++j)
        for (int ch = 0; ch < 3; ++ch) {
          const float want = hidden ? 0.0f : light.intensity[ch] / r2 * y[j];
          EXPECT_NEAR(HalfToFloat(v.ShPlane(0, 3 * j + ch)[i]), want, 1e-3f * std::abs(want) + 1e-6f) << x << "," << z;
        }
      ++(hidden ? shadowed : open);
    }
  EXPECT_GT(open, 100);
  EXPECT_GT(shadowed, 0);
  // A white floor bounces the light back up: the point under the light gets more than its direct L00.
  s.materials[0].baseColorFactor = vec4(0.8f, 0.8f, 0.8f, 1.0f);
  const EmbreeScene white(s);
  const CellBuffer wb = BakeCell(white, SceneTriangleSoup(s), lights, ivec3(0), settings, &st);
  const CellView wv(wb);
  const int32_t under = wv.Find(2, ivec3(4, 0, 4));
  ASSERT_GE(under, 0);
  const vec3 d = light.position - vec3(2.25f, 0.25f, 2.25f);
  const float direct = light.intensity.x / glm::dot(d, d) * 0.282095f;
  EXPECT_GT(HalfToFloat(wv.ShPlane(0, 0)[under]), 1.05f * direct);
}

// A lamp in physical units (radiance 1e7) drives the SH past binary16's 65504: the values are
// clamped and counted, and the file stays valid (it failed the reader's validator before).
TEST(GiBake, ValuesBeyondHalfRangeAreClampedAndTheFileStaysValid) {
  Scene lamp = Floor(4.0f, 0.8f);
  AddLamp(&lamp, 1e7f, 0.5f, dvec3(0.5, 1.5, 0.5));
  const EmbreeScene es(lamp);
  BakeSettings settings;
  settings.directions = 32;
  BakeCellStats st;
  const CellBuffer b = BakeCell(es, SceneTriangleSoup(lamp), LightSetup::FromScene(lamp), ivec3(0), settings, &st);
  EXPECT_GT(st.clamped, 0u);
  EXPECT_EQ(ValidateCell(b.data(), b.size()), "");
}

// A solid block on the floor holds leaf centres inside it; each moves to a free point or is
// filled from its neighbours, so every data point of the cell sees some sky (T_00 > 0.05: a
// point beside the block still sees a quarter of the sphere).
TEST(GiBake, PointsInsideGeometryAreMovedOutOrFilled) {
  Scene s = Floor(6.0f, 0.0f);
  s.sky = Sky{vec3(1.0f), vec3(1.0f), vec3(1.0f)};
  s.meshes.push_back(MakeBoxMesh(vec3(1.1f, 1.1f, 1.1f), 0));
  s.instances.push_back(Instance{1, glm::translate(dmat4(1.0), dvec3(2.0, 1.1, 2.0)), "block"});
  const EmbreeScene es(s);
  BakeSettings settings;
  settings.directions = 64;
  settings.path.lambert = true;
  BakeCellStats st;
  const CellBuffer b = BakeCell(es, SceneTriangleSoup(s), LightSetup::FromScene(s), ivec3(0), settings, &st);
  EXPECT_GT(st.moved + st.filled, 8u);
  const CellView v(b);
  int low = 0;
  for (uint32_t i = 0; i < v.numData(); ++i)
    if (!(HalfToFloat(v.ShPlane(2, 0)[i]) > 0.05f)) ++low;
  EXPECT_EQ(low, 0) << "of " << v.numData() << " data points (" << st.moved << " moved, " << st.filled << " filled)";
  // Their clearance is 0 on every axis (their values stand for places beside the block); the
  // leaves beside it keep theirs (the floor 0.25 m below them).
  const std::vector<DataPoint> pts = ListDataPoints(BuildCellTree(SceneTriangleSoup(s), ivec3(0)));
  ASSERT_EQ(pts.size(), size_t(v.numData()));
  int inside = 0, zero = 0, beside = 0;
  for (uint32_t i = 0; i < v.numData(); ++i) {
    const vec3 x = DataPointCentre(ivec3(0), pts[i]);
    const bool in = std::abs(x.x - 2.0f) < 1.1f && std::abs(x.z - 2.0f) < 1.1f && x.y > 0.0f && x.y < 2.2f;
    float most = 0;
    for (int p = 0; p < 6; ++p) most = std::max(most, HalfToFloat(v.ClearancePlane(p)[i]));
    if (in && pts[i].level == 2) {
      ++inside;
      zero += most == 0.0f;
    }
    const bool overFloor = x.x < 5.5f && x.z < 5.5f;  // the floor spans [-6, 6]^2
    if (!in && pts[i].level == 2 && overFloor && x.y < 0.5f && (std::abs(x.x - 2.0f) > 1.6f || std::abs(x.z - 2.0f) > 1.6f)) {
      EXPECT_EQ(HalfToFloat(v.ClearancePlane(2)[i]), x.y) << i;
      ++beside;
    }
  }
  EXPECT_GT(inside, 8);
  EXPECT_GT(beside, 8);
  EXPECT_EQ(zero, inside) << "leaves inside the block with a clearance above 0";
}

// The built-in room's cell (0,0,0), baked with given lights and settings.
struct RoomCell {
  Scene scene = MakeBuiltinRoom();
  EmbreeScene embree{scene};
  std::vector<vec3> soup = SceneTriangleSoup(scene);
  CellBuffer Bake(const LightSetup& lights, const BakeSettings& settings) const {
    BakeCellStats st;
    return BakeCell(embree, soup, lights, ivec3(0, 0, 0), settings, &st);
  }
  std::vector<uint8_t> Bytes(const LightSetup& lights, const BakeSettings& settings) const {
    const CellBuffer b = Bake(lights, settings);
    return std::vector<uint8_t>(b.data(), b.data() + b.size());
  }
};

// The same cell from 1 and 2 threads: the same bytes.
TEST(GiBake, FilesAreIdenticalForAnyThreadCount) {
  const RoomCell room;
  BakeSettings settings;
  settings.directions = 32;
  auto bake = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    return room.Bytes(LightSetup::FromScene(room.scene), settings);
  };
  const std::vector<uint8_t> one = bake(1), two = bake(2);
  EXPECT_EQ(one.size(), two.size());
  EXPECT_TRUE(one == two);
}

// Sun keyframes along a path: each keyframe's SunTransport is the one-keyframe bake in its
// direction, bit for bit (same random numbers), so moving the sun along the path needs no
// re-bake at the keyframes; the renderer interpolates between them.
TEST(GiBake, SunKeyframesEqualOneKeyframeBakesInTheirDirections) {
  const RoomCell room;
  const Scene& s = room.scene;
  ASSERT_TRUE(s.sun);
  const vec3 a = s.sun->directionToSun, b = glm::normalize(vec3(-0.4f, 0.8f, 0.3f));
  BakeSettings settings;
  settings.directions = 16;
  auto bake = [&](const LightSetup& lights, const BakeSettings& st) { return room.Bake(lights, st); };
  BakeSettings two = settings;
  two.sunKeyframes = {{6.0f, a}, {18.0f, b}};
  const CellBuffer both = bake(LightSetup::FromScene(s), two);
  LightSetup atB = LightSetup::FromScene(s);
  atB.sun->directionToSun = b;
  const CellBuffer onlyA = bake(LightSetup::FromScene(s), settings), onlyB = bake(atB, settings);
  const CellView v2(both), va(onlyA), vb(onlyB);
  ASSERT_EQ(v2.sunKeyframes(), 2);
  EXPECT_EQ(v2.header().sunTimes[0], 6.0f);
  EXPECT_EQ(v2.header().sunTimes[1], 18.0f);
  int differA = 0, differB = 0, differAB = 0;
  for (int p = 0; p < 12; ++p)
    for (uint32_t i = 0; i < v2.numData(); ++i) {
      differA += v2.ShPlane(1, p)[i] != va.ShPlane(1, p)[i];
      differB += v2.ShPlane(1, 12 + p)[i] != vb.ShPlane(1, p)[i];
      differAB += va.ShPlane(1, p)[i] != vb.ShPlane(1, p)[i];
    }
  EXPECT_EQ(differA, 0);
  EXPECT_EQ(differB, 0);
  EXPECT_GT(differAB, 100);  // the two directions light the room differently
}

// Relighting equals re-baking exactly: the bake stores transport per unit sun illuminance and
// per sky basis function, so another sky or sun colour bakes the same bytes, and the renderer's
// relight of those bytes is all a re-bake could give.
TEST(GiBake, AnotherSkyOrSunColourBakesTheSameBytes) {
  const RoomCell room;
  BakeSettings settings;
  settings.directions = 32;
  auto bake = [&](const LightSetup& lights) { return room.Bytes(lights, settings); };
  LightSetup a = LightSetup::FromScene(room.scene), b = a;
  ASSERT_TRUE(b.sun && b.sky);
  b.sun->radiance = vec3(1000.0f, 500.0f, 200.0f);
  b.sky = Sky{vec3(0.1f, 0.2f, 0.9f), vec3(0.3f), vec3(0.05f)};
  EXPECT_TRUE(bake(a) == bake(b));
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {

// A closed room of 10 cm slabs under a uniform sky: nothing lights its inside, so the exact
// irradiance there is 0. The GI volume's trilinear cells straddle the walls: corners outside
// the room in front of a receiver's normal (max(0, cos) > 0) leak the sky in, so do data points
// inside the wall (moved to the first free point, which may lie outside) and fills from the
// 2 m level, whose cells span the wall. Receivers on the floor inside at 5 cm .. 2 m from a wall
// (normal +y) against the same points mirrored outside. With QB's geometry weights alone
// (a bake without Clearance) E_in / E_out = 0.88 at 5 cm, 0.51 at 25 cm, 0.11 at 1 m, 0.10 at
// 2 m (the room's middle: fills of the empty 0.5 m points above the floor come from the 2 m
// level, plain trilinear, whose points below the ground took sky-lit values when the bake filled
// them). Clearance hides the corners across a wall, the points inside it, and the fills' corners
// across it (gi_lookup.h): 0.021, 0.020, 0.000, 0.000.
TEST(GiBake, ThinWallLeakIsBounded) {
  Scene s;
  Material m;
  m.baseColorFactor = vec4(0.5f, 0.5f, 0.5f, 1.0f);
  m.roughness = 1.0f;
  s.materials.push_back(m);
  // Interior x in [0.3, 4.3], y in [0.3, 3.3], z in [0.3, 4.3]; slabs 0.1 m thick around it,
  // standing on a ground slab.
  const vec3 lo(0.3f, 0.3f, 0.3f), hi(4.3f, 3.3f, 4.3f);
  const float t = 0.1f;
  auto slab = [&](vec3 a, vec3 b) {
    s.meshes.push_back(MakeBoxMesh((b - a) * 0.5f, 0));
    s.instances.push_back(Instance{uint32_t(s.meshes.size() - 1), glm::translate(dmat4(1.0), dvec3((a + b) * 0.5f)), "slab"});
  };
  slab({lo.x - t, lo.y - t, lo.z - t}, {hi.x + t, lo.y, hi.z + t});  // floor
  slab({lo.x - t, hi.y, lo.z - t}, {hi.x + t, hi.y + t, hi.z + t});  // ceiling
  slab({lo.x - t, lo.y, lo.z - t}, {lo.x, hi.y, hi.z + t});          // wall x = lo
  slab({hi.x, lo.y, lo.z - t}, {hi.x + t, hi.y, hi.z + t});          // wall x = hi
  slab({lo.x, lo.y, lo.z - t}, {hi.x, hi.y, lo.z});                  // wall z = lo
  slab({lo.x, lo.y, hi.z}, {hi.x, hi.y, hi.z + t});                  // wall z = hi
  slab({-8.0f, lo.y - t - 0.1f, -8.0f}, {12.0f, lo.y - t, 12.0f});   // the ground outside
  s.sky = Sky{vec3(1.0f), vec3(1.0f), vec3(1.0f)};
  const EmbreeScene es(s);
  const std::vector<vec3> soup = SceneTriangleSoup(s);
  // Bounds about twice the measured ratios, with Clearance and without it (QB's geometry weights
  // alone, the leak the comment above explains).
  struct Case {
    float distance, bound;
  };
  const Case withClearance[4] = {{0.05f, 0.04f}, {0.25f, 0.04f}, {1.0f, 0.01f}, {2.0f, 0.01f}};
  const Case geometryWeightsOnly[4] = {{0.05f, 0.95f}, {0.25f, 0.6f}, {1.0f, 0.15f}, {2.0f, 0.13f}};
  for (bool clearance : {true, false}) {
    BakeSettings settings;
    settings.directions = 128;
    settings.path.maxBounces = 3;
    settings.clearance = clearance;
    GiAtlas atlas;
    for (const ivec3& key : SceneCells(soup)) {
      BakeCellStats st;
      atlas.AddCell(BakeCell(es, soup, LightSetup::FromScene(s), key, settings, &st));
    }
    GiLighting lighting;
    ProjectSkyToSh(vec3(1.0f), vec3(1.0f), vec3(1.0f), lighting.skySh);
    atlas.Relight(lighting);
    const vec3 up(0, 1, 0);
    auto irradiance = [&](vec3 p) { return SampleIrradiance(atlas, atlas, p, &up).rgb[1]; };
    for (const Case c : clearance ? withClearance : geometryWeightsOnly) {
      double in = 0, out = 0;
      for (int k = 0; k < 16; ++k) {
        const float z = 0.8f + 0.2f * float(k);
        in += irradiance(vec3(lo.x + c.distance, lo.y + 0.01f, z));            // inside, near wall x = lo
        out += irradiance(vec3(lo.x - t - c.distance, lo.y - t + 0.01f, z));  // outside, on the ground
      }
      ASSERT_GT(out, 16 * 1.0) << "the open ground sees the sky";
      const double ratio = in / out;
      std::printf("[ thin wall%s ] %.2f m from the wall: E_in / E_out = %.3f\n", clearance ? "" : ", no clearance",
                  c.distance, ratio);
      EXPECT_LE(ratio, c.bound + 1e-6) << c.distance << " m from the wall" << (clearance ? "" : ", no clearance");
    }
  }
}

// A triangle 14,000 km wide (inside the 1e7 m coordinate limit) spans 1e10 cells: refused
// before any is listed (it took 11 GB and never finished), naming the scene and the triangle.
TEST(GiBake, AVolumeTooLargeToBakeIsRefusedBeforeListingItsCells) {
  const std::vector<vec3> soup = {vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0),
                                  vec3(-7e6f, 0, -7e6f), vec3(7e6f, 0, -7e6f), vec3(0, 0, 7e6f)};
  try {
    SceneCells(soup, "big.obj");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("big.obj: spans more than 100000 GI cells of 128 m (triangle 1 alone", 0), 0u) << m;
  }
  EXPECT_EQ(SceneCells({vec3(64, 64, 64), vec3(65, 64, 64), vec3(64, 65, 64)}).size(), 1u);
  // Triangles share cells: 300,000 small ones in one cell are one cell (the count was summed per
  // triangle, and San Miguel's 6.9 million triangles were refused).
  std::vector<vec3> many;
  for (int i = 0; i < 300000; ++i) {
    const vec3 p(10.0f + float(i % 100) * 0.5f, 10.0f + float(i / 100 % 100) * 0.5f, 10.0f + float(i / 10000) * 0.5f);
    many.insert(many.end(), {p, p + vec3(0.1f, 0, 0), p + vec3(0, 0.1f, 0)});
  }
  EXPECT_EQ(SceneCells(many, "many.obj").size(), 1u);
  // Distinct cells past the limit, each triangle in its own: refused, naming the count.
  std::vector<vec3> spread;
  for (int i = 0; i < 100001; ++i) {
    const vec3 p(float(i % 1000) * 256.0f + 64.0f, 64.0f, float(i / 1000) * 256.0f + 64.0f);
    spread.insert(spread.end(), {p, p + vec3(1, 0, 0), p + vec3(0, 0, 1)});
  }
  try {
    SceneCells(spread, "spread.obj");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("spread.obj: spans more than 100000 GI cells of 128 m (100001 by its first 100001 triangles)", 0), 0u) << m;
  }
}

// San Miguel's 6.9 million instanced triangles share a few cells: the bake lists exactly the
// cells its triangles' boxes touch (a per-triangle sum of box cells refused it as too large to
// bake). Skipped when ../shared is absent.
TEST(GiBake, SanMiguelsCellsAreListed) {
  const std::string shared = test::SharedDir();
  const std::string path = shared + "/scenes/san-miguel/san-miguel.glb";
  if (shared.empty() || !std::filesystem::is_regular_file(path)) GTEST_SKIP() << "../shared not found";
  const Scene scene = LoadScene(path);
  const std::vector<vec3> soup = SceneTriangleSoup(scene);
  ASSERT_GT(soup.size() / 3, 6000000u);
  const std::vector<ivec3> cells = SceneCells(soup, path);
  EXPECT_GE(cells.size(), 1u);
  EXPECT_LE(cells.size(), 64u);
}

}  // namespace
}  // namespace gloam
