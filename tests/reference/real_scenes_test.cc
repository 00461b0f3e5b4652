// The reference sees what the rasterizer draws, on the real scenes of ../shared: for every pixel
// the camera ray's hit is the G-buffer's instance and triangle (same cameras, culling and alpha
// cut-outs), and the path-traced passes give finite, non-negative values there.
// Skips when ../shared is absent.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "raster/raster.h"
#include "reference/pathtrace.h"
#include "reference/sampling.h"
#include "scene/load.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

struct Case {
  const char* file;
  const char* camera;
  int width, height;
  double minSameTriangle;  // fraction of pixels covered by both with the same (instance, triangle)
};

// Mismatches are pixels whose centre lies within float rounding of an edge (the rasterizer snaps
// vertices to 1/256 pixel, Embree does not) and, in San Miguel, alpha cut-outs, which the
// rasterizer filters trilinearly and the reference bilinearly on the full-resolution level.
// Measured: Cornell 100 %, San Miguel 99.77 % (20610 of 20657 pixels).
const Case kCases[] = {
    {"cornell-box/cornell-box.glb", "cornell-classic", 160, 160, 0.999},
    {"san-miguel/san-miguel-textured.glb", "sanmiguel (Camera09)", 192, 108, 0.995},
};

class ReferenceRealScene : public ::testing::TestWithParam<Case> {};

TEST_P(ReferenceRealScene, CameraRaysHitWhatTheGBufferShows) {
  const Case c = GetParam();
  const std::string shared = test::SharedDir();
  const std::string path = shared.empty() ? "" : shared + "/scenes/" + c.file;
  if (path.empty() || !std::filesystem::is_regular_file(path)) GTEST_SKIP() << "../shared not found";
  const Scene scene = LoadScene(path);
  const Camera* cam = nullptr;
  for (const Camera& k : scene.cameras)
    if (k.name.find(c.camera) != std::string::npos) cam = &k;
  ASSERT_NE(cam, nullptr) << c.camera;
  const FrameContext frame = FrameContext::Make(*cam, c.width, c.height);
  GBuffer gb;
  Rasterizer().Render(scene, frame, {}, gb);
  const EmbreeScene es(scene);
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  int both = 0, same = 0, coverageDiffers = 0;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      vec3 o, d;
      refdetail::PixelRay(frame, worldFromClip, x, y, &o, &d);
      const EmbreeScene::Hit h = es.IntersectPrimary(o, d);
      if (h.hit != (gb.coverage.at(x, y) != 0)) ++coverageDiffers;
      if (!h.hit || !gb.coverage.at(x, y)) continue;
      ++both;
      if (h.instance == gb.instanceId.at(x, y) && h.primitive == gb.primitiveId.at(x, y)) {
        ++same;
        continue;
      }
      // Coincident triangles (the Cornell box's tall block has duplicated faces) tie: the
      // rasterizer keeps the first submitted, Embree any. Same surface if the G-buffer's triangle
      // meets the ray at the same distance.
      const Instance& in = scene.instances[gb.instanceId.at(x, y)];
      const Mesh& m = scene.meshes[in.mesh];
      dvec3 p[3];
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = m.indices[3 * size_t(gb.primitiveId.at(x, y)) + k];
        p[k] = dvec3(in.worldFromObject * glm::dvec4(m.px[v], m.py[v], m.pz[v], 1.0));
      }
      const dvec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
      const double t = glm::dot(p[0] - dvec3(o), n) / glm::dot(dvec3(d), n);
      same += std::abs(t - double(h.t)) <= 1e-5 * double(h.t);
    }
  const int pixels = c.width * c.height;
  EXPECT_LE(coverageDiffers, pixels / 200) << c.file;
  EXPECT_GE(double(same) / both, c.minSameTriangle) << c.file << ": " << same << " of " << both;

  // Path-traced irradiance of the scene's own lights (Cornell: its emissive quad; San Miguel:
  // the cameras.json sun and its emissive sun quad), finite and non-negative everywhere.
  PathReference ref;
  PathDefinition def;
  def.maxBounces = 3;
  RenderPathReference(es, FrameContext::Make(*cam, 48, 27), LightSetup::FromScene(scene), def, PathPass::Irradiance, 2,
                      &ref);
  const RgbLayer* total = ref.Find("irradiance");
  ASSERT_NE(total, nullptr);
  double sum = 0;
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x)
      for (int k = 0; k < 3; ++k) {
        const float v = total->value[k].at(x, y);
        ASSERT_TRUE(std::isfinite(v) && v >= 0.0f) << x << "," << y;
        sum += v;
      }
  EXPECT_GT(sum, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Real, ReferenceRealScene, ::testing::ValuesIn(kCases), [](const auto& info) {
  return std::string(info.index == 0 ? "CornellBox" : "SanMiguelTextured");
});

}  // namespace
}  // namespace gloam
