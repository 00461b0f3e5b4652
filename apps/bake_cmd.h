// `gloam bake` (the GI volume's cells, Embree) and `gloam info` (a cell file's header, counts and
// memory by level, validated).
#pragma once
#include <string>
#include <vector>

namespace gloam::cli {
// Throw InputError for bad options or input; return the exit status otherwise.
int RunBake(const std::vector<std::string>& args);
int RunInfo(const std::vector<std::string>& args);
}  // namespace gloam::cli
