// `gloam render`: options into FrameSettings, frames through FrameRenderer (frame/frame.h), and
// the files: the EXR of the G-buffer and every plane the frame made, the tone-mapped PNG and the
// previews, the stats JSON and the trace. No pass runs here.
#include "apps/render_cmd.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/bake_cache.h"
#include "apps/bake_cmd.h"
#include "apps/light_options.h"
#include "apps/options.h"
#include "core/error.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "core/hash.h"
#include "core/trace.h"
#include "frame/frame.h"
#include "io/io.h"
#include "lighting/tonemap.h"
#include "scene/builtin.h"
#include "simd/simd.h"

namespace gloam::cli {
namespace {

const char* kRenderUsage =
    "usage: gloam render [SCENE] [options]\n"
    "\n"
    "Renders the lit frame: the G-buffer, the sun's cascaded shadow maps and the local lights'\n"
    "(point, spot, area), line-sweep AO, the GI volume's light, direct light and the compose,\n"
    "tone mapped.\n"
    "SCENE is a .gltf/.glb/.obj file (a cameras.json beside it adds cameras and a sun), or a\n"
    "built-in: room (the default), sphere-on-plane, mesh:N, soup:N:A, quads:K, quadsb:K.\n"
    "\n"
    "options:\n"
    "  --camera NAME|INDEX  camera of the scene (default: its first)\n"
    "  --size WxH           image size in pixels, 1..8192 each (default 1280x720)\n"
    "  --threads N          worker threads (default: all cores); the output does not depend on N\n"
    "  --isa ISA            best|avx3|avx2|sse4|scalar: SIMD target (default best); same output\n"
    "  --out FILE.exr       the G-buffer and every plane of the frame as EXR layers (default\n"
    "                       out/gloam.exr): final.R/G/B (linear HDR), ao, gi, sun_visibility, ...\n"
    "  --png FILE.png       the tone-mapped image (default out/gloam.png); FILE-albedo.png,\n"
    "                       FILE-depth.png, FILE-normal.png, FILE-ao.png, FILE-gi.png beside it\n"
    "  --no-output          write no image (for timing)\n"
    "  --stats FILE.json    settings, each pass's time (first frame and steady state), counters\n"
    "  --trace FILE.json    a Chrome trace of every pass and parallel task on each thread (open\n"
    "                       it in Perfetto or chrome://tracing)\n"
    "  --frames N           render N frames (default 2: the first allocates, the last is the\n"
    "                       steady state; both are reported)\n"
    "  --view VIEW          what the PNG shows: final (default), direct, indirect-diffuse,\n"
    "                       ss-diffuse, indirect-specular, emission, gi, ao, shadow, albedo, normal\n"
    "  --components         also the terms as EXR layers: direct, sun_direct, local_direct,\n"
    "                       indirect_diffuse, indirect_specular, emission\n"
    "  --exposure EV        scale by 2^EV before tone mapping, -40..40 (default: automatic, the\n"
    "                       median luminance of the covered pixels to 0.18)\n"
    "  --no-ao, --no-gi, --no-direct, --no-shadows, --no-specular   leave that part out\n"
    "  --no-ss-diffuse      no screen-space diffuse (light from LSAO's occluders; on by\n"
    "                       default, the EXR layer ss_diffuse)\n"
    "  --ss-reference N     the screen-space diffuse by brute force over N slices, every pixel\n"
    "                       (its ground truth; slow)\n"
    "  --ss-clamp K         the firefly clamp: each occluder's light at most K times the lit\n"
    "                       buffer's median (default 8; 0: off)\n"
    "  --ss-facing          weigh each occluder's light by how it faces the receiver (measured:\n"
    "                       better on the room, worse on the Cornell box; off by default)\n"
    "  --depth-only         rasterize depth only (shadow-map mode); nothing else runs\n"
    "shadows:\n"
    "  --cascades N         sun cascades, 1..8 (default 4)\n"
    "  --shadow-size N      texels a side of each cascade, a multiple of 16, 64..8192 (1024)\n"
    "  --shadow-distance M  metres of view depth the cascades cover at most (200)\n"
    "  --pcf N              bilinear taps a side of the shadow filter, 1..3: (N+1)^2 texels (1)\n"
    "  --no-penumbra        a fixed filter, not widened by the sun's angular size\n"
    "  --local-shadows N    point, spot and area lights with shadow maps, brightest first, 0..16 (4)\n"
    "  --local-shadow-size N  texels a side of their maps, 64..4096 (512)\n"
    "AO (line-sweep ambient obscurance, Quantum Break's LSAO; on by default):\n"
    "  --ao-directions N    sweep directions (default 36; a multiple of 18 when interleaved)\n"
    "  --ao-step N          pixels between line samples (default 10)\n"
    "  --ao-spacing N       pixels between lines (default 2)\n"
    "  --ao-near N          near-field sample distance in pixels, 0 = off (default 2)\n"
    "  --ao-radius R        falloff radius in metres, f = 1/(1+(d/R)^2) (default 2)\n"
    "  --ao-no-falloff, --ao-no-interleave, --ao-no-filter   turn that part off\n"
    "  --ao-stack N         entries of the sweep's ring stack: 4, 8, 16, 32 (default), 64\n"
    "  --ao-full            run LSAO and the screen-space diffuse at the frame's resolution (by\n"
    "                       default at half its width and height, even sizes, upsampled with\n"
    "                       depth- and normal-aware weights)\n"
    "  --ao-falloff-lerp    GTAO's falloff (lerp the horizon cosine) instead of weighting each\n"
    "                       occluder's occlusion by f(d)\n"
    "  --ao-horizon SxM     instead of LSAO, plain per-pixel horizon marching: S slices, M\n"
    "                       samples a side\n"
    "GI (the baked volume; by default baked once into a cache folder keyed by the scene and the\n"
    "bake settings, and reused: $GLOAM_CACHE, else ~/.cache/gloam):\n"
    "  --gi DIR             the cells baked into DIR by 'gloam bake' instead of the cache\n"
    "  --gi-radius R        metres around the camera whose cells are loaded (default 384)\n"
    "  --gi-time T          the time along the sun keyframes baked with --sun-keyframes\n"
    "  --gi-components      also the layers sun_indirect, sky and local_indirect (the names of\n"
    "                       'gloam reference --pass irradiance')\n"
    "lights (default: the scene's own; the GI volume is relit, not re-baked, for other colours):\n"
    "%s"
    "  --quiet              print nothing but errors\n"
    "\n"
    "EXR layers: depth (reversed-Z, 1 = near plane, 0 = nothing), normal.X/Y/Z (world space),\n"
    "albedo.R/G/B (linear), roughness, metalness, materialId, instanceId, primitiveId, coverage,\n"
    "then the frame's planes.\n";

std::string SiblingPng(const std::string& png, const std::string& suffix) {
  std::filesystem::path p(png);
  return (p.parent_path() / (p.stem().string() + suffix + p.extension().string())).string();
}

void WriteJsonFile(const std::string& path, const nlohmann::json& j) { WriteTextFile(path, j.dump(2) + "\n"); }

// Two columns when there are two frames: the first (allocating) and the steady state.
std::string TimesTable(const PassTimes& first, const PassTimes* steady) {
  std::vector<std::string> names;
  for (const PassTime& p : first.entries()) names.push_back(p.pass);
  if (steady)
    for (const PassTime& p : steady->entries())
      if (std::find(names.begin(), names.end(), p.pass) == names.end()) names.push_back(p.pass);
  auto ms = [](const PassTimes& t, const std::string& n) {
    for (const PassTime& p : t.entries())
      if (p.pass == n) return p.milliseconds;
    return 0.0;
  };
  std::string s;
  char line[200];
  if (steady) std::snprintf(line, sizeof line, "%-26s %12s %12s %7s\n", "pass", "first ms", "steady ms", "share");
  else std::snprintf(line, sizeof line, "%-26s %12s %7s\n", "pass", "ms", "share");
  s += line;
  const PassTimes& main = steady ? *steady : first;
  const double total = main.Total();
  for (const std::string& n : names) {
    const double v = ms(main, n);
    if (steady)
      std::snprintf(line, sizeof line, "%-26s %12.3f %12.3f %6.1f%%\n", n.c_str(), ms(first, n), v, total > 0 ? 100 * v / total : 0);
    else
      std::snprintf(line, sizeof line, "%-26s %12.3f %6.1f%%\n", n.c_str(), v, total > 0 ? 100 * v / total : 0);
    s += line;
  }
  if (steady) std::snprintf(line, sizeof line, "%-26s %12.3f %12.3f\n", "total", first.Total(), total);
  else std::snprintf(line, sizeof line, "%-26s %12.3f\n", "total", total);
  s += line;
  return s;
}

}  // namespace

int RunRender(const std::vector<std::string>& args) {
  std::string sceneSpec, cameraName, outExr = "out/gloam.exr", outPng = "out/gloam.png", statsPath, tracePath;
  int threads = 0, frames = 2;
  Isa isa = Isa::Best;
  bool noOutput = false, quiet = false, aoAsked = false;
  FrameSettings fs;
  LightOptions lightOptions;
  for (ArgCursor cursor(args); cursor.Next();) {
    const std::string& a = cursor.Arg();
    auto value = [&] { return cursor.Value(); };
    if (a == "--help" || a == "-h") {
      std::printf(kRenderUsage, kLightOptionsHelp);
      return 0;
    } else if (a == "--camera") {
      cameraName = value();
      if (cameraName.empty()) throw InputError(a, "expected a camera name or index, got ''");
    } else if (a == "--size") ParseSize(a, value(), &fs.width, &fs.height);
    else if (a == "--threads") threads = ParseThreads(a, value());
    else if (a == "--isa") isa = ParseIsaOption(a, value());
    else if (a == "--out") outExr = value();
    else if (a == "--png") outPng = value();
    else if (a == "--stats") statsPath = value();
    else if (a == "--trace") tracePath = value();
    else if (a == "--frames") frames = ParseIntIn(a, value(), 1, 10000);
    else if (a == "--no-output") noOutput = true;
    else if (a == "--depth-only") fs.depthOnly = true;
    else if (a == "--view") {
      const std::string v = value();
      if (!ParseFrameView(v, &fs.view))
        throw InputError(a, "expected final, direct, indirect-diffuse, ss-diffuse, indirect-specular, emission, gi, ao, shadow, albedo or normal, got '" + v + "'");
    } else if (a == "--components") fs.components = true;
    else if (a == "--exposure") {
      const double ev = ParseNumbers(a, value(), {1})[0];
      if (!(ev >= kMinExposureEv && ev <= kMaxExposureEv)) throw InputError(a, "expected an exposure from -40 to 40 EV");
      fs.exposureEv = float(ev);
    } else if (a == "--no-ao") fs.ao = false;
    else if (a == "--no-ss-diffuse") fs.ssDiffuse = false;
    else if (a == "--ss-reference") fs.ssDiffuseSlices = ParseIntIn(a, value(), 1, 256);
    else if (a == "--ss-facing") fs.lsao.diffuseFacing = true;
    else if (a == "--ss-clamp") fs.ssClamp = float(ParseNumbers(a, value(), {1})[0]);
    else if (a == "--no-gi") fs.gi = false;
    else if (a == "--no-direct") fs.direct = false;
    else if (a == "--no-shadows") fs.shadows = false;
    else if (a == "--no-specular") fs.specular = false;
    else if (a == "--cascades") fs.shadow.cascades = ParseIntIn(a, value(), 1, kMaxSunCascades);
    else if (a == "--shadow-size") {
      fs.shadow.resolution = ParseIntIn(a, value(), 64, 8192);
      if (fs.shadow.resolution % 16) throw InputError(a, "expected a multiple of 16");
    } else if (a == "--shadow-distance") {
      fs.shadow.maxDistance = ParseNumbers(a, value(), {1})[0];
      if (!(fs.shadow.maxDistance > 0 && fs.shadow.maxDistance <= 1e6)) throw InputError(a, "expected a distance in (0, 1e6] m");
    } else if (a == "--no-penumbra") fs.shadow.penumbra = false;
    else if (a == "--pcf") fs.shadow.pcfTaps = ParseIntIn(a, value(), 1, 3);
    else if (a == "--local-shadows") fs.shadow.localShadows = ParseIntIn(a, value(), 0, 16);
    else if (a == "--local-shadow-size") {
      fs.shadow.localResolution = ParseIntIn(a, value(), 64, 4096);
      if (fs.shadow.localResolution % 16) throw InputError(a, "expected a multiple of 16");
    }
    else if (a == "--ao") aoAsked = true;
    else if (a == "--ao-directions") aoAsked = true, fs.lsao.directions = ParseIntIn(a, value(), 2, 180);
    else if (a == "--ao-step") aoAsked = true, fs.lsao.stepPixels = ParseIntIn(a, value(), 1, 64);
    else if (a == "--ao-spacing") aoAsked = true, fs.lsao.lineSpacing = ParseIntIn(a, value(), 1, 16);
    else if (a == "--ao-near") aoAsked = true, fs.lsao.nearFieldPixels = float(ParseIntIn(a, value(), 0, 16));
    else if (a == "--ao-radius") {
      aoAsked = true;
      fs.lsao.radius = ParseNumbers(a, value(), {1})[0];
      if (!(fs.lsao.radius > 0 && fs.lsao.radius <= 1e6)) throw InputError(a, "expected a radius in (0, 1e6] m");
    } else if (a == "--ao-no-falloff") aoAsked = true, fs.lsao.falloff = false;
    else if (a == "--ao-no-interleave") aoAsked = true, fs.lsao.interleave = false;
    else if (a == "--ao-no-filter") aoAsked = true, fs.lsao.filter = false;
    else if (a == "--ao-falloff-lerp") aoAsked = true, fs.lsao.falloffLerp = true;
    else if (a == "--ao-stack") aoAsked = true, fs.lsao.stackSize = ParseIntIn(a, value(), 4, 64);
    else if (a == "--ao-full") aoAsked = true, fs.lsao.halfResolution = false;
    else if (a == "--ao-horizon") {
      aoAsked = true;
      const std::string v = value();
      const size_t xpos = v.find('x');
      if (xpos == std::string::npos) throw InputError(a, "expected SLICESxSAMPLES, e.g. 4x8, got '" + v + "'");
      fs.horizonSlices = ParseIntIn(a, v.substr(0, xpos), 1, 256);
      fs.horizonSteps = ParseIntIn(a, v.substr(xpos + 1), 1, 1024);
    } else if (a == "--gi") fs.giDirectory = value();
    else if (a == "--gi-radius") {
      fs.giRadius = ParseNumbers(a, value(), {1})[0];
      if (!(fs.giRadius > 0 && fs.giRadius <= 16384)) throw InputError(a, "expected a radius in (0, 16384] m");
    } else if (a == "--gi-components") fs.giComponents = true;
    else if (a == "--gi-time") {
      const double t = ParseNumbers(a, value(), {1})[0];
      if (!std::isfinite(float(t))) throw InputError(a, "expected a finite time");
      fs.giTime = float(t);
    }
    else if (a == "--quiet") quiet = true;
    else if (lightOptions.Parse(cursor)) continue;
    else if (!a.empty() && a[0] == '-') throw InputError(a, "unknown option (see gloam render --help)");
    else if (sceneSpec.empty()) sceneSpec = a;
    else throw InputError(a, "only one scene may be given (already have '" + sceneSpec + "')");
  }
  auto endsWith = [](const std::string& s, const char* tail) {
    const size_t n = std::strlen(tail);
    return s.size() > n && std::equal(s.end() - long(n), s.end(), tail, [](char a, char b) { return std::tolower(a) == b; });
  };
  if (!endsWith(outExr, ".exr")) throw InputError("--out", "writes an OpenEXR file: give FILE.exr (the picture is --png FILE.png)");
  if (!endsWith(outPng, ".png")) throw InputError("--png", "writes a PNG file: give FILE.png");
  if (aoAsked && !fs.ao) throw InputError("--no-ao", "contradicts the AO options given");
  if (aoAsked && fs.depthOnly) throw InputError("--ao", "needs normals: not with --depth-only");
  if (fs.depthOnly && !fs.giDirectory.empty()) throw InputError("--gi", "needs normals: not with --depth-only");
  if (!fs.gi && !fs.giDirectory.empty()) throw InputError("--gi", "and --no-gi contradict each other");
  if (!fs.giDirectory.empty() && !lightOptions.reflectors.empty())
    throw InputError("--reflector", "reflector lights are baked into the GI volume; give them to 'gloam bake' (or leave out --gi)");
  if (fs.ao)
    if (const std::string e = fs.lsao.Validate(); !e.empty()) throw InputError("--ao", e);
  if (!SelectIsa(isa))
    throw InputError("--isa", "this CPU or build cannot run the requested target; available: " + SupportedTargetNames());
  std::unique_ptr<tbb::global_control> threadLimit;
  if (threads > 0)
    threadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const int threadsUsed = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));

  // The frame's own memory against the budget (core/input_file.h), before anything is read:
  // measured 225 bytes a pixel with the half-resolution LSAO, 245 with --ao-full (G-buffer, pass
  // planes, the screen-space diffuse's winners and buffers, outputs: the room's peak RSS at
  // 2560x1440 against 1280x720), and 4 bytes a texel of every sun cascade and local map.
  {
    const double pixels = double(fs.width) * double(fs.height);
    const double texels = double(fs.shadow.resolution) * fs.shadow.resolution * fs.shadow.cascades +
                          double(fs.shadow.localResolution) * fs.shadow.localResolution * 6.0 * fs.shadow.localShadows;
    CheckAllocation(250.0 * pixels + 4.0 * texels, "--size",
                    "the frame (" + std::to_string(fs.width) + " x " + std::to_string(fs.height) + " pixels, " +
                        std::to_string(fs.shadow.cascades) + " cascades of " + std::to_string(fs.shadow.resolution) +
                        "^2 texels, " + std::to_string(fs.shadow.localShadows) + " local shadow maps)");
  }

  // Every output checked before any work (core/output_file.h): not an input, not another
  // output, in a folder that can be written. They are renamed into place together at the end.
  OutputSet outputs;
  if (!sceneSpec.empty() && std::filesystem::exists(sceneSpec)) {
    outputs.AddInput(sceneSpec);
    outputs.AddInput((std::filesystem::path(sceneSpec).parent_path() / "cameras.json").string());
  }
  if (!fs.giDirectory.empty()) outputs.AddInput(fs.giDirectory);
  if (!noOutput) {
    outputs.Plan(outExr, "--out");
    outputs.Plan(outPng, "--png");
    if (!fs.depthOnly)
      for (const char* suffix : {"-albedo", "-depth", "-normal", "-ao", "-gi"}) outputs.Plan(SiblingPng(outPng, suffix), "--png");
  }
  if (!statsPath.empty()) outputs.Plan(statsPath, "--stats");
  if (!tracePath.empty()) outputs.Plan(tracePath, "--trace");

  PassTimes loadTimes;
  Scene scene;
  {
    ScopedPassTimer t(&loadTimes, "load scene");
    scene = MakeOrLoadScene(sceneSpec, fs.width, fs.height);
  }
  fs.camera = PickCamera(scene, "--camera", cameraName);
  fs.lights = lightOptions.Resolve(scene);
  if (fs.depthOnly) fs.ao = fs.gi = false;
  std::vector<std::string> notes;
  // The GI volume: the given folder, or the cache's (baked now if it is not there yet).
  std::string giSource = fs.giDirectory;
  if (fs.gi && fs.giDirectory.empty()) {
    if (fs.camera.projection == Camera::Projection::Matrix || !HasBakeableLight(scene, fs.lights)) {
      fs.gi = false;
      if (fs.camera.projection != Camera::Projection::Matrix)
        notes.push_back("the scene has no light to bake: no GI volume");
    } else {
      ScopedPassTimer t(&loadTimes, "GI volume");
      bool baked = false;
      fs.giDirectory = CachedBake(scene, fs.lights, CacheBakeSettings(), DefaultCacheRoot(), quiet, &baked);
      giSource = fs.giDirectory + (baked ? " (baked now)" : " (cached)");
    }
  } else if (fs.gi && (lightOptions.sunDirection || lightOptions.noEmission)) {
    notes.push_back("--gi " + fs.giDirectory + ": the volume keeps the sun direction and emitters it was baked with");
  }
  if (fs.depthOnly) fs.gi = false;

  FrameRenderer renderer(scene);
  FrameOutputs out;
  PassTimes firstTimes;
  TraceRecorder trace;
  if (!tracePath.empty()) trace.Start();
  for (int f = 0; f < frames; ++f) {
    fs.frameIndex = 0;  // a still image: every frame the same (the steady state's cost)
    renderer.Render(fs, &out);
    if (f == 0) {
      firstTimes = out.times;
      for (const std::string& n : out.notes) notes.push_back(n);
    }
  }
  trace.Stop();
  const GBuffer* gbuffer = out.gbuffer;  // null with --depth-only: the "depth" plane alone
  PassTimes writeTimes;
  if (!noOutput) {
    ScopedPassTimer t(&writeTimes, "write images");
    std::vector<ExrLayer> extra;
    for (const FramePlane& p : out.planes) extra.push_back({p.name, p.plane, nullptr});
    if (fs.depthOnly) {
      outputs.Write(outExr, [&](const std::string& p) { WriteExr(p, extra); });
      outputs.Write(outPng, [&](const std::string& p) { WriteDepthPng(p, *out.Find("depth")); });
    } else {
      outputs.Write(outExr, [&](const std::string& p) { WriteGBufferExr(p, *gbuffer, extra); });
      outputs.Write(outPng, [&](const std::string& p) { WritePng(p, fs.width, fs.height, 3, out.display.data()); });
      outputs.Write(SiblingPng(outPng, "-albedo"), [&](const std::string& p) { WriteAlbedoPng(p, *gbuffer); });
      outputs.Write(SiblingPng(outPng, "-depth"), [&](const std::string& p) { WriteDepthPng(p, *gbuffer); });
      outputs.Write(SiblingPng(outPng, "-normal"), [&](const std::string& p) { WriteNormalPng(p, *gbuffer); });
      if (const Plane<float>* ao = out.Find("ao"))
        outputs.Write(SiblingPng(outPng, "-ao"), [&](const std::string& p) { WriteUnitPlanePng(p, *ao); });
      if (out.Find("gi.R")) {
        const Plane<float>* gp[3] = {out.Find("gi.R"), out.Find("gi.G"), out.Find("gi.B")};
        Plane<float> g[3];
        for (int k = 0; k < 3; ++k) gp[k]->CopyTo(g[k]);
        std::vector<uint8_t> rgb8;
        ToneMapToSrgb(g, ExposureScale(AutoExposureEv(g, &gbuffer->coverage)), DisplayMode::ToneMapped, &rgb8);
        outputs.Write(SiblingPng(outPng, "-gi"), [&](const std::string& p) { WritePng(p, fs.width, fs.height, 3, rgb8.data()); });
      }
    }
  }
  if (!tracePath.empty()) outputs.Write(tracePath, [&](const std::string& p) { trace.WriteJson(p); });
  GBufferChecksums sums;
  if (gbuffer) {
    sums = ComputeChecksums(*gbuffer);
  } else {  // depth alone: covered where drawn (depth > 0), rows summed in order
    const Plane<float>& d = *out.Find("depth");
    uint64_t covered = 0;
    for (int y = 0; y < d.height(); ++y) {
      double row = 0;
      for (int x = 0; x < d.width(); ++x)
        if (d.at(x, y) > 0.0f) ++covered, row += d.at(x, y);
      sums.sumDepth += row;
    }
    sums.covered = double(covered) / (double(d.width()) * d.height());
  }
  const PassTimes* steady = frames > 1 ? &out.times : nullptr;
  if (!quiet) {
    for (const std::string& n : notes) std::fprintf(stderr, "note: %s\n", n.c_str());
    const RasterStats& stats = out.raster;
    std::printf("scene %s, camera '%s', %dx%d, %d threads, SIMD %s\n", scene.name.c_str(), fs.camera.name.c_str(),
                fs.width, fs.height, threadsUsed, CurrentTargetName().c_str());
    std::printf("%llu instances drawn (%llu culled), %llu triangles in, %llu set up (%llu clipped), %llu fragments passed\n",
                (unsigned long long)stats.instancesDrawn, (unsigned long long)stats.instancesCulled,
                (unsigned long long)stats.trianglesIn, (unsigned long long)stats.trianglesSetUp,
                (unsigned long long)stats.trianglesClipped, (unsigned long long)stats.fragmentsPassed);
    std::printf("covered %.4f, sum normal.z %.3f", sums.covered, sums.sumNormalZ);
    if (!fs.depthOnly) std::printf(", exposure %+.3f EV", out.exposureEv);
    std::printf("\n");
    if (fs.gi) std::printf("GI volume: %s\n", giSource.c_str());
    std::printf("\nload: %.1f ms\n%s", loadTimes.Total(), TimesTable(firstTimes, steady).c_str());
    if (!noOutput)
      std::printf("write: %.1f ms -> %s, %s (+ -albedo, -depth, -normal%s%s)\n", writeTimes.Total(), outExr.c_str(),
                  outPng.c_str(), out.Find("ao") ? ", -ao" : "", out.Find("gi.R") ? ", -gi" : "");
    if (!tracePath.empty()) std::printf("trace: %zu spans -> %s\n", trace.SpanCount(), tracePath.c_str());
  }
  if (!statsPath.empty()) {
    nlohmann::json j;
    j["scene"] = scene.name;
    j["camera"] = fs.camera.name;
    j["width"] = fs.width;
    j["height"] = fs.height;
    j["threads"] = threadsUsed;
    j["isa"] = CurrentTargetName();
    j["frames"] = frames;
    j["depth_only"] = fs.depthOnly;
    j["view"] = FrameViewName(fs.view);
    j["exposure_ev"] = out.exposureEv;
    j["exposure_auto"] = !fs.exposureEv.has_value();
    j["passes_on"] = {{"ao", fs.ao}, {"gi", fs.gi}, {"direct", fs.direct}, {"shadows", fs.shadows},
                      {"specular", fs.specular}, {"emission", fs.emission}};
    if (fs.ao)
      j["ao"] = {{"directions", fs.lsao.directions}, {"step", fs.lsao.stepPixels}, {"spacing", fs.lsao.lineSpacing},
                 {"near", fs.lsao.nearFieldPixels}, {"radius", fs.lsao.radius}, {"falloff", fs.lsao.falloff},
                 {"interleave", fs.lsao.interleave}, {"filter", fs.lsao.filter}, {"falloff_lerp", fs.lsao.falloffLerp},
                 {"stack", fs.lsao.stackSize}, {"method", fs.horizonSlices > 0 ? "horizon" : "lsao"},
                 {"horizon_slices", fs.horizonSlices}, {"horizon_steps", fs.horizonSteps}};
    if (fs.gi) j["gi"] = {{"directory", fs.giDirectory}, {"radius", fs.giRadius}, {"time", fs.giTime}};
    j["shadow"] = {{"cascades", fs.shadow.cascades}, {"resolution", fs.shadow.resolution},
                   {"max_distance", fs.shadow.maxDistance}, {"penumbra", fs.shadow.penumbra}, {"pcf", fs.shadow.pcfTaps},
                   {"local_shadows", fs.shadow.localShadows}, {"local_resolution", fs.shadow.localResolution}};
    j["lights"] = {{"sun", bool(fs.lights.sun)}, {"sky", bool(fs.lights.sky)}, {"emission", fs.lights.emission},
                   {"punctual", fs.lights.punctual.size()}, {"reflectors", fs.lights.reflectors.size()}};
    j["load_ms"] = loadTimes.Total();
    for (const PassTime& p : firstTimes.entries()) j["first_frame_ms"][p.pass] = p.milliseconds;
    j["first_frame_total_ms"] = firstTimes.Total();
    for (const PassTime& p : out.times.entries()) j["passes_ms"][p.pass] = p.milliseconds;
    j["frame_ms"] = out.times.Total();
    for (const auto& [name, v] : out.counters) j["counters"][name] = v;
    const RasterStats& stats = out.raster;
    j["stats"] = {{"instances_drawn", stats.instancesDrawn}, {"instances_culled", stats.instancesCulled},
                  {"triangles_in", stats.trianglesIn}, {"triangles_set_up", stats.trianglesSetUp},
                  {"triangles_clipped", stats.trianglesClipped}, {"bin_entries", stats.binEntries},
                  {"fragments_passed", stats.fragmentsPassed}};
    // The final image's bits (its linear planes and the display bytes), hashed in order.
    uint64_t h = 0x243F6A8885A308D3ull;
    auto mix = [&](const void* p, size_t n) {
      const auto* b = static_cast<const unsigned char*>(p);
      for (size_t i = 0; i < n; ++i) h = Mix64(h ^ b[i]) + i;
    };
    for (const FramePlane& p : out.planes)
      if (p.name.rfind("final.", 0) == 0)
        for (int y = 0; y < p.plane->height(); ++y) mix(p.plane->row(y), size_t(p.plane->width()) * 4);
    mix(out.display.data(), out.display.size());
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", (unsigned long long)h);
    j["checksums"] = {{"covered", sums.covered}, {"sum_normal_z", sums.sumNormalZ}, {"sum_depth", sums.sumDepth},
                      {"final", hex}};
    j["notes"] = notes;
    outputs.Write(statsPath, [&](const std::string& p) { WriteJsonFile(p, j); });
  }
  outputs.Commit();
  return 0;
}

}  // namespace gloam::cli
