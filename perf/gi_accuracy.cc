// The GI volume's error, split as issue 5 asks, for a scene and its baked cells:
//
//   gloam_gi_accuracy SCENE DIR [--points N] [--spp N] [--lines N] [--no-emission] [--sky ...]
//
// - SH truncation: at N data points of the resident cells (every k-th valid one, deterministic)
//   and the 6 axis normals, the L1 irradiance E_SH(n) of the point's own relit payload against
//   the path-traced irradiance there (reference/pathtrace.h EstimateIrradiance, --spp samples),
//   per component (sun after >= 1 bounce, sky, local after >= 1 bounce with the reflector
//   lights in full): relMSE =
//   mean((t - r)^2 / (r^2 + 0.01)) over points, normals and channels (gloam compare's), and the
//   reference's own noise floor (its mean squared standard error over the same 0.01-regularised
//   denominator), so the truncation is the difference. Points whose centre lies inside
//   geometry (the bake's test: more than 30 % back faces among 64 first hits) are skipped: the
//   bake moved or filled them.
// - Seams: --lines random lines of 2 m inside the cells' geometry bounds, sampled every 1 mm
//   (irradiance with the normal +y, and the L00 radiance without normal); the largest jump of
//   a step relative to the mean along the line, for steps that stay inside one level and cell,
//   steps where the level changes, and steps that cross a cell border.
// The interpolation and leaking part at the G-buffer's pixels comes from 'gloam render --gi DIR
// --gi-components' against 'gloam reference --pass irradiance' (README).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "apps/args.h"
#include "apps/light_options.h"
#include "apps/options.h"
#include "core/hash.h"
#include "lighting/gi_atlas.h"
#include "lighting/gi_relight.h"
#include "reference/reference.h"
#include "reference/transport.h"
#include "scene/builtin.h"

