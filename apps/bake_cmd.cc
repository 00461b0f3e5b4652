#include "apps/bake_cmd.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "apps/bake_cache.h"
#include "apps/light_options.h"
#include "apps/options.h"
#include "core/error.h"
#include "lighting/bake/bake.h"
#include "lighting/gi_atlas.h"
#include "reference/reference.h"
#include "scene/builtin.h"

namespace gloam::cli {

bool HasBakeableLight(const Scene& scene, const LightSetup& lights) {
  return lights.sun || lights.sky || (lights.emission && LightOptions::CountEmissive(scene, nullptr)) ||
         !lights.reflectors.empty() || !lights.punctual.empty();
}

namespace {
const char* kBakeUsage =
    "usage: gloam bake [SCENE] --out DIR [options]\n"
    "\n"
    "Bakes the GI volume (technique.md 2.1-2.3) of a scene with Embree: for every 128 m world cell\n"
    "its geometry touches, the adaptive voxel tree (8 m / 2 m / 0.5 m, refined near geometry, at\n"
    "most 65,536 data points) and per data point the L1 SH of the incident radiance from the\n"
    "scene's lights, split so that the renderer can change them without a re-bake: emissive\n"
    "surfaces (direct and bounced) and glTF punctual lights (bounced), the sun after >= 1 bounce\n"
    "per unit illuminance, and the sky's transport (direct and bounced). Only the components\n"
    "the scene's lights need are stored.\n"
    "One file per cell, DIR/cell_X_Y_Z.gloamgi, written to a temporary file and renamed, so an\n"
    "interrupted bake leaves no broken file, and DIR/bake.manifest (what it was baked from, which\n"
    "cells, complete or not). Run again, a bake keeps the cells that are current (the same scene,\n"
    "lights and settings) and bakes the rest. The files are the same bytes for any --threads.\n"
    "\n"
    "options:\n"
    "  --out DIR           the output folder (created)\n"
    "  --cells X,Y,Z[;X,Y,Z...]   bake only these cells (keys: floor(position / 128 m))\n"
    "  --directions N      path samples per data point, 16..65536 (default 256)\n"
    "  --sun-keyframes T:X,Y,Z[;T:X,Y,Z...]   up to 8 sun directions along the scene's sun path\n"
    "                      at increasing times T; 'gloam render --gi-time T' interpolates them\n"
    "                      (default: one keyframe, time 0, the scene's sun direction)\n"
    "  --max-bounces N     surface vertices a path may meet, 0..1000 (default 16)\n"
    "  --no-clearance      store no Clearance (the leak test along the axes): the lookup then\n"
    "                      uses Quantum Break's geometry weights alone\n"
    "  --no-emissive-direct  emissive surfaces' light after >= 1 bounce only (not seen directly)\n"
    "  --force             bake every cell again, even those that are current\n"
    "  --threads N         worker threads (default: all cores)\n"
    "  lights (default: the scene's sun, sky and emissive surfaces)\n"
    "%s"
    "  --quiet             no progress or summary\n";

const char* kInfoUsage =
    "usage: gloam info FILE.gloamgi\n"
    "\n"
    "Validates a GI cell file (magic, version, sizes, checksum, every offset and child block) and\n"
    "prints its header, its data points and memory by level, and its payload components.\n";

std::vector<ivec3> ParseCells(const std::string& option, const std::string& text) {
  std::vector<ivec3> cells;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find(';', start), text.size());
    const std::vector<double> v = ParseNumbers(option, text.substr(start, end - start), {3});
    for (double x : v)
      if (x != std::floor(x) || std::abs(x) > 1e6) throw InputError(option, "cell keys are integers, got '" + text + "'");
    cells.push_back(ivec3(int(v[0]), int(v[1]), int(v[2])));
    start = end + 1;
  }
  return cells;
}

std::vector<std::pair<float, vec3>> ParseSunKeyframes(const std::string& option, const std::string& text) {
  std::vector<std::pair<float, vec3>> keys;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find(';', start), text.size());
    const std::string item = text.substr(start, end - start);
    const size_t colon = item.find(':');
    if (colon == std::string::npos) throw InputError(option, "expected TIME:X,Y,Z items separated by ';', got '" + item + "'");
    const double t = ParseNumbers(option, item.substr(0, colon), {1})[0];
    const std::vector<double> d = ParseNumbers(option, item.substr(colon + 1), {3});
    const vec3 dir{float(d[0]), float(d[1]), float(d[2])};
    if (!std::isfinite(float(t)) || !(glm::length(dir) > 0))
      throw InputError(option, "a keyframe needs a finite time (as a float) and a non-zero direction");
    if (!keys.empty() && !(float(t) > keys.back().first)) throw InputError(option, "keyframe times must increase");
    keys.push_back({float(t), glm::normalize(dir)});
    start = end + 1;
  }
  if (keys.size() > 8) throw InputError(option, "at most 8 keyframes");
  return keys;
}

