#include "apps/reference_cmd.h"

#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "apps/light_options.h"
#include "apps/options.h"
#include "core/error.h"
#include "core/output_file.h"
#include "io/io.h"
#include "raster/raster.h"
#include "reference/pathtrace.h"
#include "reference/reference.h"
#include "scene/builtin.h"
#include "screenspace/lsao.h"

namespace gloam::cli {

namespace {
const char* kUsage =
    "usage: gloam reference [SCENE] --pass PASS --spp N [options] --out FILE.exr\n"
    "\n"
    "Ray-traced ground truth (Embree) of the camera view, for the same triangles, instances,\n"
    "materials, alpha cut-outs and camera that 'gloam render' rasterizes. Random numbers are\n"
    "hashed from (pixel, sample, pass): the output does not depend on --threads. Every layer has\n"
    "a '.stderr' twin: the standard error of each pixel's estimate.\n"
    "\n"
    "passes:\n"
    "  ao              ambient obscurance against the true geometry: the cosine-weighted mean of\n"
    "                  1 - f(d) hit, f(d) = 1 / (1 + (d / radius)^2)\n"
    "  ao-heightfield  the same AO against the depth buffer (of 'gloam render') seen as a height\n"
    "                  field: everything behind it is solid, as screen-space AO assumes\n"
    "  sun-visibility  the fraction of the sun's disc each surface point sees ('sun_visibility'),\n"
    "                  0 where its normal faces away: the shadow maps' ground truth\n"
    "  ao-screenspace  brute-force screen-space AO of the G-buffer (the LSAO pass's definition:\n"
    "                  every pixel of --slices slices, falloff lerp, normal clamp); --spp is\n"
    "                  ignored (not random)\n"
    "  irradiance      path-traced irradiance at the G-buffer's surface points, split as the GI\n"
    "                  volume stores it: sun_direct, sun_indirect, sky (direct + bounced),\n"
    "                  local_direct, local_indirect (emissive surfaces); only the components of\n"
    "                  the lights present; 'irradiance' is their sum; and the lit frame's\n"
    "                  split: frame_direct (sun, point, spot and area lights seen directly),\n"
    "                  frame_indirect (the rest: what the frame takes from the GI volume)\n"
    "  reflection      incident radiance averaged over the GGX lobe (F = 1, alpha = roughness^2)\n"
    "                  ('reflection'), and the reflected radiance with Fresnel ('specular')\n"
    "  full            the path-traced frame ('color'), the sky where nothing is hit\n"
    "\n"
    "options:\n"
    "  --spp N           samples per pixel, 1..1000000 (required)\n"
    "  --camera NAME|INDEX, --size WxH, --threads N   as for 'gloam render'\n"
    "  --radius R        AO falloff radius in metres (default 2)\n"
    "  --no-falloff      f = 1: plain obscurance\n"
    "  --slices N        ao-screenspace: slices (2 directions each), 2..256 (default 32)\n"
    "  lights (irradiance, reflection, full; default: the scene's sun, sky and emissive surfaces)\n"
    "%s"
    "  --max-bounces N   surface vertices between the shading point and a light, 0..1000\n"
    "                    (default 16); the only bias of the estimate\n"
    "  --lambert         every material a Lambertian of its base colour\n"
    "  --out FILE.exr    the layers above and coverage (default out/reference-PASS.exr)\n"
    "  --stats FILE.json settings, times (BVH build, trace), Mrays/s and the mean standard error\n"
    "  --quiet           no progress or summary\n";

void WriteReferenceOutput(const std::string& out, const std::vector<ExrLayer>& layers) {
  const auto dir = std::filesystem::path(out).parent_path();
  std::error_code ec;
  if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  WriteExr(out, layers);
}

void WriteStats(const std::string& path, const nlohmann::json& j) {
  WriteTextFile(path, j.dump() + "\n");
}
}  // namespace

int RunReference(const std::vector<std::string>& args) {
  std::string sceneSpec, cameraName, pass, out, statsPath;
  int width = 1280, height = 720, threads = 0;
  long long spp = 0;
  bool quiet = false, haveSpp = false;
  AoDefinition def;
  PathDefinition pathDef;
  LightOptions lightOptions;
  int slices = 32;
  for (ArgCursor cursor(args); cursor.Next();) {
    const std::string& a = cursor.Arg();
    auto value = [&] { return cursor.Value(); };
    if (a == "--help" || a == "-h") {
      std::printf(kUsage, kLightOptionsHelp);
      return 0;
    } else if (a == "--pass") pass = value();
    else if (a == "--spp") {
      const std::string v = value();
      char* end = nullptr;
      spp = std::strtoll(v.c_str(), &end, 10);
      if (v.empty() || *end || spp < 1 || spp > 1000000) throw InputError(a, "expected 1..1000000 samples, got '" + v + "'");
      haveSpp = true;
    } else if (a == "--camera") {
      cameraName = value();
      if (cameraName.empty()) throw InputError(a, "expected a camera name or index, got ''");
    } else if (a == "--size") ParseSize(a, value(), &width, &height);
    else if (a == "--threads") threads = ParseThreads(a, value());
    else if (a == "--out") out = value();
    else if (a == "--radius") {
      const std::string v = value();
      if (!ParseDecimal(v, &def.radius) || !(def.radius > 0) || def.radius > 1e6) throw InputError(a, "expected a radius in (0, 1e6] m, got '" + v + "'");
    } else if (a == "--no-falloff") def.falloff = false;
    else if (lightOptions.Parse(cursor)) continue;
    else if (a == "--lambert") pathDef.lambert = true;
    else if (a == "--max-bounces") {
      const std::string v = value();
      char* end = nullptr;
      const long long n = std::strtoll(v.c_str(), &end, 10);
      if (v.empty() || *end || n < 0 || n > 1000) throw InputError(a, "expected 0..1000 bounces, got '" + v + "'");
      pathDef.maxBounces = int(n);
    }
    else if (a == "--quiet") quiet = true;
    else if (a == "--slices") slices = ParseIntIn(a, value(), 2, 256);
    else if (a == "--stats") statsPath = value();
    else if (!a.empty() && a[0] == '-') throw InputError(a, "unknown option (see gloam reference --help)");
    else if (sceneSpec.empty()) sceneSpec = a;
    else throw InputError(a, "only one scene may be given");
  }
  const char* kPasses = "ao, ao-heightfield, ao-screenspace, sun-visibility, irradiance, reflection, full";
  if (pass.empty()) throw InputError("--pass", std::string("is required (") + kPasses + ")");
  const bool isAo = pass == "ao" || pass == "ao-heightfield" || pass == "ao-screenspace" || pass == "sun-visibility";
  if (!isAo && pass != "irradiance" && pass != "reflection" && pass != "full")
    throw InputError("--pass", "unknown pass '" + pass + "'; available: " + kPasses);
  if (!haveSpp) throw InputError("--spp", "is required");
  if (out.empty()) out = "out/reference-" + pass + ".exr";
  // core/output_file.h: checked now, written together at the end.
  OutputSet outputs;
  if (!sceneSpec.empty() && std::filesystem::exists(sceneSpec)) outputs.AddInput(sceneSpec);
  outputs.Plan(out, "--out");
  if (!statsPath.empty()) outputs.Plan(statsPath, "--stats");
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));

  const Scene scene = MakeOrLoadScene(sceneSpec, width, height);
  const Camera camera = PickCamera(scene, "--camera", cameraName);
  const FrameContext frame = FrameContext::Make(camera, width, height);
  ReferenceImage img;
  auto progress = [&](double f) {
    if (!quiet) std::fprintf(stderr, "\rreference %s: %5.1f %%", pass.c_str(), 100.0 * f);
  };
  const std::function<void(double)> report = quiet ? std::function<void(double)>() : progress;
  std::chrono::steady_clock::time_point t0, t1, t2;
  if (!isAo) {
    const LightSetup lights = lightOptions.Resolve(scene);
    std::string firstEmissive;
    const size_t emissive = LightOptions::CountEmissive(scene, &firstEmissive);
    if (!quiet && lights.sun && lights.emission && emissive)
      std::fprintf(stderr,
                   "note: the scene has a sun and %zu emissive instance(s) (e.g. material '%s'); if one stands for the "
                   "sun, leave it out with --no-emission or the sun with --no-sun, or its light counts twice\n",
                   emissive, firstEmissive.c_str());
    if (!lights.sun && !lights.sky && !(lights.emission && emissive) && lights.reflectors.empty())
      throw InputError(scene.name, "has no light for the '" + pass + "' pass: give --sun-direction and --sun-radiance, --sky or --reflector");
    const PathPass pp = pass == "irradiance" ? PathPass::Irradiance : pass == "reflection" ? PathPass::Reflection : PathPass::Full;
    t0 = std::chrono::steady_clock::now();
    const EmbreeScene embree(scene);
    t1 = std::chrono::steady_clock::now();
    PathReference ref;
    RenderPathReference(embree, frame, lights, pathDef, pp, int(spp), &ref, report);
    t2 = std::chrono::steady_clock::now();
    if (!quiet) std::fprintf(stderr, "\n");
    std::vector<ExrLayer> layers;
    std::vector<std::string> names;
    const char* kChannel[3] = {".R", ".G", ".B"};
    names.reserve(ref.layers.size() * 6);
    for (const RgbLayer& l : ref.layers)
      for (int c = 0; c < 3; ++c) {
        names.push_back(l.name + kChannel[c]);
        layers.push_back({names.back(), &l.value[c], nullptr});
        names.push_back(l.name + ".stderr" + kChannel[c]);
        layers.push_back({names.back(), &l.stderr[c], nullptr});
      }
    Plane<float> coverage(width, height);
    double sumErr = 0;
    uint64_t covered = 0;
    const RgbLayer& main = ref.Find("irradiance") ? *ref.Find("irradiance") : ref.layers.front();
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        coverage.at(x, y) = ref.coverage.at(x, y);
        if (ref.coverage.at(x, y)) {
          ++covered;
          for (int c = 0; c < 3; ++c) sumErr += main.stderr[c].at(x, y) / 3.0;
        }
      }
    layers.push_back({"coverage", &coverage, nullptr});
    outputs.Write(out, [&](const std::string& p) { WriteReferenceOutput(p, layers); });
    const double buildMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
    const double traceMs = std::chrono::duration<double, std::milli>(t2 - t1).count();
    const double meanStderr = covered ? sumErr / double(covered) : 0.0;
    if (!statsPath.empty()) {
      const int threadsUsed = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
      nlohmann::json layerNames = nlohmann::json::array();
      for (const RgbLayer& l : ref.layers) layerNames.push_back(l.name);
      nlohmann::json j = {{"pass", pass}, {"scene", scene.name}, {"camera", camera.name}, {"width", width},
                          {"height", height}, {"spp", spp}, {"threads", threadsUsed}, {"layers", layerNames},
                          {"max_bounces", pathDef.maxBounces}, {"lambert", pathDef.lambert},
                          {"sun", bool(lights.sun)}, {"sky", bool(lights.sky)}, {"emission", lights.emission},
                          {"build_ms", buildMs}, {"trace_ms", traceMs}, {"rays", double(ref.rays)},
                          {"mrays_per_s", double(ref.rays) / (traceMs * 1e3)}, {"mean_stderr", meanStderr},
                          {"mean_stderr_layer", main.name}};
      outputs.Write(statsPath, [&](const std::string& p) { WriteStats(p, j); });
    }
    outputs.Commit();
    if (!quiet) {
      std::printf("scene %s, camera '%s', %dx%d, %lld spp, lights:%s%s%s, max %d bounces\n", scene.name.c_str(),
                  camera.name.c_str(), width, height, spp, lights.sun ? " sun" : "", lights.sky ? " sky" : "",
                  lights.emission && emissive ? " emission" : "", pathDef.maxBounces);
      std::printf("BVH build %.1f ms, trace %.1f ms (%.2f Mrays/s), mean standard error of '%s' %.5f -> %s\n", buildMs,
                  traceMs, double(ref.rays) / (traceMs * 1e3), main.name.c_str(), meanStderr, out.c_str());
    }
    return 0;
  }
  if (pass == "ao") {
    t0 = std::chrono::steady_clock::now();
    const EmbreeScene embree(scene);
    t1 = std::chrono::steady_clock::now();
    RenderAoReference(embree, frame, def, int(spp), &img, report);
    t2 = std::chrono::steady_clock::now();
  } else if (pass == "sun-visibility") {
    const LightSetup lights = lightOptions.Resolve(scene);
    if (!lights.sun) throw InputError(scene.name, "has no sun: give --sun-direction and --sun-radiance");
    t0 = std::chrono::steady_clock::now();
    const EmbreeScene embree(scene);
    t1 = std::chrono::steady_clock::now();
    RenderSunVisibilityReference(embree, frame, *lights.sun, int(spp), &img, report);
    t2 = std::chrono::steady_clock::now();
  } else if (pass == "ao-screenspace") {
    GBuffer gbuffer;
    Rasterizer().Render(scene, frame, {}, gbuffer);
    LsaoSettings ls;
    ls.radius = def.radius;
    ls.falloff = def.falloff;
    t0 = t1 = std::chrono::steady_clock::now();
    RenderScreenSpaceAoReference(gbuffer, frame, ls, slices, &img.value);
    t2 = std::chrono::steady_clock::now();
    img.width = width, img.height = height, img.spp = 1;
    img.stderr.Allocate(width, height);
    img.stderr.Fill(0.0f);
    img.coverage.Allocate(width, height);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) img.coverage.at(x, y) = gbuffer.coverage.at(x, y);
  } else {
    // The depth buffer Gloam's screen-space passes see: the rasterizer's, for the same view.
    GBuffer gbuffer;
    Rasterizer().Render(scene, frame, {}, gbuffer);
    t0 = t1 = std::chrono::steady_clock::now();
    RenderAoHeightfieldReference(gbuffer, frame, def, int(spp), &img, report);
    t2 = std::chrono::steady_clock::now();
  }
  if (!quiet) std::fprintf(stderr, "\n");
  Plane<float> coverage(width, height);
  double sumErr = 0;
  uint64_t covered = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      coverage.at(x, y) = img.coverage.at(x, y);
      if (img.coverage.at(x, y)) ++covered, sumErr += img.stderr.at(x, y);
    }
  const std::string layerName = pass == "sun-visibility" ? "sun_visibility" : "ao";
  outputs.Write(out, [&](const std::string& p) {
    WriteReferenceOutput(p, {{layerName, &img.value, nullptr}, {layerName + ".stderr", &img.stderr, nullptr},
                             {"coverage", &coverage, nullptr}});
  });
  const double buildMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
  const double traceMs = std::chrono::duration<double, std::milli>(t2 - t1).count();
  const double rays = double(width) * height + double(covered) * double(spp);
  const double meanStderr = covered ? sumErr / double(covered) : 0.0;
  if (!statsPath.empty()) {
    const int threadsUsed = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    nlohmann::json j = {{"pass", pass}, {"scene", scene.name}, {"camera", camera.name}, {"width", width},
                        {"height", height}, {"spp", spp}, {"threads", threadsUsed}, {"falloff", def.falloff},
                        {"radius", def.radius}, {"build_ms", buildMs}, {"trace_ms", traceMs}, {"rays", rays},
                        {"mrays_per_s", rays / (traceMs * 1e3)}, {"mean_stderr", meanStderr}};
    outputs.Write(statsPath, [&](const std::string& p) { WriteStats(p, j); });
  }
  outputs.Commit();
  if (!quiet) {
    std::printf("scene %s, camera '%s', %dx%d, %lld spp, falloff %s\n", scene.name.c_str(), camera.name.c_str(), width,
                height, spp, def.falloff ? ("radius " + std::to_string(def.radius) + " m").c_str() : "off");
    std::printf("BVH build %.1f ms, trace %.1f ms (%.2f Mrays/s), mean standard error %.5f -> %s\n", buildMs, traceMs,
                rays / (traceMs * 1e3), meanStderr, out.c_str());
  }
  return 0;
}

}  // namespace gloam::cli
