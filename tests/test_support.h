// Helpers shared by the test suites.
#pragma once
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace gloam::test {

// A deterministic 32-bit integer hash (for test data that differs at every pixel).
inline uint32_t Hash32(uint32_t a) {
  a ^= a >> 16;
  a *= 0x7feb352dU;
  a ^= a >> 15;
  a *= 0x846ca68bU;
  a ^= a >> 16;
  return a;
}

// The ../shared folder (real scenes), or "" when absent. GLOAM_SHARED_DIR overrides.
inline std::string SharedDir() {
  if (const char* e = std::getenv("GLOAM_SHARED_DIR")) return std::filesystem::is_directory(e) ? e : "";
  const std::string d = GLOAM_SHARED_DEFAULT;
  return std::filesystem::is_directory(d) ? d : "";
}

// A fresh, empty folder for files a test writes, below the build tree. It lies inside a folder
// named after the running test, so tests that ctest runs at the same time never share (or remove)
// each other's folders even when they pass the same `name`.
inline std::filesystem::path ScratchDir(const std::string& name) {
  std::filesystem::path p = std::filesystem::path(GLOAM_BINARY_DIR) / "test-scratch";
  if (const ::testing::TestInfo* t = ::testing::UnitTest::GetInstance()->current_test_info())
    p /= std::string(t->test_suite_name()) + "." + t->name();
  p /= name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace gloam::test
