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
// origin; for an orthographic camera the view direction is what matters, see ViewDirection).
inline vec3 CameraPosition(const FrameContext& frame) { return vec3(glm::inverse(frame.viewFromWorld)[3]); }

}  // namespace gloam
