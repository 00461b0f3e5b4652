// Scenes made in code. The parametric scenes follow ../shared/design/performance.md section 2
// exactly (same generator, same order), so the llvmpipe peer draws the very same triangles.
#include "scene/builtin.h"

#include <cmath>
#include <cstdlib>
#include <string>

#include "core/color.h"
#include "core/error.h"
#include "scene/load.h"

namespace gloam {
namespace {

constexpr double kPi = 3.14159265358979323846;

uint32_t AddVertex(Mesh& m, vec3 p, vec3 n, vec2 uv) {
  m.px.push_back(p.x);
  m.py.push_back(p.y);
  m.pz.push_back(p.z);
  m.nx.push_back(n.x);
  m.ny.push_back(n.y);
  m.nz.push_back(n.z);
  m.u.push_back(uv.x);
  m.v.push_back(uv.y);
  return m.vertexCount() - 1;
}

void AddTriangle(Mesh& m, uint32_t a, uint32_t b, uint32_t c) {
  m.indices.push_back(a);
  m.indices.push_back(b);
  m.indices.push_back(c);
}

void Finish(Mesh& m) {
  m.bounds = Bounds3{};
  for (uint32_t i = 0; i < m.vertexCount(); ++i) m.bounds.Extend(vec3(m.px[i], m.py[i], m.pz[i]));
}

Material MakeMaterial(const std::string& name, vec3 albedo, float roughness, float metallic,
                      bool doubleSided = false) {
  Material mat;
  mat.name = name;
  mat.baseColorFactor = vec4(albedo, 1.0f);
  mat.roughness = roughness;
  mat.metallic = metallic;
  mat.doubleSided = doubleSided;
  return mat;
}

Instance Place(uint32_t mesh, vec3 translation, const std::string& name, double yawDegrees = 0) {
  Instance in;
  in.mesh = mesh;
  in.name = name;
  in.worldFromObject = glm::translate(dmat4(1.0), dvec3(translation));
  if (yawDegrees != 0)
    in.worldFromObject = glm::rotate(in.worldFromObject, yawDegrees * kPi / 180.0, dvec3(0, 1, 0));
  return in;
}

// A box spanning [lo, hi] as its own mesh instance (the room's walls are boxes).
void AddSlab(Scene& s, vec3 lo, vec3 hi, uint32_t material, const std::string& name) {
  s.meshes.push_back(MakeBoxMesh((hi - lo) * 0.5f, material));
  s.meshes.back().name = name;
  s.instances.push_back(Place(uint32_t(s.meshes.size() - 1), (hi + lo) * 0.5f, name));
}

Camera IdentityCamera() {
  Camera c;
  c.name = "identity";
  c.projection = Camera::Projection::Matrix;
  dmat4 m(1.0);
  m[2][2] = -0.5;  // z_clip = 0.5 w - 0.5 z: GL's LESS on z is Gloam's GREATER on depth
  m[3][2] = 0.5;
  c.clipFromWorldGiven = m;
  return c;
}

// performance.md's LCG: state = state * 1664525 + 1013904223, frand = (state >> 8) / 2^24.
struct Lcg {
  uint32_t state = 12345;
  float Next() {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / 16777216.0f;
  }
};

Scene ParametricScene(const std::string& name) {
  Scene s;
  s.name = name;
  s.materials.push_back(MakeMaterial("white", vec3(1.0f), 0.5f, 0.0f, /*doubleSided=*/true));
  s.cameras.push_back(IdentityCamera());
  return s;
}

uint32_t ParseCount(const std::string& spec, const std::string& text, uint64_t max) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v == 0 || v > max)
    throw InputError(spec, "expected a whole number from 1 to " + std::to_string(max) + ", got '" + text + "'");
  return uint32_t(v);
}

}  // namespace