std::string FormatSeconds(double s) {
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else std::snprintf(buf, sizeof buf, "%d min %02d s", int(s / 60), int(s) % 60);
  return buf;
}
}  // namespace

int RunBake(const std::vector<std::string>& args) {
  std::string sceneSpec, outDir, cellsText;
  int threads = 0;
  bool quiet = false, force = false;
  BakeSettings settings;
  LightOptions lightOptions;
  for (ArgCursor cursor(args); cursor.Next();) {
    const std::string& a = cursor.Arg();
    if (a == "--help" || a == "-h") {
      std::printf(kBakeUsage, kLightOptionsHelp);
      return 0;
    } else if (a == "--out") outDir = cursor.Value();
    else if (a == "--cells") cellsText = cursor.Value();
    else if (a == "--sun-keyframes") settings.sunKeyframes = ParseSunKeyframes(a, cursor.Value());
    else if (a == "--directions") settings.directions = ParseIntIn(a, cursor.Value(), 16, 65536);
    else if (a == "--max-bounces") settings.path.maxBounces = ParseIntIn(a, cursor.Value(), 0, 1000);
    else if (a == "--no-clearance") settings.clearance = false;
    else if (a == "--no-emissive-direct") settings.emissiveDirect = false;
    else if (a == "--force") force = true;
    else if (a == "--threads") threads = ParseThreads(a, cursor.Value());
    else if (a == "--quiet") quiet = true;
    else if (lightOptions.Parse(cursor)) continue;
    else if (!a.empty() && a[0] == '-') throw InputError(a, "unknown option (see gloam bake --help)");
    else if (sceneSpec.empty()) sceneSpec = a;
    else throw InputError(a, "only one scene may be given");
  }
  if (outDir.empty()) throw InputError("--out", "is required: the folder for the cell files");
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));

  const Scene scene = MakeOrLoadScene(sceneSpec, 1280, 720);
  const LightSetup lights = lightOptions.Resolve(scene);
  std::string firstEmissive;
  const size_t emissive = LightOptions::CountEmissive(scene, &firstEmissive);
  if (!HasBakeableLight(scene, lights))
    throw InputError(scene.name, "has no light to bake: give --sun-direction and --sun-radiance, --sky or --reflector");
  if (!quiet && lights.sun && lights.emission && emissive)
    std::fprintf(stderr,
                 "note: the scene has a sun and %zu emissive instance(s) (e.g. material '%s'); if one stands for the "
                 "sun, leave it out with --no-emission, or its light counts twice\n",
                 emissive, firstEmissive.c_str());
  if (!settings.sunKeyframes.empty() && !lights.sun)
    throw InputError("--sun-keyframes", "needs a sun: the scene has none (give --sun-direction and --sun-radiance)");
  const std::vector<ivec3> cells = cellsText.empty() ? std::vector<ivec3>() : ParseCells("--cells", cellsText);
  BakeScene(scene, lights, settings, cells, outDir, quiet, force);
  return 0;
}

