// Internal to gloam_io: write a file under a temporary name in its destination folder, then
// rename it into place, so a failure at any point leaves neither a partial file nor a stray temp
// file, and an existing file at `path` stays intact until the new one is complete (rename within
// one folder is atomic on POSIX file systems).
#pragma once
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include "core/error.h"

namespace gloam::io_detail {

// The temporary name: hidden, beside `path` (same file system, so rename cannot degrade to a
// copy), and unique per process so two programs writing the same output do not share one.
inline std::filesystem::path TempPathFor(const std::filesystem::path& path) {
  std::filesystem::path dir = path.parent_path();
  // Built by append: GCC 12 warns falsely (-Wrestrict) about "." + std::string.
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp";
  name += std::to_string(::getpid());
  return dir / name;
}

// Calls write(tempPath) (which throws InputError or anything else on failure), then renames the
// temp file to `path`. Any exception removes the temp file; non-InputError exceptions become
// InputError(path, ...) so callers see one error type.
template <class WriteFn>
void WriteAtomically(const std::string& path, WriteFn&& write) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (target.filename().empty()) throw InputError(path, "not a file name");
  const fs::path dir = target.parent_path();
  std::error_code ec;
  if (!dir.empty() && !fs::is_directory(dir, ec))
    throw InputError(path, "folder " + dir.string() + " does not exist");
  const fs::path temp = TempPathFor(target);
  try {
    write(temp.string());
    fs::rename(temp, target);  // throws filesystem_error (e.g. target is a folder)
  } catch (const InputError&) {
    fs::remove(temp, ec);
    throw;
  } catch (const std::exception& e) {
    fs::remove(temp, ec);
    throw InputError(path, std::string("cannot write: ") + e.what());
  }
}

// errno as text, for "cannot create" messages.
inline std::string ErrnoText(int err) { return std::strerror(err); }

}  // namespace gloam::io_detail
