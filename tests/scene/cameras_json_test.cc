// cameras.json tests: look-at cameras, aspect, the sun (given radiance, or derived from
// irradiance and solid angle), and malformed or ill-typed files.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "scene/load.h"
#include "tests/scene/scene_test_files.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

TEST(CamerasJson, CamerasAndSunFromIrradiance) {
  const fs::path dir = test::ScratchDir("camjson-ok");
  test::WriteText(dir / "cameras.json", R"({
    "cameras": [
      {"name": "one", "position": [0, 1, 3.9], "target": [0, 1, 0], "up": [0, 1, 0],
       "vfov_deg": 39.3077, "aspect": 1.0, "note": "ignored"},
      {"name": "two", "position": [1, 2, 3], "target": [4, 2, 3], "vfov_deg": 90}
    ],
    "sun": {"direction_to_sun": [3, 4, 0], "illuminance_lux_or_rgb": [2, 4, 6],
            "solid_angle_sr": 0.5, "angular_diameter_deg": 2.0},
    "sky": {"type": "ignored"}
  })");
  Scene s;
  s.cameras.push_back(Camera{});
  LoadCamerasJson((dir / "cameras.json").string(), s);
  ASSERT_EQ(s.cameras.size(), 3u);  // appended
  const Camera& one = s.cameras[1];
  EXPECT_EQ(one.name, "one");
  EXPECT_EQ(one.projection, Camera::Projection::Perspective);
  EXPECT_NEAR(one.vfovRadians, 39.3077 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(one.aspect, 1.0);
  const Camera expected = Camera::LookAt("one", dvec3(0, 1, 3.9), dvec3(0, 1, 0), dvec3(0, 1, 0), 39.3077);
  EXPECT_EQ(one.worldFromView, expected.worldFromView);
  const Camera& two = s.cameras[2];
  EXPECT_EQ(two.aspect, 0.0);  // not given: the image's
  // Up defaults to +Y; looking down +X, the view's -Z axis is world +X.
  EXPECT_NEAR(two.worldFromView[2][0], -1.0, 1e-12);
  EXPECT_NEAR(two.worldFromView[1][1], 1.0, 1e-12);
  EXPECT_EQ(two.worldFromView[3], glm::dvec4(1, 2, 3, 1));
  ASSERT_TRUE(s.sun.has_value());
  EXPECT_FLOAT_EQ(s.sun->directionToSun.x, 0.6f);
  EXPECT_FLOAT_EQ(s.sun->directionToSun.y, 0.8f);
  EXPECT_EQ(s.sun->radiance, vec3(4, 8, 12));  // irradiance / solid angle
  EXPECT_FLOAT_EQ(s.sun->angularDiameterRadians, float(2.0 * std::numbers::pi / 180.0));
}

void ExpectJsonError(const std::string& text, const std::string& fragment) {
  const fs::path dir = test::ScratchDir("camjson-bad");
  test::WriteText(dir / "cameras.json", text);
  Scene s;
  try {
    LoadCamerasJson((dir / "cameras.json").string(), s);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cameras.json"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << "expected \"" << fragment << "\" in: " << what;
  }
  EXPECT_TRUE(s.cameras.empty()) << "a bad file must leave the scene unchanged";
  EXPECT_FALSE(s.sun.has_value());
}

TEST(CamerasJson, MalformedAndIllTyped) {
  ExpectJsonError("{\"cameras\": [", "invalid JSON");
  ExpectJsonError("", "invalid JSON");
  ExpectJsonError("[1, 2]", "top level");
  ExpectJsonError("{}", "\"cameras\": missing");
  ExpectJsonError("{\"cameras\": {}}", "\"cameras\": expected an array");
  const std::string ok = R"("name": "c", "target": [0, 0, 0], "vfov_deg": 45)";
  ExpectJsonError("{\"cameras\": [{" + ok + ", \"position\": [0, 1]}]}", "cameras[0].position");
  ExpectJsonError("{\"cameras\": [{" + ok + ", \"position\": [0, 1, \"x\"]}]}", "cameras[0].position");
  ExpectJsonError(R"({"cameras": [{"position": [0, 0, 1], "target": [0, 0, 0], "vfov_deg": 45}]})",
                  "cameras[0].name\": missing");
  ExpectJsonError(R"({"cameras": [{"name": "c", "position": [0, 0, 1], "target": [0, 0, 0],
                   "vfov_deg": "wide"}]})",
                  "cameras[0].vfov_deg\": expected a number");
  ExpectJsonError(R"({"cameras": [{"name": "c", "position": [0, 0, 1], "target": [0, 0, 0],
                   "vfov_deg": 200}]})",
                  "cameras[0].vfov_deg");
  ExpectJsonError(R"({"cameras": [{"name": "c", "position": [0, 0, 1], "target": [0, 0, 1],
                   "vfov_deg": 40}]})",
                  "equals the position");
  ExpectJsonError(R"({"cameras": [{"name": "c", "position": [0, 0, 1], "target": [0, 0, 0],
                   "up": [0, 0, 1], "vfov_deg": 40}]})",
                  "parallel");
  ExpectJsonError(R"({"cameras": [{"name": "c", "position": [0, 0, 1], "target": [0, 0, 0],
                   "vfov_deg": 40, "aspect": -1}]})",
                  "cameras[0].aspect");
  ExpectJsonError(R"({"cameras": [], "sun": {"radiance_rgb": [1, 1, 1]}})",
                  "sun.direction_to_sun\": missing");
  ExpectJsonError(R"({"cameras": [], "sun": {"direction_to_sun": [0, 1, 0]}})", "sun.radiance_rgb");
}

TEST(CamerasJson, MissingFile) {
  const fs::path dir = test::ScratchDir("camjson-missing");
  Scene s;
  EXPECT_THROW(LoadCamerasJson((dir / "cameras.json").string(), s), InputError);
}

TEST(CamerasJson, BrokenFileBesideASceneFailsTheLoad) {
  const fs::path dir = test::ScratchDir("camjson-scene");
  test::WriteText(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  test::WriteText(dir / "cameras.json", "{\"cameras\": [{\"name\": 3}]}");
  try {
    LoadScene((dir / "tri.obj").string());
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cameras.json"), std::string::npos) << what;
    EXPECT_NE(what.find("cameras[0].name"), std::string::npos) << what;
  }
  fs::remove(dir / "cameras.json");
  EXPECT_NO_THROW(LoadScene((dir / "tri.obj").string()));
}

}  // namespace
}  // namespace gloam
