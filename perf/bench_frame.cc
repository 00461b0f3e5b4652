// gloam_bench_frame: one scene, N frames, one JSON line (the format perf/peer/compare.py reads):
// {"renderer":"gloam","scene":...,"width":...,"height":...,"threads":...,"best_ms":...,
//  "median_ms":...,"covered":...,"passed_fragments":...,"sum_normal_z":...,"mtri_per_s":...}
// Usage: gloam_bench_frame --scene SPEC [--size WxH] [--threads N] [--frames F] [--camera C]
//        [--isa ISA] [--passes]   (--passes adds the last frame's per-stage times)
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/options.h"
#include "core/error.h"
#include "perf/frame_runner.h"
#include "scene/builtin.h"
#include "simd/simd.h"

int main(int argc, char** argv) {
  using namespace gloam;
  try {
    std::string sceneSpec = "quads:1", camera;
    int width = 1280, height = 720, threads = 2, frames = 20;
    bool passes = false;
    Isa isa = Isa::Best;
    std::vector<std::string> args(argv + 1, argv + argc);
    for (size_t i = 0; i < args.size(); ++i) {
      auto value = [&]() -> std::string {
        if (i + 1 >= args.size()) throw InputError(args[i], "needs a value");
        return args[++i];
      };
      const std::string a = args[i];
      if (a == "--scene") sceneSpec = value();
      else if (a == "--size") cli::ParseSize(a, value(), &width, &height);
      else if (a == "--threads") threads = cli::ParseThreads(a, value());
      else if (a == "--frames") frames = cli::ParseThreads(a, value());
      else if (a == "--camera") camera = value();
      else if (a == "--isa") isa = cli::ParseIsaOption(a, value());
      else if (a == "--passes") passes = true;
      else throw InputError(a, "unknown option");
    }
    if (!SelectIsa(isa)) throw InputError("--isa", "not supported here");
    const Scene scene = MakeOrLoadScene(sceneSpec, width, height);
    const FrameContext frame = FrameContext::Make(cli::PickCamera(scene, "--camera", camera), width, height);
    const perf::FrameResult r = perf::RunFrames(scene, frame, threads, frames);
    nlohmann::json j;
    j["renderer"] = "gloam";
    j["scene"] = sceneSpec;
    j["width"] = width;
    j["height"] = height;
    j["threads"] = threads;
    j["isa"] = CurrentTargetName();
    j["frames"] = frames;
    j["best_ms"] = r.bestMs;
    j["median_ms"] = r.medianMs;
    j["covered"] = r.covered;
    j["passed_fragments"] = r.passedFragments;
    j["sum_normal_z"] = r.sumNormalZ;
    j["triangles"] = r.stats.trianglesIn;
    j["mtri_per_s"] = double(r.stats.trianglesIn) / (r.bestMs * 1e3);
    j["mpix_per_s"] = double(width) * height / (r.bestMs * 1e3);
    if (passes)
      for (const PassTime& p : r.lastTimes.entries()) j["passes_ms"][p.pass] = p.milliseconds;
    std::printf("%s\n", j.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gloam_bench_frame: error: %s\n", e.what());
    return 2;
  }
}
