// The path-traced references: furnace tests (closed emitting boxes with known radiance), open
// planes under the sun and the sky with analytic irradiance, the BSDF's sampling against its
// evaluation, and thread-count determinism.
//
// Statistical tolerances: a check over a whole image compares the mean over its pixels with the
// expected value within 4.5 standard errors of that mean (from the per-pixel standard errors the
// reference writes, pixels being independent), plus a stated deterministic slack.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>

#include "reference/bsdf.h"
#include "core/pixel.h"
#include "reference/pathtrace.h"
#include "scene/builtin.h"

namespace gloam {
namespace {
constexpr double kPi = 3.14159265358979323846;

struct ImageMean {
  double mean = 0, stderr = 0;
  int pixels = 0;
};
// Mean of channel c of a layer over the covered pixels, and its standard error.
ImageMean MeanOf(const PathReference& ref, const std::string& layer, int c) {
  const RgbLayer* l = ref.Find(layer);
  EXPECT_NE(l, nullptr) << layer;
  ImageMean m;
  if (!l) return m;
  double sum = 0, var = 0;
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x) {
      if (!ref.coverage.at(x, y)) continue;
      sum += l->value[c].at(x, y);
      var += double(l->stderr[c].at(x, y)) * l->stderr[c].at(x, y);
      ++m.pixels;
    }
  m.mean = sum / m.pixels;
  m.stderr = std::sqrt(var) / m.pixels;
  return m;
}

// The inside of a closed 2 m box whose walls all emit Le and reflect albedo a (Lambert), seen
// from its centre looking at the floor.
Scene FurnaceBox(float le, float albedo) {
  Scene s;
  Material m;
  m.baseColorFactor = vec4(albedo, albedo, albedo, 1.0f);
  m.metallic = 0;
  m.roughness = 0.5f;
  m.emissive = vec3(le);
  m.doubleSided = true;  // seen from inside
  s.materials.push_back(m);
  s.meshes.push_back(MakeBoxMesh(vec3(1.0f), 0));
  s.instances.push_back(Instance{0, dmat4(1.0), "box"});
  s.cameras.push_back(Camera::LookAt("floor", {0, 0, 0}, {0.2, -1, 0.1}, {0, 0, 1}, 70));
  return s;
}

// Uniform radiance Le a^k arrives after k bounces; with at most B surface vertices between the
// shading point and the light, E_direct = pi Le and E_indirect = pi Le (a - a^(B+1)) / (1 - a).
// Every wall is a light, so this checks the light sampling, the MIS weights against BSDF hits
// and Russian roulette (unbiased) together. 64 spp over 24 x 24 pixels.
TEST(PathReference, FurnaceIrradianceIsTheGeometricSeries) {
  const float le = 1.5f, a = 0.6f;
  const Scene s = FurnaceBox(le, a);
  const EmbreeScene es(s);
  PathDefinition def;
  def.lambert = true;
  def.maxBounces = 6;
  PathReference ref;
  RenderPathReference(es, FrameContext::Make(s.cameras[0], 24, 24), LightSetup::FromScene(s), def,
                      PathPass::Irradiance, 64, &ref);
  EXPECT_EQ(ref.layers.size(), 5u);  // local_direct, local_indirect, irradiance, frame_direct, frame_indirect
  const double direct = kPi * le, indirect = kPi * le * (a - std::pow(a, def.maxBounces + 1)) / (1 - a);
  for (int c = 0; c < 3; ++c) {
    const ImageMean d = MeanOf(ref, "local_direct", c), i = MeanOf(ref, "local_indirect", c);
    EXPECT_EQ(d.pixels, 24 * 24);
    EXPECT_NEAR(d.mean, direct, 4.5 * d.stderr + 1e-4 * direct);
    EXPECT_NEAR(i.mean, indirect, 4.5 * i.stderr + 1e-4 * indirect);
    EXPECT_LT(i.stderr, 0.01 * indirect);  // the test has power: 1 % of the value
  }
}

// The full frame in the furnace: L = Le (1 + a + ... + a^(B+1)) (the visible wall reflects too).
// The reflection reference there: incident radiance is uniform, so the lobe mean is
// Le (1 + ... + a^B) whatever the roughness.
TEST(PathReference, FurnaceFullFrameAndReflection) {
  const float le = 1.0f, a = 0.5f;
  Scene s = FurnaceBox(le, a);
  s.materials[0].roughness = 0.3f;
  const EmbreeScene es(s);
  PathDefinition def;
  def.lambert = true;
  def.maxBounces = 5;
  const FrameContext frame = FrameContext::Make(s.cameras[0], 20, 20);
  PathReference full, refl;
  RenderPathReference(es, frame, LightSetup::FromScene(s), def, PathPass::Full, 64, &full);
  RenderPathReference(es, frame, LightSetup::FromScene(s), def, PathPass::Reflection, 64, &refl);
  auto series = [&](int n) { return le * (1 - std::pow(a, n + 1)) / (1 - a); };
  const ImageMean f = MeanOf(full, "color", 1), r = MeanOf(refl, "reflection", 1);
  EXPECT_NEAR(f.mean, series(def.maxBounces + 1), 4.5 * f.stderr + 1e-4);
  EXPECT_NEAR(r.mean, series(def.maxBounces), 4.5 * r.stderr + 1e-4);
  EXPECT_LT(r.stderr, 0.01);
}

Scene OpenPlane() {
  Scene s = MakeSphereOnPlane();  // a 20 x 20 m plane at y = 0 facing +y
  s.instances.pop_back();
  s.cameras.clear();
  // Straight down on the middle 2 m of the plane: all points far from its edges.
  s.cameras.push_back(Camera::LookAt("down", {0, 3, 0}, {0, 0, 0}, {0, 0, -1}, 36));
  return s;
}

// The sun, a disc of half-angle alpha at angle theta from the normal, fully above the horizon,
// gives E = L pi sin^2(alpha) cos(theta) on an open plane; nothing bounces back.
TEST(PathReference, OpenPlaneUnderTheSunMatchesTheDiscFormula) {
  const Scene s = OpenPlane();
  const EmbreeScene es(s);
  LightSetup lights;
  Sun sun;
  const double theta = 50.0 * kPi / 180.0;
  sun.directionToSun = glm::normalize(vec3(float(std::sin(theta)), float(std::cos(theta)), 0.0f));
  sun.radiance = vec3(1.0e4f, 2.0e4f, 3.0e4f);
  sun.angularDiameterRadians = 0.05f;  // larger than the real sun: a visible sin^2 term
  lights.sun = sun;
  PathReference ref;
  RenderPathReference(es, FrameContext::Make(s.cameras[0], 16, 16), lights, PathDefinition{}, PathPass::Irradiance,
                      16, &ref);
  const double half = 0.5 * sun.angularDiameterRadians;
  for (int c = 0; c < 3; ++c) {
    const double expected = double(sun.radiance[c]) * kPi * std::sin(half) * std::sin(half) * std::cos(theta);
    const ImageMean d = MeanOf(ref, "sun_direct", c), i = MeanOf(ref, "sun_indirect", c);
    EXPECT_NEAR(d.mean, expected, 4.5 * d.stderr + 2e-4 * expected) << c;
    EXPECT_EQ(i.mean, 0.0);
  }
}

// A reflector light (bake-only point light) over an open plane: E = I cos(theta) / r^2 with no
// noise (a delta light, one shadow ray a sample), counted in local_indirect (what the GI bake's
// LocalIrr holds), never in local_direct; a box between hides it.
TEST(PathReference, ReflectorLightCountsInFullInLocalIndirect) {
  Scene s = OpenPlane();
  const EmbreeScene open(s);
  LightSetup lights;
  lights.reflectors.push_back(ReflectorLight{vec3(0.5f, 2.0f, 0.0f), vec3(4.0f, 8.0f, 12.0f)});
  for (const vec3 p : {vec3(0.0f), vec3(1.5f, 0.0f, -0.5f), vec3(-3.0f, 0.0f, 2.0f)}) {
    const IrradianceComponents c = EstimateIrradiance(open, lights, PathDefinition{}, p, vec3(0, 1, 0), vec3(0, 1, 0), 4, 7);
    const vec3 d = lights.reflectors[0].position - p;
    const float r2 = glm::dot(d, d), cosT = d.y / std::sqrt(r2);
    for (int ch = 0; ch < 3; ++ch) {
      const float want = lights.reflectors[0].intensity[ch] * cosT / r2;
      EXPECT_NEAR(c.localIndirect[ch], want, 1e-3f * want) << p.x;
      EXPECT_EQ(c.localDirect[ch], 0.0f);
    }
  }
  s.meshes.push_back(MakeBoxMesh(vec3(0.2f), 0));
  s.instances.push_back(Instance{uint32_t(s.meshes.size() - 1), glm::translate(dmat4(1.0), dvec3(0.25, 1.0, 0.0)), "blocker"});
  const EmbreeScene blocked(s);
  EXPECT_EQ(EstimateIrradiance(blocked, lights, PathDefinition{}, vec3(0.0f), vec3(0, 1, 0), vec3(0, 1, 0), 4, 7).localIndirect,
            vec3(0.0f));
  // The image layers: local_direct and local_indirect exist (a local light), local_direct is 0.
  PathReference ref;
  RenderPathReference(open, FrameContext::Make(s.cameras[0], 8, 8), lights, PathDefinition{}, PathPass::Irradiance, 2, &ref);
  for (int ch = 0; ch < 3; ++ch) {
    EXPECT_EQ(MeanOf(ref, "local_direct", ch).mean, 0.0);
    EXPECT_GT(MeanOf(ref, "local_indirect", ch).mean, 0.0);
    EXPECT_NEAR(MeanOf(ref, "irradiance", ch).mean, MeanOf(ref, "local_indirect", ch).mean, 1e-6);
  }
}

// Punctual lights are local light seen directly (local_direct): on an open plane (nothing to
// bounce from) E = I cos / r^2 x the range window x the spot's cone falloff, exactly (delta
// lights: one shadow ray, no noise); a box between light and point stops it.
TEST(PathReference, PunctualLightsAreLocalDirectLight) {
  Scene s = OpenPlane();
  const EmbreeScene open(s);
  LightSetup lights;
  PunctualLight point;
  point.position = vec3(0.5f, 2.0f, 0.0f);
  point.intensity = vec3(4.0f, 8.0f, 12.0f);
  point.range = 5.0f;
  PunctualLight spot;
  spot.type = PunctualType::Spot;
  spot.position = vec3(-1.0f, 3.0f, 0.0f);
  spot.direction = vec3(0, -1, 0);
  spot.intensity = vec3(30.0f);
  spot.innerConeAngle = 0.3f;
  spot.outerConeAngle = 0.7f;
  lights.punctual = {point, spot};
  for (const vec3 p : {vec3(0.0f), vec3(1.5f, 0.0f, -0.5f), vec3(-2.0f, 0.0f, 1.0f), vec3(-3.5f, 0.0f, 0.0f)}) {
    const IrradianceComponents c = EstimateIrradiance(open, lights, PathDefinition{}, p, vec3(0, 1, 0), vec3(0, 1, 0), 4, 7);
    vec3 want(0.0f);
    for (const PunctualLight& l : lights.punctual) {
      const vec3 d = l.position - p;
      const float r2 = glm::dot(d, d), r = std::sqrt(r2);
      const float q = r2 / (l.range * l.range);
      const float window = l.range > 0 ? std::clamp(1.0f - q * q, 0.0f, 1.0f) : 1.0f;
      float cone = 1.0f;
      if (l.type == PunctualType::Spot) {
        const float cd = glm::dot(-d / r, l.direction);
        const float t = std::clamp((cd - std::cos(0.7f)) / (std::cos(0.3f) - std::cos(0.7f)), 0.0f, 1.0f);
        cone = t * t;
      }
      want += l.intensity * (d.y / r / r2) * window * cone;
    }
    for (int ch = 0; ch < 3; ++ch) {
      EXPECT_NEAR(c.localDirect[ch], want[ch], 1e-3f * want[ch] + 1e-7f) << p.x;  // the origin offset
      EXPECT_EQ(c.localIndirect[ch], 0.0f);
    }
  }
  s.meshes.push_back(MakeBoxMesh(vec3(0.2f), 0));
  s.instances.push_back(Instance{uint32_t(s.meshes.size() - 1), glm::translate(dmat4(1.0), dvec3(0.25, 1.0, 0.0)), "blocker"});
  const EmbreeScene blocked(s);
  lights.punctual.resize(1);
  EXPECT_EQ(EstimateIrradiance(blocked, lights, PathDefinition{}, vec3(0.0f), vec3(0, 1, 0), vec3(0, 1, 0), 4, 7).localDirect,
            vec3(0.0f));
}

// The gradient sky over an open plane: E = pi horizon + (2 pi / 3) (zenith - horizon); the ground
// colour lies below the horizon and never counts.
TEST(PathReference, OpenPlaneUnderTheGradientSky) {
  const Scene s = OpenPlane();
  const EmbreeScene es(s);
  LightSetup lights;
  lights.sky = Sky{vec3(0.2f, 0.4f, 1.0f), vec3(1.0f, 0.8f, 0.5f), vec3(50.0f)};
  PathReference ref;
  RenderPathReference(es, FrameContext::Make(s.cameras[0], 16, 16), lights, PathDefinition{}, PathPass::Irradiance,
                      64, &ref);
  ASSERT_EQ(ref.layers.size(), 4u);  // sky, irradiance, frame_direct, frame_indirect
  for (int c = 0; c < 3; ++c) {
    const double z = lights.sky->zenith[c], h = lights.sky->horizon[c];
    const double expected = kPi * h + 2 * kPi / 3 * (z - h);
    const ImageMean m = MeanOf(ref, "sky", c);
    EXPECT_NEAR(m.mean, expected, 4.5 * m.stderr + 1e-5) << c;
    EXPECT_LT(m.stderr, 0.01 * expected);
  }
}

// A uniform sky seen in any lobe is the sky: the reflection mean is exact, sample by sample.
TEST(PathReference, ReflectionOfAUniformSkyIsTheSky) {
  Scene s = OpenPlane();
  s.materials[0].roughness = 0.4f;
  const EmbreeScene es(s);
  LightSetup lights;
  lights.sky = Sky{vec3(0.7f, 0.5f, 0.3f), vec3(0.7f, 0.5f, 0.3f), vec3(0.7f, 0.5f, 0.3f)};
  Camera cam = Camera::LookAt("oblique", {0, 1.5, 3}, {0, 0, 0}, {0, 1, 0}, 30);
  PathReference ref;
  RenderPathReference(es, FrameContext::Make(cam, 16, 16), lights, PathDefinition{}, PathPass::Reflection, 16, &ref);
  const RgbLayer* r = ref.Find("reflection");
  ASSERT_NE(r, nullptr);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      ASSERT_TRUE(ref.coverage.at(x, y));
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(r->value[c].at(x, y), lights.sky->zenith[c], 2e-6f);
    }
}

