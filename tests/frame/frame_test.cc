// The lit frame end to end (frame/frame.h): analytic cases with known answers, the shadow maps'
// hard cases, bit-identical output for any thread count, SIMD target and the scalar twins, and a
// golden image of the built-in room.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <hwy/targets.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <memory>

#include "apps/bake_cache.h"
#include "apps/bake_cmd.h"
#include "core/pixel.h"
#include "frame/frame.h"
#include "io/io.h"
#include "lighting/gi_file.h"
#include "lighting/shade.h"
#include "lighting/shadow.h"
#include "scene/builtin.h"
#include "tests/test_support.h"

namespace gloam {
namespace {
namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

Material Matte(vec3 albedo, bool doubleSided = false) {
  Material m;
  m.name = "matte";
  m.baseColorFactor = vec4(albedo, 1.0f);
  m.roughness = 1.0f;
  m.metallic = 0.0f;
  m.doubleSided = doubleSided;
  return m;
}

// A 40 x 40 m floor at y = 0 (a grid facing +y), material 0.
Scene FloorScene() {
  Scene s;
  s.name = "floor";
  s.materials.push_back(Matte(vec3(0.5f)));
  s.meshes.push_back(MakeGridMesh(4, 0));
  s.instances.push_back(Instance{0, glm::rotate(dmat4(1.0), -kPi / 2, dvec3(1, 0, 0)) * glm::scale(dmat4(1.0), dvec3(20, 20, 1)), "floor"});
  return s;
}

void AddBox(Scene& s, vec3 lo, vec3 hi, uint32_t material, const std::string& name) {
  s.meshes.push_back(MakeBoxMesh((hi - lo) * 0.5f, material));
  s.instances.push_back(Instance{uint32_t(s.meshes.size() - 1), glm::translate(dmat4(1.0), dvec3((lo + hi) * 0.5f)), name});
}

// Direct light alone: no AO, no GI, no emission.
FrameSettings DirectOnly(const Scene& scene, const Camera& camera, int w, int h) {
  FrameSettings f;
  f.camera = camera;
  f.width = w;
  f.height = h;
  f.lights = LightSetup::FromScene(scene);
  f.ao = false;
  f.gi = false;
  f.components = true;
  return f;
}

Sun SunAt(double elevationDeg, double azimuthDeg) {
  const double e = elevationDeg * kPi / 180, a = azimuthDeg * kPi / 180;
  Sun sun;
  sun.directionToSun = vec3(float(std::cos(e) * std::cos(a)), float(std::sin(e)), float(std::cos(e) * std::sin(a)));
  sun.radiance = vec3(1000.0f, 900.0f, 800.0f);
  sun.angularDiameterRadians = 0.0093f;
  return sun;
}

// One frame of `scene`; the renderer lives as long as its outputs' planes.
struct Rendered {
  std::unique_ptr<FrameRenderer> renderer;
  FrameOutputs out;
};
Rendered RenderOnce(const Scene& scene, const FrameSettings& f) {
  Rendered r{std::make_unique<FrameRenderer>(scene), {}};
  r.renderer->Render(f, &r.out);
  return r;
}
// A counter of the frame, -1 when absent.
double Counter(const FrameOutputs& out, const std::string& name) {
  for (const auto& [n, v] : out.counters)
    if (n == name) return v;
  return -1;
}

// Calls f(x, y, worldPoint) for every covered pixel.
void ForEachCovered(const FrameOutputs& out, const FrameSettings& s, const std::function<void(int, int, vec3)>& f) {
  const FrameContext frame = FrameContext::Make(s.camera, s.width, s.height);
  float m[16];
  WorldFromClipFloat(frame, m);
  const GBuffer& gb = *out.gbuffer;
  for (int y = 0; y < gb.height; ++y)
    for (int x = 0; x < gb.width; ++x)
      if (gb.coverage.at(x, y)) f(x, y, PixelWorld(m, PixelNdcX(x, gb.width), PixelNdcY(y, gb.height), gb.depth.at(x, y)));
}

// A Lambert plane under the sun: E = E_sun cos(theta) exactly where lit, and lit everywhere (no
// acne) from 60 degrees down to 3 degrees above the horizon.
TEST(FrameAnalytic, PlaneUnderTheSunGetsESunCosTheta) {
  for (const double elevation : {60.0, 30.0, 10.0, 5.0, 3.0}) {
    Scene s = FloorScene();
    s.sun = SunAt(elevation, 20);
    const Camera cam = Camera::LookAt("cam", {0, 3, 6}, {0, 0, -2}, {0, 1, 0}, 60);
    const FrameSettings f = DirectOnly(s, cam, 160, 90);
    FrameRenderer r(s);
    FrameOutputs out;
    r.Render(f, &out);
    const Plane<float>* vis = out.Find("sun_visibility");
    const Plane<float>* e[3] = {out.Find("sun_direct.R"), out.Find("sun_direct.G"), out.Find("sun_direct.B")};
    ASSERT_TRUE(vis && e[0] && e[1] && e[2]);
    const vec3 eSun = SunIlluminance(*s.sun);
    int covered = 0;
    ForEachCovered(out, f, [&](int x, int y, vec3) {
      ++covered;
      ASSERT_EQ(vis->at(x, y), 1.0f) << "acne at " << x << "," << y << ", elevation " << elevation;
      ASSERT_EQ(out.gbuffer->normalY.at(x, y), 1.0f);
      for (int c = 0; c < 3; ++c) ASSERT_EQ(e[c]->at(x, y), eSun[c] * s.sun->directionToSun.y) << elevation;
    });
    EXPECT_GT(covered, 160 * 90 / 2);
    // And E_sun is the disc's: pi L sin^2(a).
    const double sa = std::sin(0.5 * 0.0093);
    EXPECT_NEAR(eSun.x, kPi * 1000.0 * sa * sa, 1e-6 * eSun.x);
  }
}

// A point light's inverse-square law and a spot light's cone falloff, with their shadow maps on
// (an open floor: nothing to shadow, so the maps must give 1).
TEST(FrameAnalytic, PointLightInverseSquareAndSpotFalloff) {
  for (const bool spot : {false, true}) {
    Scene s = FloorScene();
    PunctualLight l;
    l.position = vec3(0.5f, 2.0f, -1.0f);
    l.intensity = vec3(40.0f, 20.0f, 10.0f);
    if (spot) {
      l.type = PunctualType::Spot;
      l.direction = glm::normalize(vec3(0.1f, -1.0f, 0.05f));
      l.innerConeAngle = 0.3f;
      l.outerConeAngle = 0.6f;
    }
    s.lights.push_back(l);
    const Camera cam = Camera::LookAt("cam", {0, 4, 4}, {0, 0, -1}, {0, 1, 0}, 70);
    const FrameSettings f = DirectOnly(s, cam, 128, 96);
    const Rendered rendered = RenderOnce(s, f);
    const FrameOutputs& out = rendered.out;
    const Plane<float>* e = out.Find("local_direct.R");
    ASSERT_TRUE(e);
    double worst = 0;
    int lit = 0, dark = 0;
    ForEachCovered(out, f, [&](int x, int y, vec3 p) {
      const dvec3 d = dvec3(l.position) - dvec3(p);
      const double r2 = glm::dot(d, d), r = std::sqrt(r2);
      const double full = double(l.intensity.x) * (d.y / r) / r2;
      double want = full;
      if (spot) {
        const double cd = glm::dot(-d / r, dvec3(l.direction));
        const double t = std::clamp((cd - std::cos(0.6)) / (std::cos(0.3) - std::cos(0.6)), 0.0, 1.0);
        want *= t * t;
        if (cd < std::cos(0.6) - 1e-4) {
          EXPECT_EQ(e->at(x, y), 0.0f);
          ++dark;
          return;
        }
      }
      ++lit;
      // Relative to the unwindowed value: the cone's t^2 near 0 has float's absolute error.
      worst = std::max(worst, std::abs(double(e->at(x, y)) - want) / full);
    });
    // float arithmetic of a point 4 m away: a few ulps of relative error.
    EXPECT_LT(worst, 2e-5) << (spot ? "spot" : "point");
    EXPECT_GT(lit, 300);
    if (spot) {
      EXPECT_GT(dark, 1000);
    }
    EXPECT_EQ(Counter(out, "shadow.local_maps"), spot ? 1.0 : 6.0);
  }
}

// A box resting on a floor under a 40-degree sun: the floor in the box's shadow is dark up to
// the box's base (no light leaking under it), and lit outside, away from the edge.
TEST(FrameShadows, NoLeakUnderABoxOnAFloor) {
  Scene s = FloorScene();
  AddBox(s, vec3(-0.5f, 0.0f, -0.5f), vec3(0.5f, 1.0f, 0.5f), 0, "box");
  s.sun = SunAt(40, 200);
  const vec3 l = s.sun->directionToSun;
  // The shadow on the floor: the footprint swept along the sun's floor projection by the box's
  // height (the top face's shadow); q is shadowed when q - t sweep lies in the footprint for
  // some t in [0, 1].
  const vec2 sweep = -vec2(l.x, l.z) / l.y;
  const Camera cam = Camera::LookAt("cam", {2.5, 3.0, 3.0}, {-0.6, 0.0, -0.3}, {0, 1, 0}, 60);
  const FrameSettings f = DirectOnly(s, cam, 320, 180);
  FrameRenderer r(s);
  FrameOutputs out;
  r.Render(f, &out);
  const Plane<float>* vis = out.Find("sun_visibility");
  ASSERT_TRUE(vis);
  int inside = 0, outside = 0, nearBase = 0;
  // A few texels of the cascade each pixel picks (about one a pixel: 2-3 cm here) and the
  // penumbra; the contact region at the base is tested on its own (nearBase).
  const float margin = 0.08f;
  ForEachCovered(out, f, [&](int x, int y, vec3 p) {
    if (std::abs(p.y) > 1e-3f) return;  // floor pixels only
    const vec2 q(p.x, p.z);
    bool shadowed = false, clear = true;
    for (int k = 0; k <= 200; ++k) {
      const vec2 c = q - sweep * (float(k) / 200.0f);
      const float m = std::max(std::abs(c.x), std::abs(c.y));
      shadowed = shadowed || m < 0.5f - margin;
      clear = clear && m > 0.5f + margin;
    }
    if (std::max(std::abs(q.x), std::abs(q.y)) < 0.5f) return;  // under the box: not visible
    if (shadowed) {
      ++inside;
      EXPECT_EQ(vis->at(x, y), 0.0f) << "light under the box's shadow at (" << q.x << ", " << q.y << ")";
      if (std::max(std::abs(q.x), std::abs(q.y)) < 0.5f + 0.04f) ++nearBase;
    } else if (clear) {
      ++outside;
      EXPECT_EQ(vis->at(x, y), 1.0f) << "shadow where the floor is lit at (" << q.x << ", " << q.y << ")";
    }
  });
  EXPECT_GT(inside, 500);
  EXPECT_GT(outside, 5000);
  EXPECT_GT(nearBase, 50);  // the contact region was seen and is dark
}

// A thin wall (5 cm) standing on the floor, the sun low behind it: its shadow starts at its foot
// (no peter-panning gap), and its sunlit face is lit (no acne on a thin caster).
TEST(FrameShadows, ThinWallCastsFromItsFootAndIsLitOnItsFace) {
  Scene s = FloorScene();
  AddBox(s, vec3(-2.0f, 0.0f, -0.025f), vec3(2.0f, 1.0f, 0.025f), 0, "wall");
  s.sun = SunAt(30, -90);  // the sun towards -z: the shadow falls towards +z
  const Camera cam = Camera::LookAt("cam", {1.5, 2.0, 3.5}, {0, 0.2, 0.6}, {0, 1, 0}, 65);
  const FrameSettings f = DirectOnly(s, cam, 320, 180);
  FrameRenderer r(s);
  FrameOutputs out;
  r.Render(f, &out);
  const Plane<float>* vis = out.Find("sun_visibility");
  ASSERT_TRUE(vis);
  const float shadowLength = 1.0f / std::tan(float(30 * kPi / 180));
  int behind = 0, atFoot = 0;
  ForEachCovered(out, f, [&](int x, int y, vec3 p) {
    if (std::abs(p.y) > 1e-3f || std::abs(p.x) > 1.5f) return;
    if (p.z > 0.025f && p.z < 0.025f + shadowLength - 0.1f) {
      ++behind;
      EXPECT_EQ(vis->at(x, y), 0.0f) << "a gap in the wall's shadow at z " << p.z;
      if (p.z < 0.06f) ++atFoot;
    }
    if (p.z > 0.025f + shadowLength + 0.1f) {
      EXPECT_EQ(vis->at(x, y), 1.0f) << "shadow beyond the wall's at z " << p.z;
    }
  });
  EXPECT_GT(behind, 2000);
  EXPECT_GT(atFoot, 10);
  // The wall's sunlit face (its -z side, normal (0, 0, -1)) is lit: seen from a camera on that side.
  const Camera front = Camera::LookAt("front", {0.8, 0.8, -3.0}, {0, 0.5, 0}, {0, 1, 0}, 50);
  const FrameSettings g = DirectOnly(s, front, 160, 90);
  r.Render(g, &out);
  int face = 0;
  ForEachCovered(out, g, [&](int x, int y, vec3 p) {
    if (std::abs(p.z + 0.025f) > 1e-3f || p.y < 0.05f || p.y > 0.95f || std::abs(p.x) > 1.9f) return;
    ++face;
    EXPECT_EQ(out.Find("sun_visibility")->at(x, y), 1.0f) << "acne on the wall's face at " << p.x << "," << p.y;
  });
  EXPECT_GT(face, 1000);
}

// Cascades are snapped to their texels: moving the camera moves a fixed world point by a whole
// number of texels in every cascade, so shadow edges do not crawl.
TEST(FrameShadows, CascadesMoveByWholeTexels) {
  const Scene room = MakeBuiltinRoom();
  Bounds3 b;
  for (const Instance& in : room.instances)
    for (int c = 0; c < 8; ++c) {
      const Mesh& m = room.meshes[in.mesh];
      b.Extend(vec3(in.worldFromObject * glm::dvec4(c & 1 ? m.bounds.hi.x : m.bounds.lo.x, c & 2 ? m.bounds.hi.y : m.bounds.lo.y,
                                                    c & 4 ? m.bounds.hi.z : m.bounds.lo.z, 1.0)));
    }
  ShadowSettings ss;
  const vec3 toSun = room.sun->directionToSun;
  const SunCascades a = FitSunCascades(FrameContext::Make(room.cameras[0], 1280, 720), b, toSun, ss);
  Camera moved = room.cameras[0];
  moved.worldFromView = glm::translate(dmat4(1.0), dvec3(0.0123, -0.0071, 0.0311)) * moved.worldFromView;
  const SunCascades c = FitSunCascades(FrameContext::Make(moved, 1280, 720), b, toSun, ss);
  ASSERT_EQ(a.count, ss.cascades);
  ASSERT_EQ(c.count, ss.cascades);
  for (int k = 0; k < a.count; ++k) {
    EXPECT_EQ(a.radius[k], c.radius[k]) << k;
    for (const dvec3 p : {dvec3(0.3, 0.2, -1.0), dvec3(-2.0, 1.0, 2.5)}) {
      const glm::dvec4 pa = a.views[k].clipFromWorldD * glm::dvec4(p, 1.0), pc = c.views[k].clipFromWorldD * glm::dvec4(p, 1.0);
      const double dx = (pa.x - pc.x) * 0.5 * ss.resolution, dy = (pa.y - pc.y) * 0.5 * ss.resolution;
      EXPECT_NEAR(dx, std::round(dx), 1e-6) << "cascade " << k;
      EXPECT_NEAR(dy, std::round(dy), 1e-6) << "cascade " << k;
    }
  }
}

// Area lights (scene/lights.h): a one-sided emissive rectangle of half sizes (hx, hz) at height
// y facing down, material `material`.
void AddCeilingLight(Scene& s, vec3 centre, float hx, float hz, uint32_t material) {
  s.meshes.push_back(MakeGridMesh(1, material));  // z = 0, facing +z; turned to face -y
  s.instances.push_back(Instance{uint32_t(s.meshes.size() - 1),
                                 glm::translate(dmat4(1.0), dvec3(centre)) * glm::rotate(dmat4(1.0), kPi / 2, dvec3(1, 0, 0)) *
                                     glm::scale(dmat4(1.0), dvec3(hx, hz, 1)),
                                 "ceiling light"});
}
Material Emitter(vec3 radiance) {
  Material m = Matte(vec3(0.0f));
  m.name = "emitter";
  m.emissive = radiance;
  return m;
}

// E / L at p (unit normal n) of a one-sided rectangle facing -y at height y0 (half sizes hx, hz
// about (cx, cz)), numerically: an N x N midpoint rule in double, with both cosines clamped, and
// only the light's points `seen` accepts.
double RectIrradiance(dvec3 p, dvec3 n, dvec3 centre, double hx, double hz, const std::function<bool(dvec3)>& seen = {},
                      int N = 100) {
  double sum = 0;
  const double dA = (2 * hx / N) * (2 * hz / N);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      const dvec3 q(centre.x - hx + (i + 0.5) * 2 * hx / N, centre.y, centre.z - hz + (j + 0.5) * 2 * hz / N);
      const dvec3 d = q - p;
      const double r2 = glm::dot(d, d), r = std::sqrt(r2);
      const double cp = glm::dot(n, d) / r, cl = d.y / r;  // the light faces -y: its cosine towards p
      if (cp <= 0 || cl <= 0) continue;
      if (seen && !seen(q)) continue;
      sum += cp * cl / r2 * dA;
    }
  return sum;
}

// Lambert's polygon formula (lighting/shade.h AreaIrradiance) against numerical integration:
// the whole light above the receiver, a receiver whose horizon cuts the light, one facing away,
// the light's back side (dark unless two-sided), and points far off.
TEST(FrameAreaLights, IrradianceIsLambertsPolygonFormula) {
  AreaLight a;
  const vec3 A(-0.5f, 1, -0.3f), B(0.5f, 1, -0.3f), C(0.5f, 1, 0.3f), D(-0.5f, 1, 0.3f);  // cross(B - A, C - A) = -y
  a.triangles = {A, B, C, A, C, D};
  a.radiance = vec3(1.0f);
  a.centroid = vec3(0, 1, 0);
  a.normal = vec3(0, -1, 0);
  a.area = 0.6f;
  const ShadeAreaLight one = MakeShadeAreaLight(a);
  a.twoSided = true;
  const ShadeAreaLight two = MakeShadeAreaLight(a);
  const dvec3 centre(0, 1, 0);
  struct Case {
    dvec3 p, n;
  };
  const Case cases[] = {
      {{0, 0, 0}, {0, 1, 0}},                                  // below, facing it
      {{0.7, 0.2, -0.4}, glm::normalize(dvec3(-0.3, 1, 0.2))},  // off to a side, tilted
      {{0, 0.8, 0}, {1, 0, 0}},                                // horizon through the light's middle
      {{0.2, 0.95, 0.1}, glm::normalize(dvec3(-1, 0.3, 0.5))},  // near the light, horizon cutting it
      {{0, 0.5, 0}, {0, -1, 0}},                               // facing away: 0
      {{8, -3, 5}, glm::normalize(dvec3(-0.6, 1, -0.4))},       // far off: a small solid angle
      {{0.1, 1.4, 0.2}, {0, -1, 0}},                           // above it: its back side
  };
  for (const Case& c : cases) {
    const double want = RectIrradiance(c.p, c.n, centre, 0.5, 0.3, {}, 400);
    const float got = AreaIrradiance(one, vec3(c.p), vec3(c.n));
    // float sums of a few acos terms: 2e-5 of the light's largest E here (about 0.4) plus 1e-4
    // relative; the midpoint rule is good to about 1e-6.
    EXPECT_NEAR(got, want, 1e-4 * want + 1e-5) << c.p.x << "," << c.p.y << "," << c.p.z;
    // Two-sided: the back side shines the same as the front, mirrored through the light's plane.
    const dvec3 pm(c.p.x, 2.0 - c.p.y, c.p.z), nm(c.n.x, -c.n.y, c.n.z);
    const double wantBack = RectIrradiance(pm, nm, centre, 0.5, 0.3, {}, 400);
    EXPECT_NEAR(AreaIrradiance(two, vec3(c.p), vec3(c.n)), want + wantBack, 1e-4 * (want + wantBack) + 1e-5);
  }
  EXPECT_EQ(AreaIrradiance(one, vec3(0, 0.5f, 0), vec3(0, -1, 0)), 0.0f);
  EXPECT_EQ(AreaIrradiance(one, vec3(0.1f, 1.4f, 0.2f), vec3(0, -1, 0)), 0.0f);  // behind a one-sided light
  EXPECT_GT(AreaIrradiance(one, vec3(0.2f, 0.95f, 0.1f), vec3(-1, 0.3f, 0.5f) / std::sqrt(1.34f)), 0.0f);
}

// An emissive rectangle over an open floor, with its shadow maps on: the frame's local_direct is
// L E(p) of the polygon formula at every floor pixel, to 1 metre and out to grazing angles 10 m
// away (no acne, no false blocker from the penumbra's search).
TEST(FrameAreaLights, OpenFloorGetsTheRectanglesIrradiance) {
  Scene s = FloorScene();
  s.materials.push_back(Emitter(vec3(5.0f, 4.0f, 3.0f)));
  AddCeilingLight(s, vec3(0.3f, 1.5f, -0.2f), 0.4f, 0.25f, 1);
  const Camera cam = Camera::LookAt("cam", {0, 1.0, 4}, {0, 0, -3}, {0, 1, 0}, 75);
  const FrameSettings f = DirectOnly(s, cam, 160, 90);
  const Rendered rendered = RenderOnce(s, f);
  const FrameOutputs& out = rendered.out;
  const Plane<float>* e = out.Find("local_direct.R");
  ASSERT_TRUE(e);
  // Relative error, absolute below 1e-3 (the peak is about 2): within 14 m of the light the
  // polygon formula's float error (~1e-5 measured), beyond it the far field's point (7e-4 of the
  // value at 20 m); and the shadow maps' visibility 1 everywhere.
  double worst = 0, peak = 0;
  int n = 0;
  ForEachCovered(out, f, [&](int x, int y, vec3 p) {
    if (std::abs(p.y) > 1e-4f) return;
    const double want = 5.0 * RectIrradiance(dvec3(p), {0, 1, 0}, {0.3, 1.5, -0.2}, 0.4, 0.25);
    const double err = std::abs(double(e->at(x, y)) - want) / std::max(want, 1e-3);
    worst = std::max(worst, err);
    peak = std::max(peak, want);
    ++n;
  });
  EXPECT_GT(n, 6000);
  EXPECT_GT(peak, 0.5);
  EXPECT_LT(worst, 2e-4);
  EXPECT_EQ(Counter(out, "shade.area_lights"), 1.0);
  EXPECT_EQ(Counter(out, "shadow.local_maps"), 6.0);
  EXPECT_EQ(Counter(out, "shadow.local_maps_behind_lights"), 1.0);  // the +y face sees only the light's back
}

// The soft shadow of a straight edge: a thin slab at 1 m covers x < 0 between a 0.6 m square
// light at 2 m and the floor. The true visibility at a floor point is the part of the light's
// irradiance whose rays pass the slab's edge (midpoint rule); the frame's (local_direct over the
// unshadowed E) must be 0 in the umbra, 1 in the light, and follow the penumbra between.
TEST(FrameAreaLights, SoftShadowOfAnEdgeFollowsTheTrueVisibility) {
  Scene s = FloorScene();
  s.materials.push_back(Emitter(vec3(4.0f)));
  AddCeilingLight(s, vec3(0.0f, 2.0f, 0.0f), 0.3f, 0.3f, 1);
  AddBox(s, vec3(-3.0f, 0.99f, -3.0f), vec3(0.0f, 1.01f, 3.0f), 0, "slab");
  const Camera cam = Camera::LookAt("cam", {0, 0.6, 2.2}, {0, 0, 0}, {0, 1, 0}, 60);
  FrameSettings f = DirectOnly(s, cam, 192, 108);
  // Texels of 3 cm at the floor: the penumbra (0.6 m wide) spans ~20 of them, within the cap.
  f.shadow.localResolution = 128;
  const Rendered rendered = RenderOnce(s, f);
  const FrameOutputs& out = rendered.out;
  const Plane<float>* e = out.Find("local_direct.R");
  ASSERT_TRUE(e);
  int umbra = 0, lit = 0, pen = 0;
  double penErr = 0, penWorst = 0;
  ForEachCovered(out, f, [&](int x, int y, vec3 p) {
    if (std::abs(p.y) > 1e-4f || std::abs(p.z) > 1.0f || std::abs(p.x) > 1.0f) return;
    const dvec3 pd(p);
    auto passes = [&](dvec3 q) {
      for (const double h : {0.99, 1.01}) {
        const double t = h / q.y;  // the ray's parameter at height h (the floor is at 0)
        if (pd.x + (q.x - pd.x) * t < 0) return false;
      }
      return true;
    };
    const double full = RectIrradiance(pd, {0, 1, 0}, {0, 2, 0}, 0.3, 0.3);
    const double truth = RectIrradiance(pd, {0, 1, 0}, {0, 2, 0}, 0.3, 0.3, passes) / full;
    const double vis = double(e->at(x, y)) / (4.0 * full);
    if (truth == 0.0 && p.x < -0.45f) {
      ++umbra;
      EXPECT_EQ(e->at(x, y), 0.0f) << "light in the umbra at x " << p.x;
    } else if (truth == 1.0 && p.x > 0.45f) {
      ++lit;
      EXPECT_NEAR(vis, 1.0, 2e-4) << "shadow in the light at x " << p.x;
    } else {
      ++pen;
      penErr += std::abs(vis - truth);
      penWorst = std::max(penWorst, std::abs(vis - truth));
    }
  });
  EXPECT_GT(umbra, 500);
  EXPECT_GT(lit, 500);
  ASSERT_GT(pen, 1000);
  // Measured: mean 0.039, worst 0.10 (the filter's width is the equal-area disc's, 13 % wider
  // than the square's side). A hard shadow scores 0.25 and 0.5; the 4 x 4 grid unturned, in 4
  // steps, 0.088 and 0.25.
  EXPECT_LT(penErr / pen, 0.06) << pen << " penumbra pixels";
  EXPECT_LT(penWorst, 0.15);
}

// The bake says whether its LocalIrr holds the area lights' direct light; the frame draws them
// analytically only when it does not (no double counting, no missing light) and says so.
TEST(FrameAreaLights, TheVolumeDecidesWhoLightsThem) {
  Scene s = FloorScene();
  s.materials.push_back(Emitter(vec3(5.0f)));
  AddCeilingLight(s, vec3(0.0f, 1.5f, 0.0f), 0.4f, 0.4f, 1);
  const Camera cam = Camera::LookAt("cam", {0, 1.0, 3}, {0, 0, -1}, {0, 1, 0}, 60);
  FrameSettings f = DirectOnly(s, cam, 64, 36);
  BakeSettings bake;
  bake.directions = 8;
  bake.path.maxBounces = 1;
  for (const bool apart : {true, false}) {
    LightSetup lights = f.lights;
    lights.areaLights = apart;
    const fs::path dir = test::ScratchDir(apart ? "frame-area-apart" : "frame-area-in-volume");
    cli::BakeScene(s, lights, bake, {}, dir.string(), true);
    int cells = 0;
    for (const auto& file : fs::directory_iterator(dir)) {
      if (file.path().extension() != ".gloamgi") continue;  // the bake.manifest
      const CellBuffer cell = ReadCellFile(file.path().string());
      const CellView view(cell.data());
      EXPECT_EQ((view.flags() & kGiFlagAreaLightsApart) != 0, apart);
      ++cells;
    }
    EXPECT_GT(cells, 0);
    FrameSettings g = f;
    g.gi = true;
    g.giDirectory = dir.string();
    const Rendered rendered = RenderOnce(s, g);
    const FrameOutputs& out = rendered.out;
    EXPECT_EQ(Counter(out, "shade.area_lights"), apart ? 1.0 : 0.0);
    bool noted = false;
    for (const std::string& n : out.notes) noted = noted || n.find("area lights' direct light") != std::string::npos;
    EXPECT_EQ(noted, !apart);  // the frame asked for analytic area lights, the volume holds them
  }
}

// The room with a spot, a point and an area light added, and its GI volume baked quickly.
struct LitRoom {
  Scene scene;
  FrameSettings settings;
};
const LitRoom& Room() {
  static const LitRoom r = [] {
    LitRoom room;
    room.scene = MakeBuiltinRoom();
    PunctualLight spot;
    spot.type = PunctualType::Spot;
    spot.position = vec3(-1.5f, 2.6f, -2.0f);
    spot.direction = glm::normalize(vec3(0.3f, -1.0f, 0.2f));
    spot.intensity = vec3(8.0f, 6.0f, 4.0f);
    spot.innerConeAngle = 0.3f;
    spot.outerConeAngle = 0.7f;
    PunctualLight point;
    point.position = vec3(1.8f, 1.2f, 2.0f);
    point.intensity = vec3(2.0f, 3.0f, 4.0f);
    point.range = 6.0f;
    room.scene.lights = {spot, point};
    // And an area light on the ceiling (analytic, shadow-mapped; left out of the bake).
    room.scene.materials.push_back(Emitter(vec3(6.0f, 5.0f, 4.0f)));
    AddCeilingLight(room.scene, vec3(1.5f, 2.98f, 1.0f), 0.3f, 0.2f, uint32_t(room.scene.materials.size() - 1));
    FrameSettings& f = room.settings;
    f.camera = room.scene.cameras[0];
    f.width = 160;
    f.height = 90;
    f.lights = LightSetup::FromScene(room.scene);
    f.shadow.resolution = 256;
    f.shadow.localResolution = 128;
    f.components = true;
    const fs::path dir = test::ScratchDir("frame-room-gi");
    BakeSettings bake;
    bake.directions = 16;
    bake.path.maxBounces = 2;
    cli::BakeScene(room.scene, f.lights, bake, {}, dir.string(), true);
    f.giDirectory = dir.string();
    return room;
  }();
  return r;
}

std::string DiffPlanes(const FrameOutputs& a, const FrameOutputs& b) {
  if (a.planes.size() != b.planes.size()) return "different plane sets";
  for (size_t i = 0; i < a.planes.size(); ++i) {
    const Plane<float>& p = *a.planes[i].plane;
    const Plane<float>& q = *b.planes[i].plane;
    if (a.planes[i].name != b.planes[i].name) return "plane order differs";
    for (int y = 0; y < p.height(); ++y)
      if (std::memcmp(p.row(y), q.row(y), size_t(p.width()) * 4) != 0) return a.planes[i].name + " differs in row " + std::to_string(y);
  }
  if (a.display != b.display) return "display differs";
  return "";
}

// Light values at the loaders' limit (kMaxLightValue, scene/scene.h) stay finite through every
// pass and the display: a 3e38 emitter made NaN pixels, so the limit must leave float headroom.
TEST(FrameLimits, LightsAtTheLoadersLimitStayFinite) {
  Scene s = FloorScene();
  Material glow = Matte(vec3(1.0f));
  glow.emissive = vec3(float(kMaxLightValue));
  s.materials.push_back(glow);
  AddBox(s, vec3(-0.5f, 0.0f, -0.5f), vec3(0.5f, 1.0f, 0.5f), 1, "glow");   // an area light of 12 triangles
  AddBox(s, vec3(2.0f, 0.0f, -0.5f), vec3(3.0f, 0.01f, 0.5f), 0, "slab");  // a shadow caster beside it
  s.sun = SunAt(30, 40);
  s.sun->radiance = vec3(float(kMaxLightValue));
  s.sky = Sky{vec3(float(kMaxLightValue)), vec3(float(kMaxLightValue)), vec3(float(kMaxLightValue))};
  PunctualLight point;
  point.name = "point";
  point.position = vec3(1.5f, 0.001f, 0.0f);  // 1 mm above the floor
  point.intensity = vec3(float(kMaxLightValue));
  s.lights.push_back(point);
  ValidateScene(s, "limits");  // the limit itself is valid
  FrameSettings f = DirectOnly(s, Camera::LookAt("cam", {0, 3, 6}, {0.5, 0, 0}, {0, 1, 0}, 60), 96, 64);
  f.ao = true;
  const Rendered r = RenderOnce(s, f);
  ASSERT_FALSE(r.out.planes.empty());
  for (const auto& p : r.out.planes)
    for (int y = 0; y < p.plane->height(); ++y)
      for (int x = 0; x < p.plane->width(); ++x)
        ASSERT_TRUE(std::isfinite(p.plane->at(x, y))) << p.name << " at " << x << "," << y << ": " << p.plane->at(x, y);
  EXPECT_GT(r.out.Find("final.R")->at(48, 32), 0.0f);
}

// The screen-space diffuse's analytic case (technique.md §2.6, issue 14's hard case): a white
// wall lit by the sun meets a black floor at 90 degrees. The lit buffer is L = E_sun cos / pi on
// the wall and 0 on the floor; a floor pixel's occluders all lie on the wall, so there, without
// the filters, E_ss = pi L (1 - AO) where AO is not clamped (the same sides' occluders). E_ss appears on the floor near
// the wall (there, without falloff, the wall's form factor from the floor is 1/2 (1 - a /
// sqrt(a^2 + H^2)) at distance a, H the wall's height the screen shows: E = pi L F), and
// nowhere else: not on the wall (its occluder, the floor, is black), not far out on the floor
// with the falloff on, never on the sky.
TEST(FrameSsDiffuse, LitWallOverABlackFloorGivesPiLTimesTheOccludedPart) {
  Scene s;
  s.name = "wall-floor";
  s.materials.push_back(Matte(vec3(0.0f)));  // the floor
  s.materials.push_back(Matte(vec3(1.0f)));  // the wall
  s.meshes.push_back(MakeGridMesh(4, 0));
  s.instances.push_back(Instance{0, glm::rotate(dmat4(1.0), -kPi / 2, dvec3(1, 0, 0)) * glm::scale(dmat4(1.0), dvec3(20, 20, 1)), "floor"});
  s.meshes.push_back(MakeGridMesh(4, 1));  // facing +z, at z = -2, 0 <= y <= 20
  s.instances.push_back(Instance{1, glm::translate(dmat4(1.0), dvec3(0, 10, -2)) * glm::scale(dmat4(1.0), dvec3(20, 10, 1)), "wall"});
  s.sun = SunAt(40, 90);  // from +z, 40 degrees up: the wall's face is lit, nothing shadows it
  const Camera cam = Camera::LookAt("cam", {0, 1.2, 3}, {0, 0.4, -2}, {0, 1, 0}, 60);
  // At full resolution (the estimator itself), and at the frame's default half resolution,
  // whose 2x2 blocks and upsample blur the corner further (bounds measured at each).
  for (const bool half : {false, true})
  for (const bool falloff : {false, true})
  for (const bool filter : {false, true}) {
    FrameSettings f = DirectOnly(s, cam, 128, 96);
    f.ao = true;
    f.lsao.halfResolution = half;
    f.lsao.falloff = falloff;
    f.lsao.filter = filter;
    f.shadows = false;  // the wall's foot exactly as lit as the rest (no shadow-map bias there)
    const Rendered r = RenderOnce(s, f);
    const Plane<float>* ss = r.out.Find("ss_diffuse.R");
    ASSERT_NE(ss, nullptr);
    const Plane<float>& ao = *r.out.Find("ao");
    const Plane<float>& sunE = *r.out.Find("sun_direct.R");
    const FrameContext frame = FrameContext::Make(cam, f.width, f.height);
    float m[16];
    WorldFromClipFloat(frame, m);
    const GBuffer& gb = *r.out.gbuffer;
    // The wall's lit radiance (albedo 1): its irradiance / pi.
    const float L = sunE.at(64, 10) / float(kPi);
    ASSERT_GT(L, 1e-3f);
    // The wall height the top row shows.
    const vec3 top = PixelWorld(m, PixelNdcX(64, f.width), PixelNdcY(0, f.height), gb.depth.at(64, 0));
    ASSERT_NEAR(top.z, -2.0f, 1e-3f);
    const double H = top.y;
    int nearWall = 0, onWall = 0, farFloor = 0;
    double worstForm = 0, farMax = 0, nearMin = 1, ratioMin = 2, ratioSum = 0;
    int ratioCount = 0;
    int worstX = 0, worstY = 0;
    double worstE = 0, worstF = 0;
    for (int y = 0; y < f.height; ++y)
      for (int x = 8; x < f.width - 8; ++x) {
        ASSERT_TRUE(gb.coverage.at(x, y));
        const vec3 p = PixelWorld(m, PixelNdcX(x, f.width), PixelNdcY(y, f.height), gb.depth.at(x, y));
        const float e = ss->at(x, y), a = ao.at(x, y);
        if (p.z > -1.99f && p.y < 0.01f) {  // the floor: its occluders are the wall's pixels
          // Unfiltered: the same pixel's sides (16 pixels from the screen's sides, where lines end).
          if (!filter && a > 0.031f && a < 0.95f && x >= 16 && x < f.width - 16) {
            // Never more light than the occluded part can carry; less where a floor pixel's line
            // sample off its slice rises above its tangent (LSAO's own bias, AO counts it too) or
            // a near-field sample at the corner takes the floor's light.
            const double ratio = double(e) / (kPi * double(L) * (1.0 - double(a)));
            EXPECT_LT(ratio, 1.0 + 4e-3) << x << "," << y << (falloff ? " falloff" : "");  // RGBE: 2^-8
            ratioMin = std::min(ratioMin, ratio);
            ratioSum += ratio;
            ++ratioCount;
          }
          const double dist = -2.0 - double(p.z);
          if (!falloff && -dist > 0.2 && -dist < 0.6 && std::abs(p.x) < 1.0f) {
            const double form = 0.5 * (1.0 + dist / std::sqrt(dist * dist + H * H));  // dist < 0: a = -dist
            const double err = std::abs(double(e) / (kPi * L) - form) / form;
            if (err > worstForm) worstForm = err, worstX = x, worstY = y, worstE = double(e) / (kPi * L), worstF = form;
            ++nearWall;
          }
          if (falloff && -dist > 3.5) {
            farMax = std::max(farMax, double(e) / (kPi * L));
            ++farFloor;
          }
          if (falloff && -dist < 0.5) nearMin = std::min(nearMin, double(e) / (kPi * L));
        } else if (p.y > 0.3f) {  // the wall, away from the corner
          // Off-slice line samples: the wall shades itself a little (measured: 2e-3 unfiltered).
          EXPECT_LT(e, 5e-3f * float(kPi) * L) << x << "," << y;
          ++onWall;
        }
      }
    if (!falloff) {
      // Measured: 0.06 unfiltered (the screen's top row bounds H only roughly off the centre
      // column); 0.154 filtered, where the a trous filter's second pass averages the floor's
      // first rows with rows farther out only (the wall's pixels are another plane).
      EXPECT_GT(nearWall, 50);
      // Half resolution (measured): 0.31 filtered, at the floor's first rows.
      EXPECT_LT(worstForm, half ? 0.4 : filter ? 0.2 : 0.1) << "E_ss / (pi L) against the wall's form factor at " << worstX << ","
                                               << worstY << ": " << worstE << " for " << worstF;
    }
    if (!filter) {
      // Measured: at least 0.94 (mean 0.999) without the falloff, 0.49 (mean 0.987) with it.
      ASSERT_GT(ratioCount, 500);
      EXPECT_GT(ratioSum / ratioCount, 0.98);
      EXPECT_GT(ratioMin, falloff ? 0.4 : half ? 0.85 : 0.9);  // half: measured 0.89
      continue;
    }
    if (falloff) {
      // With the falloff (2 m), measured: at most 0.015 pi L beyond 3.5 m, at least 0.169 within 0.5 m.
      EXPECT_GT(farFloor, 50);
      EXPECT_LT(farMax, 0.03);
      EXPECT_GT(nearMin, half ? 0.08 : 0.12);  // half: measured 0.100
    }
    EXPECT_GT(onWall, 1000);
  }
}

// A bake killed by a signal (or SIGKILL) leaves its KEY.partial-PID folder; the next cache bake
// removes it, and leaves a running process's alone.
TEST(FrameCache, AbandonedPartialBakesAreRemoved) {
  const fs::path root = test::ScratchDir("cache-partials") / "gi";
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // its PID now names no process
  const fs::path dead = root / ("0123456789abcdef.partial-" + std::to_string(child));
  const fs::path live = root / ("0123456789abcdef.partial-" + std::to_string(::getppid()));
  const fs::path other = root / "0123456789abcdef";
  for (const fs::path& d : {dead, live, other}) {
    fs::create_directories(d);
    std::ofstream(d / "cell_0_0_0.gloamgi") << "x";
  }
  cli::RemoveAbandonedPartials(root.string());
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live / "cell_0_0_0.gloamgi"));
  EXPECT_TRUE(fs::exists(other / "cell_0_0_0.gloamgi"));
}

