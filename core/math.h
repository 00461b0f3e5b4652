// Math types shared by every module: GLM, with names that carry their space.
// Matrices are column-major (GLM), named aFromB: `viewFromWorld * pWorld` gives a view-space point.
// World space: right-handed, +Y up, metres (the glTF frame). View space: camera at the origin
// looking down -Z, +Y up, +X right. Clip space: reversed Z (see core/gbuffer.h).
#pragma once
#define GLM_FORCE_XYZW_ONLY
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace gloam {
using glm::dmat3;
using glm::dmat4;
using glm::dvec3;
using glm::ivec2;
using glm::mat3;
using glm::mat4;
using glm::vec2;
using glm::vec3;
using glm::vec4;

struct Bounds3 {
  vec3 lo{1e30f}, hi{-1e30f};
  void Extend(vec3 p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  bool Empty() const { return lo.x > hi.x; }
};
}  // namespace gloam
