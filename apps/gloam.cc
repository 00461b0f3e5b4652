// gloam: the command-line front end. Subcommands: render, reference, compare (and, in later
// issues, bake). Only `reference` uses Embree; the rendering libraries never link it. Errors in input or options print one line naming the file or option and exit
// with status 2; no output file is written unless the frame rendered.
#include <tbb/global_control.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/compare.h"
#include "apps/options.h"
#include "apps/bake_cmd.h"
#include "apps/gi_render.h"
#include "apps/reference_cmd.h"
#include "core/error.h"
#include "core/timing.h"
#include "io/io.h"
#include "raster/raster.h"
#include "scene/builtin.h"
#include "screenspace/lsao.h"
#include "simd/simd.h"

namespace gloam {
namespace {

const char* kUsage =
    "gloam: a SIMD-first CPU renderer of Quantum Break's lighting pipeline.\n"
    "\n"
    "usage: gloam <command> [options]\n"
    "\n"
    "commands:\n"
    "  render     rasterize a scene into a G-buffer; write EXR layers and PNG previews\n"
    "  reference  ray-traced ground truth of a pass (Embree), as an EXR\n"
    "  compare    error metrics of one EXR layer against a reference (RMSE, MAE, relMSE, PSNR,\n"
    "             SSIM, max) and an error heat map\n"
    "  bake       the GI volume of a scene (Embree): one file per 128 m world cell\n"
    "  info       validate a GI cell file and print its header, counts and memory by level\n"
    "\n"
    "Run 'gloam render --help' for the options of a command.\n";

const char* kRenderUsage =
    "usage: gloam render [SCENE] [options]\n"
    "\n"
    "SCENE is a .gltf/.glb/.obj file (a cameras.json beside it adds cameras), or a built-in:\n"
    "  room (the default: a room with a window, a skylight, boxes, a sphere, a glossy floor),\n"
    "  sphere-on-plane, mesh:N, soup:N:A, quads:K, quadsb:K (performance.md test scenes).\n"
    "\n"
    "options:\n"
    "  --camera NAME|INDEX  camera of the scene (default: its first)\n"
    "  --size WxH           image size in pixels, 1..8192 each (default 1280x720)\n"
    "  --threads N          worker threads (default: all cores); the output does not depend on N\n"
    "  --isa ISA            best|avx3|avx2|sse4|scalar: SIMD target (default best); same output\n"
    "  --out FILE.exr       multi-layer EXR of every G-buffer plane (default out/gloam.exr)\n"
    "  --png FILE.png       albedo preview; FILE-depth.png and FILE-normal.png beside it\n"
    "                       (default out/gloam.png)\n"
    "  --no-output          write no image (for timing)\n"
    "  --stats FILE.json    per-pass times, settings and checksums as JSON\n"
    "  --frames N           render N times and report the last frame's times (default 1)\n"
    "  --depth-only         rasterize depth only (shadow-map mode)\n"
    "  --ao                 line-sweep ambient obscurance (Quantum Break's LSAO): the 'ao' EXR\n"
    "                       layer and FILE-ao.png; the options below imply --ao\n"
    "  --ao-directions N    sweep directions (default 36; a multiple of 18 when interleaved)\n"
    "  --ao-step N          pixels between line samples (default 10)\n"
    "  --ao-spacing N       pixels between lines (default 2)\n"
    "  --ao-near N          near-field sample distance in pixels, 0 = off (default 2)\n"
    "  --ao-radius R        falloff radius in metres, f = 1/(1+(d/R)^2) (default 2)\n"
    "  --ao-no-falloff, --ao-no-interleave, --ao-no-filter   turn that part off\n"
    "  --ao-stack N         entries of the sweep's ring stack: 4, 8, 16, 32 (default), 64\n"
    "  --ao-falloff-lerp    GTAO's falloff (lerp the horizon cosine) instead of weighting each\n"
    "                       occluder's occlusion by f(d), the reference's definition\n"
    "  --ao-horizon SxM     instead of LSAO, plain per-pixel horizon marching (GTAO-like, the\n"
    "                       baseline): S slices, M samples a side over 4 radii\n"
    "%s"
    "  --quiet              print nothing but errors\n"
    "\n"
    "EXR layers: depth (reversed-Z, 1 = near plane, 0 = nothing), normal.X/Y/Z (world space),\n"
    "albedo.R/G/B (linear), roughness, metalness, materialId, instanceId, primitiveId, coverage.\n";

std::string SiblingPng(const std::string& png, const std::string& suffix) {
  std::filesystem::path p(png);
  return (p.parent_path() / (p.stem().string() + suffix + p.extension().string())).string();
}

int Render(const std::vector<std::string>& args) {
  std::string sceneSpec, cameraName, outExr = "out/gloam.exr", outPng = "out/gloam.png", statsPath;
  int width = 1280, height = 720, threads = 0, frames = 1;
  Isa isa = Isa::Best;
  bool noOutput = false, quiet = false, ao = false;
  int horizonSlices = 0, horizonSteps = 0;
  RasterOptions ropts;
  LsaoSettings aoSettings;
  cli::GiRenderOptions giOptions;
  for (cli::ArgCursor cursor(args); cursor.Next();) {
    const std::string& a = cursor.Arg();
    auto value = [&] { return cursor.Value(); };
    if (a == "--help" || a == "-h") {
      std::printf(kRenderUsage, cli::kGiOptionsHelp);
      return 0;
    } else if (a == "--camera") cameraName = value();
    else if (a == "--size") cli::ParseSize(a, value(), &width, &height);
    else if (a == "--threads") threads = cli::ParseThreads(a, value());
    else if (a == "--isa") isa = cli::ParseIsaOption(a, value());
    else if (a == "--out") outExr = value();
    else if (a == "--png") outPng = value();
    else if (a == "--stats") statsPath = value();
    else if (a == "--frames") frames = cli::ParseThreads(a, value());
    else if (a == "--no-output") noOutput = true;
    else if (a == "--depth-only") ropts.depthOnly = true;
    else if (a == "--ao") ao = true;
    else if (a == "--ao-directions") ao = true, aoSettings.directions = cli::ParseIntIn(a, value(), 2, 180);
    else if (a == "--ao-step") ao = true, aoSettings.stepPixels = cli::ParseIntIn(a, value(), 1, 64);
    else if (a == "--ao-spacing") ao = true, aoSettings.lineSpacing = cli::ParseIntIn(a, value(), 1, 16);
    else if (a == "--ao-near") ao = true, aoSettings.nearFieldPixels = float(cli::ParseIntIn(a, value(), 0, 16));
    else if (a == "--ao-radius") {
      ao = true;
      aoSettings.radius = cli::ParseNumbers(a, value(), {1})[0];
      if (!(aoSettings.radius > 0 && aoSettings.radius <= 1e6)) throw InputError(a, "expected a radius in (0, 1e6] m");
    } else if (a == "--ao-no-falloff") ao = true, aoSettings.falloff = false;
    else if (a == "--ao-no-interleave") ao = true, aoSettings.interleave = false;
    else if (a == "--ao-no-filter") ao = true, aoSettings.filter = false;
    else if (a == "--ao-falloff-lerp") ao = true, aoSettings.falloffLerp = true;
    else if (a == "--ao-stack") ao = true, aoSettings.stackSize = cli::ParseIntIn(a, value(), 4, 64);
    else if (a == "--ao-horizon") {
      ao = true;
      const std::string v = value();
      const size_t xpos = v.find('x');
      if (xpos == std::string::npos) throw InputError(a, "expected SLICESxSAMPLES, e.g. 4x8, got '" + v + "'");
      horizonSlices = cli::ParseIntIn(a, v.substr(0, xpos), 1, 256);
      horizonSteps = cli::ParseIntIn(a, v.substr(xpos + 1), 1, 1024);
    }
    else if (a == "--quiet") quiet = true;
    else if (giOptions.Parse(cursor)) continue;
    else if (!a.empty() && a[0] == '-') throw InputError(a, "unknown option (see gloam render --help)");
    else if (sceneSpec.empty()) sceneSpec = a;
    else throw InputError(a, "only one scene may be given (already have '" + sceneSpec + "')");
  }
  if (ao && ropts.depthOnly) throw InputError("--ao", "needs normals: not with --depth-only");
  const bool gi = !giOptions.directory.empty();
  if (gi && ropts.depthOnly) throw InputError("--gi", "needs normals: not with --depth-only");
  {
    const cli::LightOptions& l = giOptions.lights;
    if (!gi && (l.sunRadiance || l.sunDiameterDeg || l.sky || l.noSun || l.noSky || giOptions.components))
      throw InputError("--gi", "is needed: the light options and --gi-components light the GI volume");
  }
  if (const std::string e = aoSettings.Validate(); ao && !e.empty()) throw InputError("--ao", e);
  if (!SelectIsa(isa))
    throw InputError("--isa", "this CPU or build cannot run the requested target; available: " + SupportedTargetNames());
  std::unique_ptr<tbb::global_control> threadLimit;
  if (threads > 0)
    threadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const int threadsUsed = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));

