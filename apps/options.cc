#include "apps/options.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/error.h"
#include "raster/fixed_point.h"

namespace gloam::cli {

namespace {
bool ParseInt(const std::string& s, long long* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtoll(s.c_str(), &end, 10);
  return *end == '\0';
}
}  // namespace

void ParseSize(const std::string& option, const std::string& text, int* width, int* height) {
  const size_t x = text.find('x');
  long long w = 0, h = 0;
  if (x == std::string::npos || !ParseInt(text.substr(0, x), &w) || !ParseInt(text.substr(x + 1), &h))
    throw InputError(option, "expected WIDTHxHEIGHT, e.g. 1280x720, got '" + text + "'");
  if (w < 1 || h < 1 || w > raster::kMaxImageSize || h > raster::kMaxImageSize)
    throw InputError(option, "width and height must be from 1 to " + std::to_string(raster::kMaxImageSize) +
                                 ", got '" + text + "'");
  *width = int(w);
  *height = int(h);
}

int ParseThreads(const std::string& option, const std::string& text) {
  long long n = 0;
  if (!ParseInt(text, &n) || n < 1 || n > 1024)
    throw InputError(option, "expected a thread count from 1 to 1024, got '" + text + "'");
  return int(n);
}

int ParseIntIn(const std::string& option, const std::string& text, int lo, int hi) {
  long long n = 0;
  if (!ParseInt(text, &n) || n < lo || n > hi)
    throw InputError(option, "expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", got '" + text + "'");
  return int(n);
}

std::vector<double> ParseNumbers(const std::string& option, const std::string& text,
                                 std::initializer_list<size_t> counts) {
  std::vector<double> v;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string word = text.substr(start, comma - start);
    double x = 0;
    if (!ParseDecimal(word, &x)) throw InputError(option, "expected numbers separated by commas, got '" + text + "'");
    v.push_back(x);
    start = comma + 1;
  }
  for (size_t c : counts)
    if (v.size() == c) return v;
  std::string expected;
  for (size_t c : counts) expected += (expected.empty() ? "" : " or ") + std::to_string(c);
  throw InputError(option, "expected " + expected + " numbers, got " + std::to_string(v.size()) + " in '" + text + "'");
}

Isa ParseIsaOption(const std::string& option, const std::string& text) {
  Isa isa;
  if (!ParseIsa(text, &isa)) throw InputError(option, "expected best, avx3, avx2, sse4 or scalar, got '" + text + "'");
  return isa;
}

Camera PickCamera(const Scene& scene, const std::string& option, const std::string& text) {
  if (text.empty()) {
    if (!scene.cameras.empty()) return scene.cameras[0];
    // No camera: look at the scene's bounds from +z, a little above.
    Bounds3 b;
    for (const Instance& in : scene.instances) {
      const Mesh& m = scene.meshes[in.mesh];
      for (int c = 0; c < 8; ++c) {
        const glm::dvec4 p = in.worldFromObject * glm::dvec4(c & 1 ? m.bounds.hi.x : m.bounds.lo.x,
                                                            c & 2 ? m.bounds.hi.y : m.bounds.lo.y,
                                                            c & 4 ? m.bounds.hi.z : m.bounds.lo.z, 1.0);
        b.Extend(vec3(p));
      }
    }
    if (b.Empty()) b.Extend(vec3(0));
    const dvec3 centre = (dvec3(b.lo) + dvec3(b.hi)) * 0.5;
    const double radius = std::max(1e-3, glm::length(dvec3(b.hi) - dvec3(b.lo)) * 0.5);
    const double fov = 50.0;
    const double dist = radius / std::sin(fov * 0.5 * 3.14159265358979 / 180.0);
    return Camera::LookAt("auto", centre + dvec3(0, 0.3 * radius, dist), centre, {0, 1, 0}, fov,
                          std::max(1e-4, dist * 1e-3));
  }
  // A name two cameras share picks neither: exporters number unnamed cameras alike, and the
  // first one may not be the view the user means.
  std::vector<size_t> named;
  for (size_t i = 0; i < scene.cameras.size(); ++i)
    if (scene.cameras[i].name == text) named.push_back(i);
  if (named.size() == 1) return scene.cameras[named[0]];
  if (named.size() > 1) {
    std::string list;
    for (size_t i : named) list += (list.empty() ? "" : ", ") + std::to_string(i);
    throw InputError(option, std::to_string(named.size()) + " cameras of " + scene.name + " are named '" + text +
                                 "' (indices " + list + "): pick one by its index");
  }
  long long idx = -1;
  if (ParseInt(text, &idx) && idx >= 0 && idx < (long long)scene.cameras.size()) return scene.cameras[size_t(idx)];
  std::string names;
  for (size_t i = 0; i < scene.cameras.size(); ++i)
    names += (i ? ", " : "") + std::to_string(i) + " '" + scene.cameras[i].name + "'";
  throw InputError(option, "no camera '" + text + "' in " + scene.name +
                               (names.empty() ? " (it has no cameras)" : "; it has: " + names));
}

}  // namespace gloam::cli
