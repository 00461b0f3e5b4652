// Internal to reference/: the pieces every reference estimator shares. Random numbers are hashes
// of (pixel, sample, pass[, dimension]), never a stateful generator, so any thread may compute any
// pixel and the output cannot depend on scheduling.
#pragma once
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <cmath>
#include <cstdint>
#include <functional>

#include "core/camera.h"
#include "core/hash.h"
#include "core/math.h"

namespace gloam::refdetail {

constexpr double kPi = 3.14159265358979323846;

// Embree asks for flush-to-zero and denormals-are-zero on every thread that traces.
inline void SetEmbreeFloatModes() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

using gloam::Mix64;  // core/hash.h

// Two uniform numbers in [0, 1), 24 bits each, for (pixel, sample, pass).
inline void Random2(uint64_t pixelKey, uint32_t sample, uint64_t pass, double* u1, double* u2) {
  const uint64_t h = Mix64(Mix64(pixelKey * 0x9E3779B97F4A7C15ull + pass) ^ (uint64_t(sample) * 0xD1B54A32D192ED03ull));
  *u1 = double(h >> 40) / double(1ull << 24);
  *u2 = double((h >> 16) & 0xFFFFFF) / double(1ull << 24);
}

// An orthonormal basis around unit n (Duff et al. 2017).
inline void Basis(vec3 n, vec3* t, vec3* b) {
  const float sign = std::copysign(1.0f, n.z);
  const float a = -1.0f / (sign + n.z);
  const float c = n.x * n.y * a;
  *t = vec3(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
  *b = vec3(c, sign + n.y * n.y * a, -n.y);
}

// The camera ray through the centre of pixel (x, y): from the near plane, unit direction.
void PixelRay(const FrameContext& frame, const dmat4& worldFromClip, int x, int y, vec3* origin, vec3* dir);

// Runs traceRow(y) for every row in parallel (oneTBB), with Embree's float modes set, calling
// progress(fraction of rows done) from the calling thread a few times a second when given.
void ForEachRow(int height, const std::function<void(int)>& traceRow, const std::function<void(double)>& progress);

}  // namespace gloam::refdetail