  PassTimes loadTimes;
  Scene scene;
  {
    ScopedPassTimer t(&loadTimes, "load scene");
    scene = MakeOrLoadScene(sceneSpec, width, height);
  }
  const Camera camera = cli::PickCamera(scene, "--camera", cameraName);
  const FrameContext frame = FrameContext::Make(camera, width, height);
  std::unique_ptr<cli::GiRenderer> giRenderer;
  if (gi) {
    ScopedPassTimer t(&loadTimes, "load GI cells");
    giRenderer = std::make_unique<cli::GiRenderer>(giOptions, scene, frame);
    if (!quiet)
      for (const std::string& n : giRenderer->notes()) std::fprintf(stderr, "note: %s\n", n.c_str());
  }
  cli::GiRenderResult giResult;
  Rasterizer rasterizer;
  GBuffer gbuffer;
  RasterStats stats;
  PassTimes times;
  Lsao lsao;
  Plane<float> aoPlane;
  LsaoStats aoStats;
  for (int f = 0; f < frames; ++f) {
    times = PassTimes();
    rasterizer.Render(scene, frame, ropts, gbuffer, &stats, &times);
    if (ao && horizonSlices > 0) {
      ScopedPassTimer t(&times, "ao horizon");
      RenderHorizonAo(gbuffer, frame, aoSettings, horizonSlices, horizonSteps, &aoPlane);
    } else if (ao) {
      lsao.Run(gbuffer, frame, aoSettings, &aoPlane, &aoStats);
      times.Add("lsao setup", aoStats.setupMs);
      times.Add("lsao sweep", aoStats.sweepMs);
      times.Add("lsao gather", aoStats.gatherMs);
      times.Add("lsao filter", aoStats.filterMs);
    }
    if (gi) {
      giRenderer->Render(gbuffer, frame, &giResult);
      times.Add("gi relight", giResult.relightMs);
      times.Add("gi", giResult.passMs);
    }
  }
  PassTimes writeTimes;
  if (!noOutput) {
    for (const std::string& p : {outExr, outPng}) {
      const auto dir = std::filesystem::path(p).parent_path();
      std::error_code ec;
      if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    }
    ScopedPassTimer t(&writeTimes, "write images");
    std::vector<ExrLayer> extra;
    if (ao) extra.push_back({"ao", &aoPlane, nullptr});
    const char* kRgb[3] = {".R", ".G", ".B"};
    if (gi) {
      for (int c = 0; c < 3; ++c) extra.push_back({std::string("gi") + kRgb[c], &giResult.total[c], nullptr});
      for (const auto& [name, planes] : giResult.parts)
        for (int c = 0; c < 3; ++c) extra.push_back({name + kRgb[c], &planes[c], nullptr});
    }
    WriteGBufferExr(outExr, gbuffer, extra);
    WriteAlbedoPng(outPng, gbuffer);
    if (ao) WriteUnitPlanePng(SiblingPng(outPng, "-ao"), aoPlane);
    if (gi) cli::WriteExposedPng(SiblingPng(outPng, "-gi"), giResult.total, gbuffer);
    WriteDepthPng(SiblingPng(outPng, "-depth"), gbuffer);
    WriteNormalPng(SiblingPng(outPng, "-normal"), gbuffer);
  }
  const GBufferChecksums sums = ComputeChecksums(gbuffer);
  if (!quiet) {
    std::printf("scene %s, camera '%s', %dx%d, %d threads, SIMD %s\n", scene.name.c_str(), camera.name.c_str(),
                width, height, threadsUsed, CurrentTargetName().c_str());
    std::printf("%llu instances drawn (%llu culled), %llu triangles in, %llu set up (%llu clipped), %llu fragments passed\n",
                (unsigned long long)stats.instancesDrawn, (unsigned long long)stats.instancesCulled,
                (unsigned long long)stats.trianglesIn, (unsigned long long)stats.trianglesSetUp,
                (unsigned long long)stats.trianglesClipped, (unsigned long long)stats.fragmentsPassed);
    std::printf("covered %.4f, sum normal.z %.3f\n\n", sums.covered, sums.sumNormalZ);
    std::printf("load: %.1f ms\n%s", loadTimes.Total(), times.Table().c_str());
    if (!noOutput)
      std::printf("write: %.1f ms -> %s, %s (+ -depth, -normal)\n", writeTimes.Total(), outExr.c_str(), outPng.c_str());
  }
  if (!statsPath.empty()) {
    nlohmann::json j;
    j["scene"] = scene.name;
    j["camera"] = camera.name;
    j["width"] = width;
    j["height"] = height;
    j["threads"] = threadsUsed;
    j["isa"] = CurrentTargetName();
    j["frames"] = frames;
    j["depth_only"] = ropts.depthOnly;
    if (ao)
      j["ao"] = {{"directions", aoSettings.directions}, {"step", aoSettings.stepPixels},
                 {"spacing", aoSettings.lineSpacing}, {"near", aoSettings.nearFieldPixels},
                 {"radius", aoSettings.radius}, {"falloff", aoSettings.falloff},
                 {"interleave", aoSettings.interleave}, {"filter", aoSettings.filter},
                 {"falloff_lerp", aoSettings.falloffLerp}, {"stack", aoSettings.stackSize},
                 {"method", horizonSlices > 0 ? "horizon" : "lsao"}, {"horizon_slices", horizonSlices},
                 {"horizon_steps", horizonSteps}, {"lines", aoStats.lines}, {"line_samples", aoStats.lineSamples}};
    if (gi)
      j["gi"] = {{"directory", giOptions.directory}, {"radius", giOptions.radius},
                 {"resident_cells", giResult.resident}, {"bytes", giResult.bytes},
                 {"components", giResult.components},
                 {"sun_illuminance", {giResult.lighting.sunIlluminance.x, giResult.lighting.sunIlluminance.y,
                                      giResult.lighting.sunIlluminance.z}},
                 {"sky_sh", std::vector<float>(giResult.lighting.skySh, giResult.lighting.skySh + 12)}};
    j["load_ms"] = loadTimes.Total();
    for (const PassTime& p : times.entries()) j["passes_ms"][p.pass] = p.milliseconds;
    j["frame_ms"] = times.Total();
    j["stats"] = {{"instances_drawn", stats.instancesDrawn}, {"instances_culled", stats.instancesCulled},
                  {"triangles_in", stats.trianglesIn}, {"triangles_set_up", stats.trianglesSetUp},
                  {"triangles_clipped", stats.trianglesClipped}, {"bin_entries", stats.binEntries},
                  {"fragments_passed", stats.fragmentsPassed}};
    j["checksums"] = {{"covered", sums.covered}, {"sum_normal_z", sums.sumNormalZ}, {"sum_depth", sums.sumDepth}};
    const std::string tmp = statsPath + ".tmp";
    {
      std::ofstream out(tmp);
      if (!out) throw InputError(statsPath, "cannot write the stats file");
      out << j.dump(2) << "\n";
      if (!out) throw InputError(statsPath, "cannot write the stats file");
    }
    std::filesystem::rename(tmp, statsPath);
  }
  return 0;
}

}  // namespace
}  // namespace gloam

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
      std::fputs(gloam::kUsage, args.empty() ? stderr : stdout);
      return args.empty() ? 2 : 0;
    }
    const std::string cmd = args[0];
    args.erase(args.begin());
    if (cmd == "render") return gloam::Render(args);
    if (cmd == "reference") return gloam::cli::RunReference(args);
    if (cmd == "compare") return gloam::RunCompare(args);
    if (cmd == "bake") return gloam::cli::RunBake(args);
    if (cmd == "info") return gloam::cli::RunInfo(args);
    std::fprintf(stderr, "gloam: error: unknown command '%s'\n\n%s", cmd.c_str(), gloam::kUsage);
    return 2;
  } catch (const gloam::InputError& e) {
    std::fprintf(stderr, "gloam: error: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "gloam: error: out of memory\n");
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gloam: error: %s\n", e.what());
    return 3;
  }
}
