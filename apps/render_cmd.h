// `gloam render` (the lit frame, frame/frame.h).
#pragma once
#include <string>
#include <vector>

namespace gloam::cli {
// Throws InputError for bad options or input; returns the exit status otherwise.
int RunRender(const std::vector<std::string>& args);
}  // namespace gloam::cli
