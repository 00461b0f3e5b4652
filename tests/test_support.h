// Helpers shared by the test suites.
#pragma once
#include <cstdlib>
#include <filesystem>
#include <string>

namespace gloam::test {

// The ../shared folder (real scenes), or "" when absent. GLOAM_SHARED_DIR overrides.
inline std::string SharedDir() {
  if (const char* e = std::getenv("GLOAM_SHARED_DIR")) return std::filesystem::is_directory(e) ? e : "";
  const std::string d = GLOAM_SHARED_DEFAULT;
  return std::filesystem::is_directory(d) ? d : "";
}

// A fresh, empty folder for files a test writes, below the build tree.
inline std::filesystem::path ScratchDir(const std::string& name) {
  std::filesystem::path p = std::filesystem::path(GLOAM_BINARY_DIR) / "test-scratch" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace gloam::test
