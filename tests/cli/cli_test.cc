// The gloam executable as a user runs it: good runs produce the documented files, bad options
// and bad scene files give exit status 2, one error line naming the option or file, and no
// output file.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "io/io.h"
#include "tests/test_support.h"

namespace gloam {
namespace {
namespace fs = std::filesystem;

struct CliRun {
  int status = -1;
  std::string output;  // stdout and stderr
};

// Runs a shell command line (stderr joined to stdout).
CliRun Shell(const std::string& commandLine) {
  CliRun r;
  const std::string cmd = commandLine + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// gloam with its GI cache (the volumes `render` bakes for itself) in the build tree, shared by
// the tests: the first that renders the room bakes it.
CliRun Gloam(const std::string& args) {
  return Shell("GLOAM_CACHE=" + (fs::path(GLOAM_BINARY_DIR) / "test-gi-cache").string() + " " + std::string(GLOAM_EXE) + " " + args);
}

// perf/harness.py with these arguments, its cache and output in `dir`.
CliRun Harness(const fs::path& dir, const std::string& args) {
  return Shell("GLOAM_CACHE=" + (dir / "cache").string() + " python3 " + std::string(GLOAM_SOURCE_DIR) +
               "/perf/harness.py " + std::string(GLOAM_BINARY_DIR) + " " + args + " --out " + dir.string());
}

TEST(Cli, RenderWritesEveryLayerPreviewsAndStats) {
  const fs::path dir = test::ScratchDir("cli-render");
  const std::string exr = (dir / "room.exr").string(), png = (dir / "room.png").string(),
                    stats = (dir / "stats.json").string();
  const CliRun r = Gloam("render --size 160x90 --threads 2 --out " + exr + " --png " + png + " --stats " + stats);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("raster.tiles"), std::string::npos) << "per-pass table missing:\n" << r.output;
  for (const char* f : {"room.exr", "room.png", "room-depth.png", "room-normal.png", "stats.json"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  const ExrImage img = ReadExr(exr);
  EXPECT_EQ(img.width, 160);
  EXPECT_EQ(img.height, 90);
  for (const char* layer : {"depth", "normal.X", "normal.Y", "normal.Z", "albedo.R", "albedo.G", "albedo.B", "roughness",
                            "metalness", "materialId", "instanceId", "primitiveId", "coverage"})
    EXPECT_NE(img.Find(layer), nullptr) << layer;
  std::ifstream in(stats);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["width"], 160);
  EXPECT_EQ(j["threads"], 2);
  EXPECT_GT(j["stats"]["fragments_passed"].get<uint64_t>(), 160u * 90u / 2);
  EXPECT_TRUE(j["passes_ms"].contains("raster.tiles"));
}

// The lit frame as a new user gets it: the tone-mapped image and the previews, a trace of the
// passes and tasks, first-frame and steady-state times, the debug views.
TEST(Cli, RenderLitFrameTraceTimesAndViews) {
  const fs::path dir = test::ScratchDir("cli-lit");
  const std::string png = (dir / "lit.png").string(), trace = (dir / "trace.json").string(),
                    stats = (dir / "s.json").string();
  const CliRun r = Gloam("render --size 96x54 --threads 2 --out " + (dir / "lit.exr").string() + " --png " + png +
                         " --trace " + trace + " --stats " + stats);
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* col : {"first ms", "steady ms", "shadow.lookup", "shade", "tonemap", "gi", "lsao.gather"})
    EXPECT_NE(r.output.find(col), std::string::npos) << col << "\n" << r.output;
  for (const char* f : {"lit.png", "lit-albedo.png", "lit-depth.png", "lit-normal.png", "lit-ao.png", "lit-gi.png"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  const ExrImage img = ReadExr((dir / "lit.exr").string());
  for (const char* layer : {"final.R", "final.G", "final.B", "ao", "gi.R", "gi_specular.G", "sun_visibility"})
    EXPECT_NE(img.Find(layer), nullptr) << layer;
  std::ifstream ts(trace);
  const nlohmann::json t = nlohmann::json::parse(ts);
  std::set<std::string> passes, tasks;
  std::set<int> threads;
  for (const auto& e : t["traceEvents"]) {
    if (e["ph"] != "X") continue;
    (e["cat"] == "pass" ? passes : tasks).insert(e["name"].get<std::string>());
    threads.insert(e["tid"].get<int>());
    EXPECT_GE(e["dur"].get<double>(), 0.0);
  }
  for (const char* p : {"raster.tiles", "shadow.lookup", "lsao", "gi", "shade", "tonemap"}) EXPECT_TRUE(passes.count(p)) << p;
  for (const char* p : {"raster.tile", "shade.rows", "gi.rows", "lsao.gather"}) EXPECT_TRUE(tasks.count(p)) << p;
  EXPECT_GE(threads.size(), 1u);
  std::ifstream ss(stats);
  const nlohmann::json j = nlohmann::json::parse(ss);
  EXPECT_TRUE(j["first_frame_ms"].contains("raster.allocate"));
  EXPECT_TRUE(j["passes_ms"].contains("shade"));
  EXPECT_EQ(j["frames"], 2);
  // --view albedo shows the albedo preview's bytes; the default view is another picture.
  const CliRun a = Gloam("render --size 96x54 --view albedo --png " + (dir / "a.png").string() + " --out " +
                         (dir / "a.exr").string());
  ASSERT_EQ(a.status, 0) << a.output;
  EXPECT_EQ(ReadPng((dir / "a.png").string()).pixels, ReadPng((dir / "lit-albedo.png").string()).pixels);
  EXPECT_NE(ReadPng(png).pixels, ReadPng((dir / "lit-albedo.png").string()).pixels);
}

TEST(Cli, OutputDoesNotDependOnThreadsOrIsa) {
  const fs::path dir = test::ScratchDir("cli-determinism");
  std::string first;
  for (const std::string opts : {"--threads 1 --isa scalar", "--threads 2", "--threads 3 --isa sse4", "--threads 8 --isa avx2"}) {
    const std::string exr = (dir / "a.exr").string();
    const CliRun r = Gloam("render --size 200x120 --no-output --stats " + (dir / "s.json").string() + " " + opts);
    // A CPU may lack SSE4, AVX2 or AVX3; the scalar fallback is always there.
    if (r.status != 0 && (opts.find("avx") != std::string::npos || opts.find("sse") != std::string::npos) &&
        r.output.find("cannot run the requested target") != std::string::npos)
      continue;
    ASSERT_EQ(r.status, 0) << r.output;
    std::ifstream in(dir / "s.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    const std::string sums = j["checksums"].dump() + j["stats"].dump();
    if (first.empty()) first = sums;
    EXPECT_EQ(sums, first) << opts;
  }
}

TEST(Cli, BadOptionsFailCleanlyWithoutOutput) {
  const fs::path dir = test::ScratchDir("cli-bad");
  const std::string out = " --out " + (dir / "x.exr").string() + " --png " + (dir / "x.png").string();
  const struct {
    std::string args, mention;
  } cases[] = {
      {"render --threads 0", "--threads"},
      {"render --frames 0", "--frames: expected an integer from 1 to 10000"},  // said "a thread count"
      // The frame's memory is budgeted like a file's (it took 7.6 GB past a 50 MB budget).
      {"render --size 8192x8192 --max-memory 50", "--size: the frame (8192 x 8192 pixels"},
      {"render --shadow-size 8192 --cascades 8 --max-memory 100", "memory budget"},
      {"render --threads lots", "--threads"},
      {"render --size 0x100", "--size"},
      {"render --size 100000x10", "--size"},
      {"render --size 640", "--size"},
      {"render --isa neon", "--isa"},
      {"render --camera nowhere", "nowhere"},
      {"render --camera 99", "99"},
      {"render --frobnicate", "--frobnicate"},
      {"render --threads", "--threads"},
      {"render " + (dir / "missing.glb").string(), "missing.glb"},
      {"render " + (dir / "scene.fbx").string(), "scene.fbx"},
      {"render mesh:0", "mesh:0"},
      {"render soup:10", "soup:10"},
      {"render quads:-3", "quads:-3"},
      {"explode", "explode"},
      {"render --exposure 50", "--exposure"},
      {"render --view bogus", "--view"},
      {"render --cascades 0", "--cascades"},
      {"render --shadow-size 100", "--shadow-size"},
      {"render --pcf 4", "--pcf"},
      {"render --local-shadows 99", "--local-shadows"},
      {"render --no-ao --ao-step 4", "--no-ao"},
      {"render --max-memory 5", "--max-memory"},
      {"render --max-memory lots", "--max-memory"},
      {"render --max-memory", "--max-memory"},
      {"render --exposure 0x10", "--exposure"},  // strtod read hex: 16
      {"render --max-memory 0x100", "--max-memory"},
      {"render --camera ''", "--camera: expected a camera name or index"},  // was the first camera
  };
  for (const auto& c : cases) {
    const CliRun r = Gloam(c.args + out);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find("error"), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mention), std::string::npos) << c.args << " should name " << c.mention << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir / "x.exr")) << c.args;
    EXPECT_FALSE(fs::exists(dir / "x.png")) << c.args;
  }
}

// A scene naming a file outside its folder is refused (exit 2, naming the scene and the file, no
// output) unless --allow-outside-paths is given, wherever it stands on the command line.
TEST(Cli, FilesOutsideTheSceneFolderNeedTheOption) {
  const fs::path dir = fs::path(GLOAM_BINARY_DIR) / "test-scratch" / "cli-outside";
  fs::remove_all(dir);
  fs::create_directories(dir / "scene");
  std::ofstream(dir / "red.mtl") << "newmtl red\nKd 1 0 0\n";
  std::ofstream(dir / "scene" / "tri.obj") << "mtllib ../red.mtl\nv -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nusemtl red\nf 1 2 3\n";
  const std::string out = " --size 32x32 --no-gi --out " + (dir / "x.exr").string() + " --png " + (dir / "x.png").string();
  CliRun r = Gloam("render " + (dir / "scene" / "tri.obj").string() + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("tri.obj"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("../red.mtl"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "x.exr"));
  r = Gloam("render " + (dir / "scene" / "tri.obj").string() + out + " --allow-outside-paths");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "x.exr"));
}

