// Command-line word cursor shared by the gloam subcommands (header-only: gloam_compare uses it
// without the renderer's libraries).
#pragma once
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/error.h"

namespace gloam::cli {

// Walks command-line words: for (ArgCursor c(args); c.Next();) { if (c.Arg() == "--x") x = c.Value(); }
class ArgCursor {
 public:
  explicit ArgCursor(const std::vector<std::string>& args) : args_(args) {}
  bool Next() { return ++next_ <= args_.size(); }
  const std::string& Arg() const { return args_[next_ - 1]; }
  // The word after the current option; throws InputError naming the option when there is none.
  std::string Value() {
    if (next_ >= args_.size()) throw InputError(Arg(), "needs a value");
    return args_[next_++];
  }

 private:
  const std::vector<std::string>& args_;
  size_t next_ = 0;
};

// A finite number written in decimal ("0.5", "-2", "1e-3"), the whole word: strtod alone also
// reads hex ("0x10" is 16), "inf", "nan" and leading spaces, none of which an option means.
inline bool ParseDecimal(const std::string& text, double* x) {
  if (text.empty() || text.find_first_not_of("0123456789+-.eE") != std::string::npos) return false;
  errno = 0;
  char* end = nullptr;
  *x = std::strtod(text.c_str(), &end);
  return *end == '\0' && end != text.c_str() && errno != ERANGE && std::isfinite(*x);
}

}  // namespace gloam::cli
