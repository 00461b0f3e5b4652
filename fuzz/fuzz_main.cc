// The libFuzzer entry point of one target: GLOAM_FUZZ_TARGET is its name in targets.h's
// kFuzzTargets (fuzz/CMakeLists.txt builds gloam_fuzz_<name> for each).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "fuzz/targets.h"

#define GLOAM_FUZZ_STR2(x) #x
#define GLOAM_FUZZ_STR(x) GLOAM_FUZZ_STR2(x)

namespace {

gloam::fuzz::FuzzFunction gRun = nullptr;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* name = GLOAM_FUZZ_STR(GLOAM_FUZZ_TARGET);
  for (const gloam::fuzz::FuzzTarget& t : gloam::fuzz::kFuzzTargets)
    if (std::strcmp(t.name, name) == 0) gRun = t.run;
  if (!gRun) {
    std::fprintf(stderr, "gloam fuzz: no target named %s\n", name);
    std::abort();
  }
  // The loaders print warnings (a tinyobjloader or tinygltf warning) to std::cerr for many
  // inputs; silence them so libFuzzer's and the sanitizers' reports (written to fd 2
  // directly) stand out and the run is not slowed by terminal output.
  std::cerr.rdbuf(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  gRun(data, size);
  return 0;
}