Mesh MakeBoxMesh(vec3 h, uint32_t material) {
  Mesh m;
  m.material = material;
  // Each face: outward normal n, tangent axes t (u) and b (v) with t x b = n, so (0,0),(1,0),(1,1)
  // corners run counter-clockwise seen from outside.
  const vec3 normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const vec3 tangents[6] = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {-1, 0, 0}};
  for (int f = 0; f < 6; ++f) {
    const vec3 n = normals[f], t = tangents[f], b = glm::cross(n, t);
    const vec3 centre = n * h;
    const float et = glm::dot(glm::abs(t), h), eb = glm::dot(glm::abs(b), h);
    uint32_t idx[4];
    const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (int c = 0; c < 4; ++c) {
      const vec3 p = centre + t * (corners[c][0] * et) + b * (corners[c][1] * eb);
      idx[c] = AddVertex(m, p, n, vec2((corners[c][0] + 1) * et, (1 - corners[c][1]) * eb));
    }
    AddTriangle(m, idx[0], idx[1], idx[2]);
    AddTriangle(m, idx[0], idx[2], idx[3]);
  }
  Finish(m);
  return m;
}

Mesh MakeSphereMesh(float radius, int segments, int rings, uint32_t material) {
  Mesh m;
  m.material = material;
  // Row 0 is the north pole (one vertex), rows 1..rings-1 have `segments` vertices each (the
  // seam is shared, not duplicated), row `rings` is the south pole.
  const uint32_t north = AddVertex(m, vec3(0, radius, 0), vec3(0, 1, 0), vec2(0.5f, 0));
  for (int r = 1; r < rings; ++r) {
    const double theta = kPi * r / rings;
    for (int sgm = 0; sgm < segments; ++sgm) {
      const double phi = 2 * kPi * sgm / segments;
      const vec3 n(float(std::sin(theta) * std::cos(phi)), float(std::cos(theta)),
                   float(-std::sin(theta) * std::sin(phi)));
      AddVertex(m, n * radius, n, vec2(float(sgm) / segments, float(r) / rings));
    }
  }
  const uint32_t south = AddVertex(m, vec3(0, -radius, 0), vec3(0, -1, 0), vec2(0.5f, 1));
  auto at = [&](int r, int sgm) { return uint32_t(1 + (r - 1) * segments + (sgm % segments)); };
  for (int sgm = 0; sgm < segments; ++sgm) AddTriangle(m, north, at(1, sgm), at(1, sgm + 1));
  for (int r = 1; r < rings - 1; ++r) {
    for (int sgm = 0; sgm < segments; ++sgm) {
      AddTriangle(m, at(r, sgm), at(r + 1, sgm), at(r + 1, sgm + 1));
      AddTriangle(m, at(r, sgm), at(r + 1, sgm + 1), at(r, sgm + 1));
    }
  }
  for (int sgm = 0; sgm < segments; ++sgm) AddTriangle(m, at(rings - 1, sgm), south, at(rings - 1, sgm + 1));
  Finish(m);
  return m;
}

Mesh MakeGridMesh(int cells, uint32_t material) {
  Mesh m;
  m.material = material;
  for (int y = 0; y <= cells; ++y)
    for (int x = 0; x <= cells; ++x)
      AddVertex(m, vec3(2.0f * x / cells - 1, 2.0f * y / cells - 1, 0), vec3(0, 0, 1),
                vec2(float(x) / cells, float(y) / cells));
  for (int y = 0; y < cells; ++y)
    for (int x = 0; x < cells; ++x) {
      const uint32_t a = y * (cells + 1) + x, b = a + 1, c = a + cells + 1, d = c + 1;
      AddTriangle(m, a, b, d);
      AddTriangle(m, a, d, c);
    }
  Finish(m);
  return m;
}

