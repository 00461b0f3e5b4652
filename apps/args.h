// Command-line word cursor shared by the gloam subcommands (header-only: gloam_compare uses it
// without the renderer's libraries).
#pragma once
#include <string>
#include <vector>

#include "core/error.h"
#include "core/input_file.h"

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

using gloam::ParseDecimal;  // core/input_file.h

}  // namespace gloam::cli
