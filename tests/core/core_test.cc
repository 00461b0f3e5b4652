// Shared contracts: plane layout, the G-buffer's cleared state, sRGB tables, camera conventions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "core/camera.h"
#include "core/color.h"
#include "core/gbuffer.h"
#include "core/plane.h"

namespace gloam {
namespace {

TEST(Plane, RowsAreAlignedAndPaddedForBlockKernels) {
  for (int w : {1, 15, 16, 17, 1000, 1280}) {
    for (int h : {1, 7, 8, 9, 720}) {
      Plane<float> f(w, h);
      Plane<uint8_t> b(w, h);
      EXPECT_EQ(reinterpret_cast<uintptr_t>(f.data()) % 64, 0u);
      EXPECT_EQ(f.rowStride() * sizeof(float) % 64, 0u) << w;
      EXPECT_GE(f.rowStride(), (w + 15) / 16 * 16);
      EXPECT_EQ(b.rowStride() % 64, 0) << w;
      EXPECT_EQ(f.paddedHeight() % 8, 0);
      EXPECT_GE(f.paddedHeight(), h);
      EXPECT_EQ(reinterpret_cast<uintptr_t>(f.row(h - 1)) % 64, 0u);
    }
  }
}

TEST(Plane, MoveAndCopyTo) {
  Plane<float> a(5, 3);
  a.Fill(2.5f);
  a.at(4, 2) = 7.0f;
  Plane<float> b = std::move(a);
  EXPECT_EQ(a.data(), nullptr);
  EXPECT_EQ(b.at(4, 2), 7.0f);
  Plane<float> c;
  b.CopyTo(c);
  EXPECT_EQ(c.width(), 5);
  EXPECT_EQ(c.at(0, 0), 2.5f);
  EXPECT_EQ(c.at(4, 2), 7.0f);
  EXPECT_NE(c.data(), b.data());
}

TEST(GBuffer, ClearedStateIsNoGeometry) {
  GBuffer g;
  g.Allocate(10, 4);
  g.depth.at(3, 3) = 0.5f;
  g.instanceId.at(2, 1) = 7;
  g.coverage.at(1, 1) = 1;
  g.Clear();
  EXPECT_EQ(g.depth.at(3, 3), 0.0f);
  EXPECT_EQ(g.instanceId.at(2, 1), kNoId);
  EXPECT_EQ(g.primitiveId.at(0, 0), kNoId);
  EXPECT_EQ(g.coverage.at(1, 1), 0);
}

// Decoding is the IEC 61966-2-1 formula; encoding returns the nearest code, and every code
// survives a round trip.
TEST(Color, SrgbTablesRoundTripAndMatchTheFormula) {
  for (int c = 0; c < 256; ++c) {
    const double s = c / 255.0;
    const double lin = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
    EXPECT_EQ(SrgbToLinear(uint8_t(c)), float(lin)) << c;
    EXPECT_EQ(LinearToSrgb(SrgbToLinear(uint8_t(c))), c);
  }
  EXPECT_EQ(LinearToSrgb(-1.0f), 0);
  EXPECT_EQ(LinearToSrgb(2.0f), 255);
  EXPECT_EQ(LinearToSrgb(std::nanf("")), 0);
  EXPECT_EQ(LinearToSrgb(0.5f), 188);  // 0.5 linear is sRGB 187.5..188.5 -> 188
}

// Reversed Z with an infinite far plane: depth = zNear / distance along the view axis.
TEST(Camera, PerspectiveDepthIsNearOverDistance) {
  const Camera cam = Camera::LookAt("c", {0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 60, 0.1);
  const FrameContext f = FrameContext::Make(cam, 200, 100);
  for (double d : {0.1, 1.0, 37.5, 1e4}) {
    const glm::dvec4 c = f.clipFromWorld * glm::dvec4(0.3, -0.2, -d, 1.0);
    EXPECT_NEAR(c.z / c.w, 0.1 / d, 1e-15);
    EXPECT_NEAR(f.ViewDistanceFromDepth(float(c.z / c.w)), d, d * 1e-6);
  }
  // The vertical field of view spans NDC y in [-1, 1]; the aspect comes from the image.
  const double t = std::tan(30.0 * 3.14159265358979323846 / 180.0);
  const glm::dvec4 top = f.clipFromWorld * glm::dvec4(0, t * 5, -5, 1);
  EXPECT_NEAR(top.y / top.w, 1.0, 1e-12);
  const glm::dvec4 right = f.clipFromWorld * glm::dvec4(t * 2 * 5, 0, -5, 1);
  EXPECT_NEAR(right.x / right.w, 1.0, 1e-12);
}

TEST(Camera, OrthographicDepthIsOneAtNearZeroAtFar) {
  Camera cam;
  cam.projection = Camera::Projection::Orthographic;
  cam.zNear = 1;
  cam.zFar = 11;
  cam.ymag = 2;
  const FrameContext f = FrameContext::Make(cam, 100, 100);
  EXPECT_NEAR((f.clipFromWorld * glm::dvec4(0, 0, -1, 1)).z, 1.0, 1e-15);
  EXPECT_NEAR((f.clipFromWorld * glm::dvec4(0, 0, -11, 1)).z, 0.0, 1e-15);
  EXPECT_NEAR((f.clipFromWorld * glm::dvec4(0, 2, -5, 1)).y, 1.0, 1e-15);
}

}  // namespace
}  // namespace gloam
