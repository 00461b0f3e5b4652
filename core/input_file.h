// The rules for every file Gloam reads (README, "Input rules"), in one place:
// - A file a scene names (a glTF buffer or image URI, an OBJ's mtllib or map_Kd) resolves inside
//   the folder of the file that names it: no absolute path, no ".." out of it, no symbolic link
//   that leads out (the path is compared after resolving links). InputPolicy::allowOutsidePaths
//   (`--allow-outside-paths`) lifts this for users who keep textures elsewhere.
// - Only regular files are opened: a folder, a FIFO (which would block forever), a device or a
//   socket is an error naming the path.
// - Sizes are checked before reading, and every count, image dimension and byte length a file
//   asks to allocate is checked against the memory budget first (InputPolicy::maxMemoryBytes,
//   `--max-memory MB`; default three quarters of the machine's memory): an error names the file,
//   the field and the size it would need, where the allocator would otherwise fail or the OOM
//   killer strike.
// - Numbers in text (OBJ and MTL components, option values) are decimal: ParseDecimal.
// Thread safety: the policy is process-wide, set once by the CLI before anything is loaded; the
// functions are safe to call from any thread.
#pragma once
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

namespace gloam {

// A finite number written in decimal ("0.5", "-2", "1e-3"), the whole word: strtod alone also
// reads hex ("0x10" is 16; tinyobjloader reads "0x2" as 0), "inf", "nan" and leading spaces,
// none of which a file or an option means. Underflow is accepted (as strtod rounds it).
inline bool ParseDecimal(const std::string& word, double* x) {
  if (word.empty() || word.find_first_not_of("0123456789+-.eE") != std::string::npos) return false;
  char* end = nullptr;
  *x = std::strtod(word.c_str(), &end);
  return *end == '\0' && end != word.c_str() && std::isfinite(*x);
}

struct InputPolicy {
  bool allowOutsidePaths = false;
  uint64_t maxMemoryBytes = 0;  // 0: DefaultMemoryBudget()
  bool allowEmptyScene = false;  // a scene file with no triangle loads (`--allow-empty`)
};
// The policy in force (set it before loading anything).
InputPolicy& GlobalInputPolicy();
// Three quarters of the machine's physical memory (8 GiB when it cannot be read).
uint64_t DefaultMemoryBudget();
// The budget in force, in bytes.
uint64_t MemoryBudget();

// The path of `uri` (a relative path as written in the file `referrer`, already percent-decoded)
// inside `folder`, the folder of `referrer`. Throws InputError(referrer, ...) naming `what` (e.g.
// "image 3") and the URI when it leaves the folder and the policy does not allow that.
std::string ResolveInside(const std::string& folder, const std::string& uri, const std::string& referrer,
                          const std::string& what);

// Throws InputError(path, ...) unless `path` is a regular file (after following links).
// Returns its size in bytes.
uint64_t CheckRegularFile(const std::string& path);

// The whole file: a regular file no larger than the memory budget. Throws InputError(path, ...).
std::vector<unsigned char> ReadInputFile(const std::string& path);

// Throws InputError(file, ...) when `bytes` (what `field` would make Gloam allocate) exceeds the
// memory budget; the message names the field, the size and the budget. AllocationProblem: that
// message, or "" within the budget (for callbacks that must not throw).
void CheckAllocation(double bytes, const std::string& file, const std::string& field);
std::string AllocationProblem(double bytes, const std::string& field);

// The deepest nesting of JSON arrays and objects in `text` (strings skipped), stopping once it
// exceeds `limit` (returns limit + 1 then). JSON parsers recurse per level: a file nesting
// thousands of levels would overflow the stack.
int JsonNestingDepth(const char* text, size_t size, int limit);
constexpr int kMaxJsonNesting = 256;

}  // namespace gloam