// Every plane and the display image: the same bits for 1, 2 and 3 threads, on every SIMD target,
// and for the scalar twins of every pass.
TEST(FrameDeterminism, SameBitsForThreadsTargetsAndScalarTwins) {
  const LitRoom& room = Room();
  FrameOutputs base;
  FrameRenderer r0(room.scene);
  tbb::task_arena(1).execute([&] { r0.Render(room.settings, &base); });
  ASSERT_NE(base.Find("final.R"), nullptr);
  ASSERT_NE(base.Find("gi.R"), nullptr);
  ASSERT_NE(base.Find("sun_visibility"), nullptr);
  double sumLocal = 0;
  for (int y = 0; y < 90; ++y)
    for (int x = 0; x < 160; ++x) sumLocal += base.Find("local_direct.G")->at(x, y);
  EXPECT_GT(sumLocal, 0.0);
  for (int threads : {2, 3}) {
    FrameRenderer r(room.scene);
    FrameOutputs out;
    tbb::task_arena(threads).execute([&] { r.Render(room.settings, &out); });
    EXPECT_EQ(DiffPlanes(out, base), "") << threads << " threads";
  }
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    FrameRenderer r(room.scene);
    FrameOutputs out;
    r.Render(room.settings, &out);
    EXPECT_EQ(DiffPlanes(out, base), "") << hwy::TargetName(target);
  }
  hwy::SetSupportedTargetsForTest(0);
  FrameSettings ref = room.settings;
  ref.reference = true;
  FrameRenderer rr(room.scene);
  FrameOutputs out;
  rr.Render(ref, &out);
  EXPECT_EQ(DiffPlanes(out, base), "") << "scalar twins";
}