Scene MakeBuiltinRoom() {
  Scene s;
  s.name = "room";
  // Materials: walls, glossy floor (checker texture), ceiling, three box colours, sphere.
  s.materials.push_back(MakeMaterial("wall", vec3(0.75f, 0.73f, 0.70f), 0.9f, 0.0f));
  Material floor = MakeMaterial("glossy floor", vec3(1.0f), 0.12f, 0.0f);
  floor.baseColorTexture = 0;
  s.materials.push_back(floor);
  s.materials.push_back(MakeMaterial("ceiling", vec3(0.8f), 0.95f, 0.0f));
  s.materials.push_back(MakeMaterial("red box", vec3(0.63f, 0.07f, 0.05f), 0.6f, 0.0f));
  s.materials.push_back(MakeMaterial("green box", vec3(0.12f, 0.45f, 0.15f), 0.5f, 0.0f));
  s.materials.push_back(MakeMaterial("blue box", vec3(0.10f, 0.16f, 0.55f), 0.35f, 0.0f));
  s.materials.push_back(MakeMaterial("gold sphere", vec3(1.0f, 0.78f, 0.34f), 0.25f, 1.0f));
  enum { kWall, kFloor, kCeiling, kRed, kGreen, kBlue, kGold };

  // Floor checker: 0.5 m tiles of two warm greys, 256 px texture repeating every metre.
  Texture checker;
  checker.name = "builtin checker";
  TextureMip mip0;
  mip0.width = mip0.height = 256;
  mip0.texels.resize(256 * 256);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      const bool dark = ((x / 128) ^ (y / 128)) & 1;
      const uint8_t r = LinearToSrgb(dark ? 0.30f : 0.62f), g = LinearToSrgb(dark ? 0.27f : 0.58f),
                    b = LinearToSrgb(dark ? 0.24f : 0.52f);
      mip0.texels[y * 256 + x] = r | (g << 8) | (b << 16) | (0xFFu << 24);
    }
  checker.mips.push_back(std::move(mip0));
  BuildMipChain(checker);
  s.textures.push_back(std::move(checker));

  // Interior: x in [-3, 3], y in [0, 3], z in [-4, 4]; walls 0.2 m thick. Window in the east
  // wall (x = 3): y in [0.9, 2.2], z in [-1.5, 1]. Skylight: x in [-1, 0.5], z in [-2.5, -1].
  const float t = 0.2f;
  AddSlab(s, {-3 - t, -t, -4 - t}, {3 + t, 0, 4 + t}, kFloor, "floor");
  AddSlab(s, {-3 - t, 3, -4 - t}, {-1, 3 + t, 4 + t}, kCeiling, "ceiling west");
  AddSlab(s, {0.5f, 3, -4 - t}, {3 + t, 3 + t, 4 + t}, kCeiling, "ceiling east");
  AddSlab(s, {-1, 3, -4 - t}, {0.5f, 3 + t, -2.5f}, kCeiling, "ceiling north");
  AddSlab(s, {-1, 3, -1}, {0.5f, 3 + t, 4 + t}, kCeiling, "ceiling south");
  AddSlab(s, {-3 - t, 0, -4 - t}, {-3, 3, 4 + t}, kWall, "west wall");
  AddSlab(s, {-3, 0, -4 - t}, {3, 3, -4}, kWall, "north wall");
  AddSlab(s, {-3, 0, 4}, {3, 3, 4 + t}, kWall, "south wall");
  AddSlab(s, {3, 0, -4 - t}, {3 + t, 0.9f, 4 + t}, kWall, "east wall below window");
  AddSlab(s, {3, 2.2f, -4 - t}, {3 + t, 3, 4 + t}, kWall, "east wall above window");
  AddSlab(s, {3, 0.9f, -4 - t}, {3 + t, 2.2f, -1.5f}, kWall, "east wall north of window");
  AddSlab(s, {3, 0.9f, 1}, {3 + t, 2.2f, 4 + t}, kWall, "east wall south of window");

  // Boxes share one unit-cube mesh per material through instancing.
  const uint32_t cubeRed = uint32_t(s.meshes.size());
  s.meshes.push_back(MakeBoxMesh(vec3(0.4f), kRed));
  s.meshes.back().name = "cube red";
  const uint32_t cubeGreen = uint32_t(s.meshes.size());
  s.meshes.push_back(MakeBoxMesh(vec3(0.4f), kGreen));
  s.meshes.back().name = "cube green";
  const uint32_t tall = uint32_t(s.meshes.size());
  s.meshes.push_back(MakeBoxMesh(vec3(0.35f, 0.9f, 0.35f), kBlue));
  s.meshes.back().name = "tall box";
  s.instances.push_back(Place(cubeRed, {0.8f, 0.4f, -1.8f}, "red cube", 18));
  s.instances.push_back(Place(cubeRed, {0.9f, 1.2f, -1.7f}, "red cube stacked", -9));
  s.instances.push_back(Place(cubeGreen, {-1.2f, 0.4f, 1.6f}, "green cube", 35));
  s.instances.push_back(Place(tall, {-2.4f, 0.9f, -3.3f}, "tall box in the corner", 10));
  const uint32_t sphere = uint32_t(s.meshes.size());
  s.meshes.push_back(MakeSphereMesh(0.55f, 64, 32, kGold));
  s.meshes.back().name = "sphere";
  s.instances.push_back(Place(sphere, {-0.6f, 0.55f, -0.4f}, "sphere"));

  Sun sun;
  sun.directionToSun = glm::normalize(vec3(0.62f, 0.70f, 0.35f));
  sun.radiance = vec3(1.0f, 0.95f, 0.85f) * 6.0e4f;
  s.sun = sun;
  // A clear sky: about a tenth of the sun's illuminance on an open horizontal surface.
  s.sky = Sky{vec3(0.10f, 0.17f, 0.34f), vec3(0.28f, 0.31f, 0.36f), vec3(0.07f, 0.06f, 0.05f)};

  s.cameras.push_back(Camera::LookAt("overview", {2.4, 1.7, 3.7}, {-0.8, 0.8, -1.6}, {0, 1, 0}, 65));
  s.cameras.push_back(Camera::LookAt("corner", {0.5, 1.4, 0.5}, {-3.0, 0.8, -4.0}, {0, 1, 0}, 55));
  s.cameras.push_back(Camera::LookAt("floor", {2.2, 0.35, 3.5}, {-1.5, 0.3, -3.0}, {0, 1, 0}, 60));
  return s;
}

