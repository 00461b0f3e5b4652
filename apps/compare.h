// gloam compare: image metrics of one EXR layer of a test image against a reference, a heat map
// of the error, and the numbers as JSON. Definitions of the metrics: metrics/metrics.h; of the heat
// map: metrics/heatmap.h.
#pragma once
#include <string>
#include <vector>

namespace gloam {

// The text of `gloam compare --help`.
extern const char* const kCompareUsage;

// args are the arguments after "compare". Prints the metrics table to stdout and returns 0
// (--help: prints kCompareUsage and returns 0). Bad input (a missing or unreadable file, a missing
// layer, images of different sizes, an unknown option or bad value, a mask selecting no pixels)
// throws InputError naming the file or option; nothing is written in that case.
int RunCompare(const std::vector<std::string>& args);

}  // namespace gloam
