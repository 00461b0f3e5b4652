// Parsing of the option values the command-line tools share. Each parser throws InputError
// naming the option and the bad value.
#pragma once
#include <initializer_list>
#include <string>
#include <vector>

#include "apps/args.h"
#include "scene/scene.h"
#include "simd/simd.h"

namespace gloam::cli {


void ParseSize(const std::string& option, const std::string& text, int* width, int* height);
int ParseThreads(const std::string& option, const std::string& text);
// An integer in [lo, hi].
int ParseIntIn(const std::string& option, const std::string& text, int lo, int hi);
// Comma-separated finite numbers, e.g. "0.3,0.8,0.5"; the count must be one of `counts`.
std::vector<double> ParseNumbers(const std::string& option, const std::string& text, std::initializer_list<size_t> counts);
Isa ParseIsaOption(const std::string& option, const std::string& text);
// A camera by name or index into scene.cameras; "" picks the first (or a default view of the
// scene's bounds when it has none). A name that several cameras share is an error.
Camera PickCamera(const Scene& scene, const std::string& option, const std::string& text);

}  // namespace gloam::cli