// Depth alone: one plane, "depth", no G-buffer, and the same bits as the full frame's depth
// (SIMD and the scalar twin).
TEST(FrameDepthOnly, DepthAloneWithTheGBuffersBits) {
  const LitRoom& room = Room();
  FrameSettings f = room.settings;
  f.gi = false;
  const Rendered full = RenderOnce(room.scene, f);
  f.depthOnly = true;
  f.ao = false;
  for (const bool reference : {false, true}) {
    f.reference = reference;
    const Rendered d = RenderOnce(room.scene, f);
    EXPECT_EQ(d.out.gbuffer, nullptr);
    ASSERT_EQ(d.out.planes.size(), 1u);
    ASSERT_EQ(d.out.planes[0].name, "depth");
    const Plane<float>& depth = *d.out.planes[0].plane;
    int drawn = 0;
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        ASSERT_EQ(depth.at(x, y), full.out.gbuffer->depth.at(x, y)) << x << "," << y << (reference ? " (scalar)" : "");
        drawn += depth.at(x, y) > 0;
      }
    EXPECT_GT(drawn, f.width * f.height / 2);
  }
}

// The final image's terms add up to it (to rounding), the first frame is marked, the second reuses memory.
TEST(FrameOutputsTest, TermsAddUpAndTheFirstFrameIsMarked) {
  const LitRoom& room = Room();
  FrameRenderer r(room.scene);
  FrameOutputs out;
  r.Render(room.settings, &out);
  EXPECT_TRUE(out.firstFrame);
  r.Render(room.settings, &out);
  EXPECT_FALSE(out.firstFrame);
  const GBuffer& gb = *out.gbuffer;
  int checked = 0;
  for (int y = 0; y < gb.height; ++y)
    for (int x = 0; x < gb.width; ++x) {
      if (!gb.coverage.at(x, y)) continue;
      for (const char* c : {"R", "G", "B"}) {
        auto v = [&](const std::string& n) { return out.Find(n + "." + c)->at(x, y); };
        const float sum = ((v("direct") + v("indirect_diffuse")) + v("indirect_specular")) + v("emission");
        // The screen-space diffuse is added to both the final image and indirect_diffuse after
        // the shading pass's sum, so the two orders round apart by a few ulps.
        ASSERT_NEAR(sum, v("final"), 1e-6f * std::abs(v("final")) + 1e-12f) << x << "," << y;
      }
      ++checked;
    }
  EXPECT_GT(checked, 10000);
}

