// Pixel centres, NDC and world positions from the G-buffer's reversed-Z depth: the one home of
// these per-pixel helpers (scalar); simd/pixel-inl.h has their Highway twins (same operations in
// the same order, so every target gives these bits).
//
// Conventions (core/gbuffer.h, core/camera.h): pixel (x, y) has its centre at (x + 0.5, y + 0.5),
// y down; NDC x = (x + 0.5) (2 / W) - 1 and y = (y + 0.5) (-2 / H) + 1 (up); depth d is reversed Z.
// World point: h = worldFromClip (ndcX, ndcY, d, 1), each row summed ((m0 x + m4 y) + m8 d) + m12,
// then h.xyz * (1 / h.w), with worldFromClip = inverse(clipFromWorld) computed in double and
// rounded once to float (column-major, WorldFromClipFloat).
// Thread safety: pure functions.
#pragma once
#include <cmath>

#include "core/camera.h"

namespace gloam {

inline float PixelNdcX(int x, int width) { return (float(x) + 0.5f) * (2.0f / float(width)) - 1.0f; }
inline float PixelNdcY(int y, int height) { return (float(y) + 0.5f) * (-2.0f / float(height)) + 1.0f; }

inline vec3 PixelWorld(const float* m, float ndcX, float ndcY, float depth) {
  float h[4];
  for (int r = 0; r < 4; ++r) h[r] = ((m[r] * ndcX + m[4 + r] * ndcY) + m[8 + r] * depth) + m[12 + r];
  const float inv = 1.0f / h[3];
  return vec3(h[0] * inv, h[1] * inv, h[2] * inv);
}

// inverse(frame.clipFromWorld) in double, rounded once to float, column-major.
inline void WorldFromClipFloat(const FrameContext& frame, float out[16]) {
  const dmat4 m = glm::inverse(frame.clipFromWorld);
  for (int col = 0; col < 4; ++col)
    for (int r = 0; r < 4; ++r) out[4 * col + r] = float(m[col][r]);
}

// The camera's position in world space (perspective and orthographic cameras alike: the view
// origin; for an orthographic camera the view direction is what matters, see ViewRule).
inline vec3 CameraPosition(const FrameContext& frame) { return vec3(glm::inverse(frame.viewFromWorld)[3]); }

// The unit direction from a surface point towards the viewer (the BSDF's v): for a perspective
// camera normalize(eye - p), with s (1 / sqrt(max(s.s, 1e-20))); for orthographic and Matrix
// cameras the constant direction against the view axis (Matrix: its clip z towards the viewer).
struct ViewRule {
  bool perspective = true;
  float eye[3] = {}, towards[3] = {0, 0, 1};
};
inline ViewRule MakeViewRule(const FrameContext& frame) {
  ViewRule r;
  r.perspective = frame.camera.projection == Camera::Projection::Perspective;
  const vec3 eye = CameraPosition(frame);
  for (int k = 0; k < 3; ++k) r.eye[k] = eye[k];
  // World direction of clip +z (towards the near plane, the viewer, in reversed Z).
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  const glm::dvec4 a = worldFromClip * glm::dvec4(0, 0, 1, 1), b = worldFromClip * glm::dvec4(0, 0, 0.5, 1);
  const dvec3 d = glm::normalize(dvec3(a) / a.w - dvec3(b) / b.w);
  for (int k = 0; k < 3; ++k) r.towards[k] = float(d[k]);
  return r;
}
inline vec3 TowardsViewer(const ViewRule& r, vec3 p) {
  if (!r.perspective) return vec3(r.towards[0], r.towards[1], r.towards[2]);
  const vec3 s(r.eye[0] - p.x, r.eye[1] - p.y, r.eye[2] - p.z);
  const float len2 = (s.x * s.x + s.y * s.y) + s.z * s.z;
  const float inv = 1.0f / std::sqrt(len2 > 1e-20f ? len2 : 1e-20f);
  return vec3(s.x * inv, s.y * inv, s.z * inv);
}

}  // namespace gloam