TEST(PathReference, SameBitsForAnyThreadCount) {
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 4);
  const Scene s = MakeBuiltinRoom();
  const EmbreeScene es(s);
  const FrameContext frame = FrameContext::Make(s.cameras[0], 40, 24);
  for (PathPass pass : {PathPass::Irradiance, PathPass::Reflection, PathPass::Full}) {
    PathReference one, three;
    tbb::task_arena(1).execute([&] { RenderPathReference(es, frame, LightSetup::FromScene(s), {}, pass, 4, &one); });
    tbb::task_arena(3).execute([&] { RenderPathReference(es, frame, LightSetup::FromScene(s), {}, pass, 4, &three); });
    ASSERT_EQ(one.layers.size(), three.layers.size());
    EXPECT_EQ(one.rays, three.rays);
    for (size_t k = 0; k < one.layers.size(); ++k)
      for (int c = 0; c < 3; ++c)
        for (int y = 0; y < frame.height; ++y)
          for (int x = 0; x < frame.width; ++x) {
            ASSERT_EQ(one.layers[k].value[c].at(x, y), three.layers[k].value[c].at(x, y)) << one.layers[k].name;
            ASSERT_EQ(one.layers[k].stderr[c].at(x, y), three.layers[k].stderr[c].at(x, y));
          }
  }
}