// The golden image: the built-in room as `gloam render --size 320x180` makes it (its GI volume
// baked as the render's cache bakes it), against tests/golden/room-final-320x180.png. Metric: per
// 8-bit channel, the mean absolute difference at most 0.5 codes and no pixel off by more than 24
// codes (another compiler's or libm's last bits may move a shadow edge or a bake sample; a
// change of the frame moves far more). GLOAM_UPDATE_GOLDEN=1 writes the image instead.
TEST(FrameGolden, BuiltinRoom) {
  const Scene scene = MakeBuiltinRoom();
  FrameSettings f;
  f.camera = scene.cameras[0];
  f.width = 320;
  f.height = 180;
  f.lights = LightSetup::FromScene(scene);
  const fs::path dir = test::ScratchDir("frame-golden-gi");
  cli::BakeScene(scene, f.lights, cli::CacheBakeSettings(), {}, dir.string(), true);
  f.giDirectory = dir.string();
  FrameRenderer r(scene);
  FrameOutputs out;
  r.Render(f, &out);
  const std::string golden = std::string(GLOAM_SOURCE_DIR) + "/tests/golden/room-final-320x180.png";
  if (std::getenv("GLOAM_UPDATE_GOLDEN")) {
    WritePng(golden, 320, 180, 3, out.display.data());
    GTEST_SKIP() << "wrote " << golden;
  }
  const Png8 want = ReadPng(golden);
  ASSERT_EQ(want.width, 320);
  ASSERT_EQ(want.height, 180);
  ASSERT_EQ(want.channels, 3);
  double sum = 0;
  int worst = 0;
  for (size_t i = 0; i < want.pixels.size(); ++i) {
    const int d = std::abs(int(want.pixels[i]) - int(out.display[i]));
    sum += d;
    worst = std::max(worst, d);
  }
  EXPECT_LE(sum / double(want.pixels.size()), 0.5);
  EXPECT_LE(worst, 24);
  // The image is lit: sunlight on the floor near white, the shadowed room well above black.
  double mean = 0;
  for (uint8_t v : out.display) mean += v;
  mean /= double(out.display.size());
  EXPECT_GT(mean, 60.0);
  EXPECT_LT(mean, 200.0);
}

}  // namespace
}  // namespace gloam