// --depth-only writes the depth and nothing else (it used to write all 13 G-buffer layers
// zero-filled, ids 0 where the contract says kNoId).
TEST(Cli, DepthOnlyWritesDepthAlone) {
  const fs::path dir = fs::path(GLOAM_BINARY_DIR) / "test-scratch" / "cli-depth-only";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const CliRun r = Gloam("render --depth-only --size 64x36 --no-gi --out " + (dir / "d.exr").string() + " --png " +
                         (dir / "d.png").string() + " --stats " + (dir / "d.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const ExrImage e = ReadExr((dir / "d.exr").string());
  EXPECT_EQ(e.names, std::vector<std::string>{"depth"});
  EXPECT_TRUE(fs::exists(dir / "d.png"));
  EXPECT_FALSE(fs::exists(dir / "d-albedo.png"));
  std::ifstream j(dir / "d.json");
  const nlohmann::json stats = nlohmann::json::parse(j);
  EXPECT_GT(stats["checksums"]["covered"].get<double>(), 0.5);
}

// Outputs are all or nothing (core/output_file.h): an output that is an input or another output,
// or a path that cannot be written, is refused before any work; a write that fails (a file-size
// limit standing in for a full disk) fails the command and leaves no file, not even 0-byte ones.
TEST(Cli, OutputsAreAllOrNothing) {
  const fs::path dir = fs::path(GLOAM_BINARY_DIR) / "test-scratch" / "cli-outputs";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string tri = "v -1 -1 -2\nv 1 -1 -2\nv 0 1 -2\nf 1 2 3\n";
  std::ofstream(dir / "tri.obj") << tri;
  auto listing = [&] {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
  };
  const std::string scene = (dir / "tri.obj").string(), x = (dir / "x").string();
  const std::string base = "render " + scene + " --size 64x36 --no-gi --out " + x + ".exr --png " + x + ".png";
  struct Case {
    std::string args, mention;
  } cases[] = {
      {base + " --stats " + scene, "is an input"},
      {base + " --stats " + x + ".exr", "also the output of --out"},
      {base + " --stats " + (dir / "tri.obj" / "s.json").string(), "not a folder"},
      {base + " --trace " + dir.string(), "is a folder"},
  };
  for (const Case& c : cases) {
    const CliRun r = Gloam(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mention), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_EQ(listing(), std::set<std::string>{"tri.obj"}) << c.args;
  }
  std::string kept;
  std::getline(std::ifstream(scene), kept);
  EXPECT_EQ(kept, "v -1 -1 -2");  // the input survived
  // compare's --json naming one of its inputs.
  ASSERT_EQ(Gloam(base).status, 0);
  std::ifstream in(x + ".exr", std::ios::binary);
  const std::string exrBefore((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const CliRun c = Gloam("compare " + x + ".exr " + x + ".exr --layer depth --json " + x + ".exr");
  EXPECT_EQ(c.status, 2) << c.output;
  std::ifstream again(x + ".exr", std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>()), exrBefore);
  // A full disk: every file fails or none lands; the command fails.
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename() != "tri.obj") fs::remove(e.path());
  const CliRun full = Shell("ulimit -f 64; GLOAM_CACHE=" + (dir / "cache").string() + " " + std::string(GLOAM_EXE) + " " + base +
                            " --size 320x180 --stats " + x + ".json");
  EXPECT_NE(full.status, 0) << full.output;
  EXPECT_NE(full.output.find("x.exr: cannot write"), std::string::npos) << full.output;
  EXPECT_EQ(listing(), std::set<std::string>{"tri.obj"});
}

TEST(Cli, HelpDocumentsEveryOption) {
  const CliRun r = Gloam("render --help");
  EXPECT_EQ(r.status, 0);
  for (const char* opt : {"--camera", "--size", "--threads", "--isa", "--out", "--png", "--stats"})
    EXPECT_NE(r.output.find(opt), std::string::npos) << opt;
  const CliRun top = Gloam("--help");
  EXPECT_EQ(top.status, 0);
  EXPECT_NE(top.output.find("render"), std::string::npos);
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {

TEST(Cli, ReferenceAoWritesItsLayersAndRejectsBadOptions) {
  const fs::path dir = test::ScratchDir("cli-reference");
  const std::string exr = (dir / "ao.exr").string();
  const CliRun r = Gloam("reference sphere-on-plane --pass ao --spp 4 --size 40x30 --threads 2 --quiet --out " + exr);
  ASSERT_EQ(r.status, 0) << r.output;
  const ExrImage img = ReadExr(exr);
  ASSERT_NE(img.Find("ao"), nullptr);
  ASSERT_NE(img.Find("ao.stderr"), nullptr);
  ASSERT_NE(img.Find("coverage"), nullptr);
  const Plane<float>& ao = *img.Find("ao");
  int covered = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x)
      if (img.Find("coverage")->at(x, y) > 0.5f) {
        ++covered;
        EXPECT_GE(ao.at(x, y), 0.0f);
        EXPECT_LE(ao.at(x, y), 1.0f);
      }
  EXPECT_GT(covered, 40 * 30 / 2);
  const struct {
    std::string args, mention;
  } bad[] = {
      {"reference --spp 4", "--pass"},
      {"reference --pass ao", "--spp"},
      {"reference --pass ao --spp 0", "--spp"},
      {"reference --pass shadows --spp 4", "shadows"},
      {"reference --pass ao --spp 4 --radius -1", "--radius"},
      {"reference --pass irradiance --spp 4 --sky 1,2", "3 or 9 numbers"},
      {"reference --pass irradiance --spp 4 --sky 1,-2,3", "--sky"},
      {"reference --pass full --spp 4 --sun-direction 0,0,0", "zero"},
      {"reference --pass full --spp 4 --sun-radiance 1,nan,1", "--sun-radiance"},
      {"reference --pass full --spp 4 --max-bounces 1001", "--max-bounces"},
      {"reference sphere-on-plane --pass full --spp 4", "no light"},
      {"reference sphere-on-plane --pass irradiance --spp 4 --sun-direction 0,1,0", "--sun-radiance"},
  };
  for (const auto& c : bad) {
    const std::string out = (dir / "bad.exr").string();
    const CliRun b = Gloam(c.args + " --size 8x8 --out " + out);
    EXPECT_EQ(b.status, 2) << c.args << "\n" << b.output;
    EXPECT_NE(b.output.find(c.mention), std::string::npos) << c.args << "\n" << b.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

// perf/harness.py --pass ao-family: LSAO's settings, horizon marching and the reference, one row
// each, all with finite errors against the same cached reference.
TEST(Cli, HarnessAoFamilyWritesEveryMethod) {
  const fs::path dir = test::ScratchDir("cli-harness-family");
  const CliRun run = Harness(dir, "--pass ao-family --size 32x18 --spp 1 --reference-spp 64 --repeat 1");
  const std::string& out = run.output;
  ASSERT_EQ(run.status, 0) << out;
  std::ifstream csv(dir / "ao-family-32x18.csv");
  ASSERT_TRUE(csv) << out;
  std::string line;
  std::map<std::string, int> rows;
  std::getline(csv, line);
  while (std::getline(csv, line)) ++rows[line.substr(line.find(',') + 1, line.find(',', line.find(',') + 1) - line.find(',') - 1)];
  EXPECT_EQ(rows["LSAO"], 7) << out;
  EXPECT_EQ(rows["horizon marching"], 4) << out;
  EXPECT_EQ(rows["reference (Embree)"], 1) << out;
}

// gloam render --ao writes the 'ao' layer and its PNG preview; bad AO options are refused.
TEST(Cli, RenderAoWritesItsLayerAndPreview) {
  const fs::path dir = test::ScratchDir("cli-render-ao");
  const std::string exr = (dir / "g.exr").string(), png = (dir / "g.png").string();
  const CliRun r = Gloam("render sphere-on-plane --ao --size 64x36 --quiet --out " + exr + " --png " + png);
  ASSERT_EQ(r.status, 0) << r.output;
  const ExrImage img = ReadExr(exr);
  const Plane<float>* ao = img.Find("ao");
  ASSERT_NE(ao, nullptr);
  const Plane<float>* coverage = img.Find("coverage");
  float lo = 1;
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 64; ++x) {
      EXPECT_GE(ao->at(x, y), 0.03f);
      EXPECT_LE(ao->at(x, y), 1.0f);
      if (coverage->at(x, y) > 0.5f) lo = std::min(lo, ao->at(x, y));
    }
  EXPECT_LT(lo, 0.9f);  // the contact under the sphere
  EXPECT_TRUE(fs::exists(dir / "g-ao.png"));
  const CliRun ss = Gloam("reference sphere-on-plane --pass ao-screenspace --spp 1 --slices 8 --size 32x18 --quiet --out " +
                          (dir / "ss.exr").string());
  ASSERT_EQ(ss.status, 0) << ss.output;
  EXPECT_NE(ReadExr((dir / "ss.exr").string()).Find("ao"), nullptr);
  for (const auto& c : std::vector<std::pair<std::string, std::string>>{
           {"--ao-directions 20", "multiple of 18"}, {"--ao-step 0", "--ao-step"}, {"--ao --depth-only", "--ao"},
           {"--ao-radius -2", "--ao-radius"}}) {
    const CliRun b = Gloam("render sphere-on-plane --size 16x16 --quiet --out " + (dir / "bad.exr").string() + " " + c.first);
    EXPECT_EQ(b.status, 2) << c.first << "\n" << b.output;
    EXPECT_NE(b.output.find(c.second), std::string::npos) << c.first << "\n" << b.output;
  }
}

// The path-traced passes write each light's component with its standard error; the lights
// follow the options.
TEST(Cli, ReferenceIrradianceWritesTheComponentsOfTheLightsGiven) {
  const fs::path dir = test::ScratchDir("cli-reference-irradiance");
  const std::string exr = (dir / "irr.exr").string(), stats = (dir / "irr.json").string();
  const CliRun r = Gloam("reference room --pass irradiance --spp 2 --size 32x18 --max-bounces 2 --no-sky --quiet --out " +
                         exr + " --stats " + stats);
  ASSERT_EQ(r.status, 0) << r.output;
  const ExrImage img = ReadExr(exr);
  for (const char* name : {"sun_direct.R", "sun_direct.stderr.B", "sun_indirect.G", "irradiance.R", "coverage"})
    EXPECT_NE(img.Find(name), nullptr) << name;
  EXPECT_EQ(img.Find("sky.R"), nullptr);  // left out by --no-sky
  EXPECT_EQ(img.Find("local_direct.R"), nullptr);  // the room has no emissive surface
  const CliRun sky = Gloam("reference sphere-on-plane --pass irradiance --spp 2 --size 16x16 --sky 1,1,1 --quiet --out " + exr);
  ASSERT_EQ(sky.status, 0) << sky.output;
  const ExrImage s = ReadExr(exr);
  ASSERT_NE(s.Find("sky.G"), nullptr);
  EXPECT_EQ(s.Find("sun_direct.R"), nullptr);
}

// The GI volume end to end: bake the room, validate a cell with info, render its irradiance
// (with components), relight it with another sky; bad input fails cleanly.
TEST(Cli, BakeInfoAndRenderGi) {
  const fs::path dir = test::ScratchDir("cli-gi");
  const std::string cells = (dir / "cells").string();
  const CliRun b = Gloam("bake room --out " + cells + " --directions 16 --max-bounces 2 --quiet");
  ASSERT_EQ(b.status, 0) << b.output;
  const std::string cell = (dir / "cells" / "cell_0_0_0.gloamgi").string();
  ASSERT_TRUE(fs::exists(cell));
  // A cell of an earlier bake left in the folder is reported, and render --gi refuses the folder.
  fs::copy_file(cell, dir / "cells" / "cell_7_0_0.gloamgi");
  const CliRun again = Gloam("bake room --out " + cells + " --directions 16 --max-bounces 2");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("1 cell file(s) not of this bake (e.g. cell_7_0_0.gloamgi)"), std::string::npos)
      << again.output;
  // The cells of the first run were current: kept, none baked again.
  EXPECT_NE(again.output.find("are current (the same scene, lights and settings): kept"), std::string::npos)
      << again.output;
  EXPECT_NE(again.output.find("baked 0 cell(s)"), std::string::npos) << again.output;
  const CliRun mixed = Gloam("render room --gi " + cells + " --gi-radius 2000 --size 16x9 --quiet --out " +
                             (dir / "mixed.exr").string());
  EXPECT_EQ(mixed.status, 2) << mixed.output;
  EXPECT_NE(mixed.output.find("cell_7_0_0.gloamgi: holds cell (0,0,0), not the cell its name says"), std::string::npos)
      << mixed.output;
  EXPECT_FALSE(fs::exists(dir / "mixed.exr"));
  fs::remove(dir / "cells" / "cell_7_0_0.gloamgi");
  const CliRun info = Gloam("info " + cell);
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("valid GI cell"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("SunTransport (1 keyframe(s)), SkyTransport, Clearance; 132 bytes per data point"),
            std::string::npos)
      << info.output;
  EXPECT_NE(info.output.find("L2  0.5 m"), std::string::npos) << info.output;

  const std::string exr = (dir / "gi.exr").string(), png = (dir / "gi.png").string();
  const CliRun r = Gloam("render room --gi " + cells + " --gi-components --size 64x36 --quiet --out " + exr + " --png " + png);
  ASSERT_EQ(r.status, 0) << r.output;
  const ExrImage img = ReadExr(exr);
  for (const char* name : {"gi.R", "gi.B", "sky.G", "sun_indirect.R"}) EXPECT_NE(img.Find(name), nullptr) << name;
  EXPECT_EQ(img.Find("local_indirect.R"), nullptr);  // the room has no emissive surface
  EXPECT_TRUE(fs::exists(dir / "gi-gi.png"));
  double sum = 0;
  const Plane<float>& g = *img.Find("gi.G");
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 64; ++x) sum += g.at(x, y);
  EXPECT_GT(sum, 0.0);
  // Relit with another sky, sun off: the volume's transport is linear, so a sky twice as bright
  // gives exactly twice the irradiance at every pixel (powers of two scale exactly), no re-bake.
  auto relit = [&](const std::string& sky, const std::string& name) {
    const CliRun rr = Gloam("render room --gi " + cells + " --no-sun --sky " + sky + " --size 64x36 --quiet --out " +
                            (dir / (name + ".exr")).string() + " --png " + (dir / (name + ".png")).string());
    EXPECT_EQ(rr.status, 0) << rr.output;
    return ReadExr((dir / (name + ".exr")).string());
  };
  const ExrImage i1 = relit("1,1,1,1,1,1,0.25,0.25,0.25", "gi1"), i2 = relit("2,2,2,2,2,2,0.5,0.5,0.5", "gi2");
  int differ = 0;
  double s1 = 0;
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 64; ++x) {
      s1 += i1.Find("gi.G")->at(x, y);
      differ += i2.Find("gi.G")->at(x, y) != 2.0f * i1.Find("gi.G")->at(x, y);
    }
  EXPECT_GT(s1, 0.0);
  EXPECT_EQ(differ, 0);

  // A sun path: two keyframes; at a keyframe's time the render equals the one-keyframe bake's.
  const std::string path = (dir / "path").string();
  const CliRun bp = Gloam("bake room --out " + path + " --directions 16 --max-bounces 2 --quiet --sun-keyframes '6:" +
                          "0.3,0.8,0.4;18:-0.4,0.8,0.3'");
  ASSERT_EQ(bp.status, 0) << bp.output;
  const CliRun ip = Gloam("info " + (dir / "path" / "cell_0_0_0.gloamgi").string());
  EXPECT_NE(ip.output.find("SunTransport (2 keyframe(s))"), std::string::npos) << ip.output;
  // --no-clearance: QB's geometry weights alone, 12 bytes a point less.
  const CliRun bn = Gloam("bake room --out " + (dir / "plain").string() + " --directions 16 --max-bounces 2 --quiet " +
                          "--cells 0,0,0 --no-clearance");
  ASSERT_EQ(bn.status, 0) << bn.output;
  const CliRun in = Gloam("info " + (dir / "plain" / "cell_0_0_0.gloamgi").string());
  EXPECT_NE(in.output.find("SunTransport (1 keyframe(s)), SkyTransport; 120 bytes per data point"), std::string::npos)
      << in.output;
  // A reflector light (bake-only) adds the LocalIrr component to a scene without emitters.
  const CliRun br = Gloam("bake room --out " + (dir / "reflector").string() + " --directions 16 --max-bounces 2 --quiet " +
                          "--cells 0,0,0 --reflector 2,1.5,2,20,20,20");
  ASSERT_EQ(br.status, 0) << br.output;
  const CliRun ir = Gloam("info " + (dir / "reflector" / "cell_0_0_0.gloamgi").string());
  EXPECT_NE(ir.output.find("LocalIrr, SunTransport (1 keyframe(s)), SkyTransport"), std::string::npos) << ir.output;
  const CliRun one = Gloam("bake room --out " + (dir / "one").string() + " --directions 16 --max-bounces 2 --quiet " +
                           "--sun-direction 0.3,0.8,0.4");
  ASSERT_EQ(one.status, 0) << one.output;
  auto render = [&](const std::string& cellsDir, const std::string& extra, const std::string& name) {
    const CliRun rr = Gloam("render room --gi " + cellsDir + " " + extra + " --size 64x36 --quiet --out " +
                            (dir / (name + ".exr")).string() + " --png " + (dir / (name + ".png")).string());
    EXPECT_EQ(rr.status, 0) << rr.output;
    return ReadExr((dir / (name + ".exr")).string());
  };
  const ExrImage atKey = render(path, "--gi-time 6", "key6"), single = render((dir / "one").string(), "", "single");
  const ExrImage late = render(path, "--gi-time 18", "key18");
  int differKey = 0, moved = 0;
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 64; ++x) {
      differKey += atKey.Find("gi.G")->at(x, y) != single.Find("gi.G")->at(x, y);
      moved += late.Find("gi.G")->at(x, y) != atKey.Find("gi.G")->at(x, y);
    }
  EXPECT_EQ(differKey, 0);
  EXPECT_GT(moved, 100);

  for (const auto& c : std::vector<std::pair<std::string, std::string>>{
           {"bake room --directions 16", "--out"},
           {"bake room --out " + cells + " --directions 4", "--directions"},
           {"bake room --out " + cells + " --cells 1,2", "--cells"},
           {"bake room --out " + cells + " --sun-keyframes '6:0,1,0;2:1,1,0'", "--sun-keyframes"},
           {"bake room --out " + cells + " --sun-keyframes '0:0,1,0;1e39:1,1,0'", "--sun-keyframes"},
           {"render room --size 16x16 --quiet --no-output --gi " + cells + " --gi-radius 20000", "--gi-radius"},
           {"render room --size 16x16 --quiet --no-output --gi " + cells + " --gi-time nan", "--gi-time"},
           {"info " + (dir / "missing.gloamgi").string(), "missing.gloamgi"},
           {"render room --size 16x16 --quiet --no-output --gi " + (dir / "nowhere").string(), "nowhere"},
           {"render room --size 16x16 --quiet --no-output --gi " + cells + " --no-gi", "--gi"},
           {"render room --size 16x16 --quiet --no-output --gi " + cells + " --gi-radius 0", "--gi-radius"},
           {"bake room --out " + cells + " --reflector 1,2,3", "--reflector"},
           {"bake room --out " + cells + " --reflector 0,1,0,-1,1,1", "--reflector"},
           {"bake room --out " + cells + " --reflector 1e9,1,0,1,1,1", "--reflector"},
           {"render room --size 16x16 --quiet --no-output --gi " + cells + " --reflector 0,1,0,1,1,1", "--reflector"}}) {
    const CliRun bad = Gloam(c.first);
    EXPECT_EQ(bad.status, 2) << c.first << "\n" << bad.output;
    EXPECT_NE(bad.output.find(c.second), std::string::npos) << c.first << "\n" << bad.output;
  }
  // A truncated cell file is rejected by name, by info and by render.
  {
    std::ifstream in(cell, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream out((dir / "cells" / "cell_0_0_0.gloamgi").string(), std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size() / 2));
  }
  const CliRun t = Gloam("info " + cell);
  EXPECT_EQ(t.status, 2) << t.output;
  EXPECT_NE(t.output.find("cell_0_0_0.gloamgi"), std::string::npos) << t.output;
  const CliRun tr = Gloam("render room --size 16x16 --quiet --no-output --gi " + cells);
  EXPECT_EQ(tr.status, 2) << tr.output;
  EXPECT_NE(tr.output.find("cell_0_0_0.gloamgi"), std::string::npos) << tr.output;
}

