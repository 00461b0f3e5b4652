// cameras.json: look-at cameras and an optional sun, in the glTF frame (right-handed, +Y up,
// metres). Format: ../shared/scenes/*/cameras.json and ../shared/README.md. Fields this renderer
// does not use (notes, pbrt crop windows, the sky description) are ignored; the ones it uses are
// checked, and a missing or ill-typed one is an InputError naming the file and the field.
//
// Sun: "direction_to_sun" is required. Its radiance is "radiance_rgb" when given; otherwise it is
// derived from the normal-incidence irradiance "illuminance_lux_or_rgb" divided by the disc's solid
// angle ("solid_angle_sr", else the one of "angular_diameter_deg", else of Sun's default size).
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"
#include "scene/load.h"

namespace gloam {
namespace {

using nlohmann::json;
constexpr double kPi = 3.14159265358979323846;

class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InputError(path_, "field \"" + field + "\": " + what);
  }

  double Number(const json& o, const std::string& key, const std::string& field) const {
    const auto it = o.find(key);
    if (it == o.end()) Fail(field, "missing");
    if (!it->is_number()) Fail(field, "expected a number");
    const double v = it->get<double>();
    if (!std::isfinite(v)) Fail(field, "not finite");
    return v;
  }

  dvec3 Vec3(const json& o, const std::string& key, const std::string& field) const {
    const auto it = o.find(key);
    if (it == o.end()) Fail(field, "missing");
    if (!it->is_array() || it->size() != 3) Fail(field, "expected an array of 3 numbers");
    dvec3 v;
    for (int i = 0; i < 3; ++i) {
      const json& e = (*it)[size_t(i)];
      if (!e.is_number()) Fail(field, "expected an array of 3 numbers");
      v[i] = e.get<double>();
      if (!std::isfinite(v[i])) Fail(field, "not finite");
    }
    return v;
  }

  std::string String(const json& o, const std::string& key, const std::string& field) const {
    const auto it = o.find(key);
    if (it == o.end()) Fail(field, "missing");
    if (!it->is_string()) Fail(field, "expected a string");
    return it->get<std::string>();
  }

 private:
  std::string path_;
};

Camera ReadCamera(const Reader& r, const json& c, const std::string& field) {
  if (!c.is_object()) r.Fail(field, "expected an object");
  const std::string name = r.String(c, "name", field + ".name");
  const dvec3 position = r.Vec3(c, "position", field + ".position");
  const dvec3 target = r.Vec3(c, "target", field + ".target");
  const dvec3 up = c.contains("up") ? r.Vec3(c, "up", field + ".up") : dvec3(0, 1, 0);
  const double vfov = r.Number(c, "vfov_deg", field + ".vfov_deg");
  if (!(vfov > 0.0 && vfov < 180.0)) r.Fail(field + ".vfov_deg", "must be in (0, 180)");
  const dvec3 forward = target - position;
  const double forwardLength = glm::length(forward);
  if (!(forwardLength > 0.0)) r.Fail(field + ".target", "equals the position");
  const double upLength = glm::length(up);
  if (!(upLength > 0.0)) r.Fail(field + ".up", "is the zero vector");
  // A look-at basis needs up not parallel to the view direction.
  if (glm::length(glm::cross(forward / forwardLength, up / upLength)) < 1e-9)
    r.Fail(field + ".up", "is parallel to the view direction");
  Camera cam = c.contains("znear")
                   ? Camera::LookAt(name, position, target, up, vfov,
                                    r.Number(c, "znear", field + ".znear"))
                   : Camera::LookAt(name, position, target, up, vfov);
  if (!(cam.zNear > 0.0)) r.Fail(field + ".znear", "must be > 0");
  if (c.contains("aspect")) {
    cam.aspect = r.Number(c, "aspect", field + ".aspect");
    if (!(cam.aspect > 0.0)) r.Fail(field + ".aspect", "must be > 0");
  }
  return cam;
}

Sun ReadSun(const Reader& r, const json& s) {
  if (!s.is_object()) r.Fail("sun", "expected an object");
  Sun sun;
  const dvec3 d = r.Vec3(s, "direction_to_sun", "sun.direction_to_sun");
  const double len = glm::length(d);
  if (!(len > 0.0)) r.Fail("sun.direction_to_sun", "is the zero vector");
  sun.directionToSun = vec3(d / len);
  if (s.contains("angular_diameter_deg")) {
    const double deg = r.Number(s, "angular_diameter_deg", "sun.angular_diameter_deg");
    if (!(deg > 0.0 && deg < 180.0)) r.Fail("sun.angular_diameter_deg", "must be in (0, 180)");
    sun.angularDiameterRadians = float(deg * kPi / 180.0);
  }
  dvec3 radiance;
  if (s.contains("radiance_rgb")) {
    radiance = r.Vec3(s, "radiance_rgb", "sun.radiance_rgb");
  } else if (s.contains("illuminance_lux_or_rgb")) {
    const dvec3 e = r.Vec3(s, "illuminance_lux_or_rgb", "sun.illuminance_lux_or_rgb");
    double solidAngle;
    if (s.contains("solid_angle_sr")) {
      solidAngle = r.Number(s, "solid_angle_sr", "sun.solid_angle_sr");
      if (!(solidAngle > 0.0)) r.Fail("sun.solid_angle_sr", "must be > 0");
    } else {
      solidAngle = 2.0 * kPi * (1.0 - std::cos(0.5 * double(sun.angularDiameterRadians)));
    }
    radiance = e / solidAngle;
  } else {
    r.Fail("sun.radiance_rgb", "missing (neither radiance_rgb nor illuminance_lux_or_rgb given)");
  }
  if (radiance.x < 0 || radiance.y < 0 || radiance.z < 0)
    r.Fail("sun.radiance_rgb", "must be >= 0");
  sun.radiance = vec3(radiance);
  return sun;
}

}  // namespace

void LoadCamerasJson(const std::string& path, Scene& scene) {
  const std::vector<unsigned char> bytes = ReadInputFile(path);
  if (JsonNestingDepth(reinterpret_cast<const char*>(bytes.data()), bytes.size(), kMaxJsonNesting) > kMaxJsonNesting)
    throw InputError(path, "its JSON nests arrays and objects more than " + std::to_string(kMaxJsonNesting) + " levels deep");
  std::stringstream text;
  text.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));

  json doc;
  try {
    doc = json::parse(text.str());
  } catch (const json::exception& e) {
    throw InputError(path, std::string("invalid JSON: ") + e.what());
  }
  const Reader r(path);
  if (!doc.is_object()) r.Fail("(top level)", "expected an object");
  const auto cams = doc.find("cameras");
  if (cams == doc.end()) r.Fail("cameras", "missing");
  if (!cams->is_array()) r.Fail("cameras", "expected an array");

  // Parsed completely before anything is appended, so a bad file leaves the scene unchanged.
  std::vector<Camera> cameras;
  for (size_t i = 0; i < cams->size(); ++i)
    cameras.push_back(ReadCamera(r, (*cams)[i], "cameras[" + std::to_string(i) + "]"));
  std::optional<Sun> sun;
  if (const auto s = doc.find("sun"); s != doc.end() && !s->is_null()) sun = ReadSun(r, *s);

  scene.cameras.insert(scene.cameras.end(), cameras.begin(), cameras.end());
  if (sun) scene.sun = sun;
}

}  // namespace gloam
