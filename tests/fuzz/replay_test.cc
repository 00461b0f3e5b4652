// Replays every file of fuzz/corpus/<target>/ and fuzz/regressions/<target>/ (past findings,
// minimised) through the fuzz target's code (fuzz/targets.h): no exception other than
// InputError may escape (a crash or an abort fails the test too), and no input may take long.
// New files are picked up without reconfiguring. fuzz/README.md says how the folders are made.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/targets.h"

namespace gloam {
namespace fuzz {
// The target's name in test names and messages (found by GoogleTest through the argument's namespace).
void PrintTo(const FuzzTarget& target, std::ostream* os) { *os << target.name; }
}  // namespace fuzz
namespace {

namespace fs = std::filesystem;

// A single input slower than this is a finding (libFuzzer's limit in fuzz/run.sh is 10 s; this
// build is not instrumented, so it is far faster).
constexpr double kMaxSecondsPerInput = 5.0;

std::vector<fs::path> Inputs(const std::string& target) {
  std::vector<fs::path> files;
  for (const char* folder : {"corpus", "regressions"}) {
    const fs::path dir = fs::path(GLOAM_FUZZ_DIR) / folder / target;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file() && e.path().filename().string().rfind("README", 0) != 0) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Silences the loaders' warnings on std::cerr while an input runs.
class QuietCerr {
 public:
  QuietCerr() : old_(std::cerr.rdbuf(nullptr)) {}
  ~QuietCerr() {
    std::cerr.rdbuf(old_);
    std::cerr.clear();
  }

 private:
  std::streambuf* old_;
};

class FuzzReplay : public testing::TestWithParam<fuzz::FuzzTarget> {};

TEST_P(FuzzReplay, EveryCorpusAndRegressionInput) {
  const fuzz::FuzzTarget& target = GetParam();
  const std::vector<fs::path> files = Inputs(target.name);
  ASSERT_FALSE(files.empty()) << "no inputs in " << GLOAM_FUZZ_DIR << "/corpus/" << target.name;
  double total = 0;
  for (const fs::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto start = std::chrono::steady_clock::now();
    try {
      QuietCerr quiet;
      target.run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    } catch (const std::exception& e) {
      ADD_FAILURE() << f.string() << ": an exception other than InputError escaped: " << e.what();
    } catch (...) {
      ADD_FAILURE() << f.string() << ": a non-standard exception escaped";
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    total += seconds;
    EXPECT_LT(seconds, kMaxSecondsPerInput) << f.string() << " took " << seconds << " s";
  }
  std::cout << target.name << ": " << files.size() << " inputs in " << total << " s\n";
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzReplay, testing::ValuesIn(fuzz::kFuzzTargets),
                         [](const testing::TestParamInfo<fuzz::FuzzTarget>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace gloam
