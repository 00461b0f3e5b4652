// `gloam reference`: ground truth traced with Embree (reference/reference.h).
#pragma once
#include <string>
#include <vector>

namespace gloam::cli {
// Throws InputError for bad options or input; returns the exit status otherwise.
int RunReference(const std::vector<std::string>& args);
}  // namespace gloam::cli