void BakeScene(const Scene& scene, const LightSetup& lights, const BakeSettings& settings, std::vector<ivec3> cells,
               const std::string& outDir, bool quiet, bool force) {
  const bool wholeScene = cells.empty();
  const std::vector<vec3> soup = SceneTriangleSoup(scene);
  const std::vector<ivec3> sceneCells = SceneCells(soup, scene.name);
  if (wholeScene) cells = sceneCells;
  if (cells.empty()) throw InputError(scene.name, "has no geometry to bake");
  std::error_code ec;
  std::filesystem::create_directories(outDir, ec);
  if (!std::filesystem::is_directory(outDir)) throw InputError(outDir, "cannot create the output folder");
  const uint64_t bakeKey = BakeKey(scene, lights, settings);
  auto cellPath = [&](ivec3 key) { return (std::filesystem::path(outDir) / GiCellFileName(key)).string(); };
  // A file of this bake already: valid and stamped with its key.
  auto current = [&](ivec3 key) {
    if (!std::filesystem::exists(cellPath(key), ec)) return false;
    try {
      const CellBuffer b = ReadCellFile(cellPath(key));
      return CellView(b).bakeKey() == bakeKey;
    } catch (const InputError&) {
      return false;  // broken or foreign: baked again
    }
  };
  GiBakeManifest manifest;
  manifest.key = bakeKey;
  manifest.sceneKey = SceneGeometryKey(scene);
  manifest.cells = sceneCells;
  WriteGiManifest(outDir, manifest);  // incomplete until the end
  size_t kept = 0;
  std::vector<ivec3> done = cells;  // current at the end: kept now or baked below
  if (!force) {
    std::vector<ivec3> todo;
    for (const ivec3& key : cells) {
      if (current(key)) ++kept;
      else todo.push_back(key);
    }
    cells = todo;
  }
  std::sort(done.begin(), done.end(), CellKeyLess);
  if (!quiet && kept)
    std::fprintf(stderr, "bake %s: %zu cell(s) in %s are current (the same scene, lights and settings): kept (--force "
                         "bakes them again)\n", scene.name.c_str(), kept, outDir.c_str());

  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const EmbreeScene embree(scene);
  const double bvhMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!quiet)
    std::fprintf(stderr, "bake %s: %zu cell(s), %d directions per data point, BVH %.0f ms\n", scene.name.c_str(),
                 cells.size(), settings.directions, bvhMs);
  const auto start = Clock::now();
  uint64_t totalRays = 0, totalPoints = 0, totalBytes = 0;
  double totalTraceMs = 0;
  auto lastPrint = Clock::now() - std::chrono::seconds(1);
  for (size_t c = 0; c < cells.size(); ++c) {
    const ivec3 key = cells[c];
    auto progress = [&](double f) {
      if (quiet) return;
      const auto now = Clock::now();
      if (f < 1.0 && now - lastPrint < std::chrono::milliseconds(250)) return;
      lastPrint = now;
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      const double overall = (double(c) + f) / double(cells.size());
      const int filled = int(f * 30.0);
      std::string bar(size_t(filled), '#');
      bar.resize(30, '.');
      std::fprintf(stderr, "\rcell %zu/%zu (%d,%d,%d) [%s] %5.1f %%  left ~%s   ", c + 1, cells.size(), key.x, key.y,
                   key.z, bar.c_str(), 100.0 * f,
                   overall > 0.001 ? FormatSeconds(elapsed * (1.0 - overall) / overall).c_str() : "?");
    };
    BakeCellStats st;
    const CellBuffer buffer = BakeCell(embree, soup, lights, key, settings, &st, progress, bakeKey);
    const std::string path = cellPath(key);
    // The bake's own output must pass the reader's validator before it replaces a file.
    if (const std::string problem = ValidateCell(buffer.data(), buffer.size()); !problem.empty())
      throw InputError(path, "the baked cell is invalid, not written: " + problem);
    WriteCellFile(path, buffer);
    if (st.clamped && !quiet)
      std::fprintf(stderr, "\rnote: cell (%d,%d,%d): %llu payload values beyond binary16's 65504 were clamped (lights "
                           "this bright need a scale)\n", key.x, key.y, key.z, (unsigned long long)st.clamped);
    totalRays += st.rays;
    totalPoints += st.nodes + st.leaves;
    totalBytes += st.bytes;
    totalTraceMs += st.traceMs;
    if (!quiet)
      std::fprintf(stderr,
                   "\rcell (%d,%d,%d): %u nodes, %u leaves (%u moved out of geometry, %u filled), tree %.0f ms, trace "
                   "%.1f s, %.2f Mrays/s, %.2f MB -> %s\n",
                   key.x, key.y, key.z, st.nodes, st.leaves, st.moved, st.filled, st.treeMs, st.traceMs * 1e-3,
                   st.traceMs > 0 ? double(st.rays) / (st.traceMs * 1e3) : 0.0, double(st.bytes) / 1e6, path.c_str());
  }
  // Cells of an earlier bake (of another scene extent) stay in the folder, and 'render --gi'
  // refuses a folder whose cells are not all of its manifest's bake: say so now (a whole-scene
  // bake only; --cells bakes part of a volume on purpose).
  if (wholeScene) {
    std::vector<std::string> written;
    for (const ivec3& key : sceneCells) written.push_back(GiCellFileName(key));
    std::sort(written.begin(), written.end());
    size_t stale = 0;
    std::string example;
    for (const auto& entry : std::filesystem::directory_iterator(outDir, ec)) {
      const std::string name = entry.path().filename().string();
      ivec3 key;
      if (ParseGiCellFileName(name, &key) == CellFileName::NotACell) continue;  // the atlas's rule
      if (std::binary_search(written.begin(), written.end(), name)) continue;
      if (!stale++) example = name;
    }
    if (stale)
      std::fprintf(stderr, "note: %s also holds %zu cell file(s) not of this bake (e.g. %s), from an earlier one; "
                           "'gloam render --gi' refuses a folder that mixes bakes: remove them or bake into an empty "
                           "folder\n",
                   outDir.c_str(), stale, example.c_str());
  }
  manifest.complete = true;
  // Only cells this run neither kept nor baked (outside --cells) are read again.
  for (const ivec3& key : sceneCells)
    manifest.complete = manifest.complete && (std::binary_search(done.begin(), done.end(), key, CellKeyLess) || current(key));
  WriteGiManifest(outDir, manifest);
  if (!quiet && !manifest.complete)
    std::fprintf(stderr, "note: %s holds part of the scene's volume (--cells): 'gloam render --gi' needs all %zu cells\n",
                 outDir.c_str(), sceneCells.size());
  if (!quiet)
    std::fprintf(stderr, "baked %zu cell(s), %llu data points, %.1f s, %.2f Mrays/s, %.2f MB\n", cells.size(),
                 (unsigned long long)totalPoints, std::chrono::duration<double>(Clock::now() - start).count(),
                 totalTraceMs > 0 ? double(totalRays) / (totalTraceMs * 1e3) : 0.0, double(totalBytes) / 1e6);
}