Scene MakeSphereOnPlane() {
  Scene s;
  s.name = "sphere-on-plane";
  s.materials.push_back(MakeMaterial("plane", vec3(0.8f), 0.8f, 0.0f));
  s.materials.push_back(MakeMaterial("sphere", vec3(0.8f), 0.5f, 0.0f));
  s.meshes.push_back(MakeGridMesh(8, 0));
  s.meshes.back().name = "plane";
  Instance plane;
  plane.mesh = 0;
  plane.name = "plane";
  // Grid is z = 0 in [-1, 1]^2 facing +z; rotate to face +y and scale to 20 x 20 m.
  plane.worldFromObject = glm::rotate(dmat4(1.0), -kPi / 2, dvec3(1, 0, 0)) *
                          glm::scale(dmat4(1.0), dvec3(10, 10, 1));
  s.instances.push_back(plane);
  s.meshes.push_back(MakeSphereMesh(1.0f, 48, 24, 1));
  s.meshes.back().name = "sphere";
  s.instances.push_back(Place(1, {0, 1, 0}, "sphere"));
  s.cameras.push_back(Camera::LookAt("default", {0, 2.5, 6}, {0, 0.8, 0}, {0, 1, 0}, 50));
  return s;
}

Scene MakeMeshGrid(uint32_t triangles) {
  Scene s = ParametricScene("mesh:" + std::to_string(triangles));
  const uint32_t cells = std::max<uint32_t>(1, triangles / 2);
  const uint32_t gy = std::max<uint32_t>(1, uint32_t(std::floor(std::sqrt(double(cells) * 9.0 / 16.0))));
  const uint32_t gx = std::max<uint32_t>(1, cells / gy);
  Mesh m;
  m.name = "height field";
  for (uint32_t y = 0; y <= gy; ++y) {
    for (uint32_t x = 0; x <= gx; ++x) {
      const double u = double(x) / gx, w = double(y) / gy;
      const double z = 0.25 * std::sin(25 * u) * std::cos(17 * w);
      // z(X, Y) with X = 2u - 1, Y = 2w - 1: dz/dX = dz/du / 2.
      const double dzdx = 0.25 * 25 * std::cos(25 * u) * std::cos(17 * w) * 0.5;
      const double dzdy = -0.25 * 17 * std::sin(25 * u) * std::sin(17 * w) * 0.5;
      const dvec3 n = glm::normalize(dvec3(-dzdx, -dzdy, 1.0));
      AddVertex(m, vec3(float(2 * u - 1), float(2 * w - 1), float(z)), vec3(n), vec2(float(u), float(w)));
    }
  }
  for (uint32_t y = 0; y < gy; ++y)
    for (uint32_t x = 0; x < gx; ++x) {
      const uint32_t a = y * (gx + 1) + x, b = a + 1, c = a + gx + 1, d = c + 1;
      AddTriangle(m, a, b, d);
      AddTriangle(m, a, d, c);
    }
  Finish(m);
  s.meshes.push_back(std::move(m));
  s.instances.push_back(Instance{0, dmat4(1.0), "height field"});
  return s;
}

