// Gloam's fuzz targets: one function per file reader, shared by the libFuzzer executables
// (fuzz_main.cc, the `fuzz` preset: clang, ASan + UBSan) and the corpus replay test
// (tests/fuzz/replay_test.cc, every build). fuzz/README.md says how to run them.
//
// Contract of every Fuzz* function: it feeds the bytes to the reader and returns normally both
// when the reader accepts them and when it refuses them with gloam::InputError (caught here).
// Anything else is a finding: another exception escapes to the caller, a broken invariant of an
// accepted input aborts (FuzzFail), a crash, a hang or a sanitizer report ends the process.
//
// Readers that take a path get the bytes written into a per-process scratch folder (under
// $TMPDIR, else /tmp: gloam-fuzz-<pid>/<target>/), which is emptied of the target's files
// before every input, so an input never sees files of an earlier one.
// The first call sets the process-wide memory budget (core/input_file.h) to kFuzzMemoryBudget.
#pragma once
#include <cstddef>
#include <cstdint>

namespace gloam::fuzz {

// Inputs that would need more are refused by Gloam's own size checks (InputError); libFuzzer's
// -rss_limit_mb (fuzz/run.sh) is set well above it.
constexpr uint64_t kFuzzMemoryBudget = uint64_t(256) << 20;

// Separates the files of a multi-file input (glTF + buffer + image, OBJ + MTL + texture).
constexpr char kPartSeparator[] = "\n@@@\n";

// glTF: the first part is the scene file, named scene.glb when it starts with the magic "glTF"
// or (when its first byte is neither '{' nor white space) that byte is odd, else scene.gltf;
// the optional second and third parts become b.bin and t.png beside it. LoadGltf.
void FuzzGltf(const uint8_t* data, size_t size);
// OBJ: parts scene.obj, m.mtl, t.png (the seeds say "mtllib m.mtl", "map_Kd t.png"). LoadObj.
void FuzzObj(const uint8_t* data, size_t size);
// cameras.json into an empty scene. LoadCamerasJson.
void FuzzCameras(const uint8_t* data, size_t size);
// The GI cell validator in memory: ValidateCell of the bytes as given, then of a copy whose
// version, totalBytes and checksum are made to match (so mutations reach the checks behind
// them, and seeds of an earlier format version still do). When
// the copy is valid, every node is found again through CellView::Find, every payload value of
// every found index is read, and Lookup and Sample run at fixed points: none may read out of
// bounds (the buffer is exactly the input's size) and every sample must be finite.
void FuzzGiCell(const uint8_t* data, size_t size);
// The GI cell file reader: the fixed-up copy (as above) written to a file, ReadCellFile, whose
// verdict must agree with ValidateCell's.
void FuzzGiFile(const uint8_t* data, size_t size);
// A GI folder's bake.manifest (lighting/gi_manifest.h): ReadGiManifest; an accepted manifest is
// written back and read again, and must give the same manifest.
void FuzzGiManifest(const uint8_t* data, size_t size);
// An EXR as `gloam compare` reads it: ReadExr, then (when it reads) ReadExrUint of its first
// channel; the planes must have the image's size.
void FuzzExr(const uint8_t* data, size_t size);

using FuzzFunction = void (*)(const uint8_t*, size_t);
struct FuzzTarget {
  const char* name;  // fuzz/corpus/<name>, fuzz/regressions/<name>, gloam_fuzz_<name>
  FuzzFunction run;
};
inline constexpr FuzzTarget kFuzzTargets[] = {
    {"gltf", FuzzGltf},       {"obj", FuzzObj},         {"cameras", FuzzCameras},
    {"gi_cell", FuzzGiCell},  {"gi_file", FuzzGiFile},  {"gi_manifest", FuzzGiManifest},
    {"exr", FuzzExr},
};

// Prints "gloam fuzz: invariant broken: <what>" and aborts (a finding).
[[noreturn]] void FuzzFail(const char* what);

}  // namespace gloam::fuzz