std::string FileBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A bake can be killed: its manifest says incomplete until the end, render --gi refuses such a
// folder (and one missing a cell near the camera, or mixing bakes), a re-run bakes only what is
// missing (the same bytes as a whole bake) and --force bakes everything again.
TEST(Cli, AKilledBakeIsRefusedThenResumed) {
  const fs::path dir = test::ScratchDir("cli-bake-resume");
  const fs::path cells = dir / "cells";
  const std::string bake = "bake room --out " + cells.string() + " --directions 16 --max-bounces 1";
  const CliRun first = Gloam(bake + " --quiet");
  ASSERT_EQ(first.status, 0) << first.output;
  const std::string manifest = FileBytes(cells / "bake.manifest");
  ASSERT_NE(manifest.find("complete 1\n"), std::string::npos) << manifest;
  const fs::path cell = cells / "cell_0_0_0.gloamgi";
  const std::string whole = FileBytes(cell);
  ASSERT_FALSE(whole.empty());
  auto render = [&](const std::string& name) {
    return Gloam("render room --gi " + cells.string() + " --size 16x9 --quiet --out " + (dir / (name + ".exr")).string());
  };
  ASSERT_EQ(render("whole").status, 0);

  // Killed halfway: a cell not written yet, the manifest as the bake wrote it when it started.
  fs::remove(cell);
  std::string incomplete = manifest;
  incomplete.replace(incomplete.find("complete 1"), 10, "complete 0");
  { std::ofstream(cells / "bake.manifest", std::ios::binary) << incomplete; }
  const CliRun killed = render("killed");
  EXPECT_EQ(killed.status, 2) << killed.output;
  EXPECT_NE(killed.output.find("holds an incomplete bake"), std::string::npos) << killed.output;
  EXPECT_FALSE(fs::exists(dir / "killed.exr"));

  // The re-run keeps the finished cells and bakes the missing one, to the same bytes.
  const CliRun resumed = Gloam(bake);
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("cell(s) in " + cells.string() + " are current"), std::string::npos) << resumed.output;
  EXPECT_NE(resumed.output.find("baked 1 cell(s)"), std::string::npos) << resumed.output;
  EXPECT_EQ(FileBytes(cell), whole);
  EXPECT_EQ(FileBytes(cells / "bake.manifest"), manifest);
  EXPECT_EQ(render("resumed").status, 0);

  // A complete manifest but the camera's cell gone.
  fs::remove(cell);
  const CliRun missing = render("missing");
  EXPECT_EQ(missing.status, 2) << missing.output;
  EXPECT_NE(missing.output.find("misses cell_0_0_0.gloamgi, a cell of its bake"), std::string::npos) << missing.output;

  // Another bake's cell (other settings, so another key) in its place.
  const fs::path other = dir / "other";
  const CliRun o = Gloam("bake room --out " + other.string() + " --directions 32 --max-bounces 1 --quiet --cells 0,0,0");
  ASSERT_EQ(o.status, 0) << o.output;
  fs::copy_file(other / "cell_0_0_0.gloamgi", cell);
  const CliRun mixed = render("mixed");
  EXPECT_EQ(mixed.status, 2) << mixed.output;
  EXPECT_NE(mixed.output.find("cell_0_0_0.gloamgi was made by another bake"), std::string::npos) << mixed.output;
  // A part bake (--cells) is incomplete by its manifest.
  const CliRun part = Gloam("render room --gi " + other.string() + " --size 16x9 --quiet --no-output");
  EXPECT_EQ(part.status, 2) << part.output;
  EXPECT_NE(part.output.find("holds an incomplete bake"), std::string::npos) << part.output;

  // The re-run replaces the foreign cell (not current) and keeps the rest; --force bakes all.
  const CliRun fixed = Gloam(bake);
  ASSERT_EQ(fixed.status, 0) << fixed.output;
  EXPECT_NE(fixed.output.find("baked 1 cell(s)"), std::string::npos) << fixed.output;
  EXPECT_EQ(FileBytes(cell), whole);
  // A resident cell the manifest does not list (a cell of an earlier bake of a larger scene).
  std::string unlisted = FileBytes(cells / "bake.manifest");
  const size_t at = unlisted.find("\n0 0 0\n");
  ASSERT_NE(at, std::string::npos) << unlisted;
  unlisted.erase(at + 1, 6);
  const size_t countAt = unlisted.find("cells ") + 6;
  const int count = std::stoi(unlisted.substr(countAt));
  unlisted.replace(countAt, std::to_string(count).size(), std::to_string(count - 1));
  { std::ofstream(cells / "bake.manifest", std::ios::binary) << unlisted; }
  const CliRun stray = render("stray");
  EXPECT_EQ(stray.status, 2) << stray.output;
  EXPECT_NE(stray.output.find("cell_0_0_0.gloamgi is not part of its bake"), std::string::npos) << stray.output;
  const CliRun forced = Gloam(bake + " --force");
  ASSERT_EQ(forced.status, 0) << forced.output;
  EXPECT_EQ(forced.output.find("are current"), std::string::npos) << forced.output;
  EXPECT_EQ(forced.output.find("baked 1 cell(s)"), std::string::npos) << forced.output;
  EXPECT_EQ(FileBytes(cell), whole);
  EXPECT_EQ(render("forced").status, 0);
}

}  // namespace
}  // namespace gloam

