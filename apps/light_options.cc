#include "apps/light_options.h"

#include <algorithm>

#include "apps/options.h"

namespace gloam::cli {

const char* kLightOptionsHelp =
    "  --sun-direction X,Y,Z    direction to the sun, world space (any length > 0)\n"
    "  --sun-radiance R,G,B     the sun disc's radiance (needed when the scene has no sun)\n"
    "  --sun-diameter DEG       its angular diameter (default: the scene sun's, else 0.533)\n"
    "  --no-sun, --no-sky, --no-emission   leave that light out\n"
    "  --no-area-lights    small emitters (<= 16 triangles) are not direct lights of their own:\n"
    "                    the GI volume holds all their light (default: the frame draws theirs)\n"
    "  --reflector X,Y,Z,R,G,B  a bake-only point light at (X, Y, Z) m of intensity R,G,B (a surface\n"
    "                    facing it at r metres receives intensity / r^2); it lights the GI volume's\n"
    "                    local light in full, direct and bounced (technique.md 2.3). Repeatable\n"
    "  --sky R,G,B | ZR,ZG,ZB,HR,HG,HB,GR,GG,GB   a uniform sky, or zenith, horizon and ground\n"
    "                    radiance of a gradient sky (linear in the direction's height)\n";

bool LightOptions::Parse(ArgCursor& cursor) {
  const std::string& a = cursor.Arg();
  auto vec = [](const std::vector<double>& v, size_t i) { return vec3(float(v[i]), float(v[i + 1]), float(v[i + 2])); };
  if (a == "--sun-direction") {
    const vec3 d = vec(ParseNumbers(a, cursor.Value(), {3}), 0);
    if (!(glm::length(d) > 0)) throw InputError(a, "the direction must not be zero");
    sunDirection = glm::normalize(d);
  } else if (a == "--sun-radiance") {
    const vec3 r = vec(ParseNumbers(a, cursor.Value(), {3}), 0);
    if (!(r.x >= 0 && r.y >= 0 && r.z >= 0) || !(std::max({r.x, r.y, r.z}) < 1e30f))
      throw InputError(a, "radiance must be >= 0 and finite");
    sunRadiance = r;
  } else if (a == "--sun-diameter") {
    const double d = ParseNumbers(a, cursor.Value(), {1})[0];
    if (!(d > 0 && d < 90)) throw InputError(a, "expected an angular diameter in (0, 90) degrees");
    sunDiameterDeg = d;
  } else if (a == "--sky") {
    const std::vector<double> v = ParseNumbers(a, cursor.Value(), {3, 9});
    for (double x : v)
      if (!(x >= 0 && x < 1e30)) throw InputError(a, "radiance must be >= 0 and finite");
    Sky k;
    k.zenith = vec(v, 0);
    k.horizon = v.size() == 9 ? vec(v, 3) : k.zenith;
    k.ground = v.size() == 9 ? vec(v, 6) : k.zenith;
    sky = k;
  } else if (a == "--no-sun") {
    noSun = true;
  } else if (a == "--no-sky") {
    noSky = true;
  } else if (a == "--no-emission") {
    noEmission = true;
  } else if (a == "--no-area-lights") {
    noAreaLights = true;
  } else if (a == "--reflector") {
    const std::vector<double> v = ParseNumbers(a, cursor.Value(), {6});
    for (int i = 0; i < 3; ++i)
      if (!(std::abs(v[size_t(i)]) <= 1e7)) throw InputError(a, "the position must be finite and within 1e7 m of the origin");
    for (int i = 3; i < 6; ++i)
      if (!(v[size_t(i)] >= 0 && v[size_t(i)] < 1e30)) throw InputError(a, "intensity must be >= 0 and finite");
    if (reflectors.size() >= kMaxReflectors)
      throw InputError(a, "at most " + std::to_string(kMaxReflectors) + " reflector lights (each costs a shadow ray per vertex)");
    reflectors.push_back(ReflectorLight{vec(v, 0), vec(v, 3)});
  } else {
    return false;
  }
  return true;
}

LightSetup LightOptions::Resolve(const Scene& scene) const {
  LightSetup lights = LightSetup::FromScene(scene);
  if (sunDirection || sunRadiance || sunDiameterDeg) {
    if (!lights.sun && !sunRadiance) throw InputError("--sun-radiance", "is needed: the scene has no sun");
    if (!lights.sun && !sunDirection) throw InputError("--sun-direction", "is needed: the scene has no sun");
    Sun sun = lights.sun.value_or(Sun{});
    if (sunDirection) sun.directionToSun = *sunDirection;
    if (sunRadiance) sun.radiance = *sunRadiance;
    if (sunDiameterDeg) sun.angularDiameterRadians = float(*sunDiameterDeg * 3.14159265358979323846 / 180.0);
    lights.sun = sun;
  }
  if (sky) lights.sky = sky;
  if (noSun) lights.sun.reset();
  if (noSky) lights.sky.reset();
  if (noEmission) lights.emission = false;
  if (noAreaLights) lights.areaLights = false;
  lights.reflectors.insert(lights.reflectors.end(), reflectors.begin(), reflectors.end());
  return lights;
}

size_t LightOptions::CountEmissive(const Scene& scene, std::string* firstMaterial) {
  size_t emissive = 0;
  for (const Instance& in : scene.instances) {
    const Material& m = scene.materials[scene.meshes[in.mesh].material];
    if (m.emissive.x > 0 || m.emissive.y > 0 || m.emissive.z > 0) {
      if (!emissive && firstMaterial) *firstMaterial = m.name;
      ++emissive;
    }
  }
  return emissive;
}

}  // namespace gloam::cli
