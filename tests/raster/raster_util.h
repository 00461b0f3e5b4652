// Shared helpers of the rasterizer tests.
#pragma once
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "core/gbuffer.h"
#include "scene/builtin.h"

namespace gloam::test {

// Compares every plane of two G-buffers bit for bit; returns "" or a description of the first
// difference.
inline std::string DiffGBuffers(GBuffer& a, GBuffer& b) {
  if (a.width != b.width || a.height != b.height) return "sizes differ";
  const char* names[] = {"depth", "normalX", "normalY", "normalZ", "albedoR", "albedoG", "albedoB", "roughness", "metalness"};
  auto fa = a.floatPlanes(), fb = b.floatPlanes();
  for (size_t p = 0; p < fa.size(); ++p)
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x) {
        const float va = fa[p]->at(x, y), vb = fb[p]->at(x, y);
        if (std::memcmp(&va, &vb, 4) != 0)
          return std::string(names[p]) + " differs at (" + std::to_string(x) + ", " + std::to_string(y) +
                 "): " + std::to_string(va) + " vs " + std::to_string(vb);
      }
  const char* idNames[] = {"materialId", "instanceId", "primitiveId"};
  auto ia = a.idPlanes(), ib = b.idPlanes();
  for (size_t p = 0; p < ia.size(); ++p)
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x)
        if (ia[p]->at(x, y) != ib[p]->at(x, y))
          return std::string(idNames[p]) + " differs at (" + std::to_string(x) + ", " + std::to_string(y) + ")";
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      if (a.coverage.at(x, y) != b.coverage.at(x, y)) return "coverage differs at (" + std::to_string(x) + ", " + std::to_string(y) + ")";
  return "";
}

inline uint64_t CoveredPixels(const GBuffer& g) {
  uint64_t n = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) n += g.coverage.at(x, y);
  return n;
}

// A tiny deterministic generator for test transforms.
struct TestRng {
  uint64_t s;
  explicit TestRng(uint64_t seed) : s(seed * 0x9E3779B97F4A7C15ull + 1) {}
  double Next() {  // [0, 1)
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return double(s >> 11) / 9007199254740992.0;
  }
};

}  // namespace gloam::test