// A small emitter (scene/lights.h IsAreaLight) is the frame's direct light: with
// LightSetup::areaLights its irradiance on an open plane is frame_direct, L times the rectangle's
// E (a midpoint rule in double), and next to none of it is frame_indirect (the emitter is black); without,
// it all moves to frame_indirect.
TEST(PathReference, AreaLightIsTheFramesDirectLight) {
  Scene s = OpenPlane();
  Material emitter;
  emitter.baseColorFactor = vec4(0, 0, 0, 1);
  emitter.emissive = vec3(3.0f);
  s.materials.push_back(emitter);
  s.meshes.push_back(MakeGridMesh(1, uint32_t(s.materials.size() - 1)));  // z = 0 facing +z: turned to face -y
  s.instances.push_back(Instance{uint32_t(s.meshes.size() - 1),
                                 glm::translate(dmat4(1.0), dvec3(0.2, 1.5, 0)) * glm::rotate(dmat4(1.0), kPi / 2, dvec3(1, 0, 0)) *
                                     glm::scale(dmat4(1.0), dvec3(0.3, 0.3, 1)),
                                 "light"});
  ASSERT_TRUE(IsAreaLight(s, uint32_t(s.instances.size() - 1)));
  const EmbreeScene es(s);
  const FrameContext frame = FrameContext::Make(s.cameras[0], 16, 16);
  float worldFromClip[16];
  WorldFromClipFloat(frame, worldFromClip);
  // The analytic mean over the pixels: each pixel's ray meets the plane y = 0.
  double want = 0;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const vec3 a = PixelWorld(worldFromClip, PixelNdcX(x, 16), PixelNdcY(y, 16), 1.0f);
      const vec3 b = PixelWorld(worldFromClip, PixelNdcX(x, 16), PixelNdcY(y, 16), 0.5f);
      const dvec3 p = dvec3(a) + (dvec3(b) - dvec3(a)) * (double(a.y) / (double(a.y) - double(b.y)));
      const int N = 200;
      double e = 0;
      for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) {
          const dvec3 q(0.2 - 0.3 + (i + 0.5) * 0.6 / N, 1.5, -0.3 + (j + 0.5) * 0.6 / N);
          const dvec3 d = q - p;
          const double r2 = glm::dot(d, d);
          e += (d.y * d.y) / (r2 * r2) * (0.36 / (N * N));  // cos_p cos_l / r^2, both d.y / r
        }
      want += 3.0 * e / 256.0;
    }
  for (const bool areaLights : {true, false}) {
    LightSetup lights = LightSetup::FromScene(s);
    lights.areaLights = areaLights;
    PathReference ref;
    RenderPathReference(es, frame, lights, {}, PathPass::Irradiance, 64, &ref);
    const ImageMean direct = MeanOf(ref, "frame_direct", 1), indirect = MeanOf(ref, "frame_indirect", 1);
    ASSERT_EQ(direct.pixels, 256);
    const ImageMean lit = areaLights ? direct : indirect, dark = areaLights ? indirect : direct;
    EXPECT_NEAR(lit.mean, want, 4.5 * lit.stderr + 1e-4 * want) << areaLights;
    EXPECT_LT(lit.stderr, 0.01 * want);
    EXPECT_LT(dark.mean, 1e-5 * want) << areaLights;  // the emitter's 4 % specular reflection
  }
}

