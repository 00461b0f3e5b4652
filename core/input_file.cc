#include "core/input_file.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

std::string Megabytes(double bytes) {
  char b[64];
  std::snprintf(b, sizeof b, "%.0f MB", std::ceil(bytes / 1e6));
  return b;
}

// `p` lies in `folder` (both absolute and free of links, "." and ".."), or is it.
bool IsInside(const fs::path& p, const fs::path& folder) {
  auto f = folder.begin(), q = p.begin();
  for (; f != folder.end(); ++f, ++q) {
    if (f->empty()) continue;  // a trailing separator
    if (q == p.end() || *q != *f) return false;
  }
  return true;
}

}  // namespace

InputPolicy& GlobalInputPolicy() {
  static InputPolicy policy;
  return policy;
}

uint64_t DefaultMemoryBudget() {
  const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || pageSize <= 0) return 8ull << 30;
  return uint64_t(pages) / 4 * 3 * uint64_t(pageSize);
}

uint64_t MemoryBudget() {
  const uint64_t b = GlobalInputPolicy().maxMemoryBytes;
  return b ? b : DefaultMemoryBudget();
}

std::string ResolveInside(const std::string& folder, const std::string& uri, const std::string& referrer,
                          const std::string& what) {
  const fs::path u(uri);
  const fs::path base = folder.empty() ? fs::path(".") : fs::path(folder);
  const fs::path joined = u.is_absolute() ? u : base / u;
  if (GlobalInputPolicy().allowOutsidePaths) return joined.string();
  if (u.is_absolute())
    throw InputError(referrer, what + " names the absolute path \"" + uri +
                                   "\": files a scene names must lie in its folder (--allow-outside-paths lifts this)");
  std::error_code ec;
  const fs::path canonicalBase = fs::weakly_canonical(fs::absolute(base, ec), ec);
  const fs::path canonical = fs::weakly_canonical(fs::absolute(joined, ec), ec);
  if (ec || !IsInside(canonical, canonicalBase))
    throw InputError(referrer, what + " \"" + uri + "\" leads outside the scene's folder " + canonicalBase.string() +
                                   " (through \"..\" or a link): files a scene names must lie in its folder "
                                   "(--allow-outside-paths lifts this)");
  return joined.string();
}

uint64_t CheckRegularFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || st.type() == fs::file_type::not_found) throw InputError(path, "file not found");
  if (st.type() == fs::file_type::directory) throw InputError(path, "is a folder, not a file");
  if (st.type() != fs::file_type::regular)
    throw InputError(path, "is not a regular file (a FIFO, device or socket): Gloam reads regular files only");
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path, "cannot read its size: " + ec.message());
  return uint64_t(size);
}

std::vector<unsigned char> ReadInputFile(const std::string& path) {
  const uint64_t size = CheckRegularFile(path);
  CheckAllocation(double(size), path, "the file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  std::vector<unsigned char> bytes(static_cast<size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size)))
    throw InputError(path, "read error (the file changed or is unreadable)");
  return bytes;
}

std::string AllocationProblem(double bytes, const std::string& field) {
  const uint64_t budget = MemoryBudget();
  if (bytes <= double(budget)) return "";
  return field + ": " + Megabytes(bytes) + " needed, more than the memory budget of " + Megabytes(double(budget)) +
         " (--max-memory MB changes it)";
}

void CheckAllocation(double bytes, const std::string& file, const std::string& field) {
  if (const std::string p = AllocationProblem(bytes, field); !p.empty()) throw InputError(file, p);
}

int JsonNestingDepth(const char* text, size_t size, int limit) {
  int depth = 0, deepest = 0;
  bool inString = false;
  for (size_t i = 0; i < size; ++i) {
    const char c = text[i];
    if (inString) {
      if (c == '\\') ++i;
      else if (c == '"') inString = false;
      continue;
    }
    if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      if (++depth > deepest) deepest = depth;
      if (deepest > limit) return limit + 1;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

}  // namespace gloam
