#include "apps/reference_cmd.h"

#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/options.h"
#include "core/error.h"
#include "io/io.h"
#include "raster/raster.h"
#include "reference/reference.h"
#include "scene/builtin.h"

namespace gloam::cli {

namespace {
const char* kUsage =
    "usage: gloam reference [SCENE] --pass PASS --spp N [options] --out FILE.exr\n"
    "\n"
    "Ray-traced ground truth (Embree) of the camera view, for the same triangles, instances and\n"
    "camera that 'gloam render' rasterizes. Random numbers are hashed from (pixel, sample, pass):\n"
    "the output does not depend on --threads.\n"
    "\n"
    "passes:\n"
    "  ao              ambient obscurance against the true geometry: the cosine-weighted mean of\n"
    "                  1 - f(d) hit, f(d) = 1 / (1 + (d / radius)^2)\n"
    "  ao-heightfield  the same AO against the depth buffer (of 'gloam render') seen as a height\n"
    "                  field: everything behind it is solid, as screen-space AO assumes\n"
    "  (irradiance, reflection and full come with the next steps of issue 3)\n"
    "\n"
    "options:\n"
    "  --spp N           samples per pixel, 1..1000000 (required)\n"
    "  --camera NAME|INDEX, --size WxH, --threads N   as for 'gloam render'\n"
    "  --radius R        AO falloff radius in metres (default 2)\n"
    "  --no-falloff      f = 1: plain obscurance\n"
    "  --out FILE.exr    layers: ao, ao.stderr (standard error of each pixel), coverage\n"
    "                    (default out/reference-ao.exr)\n"
    "  --stats FILE.json settings, times (BVH build, trace), Mrays/s and the mean standard error\n"
    "  --quiet           no progress or summary\n";
}  // namespace

int RunReference(const std::vector<std::string>& args) {
  std::string sceneSpec, cameraName, pass, out = "out/reference-ao.exr", statsPath;
  int width = 1280, height = 720, threads = 0;
  long long spp = 0;
  bool quiet = false, haveSpp = false;
  AoDefinition def;
  for (ArgCursor cursor(args); cursor.Next();) {
    const std::string& a = cursor.Arg();
    auto value = [&] { return cursor.Value(); };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--pass") pass = value();
    else if (a == "--spp") {
      const std::string v = value();
      char* end = nullptr;
      spp = std::strtoll(v.c_str(), &end, 10);
      if (v.empty() || *end || spp < 1 || spp > 1000000) throw InputError(a, "expected 1..1000000 samples, got '" + v + "'");
      haveSpp = true;
    } else if (a == "--camera") cameraName = value();
    else if (a == "--size") ParseSize(a, value(), &width, &height);
    else if (a == "--threads") threads = ParseThreads(a, value());
    else if (a == "--out") out = value();
    else if (a == "--radius") {
      const std::string v = value();
      char* end = nullptr;
      def.radius = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(def.radius > 0) || def.radius > 1e6) throw InputError(a, "expected a radius in (0, 1e6] m, got '" + v + "'");
    } else if (a == "--no-falloff") def.falloff = false;
    else if (a == "--quiet") quiet = true;
    else if (a == "--stats") statsPath = value();
    else if (!a.empty() && a[0] == '-') throw InputError(a, "unknown option (see gloam reference --help)");
    else if (sceneSpec.empty()) sceneSpec = a;
    else throw InputError(a, "only one scene may be given");
  }
  if (pass.empty()) throw InputError("--pass", "is required (ao)");
  if (pass == "irradiance" || pass == "reflection" || pass == "full")
    throw InputError("--pass", "'" + pass + "' is not implemented yet; available: ao, ao-heightfield");
  if (pass != "ao" && pass != "ao-heightfield")
    throw InputError("--pass", "unknown pass '" + pass + "'; available: ao, ao-heightfield");
  if (!haveSpp) throw InputError("--spp", "is required");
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
  if (pass == "ao") {
    t0 = std::chrono::steady_clock::now();
    const EmbreeScene embree(scene);
    t1 = std::chrono::steady_clock::now();
    RenderAoReference(embree, frame, def, int(spp), &img, report);
    t2 = std::chrono::steady_clock::now();
  } else {
    // The depth buffer Gloam's screen-space passes see: the rasterizer's, for the same view.
    GBuffer gbuffer;
    Rasterizer().Render(scene, frame, {}, gbuffer);
    t0 = t1 = std::chrono::steady_clock::now();
    RenderAoHeightfieldReference(gbuffer, frame, def, int(spp), &img, report);
    t2 = std::chrono::steady_clock::now();
  }
  if (!quiet) std::fprintf(stderr, "\n");
  const auto dir = std::filesystem::path(out).parent_path();
  std::error_code ec;
  if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  Plane<float> coverage(width, height);
  double sumErr = 0;
  uint64_t covered = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      coverage.at(x, y) = img.coverage.at(x, y);
      if (img.coverage.at(x, y)) ++covered, sumErr += img.stderr.at(x, y);
    }
  WriteExr(out, {{"ao", &img.value, nullptr}, {"ao.stderr", &img.stderr, nullptr}, {"coverage", &coverage, nullptr}});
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
    const std::string text = j.dump() + "\n";
    const std::string tmp = statsPath + ".tmp";
    FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f || std::fputs(text.c_str(), f) < 0 || std::fclose(f) != 0) throw InputError(statsPath, "cannot write the stats file");
    std::filesystem::rename(tmp, statsPath);
  }
  if (!quiet) {
    std::printf("scene %s, camera '%s', %dx%d, %lld spp, falloff %s\n", scene.name.c_str(), camera.name.c_str(), width,
                height, spp, def.falloff ? ("radius " + std::to_string(def.radius) + " m").c_str() : "off");
    std::printf("BVH build %.1f ms, trace %.1f ms (%.2f Mrays/s), mean standard error %.5f -> %s\n", buildMs, traceMs,
                rays / (traceMs * 1e3), meanStderr, out.c_str());
  }
  return 0;
}

}  // namespace gloam::cli
