// How Gloam writes files (README, "Output guarantee"):
// - Every file is written under a temporary name beside its destination (same file system, so the
//   rename cannot degrade to a copy), checked on close (a full disk, a file-size limit or any
//   write error is an InputError naming the file, never a short or 0-byte file), then renamed
//   into place: an existing file stays intact until the new one is complete.
// - A command's outputs form an OutputSet: every path is checked before the work starts (a file
//   name in a folder that exists or can be made, not a folder, not one of the command's inputs,
//   not another output), every file is staged, and the set is renamed into place only when all
//   are complete; a failure leaves none of them.
// - Temporary files are registered while they exist: SIGINT and SIGTERM remove them before the
//   process ends (InstallOutputCleanup, once, in main).
// Thread safety: the registry is locked; OutputSet is for one thread.
#pragma once
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "core/error.h"

namespace gloam {

// Registers a temporary file for removal on SIGINT / SIGTERM (at most 64 at a time; paths up to
// 4095 bytes); Unregister when it is renamed or removed.
void RegisterTempFile(const std::string& path);
void UnregisterTempFile(const std::string& path);
// Installs the handlers (removing the registered files, then the default action) and ignores
// SIGXFSZ, so a file-size limit makes writes fail with EFBIG instead of killing the process.
void InstallOutputCleanup();

// The temporary name: hidden, beside `path`, unique per process.
inline std::filesystem::path TempPathFor(const std::filesystem::path& path) {
  std::filesystem::path dir = path.parent_path();
  // Built by append: GCC 12 warns falsely (-Wrestrict) about "." + std::string.
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp";
  name += std::to_string(::getpid());
  return dir / name;
}

// errno as text, for "cannot create" messages.
inline std::string ErrnoText(int err) { return std::strerror(err); }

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
  if (!dir.empty() && !fs::is_directory(dir, ec)) throw InputError(path, "folder " + dir.string() + " does not exist");
  const fs::path temp = TempPathFor(target);
  RegisterTempFile(temp.string());
  try {
    write(temp.string());
    fs::rename(temp, target);  // throws filesystem_error (e.g. target is a folder)
    UnregisterTempFile(temp.string());
  } catch (const InputError&) {
    fs::remove(temp, ec);
    UnregisterTempFile(temp.string());
    throw;
  } catch (const std::exception& e) {
    fs::remove(temp, ec);
    UnregisterTempFile(temp.string());
    throw InputError(path, std::string("cannot write: ") + e.what());
  }
}

// `text` as the whole file `path`, atomically, every write and the close checked.
void WriteTextFile(const std::string& path, const std::string& text);

// The outputs of one command (above).
class OutputSet {
 public:
  OutputSet() = default;
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();  // removes what was staged and not committed

  // A file the command reads: no output may be it.
  void AddInput(const std::string& path);
  // Checks `path` (given by `option`) now, before any work; throws InputError(option, ...).
  void Plan(const std::string& path, const std::string& option);
  // Where to write planned `path` (a hidden name in its folder; the folder is made if needed).
  std::string Stage(const std::string& path);
  // Stages planned `path` and calls write(stagedPath); an InputError it throws is thrown again
  // naming `path`, not the staged name.
  template <class WriteFn>
  void Write(const std::string& path, WriteFn&& write) {
    const std::string staged = Stage(path);
    try {
      write(staged);
    } catch (const InputError& e) {
      std::string what = e.what();
      if (what.compare(0, staged.size() + 2, staged + ": ") == 0) what = what.substr(staged.size() + 2);
      throw InputError(path, what);
    }
  }
  // Renames every staged file into place. A file that was planned but not staged is not made.
  void Commit();

 private:
  struct Entry {
    std::string path, option, staged;
  };
  std::vector<std::string> inputs_;
  std::vector<Entry> outputs_;
};

}  // namespace gloam