// The room's irradiance has every component of its lights (sun through the window and the
// skylight, sky), all non-negative, and the total is their sum.
TEST(PathReference, RoomIrradianceComponentsAddUp) {
  const Scene s = MakeBuiltinRoom();
  const EmbreeScene es(s);
  PathReference ref;
  RenderPathReference(es, FrameContext::Make(s.cameras[0], 32, 18), LightSetup::FromScene(s), {},
                      PathPass::Irradiance, 8, &ref);
  const char* parts[] = {"sun_direct", "sun_indirect", "sky"};
  ASSERT_EQ(ref.layers.size(), 6u);  // and irradiance, frame_direct, frame_indirect
  EXPECT_EQ(ref.Find("local_direct"), nullptr);  // the room has no emissive surface
  double sums[3] = {};
  for (int k = 0; k < 3; ++k) {
    for (int c = 0; c < 3; ++c) sums[k] += MeanOf(ref, parts[k], c).mean;
    EXPECT_GT(sums[k], 0.0) << parts[k];
  }
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x)
      for (int c = 0; c < 3; ++c) {
        float total = 0;
        for (const char* p : parts) {
          const float v = ref.Find(p)->value[c].at(x, y);
          EXPECT_GE(v, 0.0f);
          total += v;
        }
        EXPECT_NEAR(ref.Find("irradiance")->value[c].at(x, y), total, 1e-4f * (1 + total));
        // The lit frame's split: the sun seen directly, and the rest.
        EXPECT_EQ(ref.Find("frame_direct")->value[c].at(x, y), ref.Find("sun_direct")->value[c].at(x, y));
        EXPECT_NEAR(ref.Find("frame_indirect")->value[c].at(x, y),
                    ref.Find("sun_indirect")->value[c].at(x, y) + ref.Find("sky")->value[c].at(x, y), 1e-4f * (1 + total));
      }
}