namespace gloam {
namespace {

// perf/harness.py end to end on a tiny setting: a cached reference, two sample counts, CSV and
// JSON written, and the error falling as 1/sqrt(spp) (1 -> 16 spp: RMSE / 4, accepted 2.5..6),
// for the AO reference and for the path-traced irradiance (sphere on a plane under a uniform sky:
// no caustics, whose rare large samples would need far more samples to show the rate).
TEST(Cli, HarnessWritesTheSpeedAgainstErrorTable) {
  const struct {
    std::string args, base;
  } cases[] = {
      {"--pass ao --size 48x27", "ao-48x27"},
      {"--pass irradiance --scene sphere-on-plane --reference-args '--sky 1,1,1 --max-bounces 3' --size 32x24",
       "irradiance-32x24"},
  };
  for (const auto& c : cases) {
    const fs::path dir = test::ScratchDir("cli-harness-" + c.base);
    const CliRun run = Harness(dir, c.args + " --spp 1,16 --reference-spp 512 --repeat 1");
    const std::string& out = run.output;
    ASSERT_EQ(run.status, 0) << out;
    std::ifstream csv(dir / (c.base + ".csv"));
    ASSERT_TRUE(csv) << out;
    std::string header, row1, row16;
    std::getline(csv, header);
    std::getline(csv, row1);
    std::getline(csv, row16);
    auto column = [&](const std::string& row, const std::string& name) {
      std::vector<std::string> names, cells;
      std::stringstream h(header), r(row);
      for (std::string cell; std::getline(h, cell, ',');) names.push_back(cell);
      for (std::string cell; std::getline(r, cell, ',');) cells.push_back(cell);
      for (size_t i = 0; i < names.size() && i < cells.size(); ++i)
        if (names[i] == name) return std::stod(cells[i]);
      ADD_FAILURE() << "no column " << name << " in " << header;
      return 0.0;
    };
    EXPECT_EQ(column(row1, "spp"), 1);
    EXPECT_EQ(column(row16, "spp"), 16);
    const double ratio = column(row1, "rmse") / column(row16, "rmse");
    EXPECT_GT(ratio, 2.5) << c.base << "\n" << out;
    EXPECT_LT(ratio, 6.0) << c.base << "\n" << out;
    EXPECT_TRUE(fs::exists(dir / (c.base + ".json")));
    EXPECT_FALSE(fs::is_empty(dir / "cache"));
  }
}

// Cases of the hostile-input probe of 2026-12-18 that the command line shows.
TEST(Cli, ProbeFindingsExitWithOneErrorLine) {
  const fs::path dir = test::ScratchDir("cli-probe");
  // A buffer the glTF names, present in the current directory but not in the scene's folder:
  // tinygltf used to fall back to "./secret.bin" and render it.
  fs::create_directories(dir / "scene");
  const std::vector<float> tri = {0, 0, -2, 1, 0, -2, 0, 1, -2};
  {
    std::ofstream(dir / "secret.bin", std::ios::binary).write(reinterpret_cast<const char*>(tri.data()), 36);
    std::ofstream(dir / "scene" / "b.gltf")
        << R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"secret.bin"}],)"
        << R"("bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,)"
        << R"("count":3,"type":"VEC3","min":[0,0,-2],"max":[1,1,-2]}],"meshes":[{"primitives":[{"attributes":)"
        << R"({"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})";
  }
  const CliRun cwd = Shell("cd " + dir.string() + " && " + std::string(GLOAM_EXE) +
                           " render scene/b.gltf --no-gi --size 16x9 --quiet --no-output");
  EXPECT_EQ(cwd.status, 2) << cwd.output;
  EXPECT_NE(cwd.output.find("secret.bin"), std::string::npos) << cwd.output;
  // A path longer than PATH_MAX: exit 2 and the system's reason (was exit 3 and a
  // std::filesystem exception's text).
  std::string deep = dir.string();
  while (deep.size() < 5000) deep += "/" + std::string(200, 'd');
  const CliRun longPath = Gloam("render " + deep + "/s.gltf --no-gi --quiet --no-output");
  EXPECT_EQ(longPath.status, 2) << longPath.output.substr(0, 300);
  EXPECT_NE(longPath.output.find("File name too long"), std::string::npos) << longPath.output.substr(0, 300);
  // One line, at most about 1,000 characters, whatever the message quotes.
  const CliRun named = Gloam("render '" + dir.string() + "/" + std::string(250, 'n') + "\n" + std::string(900, 'm') +
                             ".gltf' --quiet --no-output");
  EXPECT_EQ(named.status, 2);
  EXPECT_EQ(std::count(named.output.begin(), named.output.end(), '\n'), 1) << named.output;
  EXPECT_LT(named.output.size(), 1100u);
  EXPECT_NE(named.output.find("\\x0a"), std::string::npos) << named.output;

  // A GI folder whose listed cell is a folder, or whose manifest lists a cell twice.
  const fs::path gi = dir / "gi";
  ASSERT_EQ(Gloam("bake room --out " + gi.string() + " --directions 16 --max-bounces 1 --quiet").status, 0);
  auto render = [&] { return Gloam("render room --gi " + gi.string() + " --size 16x9 --quiet --no-output"); };
  fs::rename(gi / "cell_0_0_0.gloamgi", dir / "cell.keep");
  fs::create_directory(gi / "cell_0_0_0.gloamgi");
  CliRun r = render();
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("cell_0_0_0.gloamgi: is a folder, not a file"), std::string::npos) << r.output;
  fs::remove(gi / "cell_0_0_0.gloamgi");
  fs::rename(dir / "cell.keep", gi / "cell_0_0_0.gloamgi");
  ASSERT_EQ(render().status, 0);
  // The room's volume under another scene (was exit 0, only notes about the sun and sky).
  r = Gloam("render sphere-on-plane --gi " + gi.string() + " --size 16x9 --quiet --no-output");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("was baked from another scene"), std::string::npos) << r.output;
  std::string manifest;
  {
    std::ifstream in(gi / "bake.manifest");
    manifest.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string manifestText = manifest;
  const size_t first = manifest.find('\n', manifest.find("cells ")) + 1, second = manifest.find('\n', first) + 1;
  manifest.replace(second, manifest.find('\n', second) + 1 - second, manifest.substr(first, second - first));
  { std::ofstream(gi / "bake.manifest") << manifest; }
  r = render();
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("is listed twice"), std::string::npos) << r.output;
  { std::ofstream(gi / "bake.manifest") << manifestText; }
  ASSERT_EQ(render().status, 0);
  // A file named like a cell that no key makes (its x overflows 32 bits): was ignored.
  { std::ofstream(gi / "cell_4294967296_0_0.gloamgi") << "x"; }
  r = render();
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("cell_4294967296_0_0.gloamgi: is named like a GI cell and is not one"), std::string::npos)
      << r.output;

  // Two cameras of one name: --camera NAME picked the first silently.
  std::ofstream(dir / "scene" / "cams.gltf")
      << R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"tri.bin"}],)"
      << R"("bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,)"
      << R"("count":3,"type":"VEC3","min":[0,0,-2],"max":[1,1,-2]}],"meshes":[{"primitives":[{"attributes":)"
      << R"({"POSITION":0}}]}],"cameras":[{"name":"cam","type":"perspective","perspective":{"yfov":0.8,"znear":0.1}},)"
      << R"({"name":"cam","type":"perspective","perspective":{"yfov":0.5,"znear":0.1}}],)"
      << R"("nodes":[{"mesh":0},{"camera":0},{"camera":1,"translation":[0,0,1]}],"scenes":[{"nodes":[0,1,2]}]})";
  std::ofstream(dir / "scene" / "tri.bin", std::ios::binary).write(reinterpret_cast<const char*>(tri.data()), 36);
  const std::string cams = (dir / "scene" / "cams.gltf").string();
  r = Gloam("render " + cams + " --camera cam --no-gi --size 16x9 --quiet --no-output");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("2 cameras of " + cams + " are named 'cam' (indices 0, 1)"), std::string::npos) << r.output;
  EXPECT_EQ(Gloam("render " + cams + " --camera 1 --no-gi --size 16x9 --quiet --no-output").status, 0);
}

}  // namespace
}  // namespace gloam
