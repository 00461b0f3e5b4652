#include "core/output_file.h"

#include <signal.h>

#include <atomic>
#include <cstdio>
#include <mutex>

namespace gloam {
namespace {

namespace fs = std::filesystem;

// The registry: fixed slots, so the signal handler reads them without allocating or locking.
constexpr int kSlots = 64;
constexpr size_t kPathBytes = 4096;
char g_paths[kSlots][kPathBytes];
std::atomic<bool> g_used[kSlots];
std::mutex g_registry;

void RemoveRegistered(int sig) {
  for (int i = 0; i < kSlots; ++i)
    if (g_used[i].load(std::memory_order_acquire)) ::unlink(g_paths[i]);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

// The same file, or both missing and the same path once made absolute and normal.
bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(fs::absolute(a, ec), ec) == fs::weakly_canonical(fs::absolute(b, ec), ec);
}

}  // namespace

void RegisterTempFile(const std::string& path) {
  if (path.size() >= kPathBytes) return;
  std::lock_guard<std::mutex> lock(g_registry);
  for (int i = 0; i < kSlots; ++i)
    if (!g_used[i].load(std::memory_order_relaxed)) {
      std::memcpy(g_paths[i], path.c_str(), path.size() + 1);
      g_used[i].store(true, std::memory_order_release);
      return;
    }
}

void UnregisterTempFile(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_registry);
  for (int i = 0; i < kSlots; ++i)
    if (g_used[i].load(std::memory_order_relaxed) && path == g_paths[i]) {
      g_used[i].store(false, std::memory_order_release);
      return;
    }
}

void InstallOutputCleanup() {
  ::signal(SIGINT, RemoveRegistered);
  ::signal(SIGTERM, RemoveRegistered);
  ::signal(SIGXFSZ, SIG_IGN);
}

void WriteTextFile(const std::string& path, const std::string& text) {
  WriteAtomically(path, [&](const std::string& temp) {
    std::FILE* f = std::fopen(temp.c_str(), "wb");
    if (!f) throw InputError(path, "cannot create " + temp + ": " + ErrnoText(errno));
    const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fflush(f) == 0;
    const int err = errno;
    const bool closed = std::fclose(f) == 0;
    if (!wrote || !closed) throw InputError(path, "write failed: " + ErrnoText(wrote ? errno : err));
  });
}

OutputSet::~OutputSet() {
  std::error_code ec;
  for (const Entry& e : outputs_)
    if (!e.staged.empty()) {
      fs::remove(e.staged, ec);
      UnregisterTempFile(e.staged);
    }
}

void OutputSet::AddInput(const std::string& path) { inputs_.push_back(path); }

void OutputSet::Plan(const std::string& path, const std::string& option) {
  const fs::path p(path);
  if (path.empty() || p.filename().empty() || p.filename() == "." || p.filename() == "..")
    throw InputError(option, "\"" + path + "\" is not a file name");
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw InputError(option, path + " is a folder");
  for (const std::string& in : inputs_)
    if (SameFile(path, in)) throw InputError(option, path + " is an input of this command: writing it would destroy it");
  for (const Entry& o : outputs_)
    if (SameFile(path, o.path)) throw InputError(option, path + " is also the output of " + o.option);
  // Its folder: existing and writable, or one that can be made (the nearest existing ancestor is
  // a writable folder).
  fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  while (!dir.empty() && !fs::exists(dir, ec)) dir = dir.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec)) throw InputError(option, dir.string() + " is not a folder");
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(option, "folder " + dir.string() + " is not writable");
  outputs_.push_back({path, option, ""});
}

std::string OutputSet::Stage(const std::string& path) {
  for (Entry& e : outputs_)
    if (e.path == path) {
      const fs::path p(path);
      std::error_code ec;
      if (!p.parent_path().empty()) fs::create_directories(p.parent_path(), ec);
      // Hidden, per process, and with the target's extension (writers pick a format by it).
      std::string name = ".";
      name += p.filename().string();
      name += ".staged";
      name += std::to_string(::getpid());
      name += p.extension().string();
      e.staged = (p.parent_path() / name).string();
      RegisterTempFile(e.staged);
      return e.staged;
    }
  throw InputError(path, "an output that was not planned (internal)");
}

void OutputSet::Commit() {
  for (Entry& e : outputs_) {
    if (e.staged.empty()) continue;
    std::error_code ec;
    if (!fs::exists(e.staged, ec)) throw InputError(e.path, "was not written");
  }
  for (Entry& e : outputs_) {
    if (e.staged.empty()) continue;
    std::error_code ec;
    fs::rename(e.staged, e.path, ec);
    if (ec) throw InputError(e.path, "cannot move into place: " + ec.message());
    UnregisterTempFile(e.staged);
    e.staged.clear();
  }
}

}  // namespace gloam
