// Errors about untrusted input (scene files, images, options). Loaders and the CLI throw
// InputError naming the file or option and what is wrong; apps catch it at the boundary, print
// the message and exit non-zero. Kernels never throw.
#pragma once
#include <stdexcept>
#include <string>

namespace gloam {

class InputError : public std::runtime_error {
 public:
  // `where` is a file path or an option name; `what` says what is wrong with it.
  InputError(const std::string& where, const std::string& what)
      : std::runtime_error(where + ": " + what) {}
};

}  // namespace gloam