Scene MakeSoup(uint32_t triangles, float areaPixels, int width, int height) {
  Scene s = ParametricScene("soup:" + std::to_string(triangles) + ":" + std::to_string(areaPixels));
  Mesh m;
  m.name = "soup";
  Lcg rng;
  const float side = std::sqrt(2.0f * areaPixels);
  const float sx = 2.0f * side / float(width), sy = 2.0f * side / float(height);
  const vec3 n(0, 0, 1);
  for (uint32_t i = 0; i < triangles; ++i) {
    const float cx = rng.Next() * 2.0f - 1.0f;
    const float cy = rng.Next() * 2.0f - 1.0f;
    const float z = rng.Next() * 1.8f - 0.9f;
    vec2 uv[3];
    for (vec2& t : uv) {
      t.x = rng.Next();
      t.y = rng.Next();
    }
    const uint32_t a = AddVertex(m, vec3(cx, cy, z), n, uv[0]);
    const uint32_t b = AddVertex(m, vec3(cx + sx, cy, z), n, uv[1]);
    const uint32_t c = AddVertex(m, vec3(cx, cy + sy, z), n, uv[2]);
    AddTriangle(m, a, b, c);
  }
  Finish(m);
  s.meshes.push_back(std::move(m));
  s.instances.push_back(Instance{0, dmat4(1.0), "soup"});
  return s;
}

Scene MakeQuads(uint32_t layers, bool backToFront) {
  Scene s = ParametricScene(std::string(backToFront ? "quadsb:" : "quads:") + std::to_string(layers));
  Mesh m;
  m.name = "quads";
  const vec3 n(0, 0, 1);
  for (uint32_t k = 0; k < layers; ++k) {
    // Layer 0 is the nearest (z = -0.99 under GL's LESS), the last the farthest (z = 0.99).
    const uint32_t layer = backToFront ? layers - 1 - k : k;
    const float z = layers == 1 ? 0.0f : -0.99f + 1.98f * float(layer) / float(layers - 1);
    const uint32_t a = AddVertex(m, vec3(-1, -1, z), n, vec2(0, 0));
    const uint32_t b = AddVertex(m, vec3(1, -1, z), n, vec2(1, 0));
    const uint32_t c = AddVertex(m, vec3(1, 1, z), n, vec2(1, 1));
    const uint32_t d = AddVertex(m, vec3(-1, 1, z), n, vec2(0, 1));
    AddTriangle(m, a, b, c);
    AddTriangle(m, a, c, d);
  }
  Finish(m);
  s.meshes.push_back(std::move(m));
  s.instances.push_back(Instance{0, dmat4(1.0), "quads"});
  return s;
}

bool IsBuiltinSceneName(const std::string& spec) {
  return spec.empty() || spec == "room" || spec == "sphere-on-plane" || spec.rfind("mesh:", 0) == 0 ||
         spec.rfind("soup:", 0) == 0 || spec.rfind("quads:", 0) == 0 || spec.rfind("quadsb:", 0) == 0;
}

Scene MakeOrLoadScene(const std::string& spec, int width, int height) {
  if (spec.empty() || spec == "room") return MakeBuiltinRoom();
  if (spec == "sphere-on-plane") return MakeSphereOnPlane();
  const size_t colon = spec.find(':');
  if (colon != std::string::npos && IsBuiltinSceneName(spec)) {
    const std::string kind = spec.substr(0, colon), rest = spec.substr(colon + 1);
    if (kind == "mesh") return MakeMeshGrid(ParseCount(spec, rest, 50'000'000));
    if (kind == "quads" || kind == "quadsb") return MakeQuads(ParseCount(spec, rest, 10'000), kind == "quadsb");
    if (kind == "soup") {
      const size_t c2 = rest.find(':');
      if (c2 == std::string::npos) throw InputError(spec, "expected soup:N:A (N triangles of A pixels)");
      const uint32_t n = ParseCount(spec, rest.substr(0, c2), 50'000'000);
      const std::string a = rest.substr(c2 + 1);
      char* end = nullptr;
      const double area = std::strtod(a.c_str(), &end);
      if (a.empty() || *end != '\0' || !(area > 0) || area > 1e7)
        throw InputError(spec, "triangle area must be a number of pixels in (0, 1e7], got '" + a + "'");
      return MakeSoup(n, float(area), width, height);
    }
  }
  return LoadScene(spec);
}

}  // namespace gloam
