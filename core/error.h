// Errors about untrusted input (scene files, images, options). Loaders and the CLI throw
// InputError naming the file or option and what is wrong; apps catch it at the boundary, print
// the message and exit non-zero. Kernels never throw.
#pragma once
#include <cstdio>
#include <stdexcept>
#include <string>

namespace gloam {

class InputError : public std::runtime_error {
 public:
  // `where` is a file path or an option name; `what` says what is wrong with it.
  InputError(const std::string& where, const std::string& what)
      : std::runtime_error(where + ": " + what) {}
};

// A number for a message, in 6 significant digits ("-0.5", "3e+38", "1e-300"): std::to_string
// prints 3e38 with 39 digits and 1e-300 as 0.000000.
inline std::string MessageNumber(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", x);
  return text;
}

}  // namespace gloam