int RunInfo(const std::vector<std::string>& args) {
  std::string path;
  for (ArgCursor cursor(args); cursor.Next();) {
    const std::string& a = cursor.Arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kInfoUsage, stdout);
      return 0;
    } else if (!a.empty() && a[0] == '-') throw InputError(a, "unknown option (see gloam info --help)");
    else if (path.empty()) path = a;
    else throw InputError(a, "only one file may be given");
  }
  if (path.empty()) throw InputError("info", "needs a cell file (see gloam info --help)");
  const CellBuffer buffer = ReadCellFile(path);  // validates
  const CellView view(buffer);
  const GiCellHeader& h = view.header();
  std::printf("%s: valid GI cell, format version %u, %llu bytes, checksum %016llx\n", path.c_str(), h.version,
              (unsigned long long)h.totalBytes, (unsigned long long)h.checksum);
  std::printf("cell (%d,%d,%d), origin (%.0f, %.0f, %.0f) m, %.0f m; top grid %dx%dx%d from 8 m layer %d\n",
              h.cellKey[0], h.cellKey[1], h.cellKey[2], h.origin[0], h.origin[1], h.origin[2], h.cellSize,
              h.topDims[0], h.topDims[1], h.topDims[2], h.topOrigin[1]);
  std::printf("build: delta %.3f / %.3f m, budget %u data points, %u refinements dropped%s%s\n", h.delta1, h.delta2,
              h.budget, h.droppedSubdivisions, (h.flags & kGiFlagCoarsened) ? ", coarsened" : "",
              (h.flags & kGiFlagOverBudget) ? ", OVER BUDGET" : "");
  // Bytes per data point of the payload: every present component's planes.
  size_t payloadPerPoint = 0;
  std::string comps;
  const char* kNames[kGiComponentCount] = {"LocalIrr", "SunTransport", "SkyTransport", "ProbeVis", "Clearance"};
  for (int c = 0; c < kGiComponentCount; ++c)
    if (h.componentMask & (1u << c)) {
      payloadPerPoint += size_t(GiComponentPlanes(c, int(h.sunKeyframes))) * size_t(GiComponentElementBytes(c));
      comps += std::string(comps.empty() ? "" : ", ") + kNames[c];
      if (c == 1) comps += " (" + std::to_string(h.sunKeyframes) + " keyframe(s))";
    }
  std::printf("payload: %s; %zu bytes per data point\n", comps.empty() ? "none" : comps.c_str(), payloadPerPoint);
  const uint32_t top = uint32_t(h.topDims[0] * h.topDims[1] * h.topDims[2]);
  const uint32_t counts[3] = {top, h.numNodes - top, h.numLeaves};
  const char* kLevel[3] = {"L0  8 m  ", "L1  2 m  ", "L2  0.5 m"};
  std::printf("%-10s %10s %14s %14s\n", "level", "points", "topology B", "payload B");
  for (int l = 0; l < 3; ++l)
    std::printf("%-10s %10u %14zu %14zu\n", kLevel[l], counts[l], l < 2 ? size_t(counts[l]) * sizeof(VoxelNode) : size_t(0),
                size_t(counts[l]) * payloadPerPoint);
  std::printf("%-10s %10u %14zu %14zu\n", "total", h.numNodes + h.numLeaves, size_t(h.numNodes) * sizeof(VoxelNode),
              size_t(h.numNodes + h.numLeaves) * payloadPerPoint);
  return 0;
}

}  // namespace gloam::cli