// The BSDF's sampling and its evaluation describe the same function: the directional albedo
// Integral f cos, estimated by importance sampling (Sample, then Eval / pdf) and by uniform
// hemisphere sampling of Eval, agree; and the pdf integrates over the upper hemisphere to the
// fraction of samples that Sample does not lose. 4.5 combined standard errors.
TEST(ReferenceBsdf, SamplingMatchesEvaluation) {
  using refdetail::Bsdf;
  const int n = 200000;
  for (float roughness : {0.3f, 0.5f, 0.7f, 1.0f})  // smoother lobes escape uniform sampling
    for (float metallic : {0.0f, 1.0f})
      for (float cosO : {0.95f, 0.5f, 0.15f}) {
        const vec3 wo(std::sqrt(1 - cosO * cosO), 0, cosO);
        const Bsdf b = Bsdf::Make(vec3(0.9f, 0.6f, 0.3f), roughness, metallic, false, cosO);
        uint64_t state = 12345;
        auto rnd = [&] {
          state = state * 6364136223846793005ull + 1442695040888963407ull;
          return float(state >> 40) / 16777216.0f;
        };
        double is = 0, is2 = 0, un = 0, un2 = 0, pdfInt = 0, pdfInt2 = 0;
        int kept = 0;
        for (int i = 0; i < n; ++i) {
          vec3 wi;
          const float u0 = rnd(), u1 = rnd(), u2 = rnd();
          if (b.Sample(wo, u0, u1, u2, &wi)) {
            float pdf;
            const double v = b.Eval(wo, wi, &pdf).y / pdf;
            is += v, is2 += v * v;
            ++kept;
          }
          const float z = rnd(), phi = 2 * float(kPi) * rnd();
          const float r = std::sqrt(std::max(0.0f, 1 - z * z));
          float pdf;
          const double v = double(b.Eval(wo, vec3(r * std::cos(phi), r * std::sin(phi), z), &pdf).y) * 2 * kPi;
          const double p = double(pdf) * 2 * kPi;
          un += v, un2 += v * v, pdfInt += p, pdfInt2 += p * p;
        }
        auto se = [&](double s, double s2) { return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)) / n); };
        const double tol = 4.5 * std::hypot(se(is, is2), se(un, un2)) + 1e-4;
        EXPECT_NEAR(is / n, un / n, tol) << "roughness " << roughness << " metallic " << metallic << " cos " << cosO;
        EXPECT_NEAR(pdfInt / n, double(kept) / n, 4.5 * se(pdfInt, pdfInt2) + 4.5 * std::sqrt(0.25 / n))
            << "roughness " << roughness << " metallic " << metallic << " cos " << cosO;
        EXPECT_LE(is / n, 1.0 + tol);  // energy conserving
      }
}

// A near-mirror GGX lobe with F = 1 keeps almost all energy: G2 / G1 ~ 1 (single scattering
// loses < 1 % at roughness 0.05 and normal view).
TEST(ReferenceBsdf, SmoothLobeKeepsItsEnergy) {
  const refdetail::GgxLobe lobe(0.05f);
  const vec3 wo(0.3f, 0.0f, std::sqrt(1 - 0.09f));
  double sum = 0;
  const int n = 4096;
  for (int i = 0; i < n; ++i) {
    const vec3 h = refdetail::SampleGgxVisibleNormal(wo, lobe.alpha, (i + 0.5f) / n, float((i * 0.618034) - std::floor(i * 0.618034)));
    const vec3 wi = 2.0f * glm::dot(wo, h) * h - wo;
    float pdf;
    const float f = lobe.Eval(wo, wi, &pdf);
    if (pdf > 0) sum += f / pdf;
  }
  EXPECT_GT(sum / n, 0.99);
  EXPECT_LE(sum / n, 1.0 + 1e-5);
}

}  // namespace
}  // namespace gloam