namespace gloam {
namespace {

struct Accum {
  double err = 0, noise = 0;
  long n = 0;
  void Add(double t, double r, double stderr) {
    const double d = r * r + 0.01;
    err += (t - r) * (t - r) / d;
    noise += stderr * stderr / d;
    ++n;
  }
};

// The level and cell-local lattice point of every data index of a cell, from its nodes (the
// breadth-first layout of voxel_tree.h).
std::vector<std::pair<int, ivec3>> PointsOf(const CellView& cell) {
  std::vector<std::pair<int, ivec3>> out(cell.numData());
  const ivec3 dims = cell.topDims();
  const VoxelNode* nodes = cell.nodes();
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const uint32_t t = uint32_t(x + dims.x * (y + dims.y * z));
        const ivec3 v0(x, y + cell.topLayer0(), z);
        out[t] = {0, v0};
        const VoxelNode& n0 = nodes[t];
        for (int s = 0; s < 64; ++s) {
          if (!HasChild(n0, s)) continue;
          const uint32_t c1 = ChildIndex(n0, s);
          const ivec3 v1 = v0 * 4 + ivec3(s & 3, (s >> 2) & 3, s >> 4);
          out[c1] = {1, v1};
          const VoxelNode& n1 = nodes[c1];
          for (int s2 = 0; s2 < 64; ++s2)
            if (HasChild(n1, s2)) out[ChildIndex(n1, s2)] = {2, v1 * 4 + ivec3(s2 & 3, (s2 >> 2) & 3, s2 >> 4)};
        }
      }
  return out;
}

int Main(const std::vector<std::string>& args) {
  std::string sceneSpec, dir;
  int points = 400, spp = 1024, lines = 200;
  cli::LightOptions lightOptions;
  for (cli::ArgCursor c(args); c.Next();) {
    const std::string& a = c.Arg();
    if (a == "--points") points = cli::ParseIntIn(a, c.Value(), 1, 1000000);
    else if (a == "--spp") spp = cli::ParseIntIn(a, c.Value(), 1, 1000000);
    else if (a == "--lines") lines = cli::ParseIntIn(a, c.Value(), 0, 1000000);
    else if (lightOptions.Parse(c)) continue;
    else if (sceneSpec.empty()) sceneSpec = a;
    else if (dir.empty()) dir = a;
    else throw InputError(a, "unexpected argument");
  }
  if (dir.empty()) throw InputError("gloam_gi_accuracy", "usage: gloam_gi_accuracy SCENE DIR [options]");
  const Scene scene = MakeOrLoadScene(sceneSpec, 1280, 720);
  const LightSetup lights = lightOptions.Resolve(scene);
  GiAtlas atlas(dir);
  atlas.Update(vec3(0.0f), 1e6f);
  GiLighting lighting;
  if (lights.sun) {
    const double cosMax = std::cos(0.5 * double(lights.sun->angularDiameterRadians));
    lighting.sunIlluminance = lights.sun->radiance * float(2.0 * 3.14159265358979323846 * (1.0 - cosMax));
  }
  if (lights.sky) ProjectSkyToSh(lights.sky->zenith, lights.sky->horizon, lights.sky->ground, lighting.skySh);
  const EmbreeScene embree(scene);
  IncidentTracer::PrepareThread();
  const IncidentTracer probe(embree, lights, PathDefinition{});
  uint32_t components = 0;
  size_t total = 0;
  for (ivec3 k : atlas.ResidentKeys()) components |= atlas.CellAt(k)->components(), total += atlas.CellAt(k)->numData();
  std::printf("scene %s, %zu cells, %zu data points\n", scene.name.c_str(), atlas.residentCount(), total);

  // Lighting variants isolating each component (the relit payload is linear in the lights;
  // `none` leaves the local light alone).
  GiLighting sunOnly{}, skyOnly{}, none{};
  sunOnly.sunIlluminance = lighting.sunIlluminance;
  std::copy(lighting.skySh, lighting.skySh + 12, skyOnly.skySh);
  const bool hasSun = (components & kGiSunTransport) && lights.sun, hasSky = (components & kGiSkyTransport) && lights.sky,
             hasLocal = (components & kGiLocalIrr) && lights.emission;

  // --- SH truncation at data points.
  const char* kNames[3] = {"sun (>= 1 bounce)", "sky", "local (>= 1 b., reflectors all)"};
  const bool present[3] = {hasSun, hasSky, hasLocal};
  Accum acc[3];
  const size_t stride = std::max<size_t>(1, total / size_t(points));
  size_t index = 0, used = 0, skipped = 0;
  const vec3 normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<float> relit[3];
  LightSetup componentLights[3] = {lights, lights, lights};
  componentLights[0].sky.reset(), componentLights[0].emission = false;
  componentLights[1].sun.reset(), componentLights[1].emission = false;
  componentLights[2].sun.reset(), componentLights[2].sky.reset();
  PathDefinition def;
  for (ivec3 key : atlas.ResidentKeys()) {
    const CellView& cell = *atlas.CellAt(key);
    const std::vector<std::pair<int, ivec3>> where = PointsOf(cell);
    const GiLighting variants[3] = {sunOnly, skyOnly, none};
    for (int k = 0; k < 3; ++k) {
      relit[k].assign(size_t(12) * cell.planeStride() + 16, 0.0f);
      RelightCellScalar(cell, variants[k], relit[k].data());
    }
    for (uint32_t i = 0; i < cell.numData(); ++i, ++index) {
      if (index % stride) continue;
      const auto [level, v] = where[i];
      const vec3 x = cell.origin() + (vec3(v) + 0.5f) * kGiLevelSize[level];
      int back = 0;
      for (int r = 0; r < 64; ++r) {
        const uint64_t h = Mix64(uint64_t(index) * 64 + uint64_t(r));
        const float z = 1.0f - 2.0f * float(h >> 40) / 16777216.0f, phi = 6.2831853f * float((h >> 8) & 0xFFFF) / 65536.0f;
        const float rr = std::sqrt(std::max(0.0f, 1.0f - z * z));
        back += probe.FirstHitSide(x, vec3(rr * std::cos(phi), rr * std::sin(phi), z)) == 2;
      }
      if (back > 19) {
        ++skipped;
        continue;
      }
      ++used;
      for (const vec3& n : normals) {
        for (int k = 0; k < 3; ++k) {
          if (!present[k]) continue;
          float sh[12], rgb[3];
          for (int p = 0; p < 12; ++p) sh[p] = relit[k][size_t(p) * cell.planeStride() + i];
          EvalIrradiance(sh, n, rgb);
          const IrradianceComponents a = EstimateIrradiance(embree, componentLights[k], def, x, n, n, spp / 2, Mix64(index) * 2);
          const IrradianceComponents b = EstimateIrradiance(embree, componentLights[k], def, x, n, n, spp / 2, Mix64(index) * 2 + 1);
          const vec3 ra = k == 0 ? a.sunIndirect : k == 1 ? a.sky : a.localIndirect;
          const vec3 rb = k == 0 ? b.sunIndirect : k == 1 ? b.sky : b.localIndirect;
          for (int c = 0; c < 3; ++c) acc[k].Add(rgb[c], 0.5 * (double(ra[c]) + rb[c]), 0.5 * std::abs(double(ra[c]) - rb[c]));
        }
      }
    }
  }
  std::printf("SH truncation at %zu data points x 6 normals (%zu inside geometry skipped), %d spp:\n", used, skipped, spp);
  std::printf("  %-22s %12s %14s %12s\n", "component", "relMSE", "noise floor", "truncation");
  for (int k = 0; k < 3; ++k)
    if (present[k] && acc[k].n)
      std::printf("  %-22s %12.5f %14.5f %12.5f\n", kNames[k], acc[k].err / acc[k].n, acc[k].noise / acc[k].n,
                  std::max(0.0, (acc[k].err - acc[k].noise) / acc[k].n));

  // --- Seams along random lines, 1 mm steps.
  atlas.Relight(lighting);
  vec3 lo(1e30f), hi(-1e30f);
  for (const Instance& inst : scene.instances) {
    const Mesh& m = scene.meshes[inst.mesh];
    for (uint32_t i : m.indices) {
      const vec3 q(inst.worldFromObject * glm::dvec4(m.px[i], m.py[i], m.pz[i], 1.0));
      lo = glm::min(lo, q), hi = glm::max(hi, q);
    }
  }
  double worst[3] = {0, 0, 0}, worstSh[3] = {0, 0, 0};  // inside a level, level change, cell border
  long steps[3] = {0, 0, 0};
  const vec3 up(0, 1, 0);
  for (int l = 0; l < lines; ++l) {
    auto u = [&](int d) { return float(Mix64(uint64_t(l) * 16 + uint64_t(d)) >> 40) / 16777216.0f; };
    const vec3 a = lo + (hi - lo) * vec3(u(0), u(1), u(2));
    const float z = 1.0f - 2.0f * u(3), phi = 6.2831853f * u(4), r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const vec3 dir(r * std::cos(phi), r * std::sin(phi), z);
    std::vector<GiIrradiance> e(2001), f(2001);
    double mean = 0, meanSh = 0;
    for (int s = 0; s <= 2000; ++s) {
      const vec3 q = a + dir * (0.001f * float(s));
      e[size_t(s)] = SampleIrradiance(atlas, atlas, q, &up);
      f[size_t(s)] = SampleIrradiance(atlas, atlas, q, nullptr);
      mean += e[size_t(s)].rgb[1], meanSh += std::abs(f[size_t(s)].sh[1]);
    }
    mean /= 2001, meanSh /= 2001;
    if (!(mean > 1e-6) || !(meanSh > 1e-6)) continue;
    for (int s = 0; s < 2000; ++s) {
      const vec3 q0 = a + dir * (0.001f * float(s)), q1 = a + dir * (0.001f * float(s + 1));
      const int cls = CellKeyOf(q0) != CellKeyOf(q1) ? 2 : e[size_t(s)].level != e[size_t(s + 1)].level ? 1 : 0;
      ++steps[cls];
      worst[cls] = std::max(worst[cls], std::abs(double(e[size_t(s + 1)].rgb[1]) - e[size_t(s)].rgb[1]) / mean);
      worstSh[cls] = std::max(worstSh[cls], std::abs(double(f[size_t(s + 1)].sh[1]) - f[size_t(s)].sh[1]) / meanSh);
    }
  }
  std::printf("Seams: %d lines of 2 m in 1 mm steps; largest jump of a step / the line's mean (green):\n", lines);
  const char* kClass[3] = {"inside a level", "level change", "cell border"};
  std::printf("  %-16s %10s %18s %18s\n", "steps", "count", "E(+y) jump", "L00 jump (no n)");
  for (int c = 0; c < 3; ++c) std::printf("  %-16s %10ld %18.4f %18.4f\n", kClass[c], steps[c], worst[c], worstSh[c]);
  return 0;
}

}  // namespace
}  // namespace gloam

int main(int argc, char** argv) {
  try {
    return gloam::Main(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const gloam::InputError& e) {
    std::fprintf(stderr, "gloam_gi_accuracy: error: %s\n", e.what());
    return 2;
  }
}
