// Scene utilities: counts, validation, normal generation, bounds and mip chains.
//
// Conventions: see scene/scene.h. Validation computes in double so that the 1e7 m world-space limit
// is tested on exact transformed positions, not on float-rounded ones. Mip levels are filtered
// from the previous level's unquantized linear values, so rounding does not accumulate down the
// chain; every sum is written in a fixed order (no FMA, see cmake/GloamFlags.cmake), so the result
// is the same bits on every machine.
#include "scene/scene.h"

#include <stb/stb_image.h>

#include <algorithm>
#include <climits>
#include <atomic>
#include <cmath>
#include <string>

#include "core/color.h"
#include "core/error.h"
#include "core/hash.h"

namespace gloam {

uint64_t NextTextureVersion() {
  static std::atomic<uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}


uint64_t Scene::InstancedTriangleCount() const {
  uint64_t n = 0;
  for (const Instance& inst : instances)
    if (inst.mesh < meshes.size()) n += meshes[inst.mesh].triangleCount();
  return n;
}

uint64_t Scene::UniqueTriangleCount() const {
  uint64_t n = 0;
  for (const Mesh& m : meshes) n += m.triangleCount();
  return n;
}

namespace {

constexpr double kMaxWorldDistance = 1e7;   // metres, scene.h
constexpr float kUnitNormalTolerance = 1e-3f;

bool Finite(const dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

bool Affine(const dmat4& m) {
  return std::fabs(m[0][3]) <= 1e-9 && std::fabs(m[1][3]) <= 1e-9 && std::fabs(m[2][3]) <= 1e-9 &&
         std::fabs(m[3][3] - 1.0) <= 1e-9;
}

std::string MeshLabel(const Scene& scene, size_t i) {
  std::string s = "mesh " + std::to_string(i);
  if (!scene.meshes[i].name.empty()) s += " (\"" + scene.meshes[i].name + "\")";
  return s;
}

void ValidateMesh(const Scene& scene, size_t mi, const std::string& where) {
  const Mesh& m = scene.meshes[mi];
  const size_t n = m.px.size();
  const std::string label = MeshLabel(scene, mi);
  if (m.py.size() != n || m.pz.size() != n)
    throw InputError(where, label + ": position streams have different lengths");
  if (m.nx.size() != n || m.ny.size() != n || m.nz.size() != n)
    throw InputError(where, label + ": normal streams do not match the vertex count " +
                                std::to_string(n));
  if (!(m.u.empty() && m.v.empty()) && (m.u.size() != n || m.v.size() != n))
    throw InputError(where, label + ": uv streams do not match the vertex count " +
                                std::to_string(n));
  if (!(m.cr.empty() && m.cg.empty() && m.cb.empty()) &&
      (m.cr.size() != n || m.cg.size() != n || m.cb.size() != n))
    throw InputError(where, label + ": colour streams do not match the vertex count " +
                                std::to_string(n));
  if (n > 0xFFFFFFFFull) throw InputError(where, label + ": more than 2^32 vertices");
  if (m.indices.size() % 3 != 0)
    throw InputError(where, label + ": index count " + std::to_string(m.indices.size()) +
                                " is not a multiple of 3");
  for (size_t i = 0; i < m.indices.size(); ++i)
    if (m.indices[i] >= n)
      throw InputError(where, label + ": index " + std::to_string(i) + " = " +
                                  std::to_string(m.indices[i]) + " >= vertex count " +
                                  std::to_string(n));
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(m.px[i]) || !std::isfinite(m.py[i]) || !std::isfinite(m.pz[i]))
      throw InputError(where, label + ": vertex " + std::to_string(i) +
                                  " has a non-finite position");
    const float len = std::sqrt(m.nx[i] * m.nx[i] + m.ny[i] * m.ny[i] + m.nz[i] * m.nz[i]);
    if (!(std::fabs(len - 1.0f) <= kUnitNormalTolerance))
      throw InputError(where, label + ": vertex " + std::to_string(i) +
                                  " has a normal of length " + std::to_string(len) +
                                  " (must be unit)");
  }
  for (size_t i = 0; i < m.u.size(); ++i)
    if (!std::isfinite(m.u[i]) || !std::isfinite(m.v[i]))
      throw InputError(where, label + ": vertex " + std::to_string(i) + " has a non-finite uv");
  // A colour multiplies the albedo: outside [0, 1] a surface reflects more than it receives (or
  // negative light), which the GI bake's bounces amplify.
  for (size_t i = 0; i < m.cr.size(); ++i)
    for (const float c : {m.cr[i], m.cg[i], m.cb[i]})
      if (!(c >= -kFactorTolerance && c <= 1.0 + kFactorTolerance))
        throw InputError(where, label + ": vertex " + std::to_string(i) + " has the colour component " +
                                    MessageNumber(c) + ", outside [0, 1]");
  if (m.material >= scene.materials.size())
    throw InputError(where, label + ": material " + std::to_string(m.material) +
                                " does not exist (" + std::to_string(scene.materials.size()) +
                                " materials)");
}

// The farthest point of a transformed box is one of its 8 transformed corners (distance is
// convex), so testing corners is exact for "every vertex within the limit" whenever it passes;
// only when a corner fails are the vertices themselves tested, to name the real offender.
struct BoxD {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
};

BoxD MeshBox(const Mesh& m) {
  BoxD b;
  for (size_t i = 0; i < m.px.size(); ++i) {
    const double p[3] = {m.px[i], m.py[i], m.pz[i]};
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::min(b.lo[a], p[a]);
      b.hi[a] = std::max(b.hi[a], p[a]);
    }
  }
  return b;
}

void ValidateInstanceExtent(const Scene& scene, size_t ii, const BoxD& box,
                            const std::string& where) {
  const Instance& inst = scene.instances[ii];
  const Mesh& m = scene.meshes[inst.mesh];
  if (m.px.empty()) return;
  const double* lo = box.lo;
  const double* hi = box.hi;
  const dmat4& w = inst.worldFromObject;
  auto worldDistance = [&](double x, double y, double z) {
    const glm::dvec4 p = w * glm::dvec4(x, y, z, 1.0);
    return std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
  };
  bool cornersInside = true;
  for (int c = 0; c < 8 && cornersInside; ++c) {
    const double d = worldDistance((c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1],
                                   (c & 4) ? hi[2] : lo[2]);
    if (!(d <= kMaxWorldDistance)) cornersInside = false;
  }
  if (cornersInside) return;
  for (size_t i = 0; i < m.px.size(); ++i) {
    const double d = worldDistance(m.px[i], m.py[i], m.pz[i]);
    if (!(d <= kMaxWorldDistance))
      throw InputError(where, "instance " + std::to_string(ii) +
                                  (inst.name.empty() ? "" : " (\"" + inst.name + "\")") + " of " +
                                  MeshLabel(scene, inst.mesh) + ": vertex " + std::to_string(i) +
                                  " lies " + std::to_string(d) +
                                  " m from the origin in world space (limit 1e7 m)");
  }
}

void ValidateTexture(const Texture& t, size_t ti, const std::string& where) {
  const std::string label =
      "texture " + std::to_string(ti) + (t.name.empty() ? "" : " (\"" + t.name + "\")");
  if (t.mips.empty()) throw InputError(where, label + ": has no image");
  int w = t.mips[0].width, h = t.mips[0].height;
  if (w <= 0 || h <= 0) throw InputError(where, label + ": empty image");
  for (size_t l = 0; l < t.mips.size(); ++l) {
    const TextureMip& mip = t.mips[l];
    if (mip.width != w || mip.height != h)
      throw InputError(where, label + ": mip " + std::to_string(l) + " has the wrong size");
    if (mip.texels.size() != size_t(w) * size_t(h))
      throw InputError(where, label + ": mip " + std::to_string(l) + " has the wrong texel count");
    if (w == 1 && h == 1) {
      if (l + 1 != t.mips.size())
        throw InputError(where, label + ": mips continue past 1x1");
      return;
    }
    w = std::max(1, w / 2);
    h = std::max(1, h / 2);
  }
  throw InputError(where, label + ": mip chain does not reach 1x1");
}

}  // namespace

namespace {
constexpr double kMinFovRadians = 0.01 * 3.14159265358979323846 / 180.0;
constexpr double kMaxFovRadians = 179.0 * 3.14159265358979323846 / 180.0;
}  // namespace

void ValidateScene(const Scene& scene, const std::string& where) {
  for (size_t i = 0; i < scene.meshes.size(); ++i) ValidateMesh(scene, i, where);
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& mat = scene.materials[i];
    if (mat.baseColorTexture >= 0 && size_t(mat.baseColorTexture) >= scene.textures.size())
      throw InputError(where, "material " + std::to_string(i) + " (\"" + mat.name +
                                  "\"): texture " + std::to_string(mat.baseColorTexture) +
                                  " does not exist");
    if (mat.baseColorTexture < -1)
      throw InputError(where, "material " + std::to_string(i) + ": negative texture index");
    const std::string label = "material " + std::to_string(i) + " (\"" + mat.name + "\")";
    const float f[] = {mat.baseColorFactor.x, mat.baseColorFactor.y, mat.baseColorFactor.z,
                       mat.baseColorFactor.w, mat.metallic, mat.roughness, mat.emissive.x,
                       mat.emissive.y, mat.emissive.z, mat.alphaCutoff};
    for (float x : f)
      if (!std::isfinite(x)) throw InputError(where, label + ": non-finite factor");
    // glTF's ranges, for every loader: a base colour above 1 or a negative one is more (or less)
    // light out than in; metallic 5 or roughness -3 leave the BRDF's domain.
    const std::pair<const char*, float> unit[] = {
        {"base colour red", mat.baseColorFactor.x}, {"base colour green", mat.baseColorFactor.y},
        {"base colour blue", mat.baseColorFactor.z}, {"base colour alpha", mat.baseColorFactor.w},
        {"metallic", mat.metallic}, {"roughness", mat.roughness}};
    for (const auto& [name, x] : unit)
      if (!(x >= -kFactorTolerance && x <= 1.0 + kFactorTolerance))
        throw InputError(where, label + ": " + name + " " + MessageNumber(x) + " is outside [0, 1]");
    for (int k = 0; k < 3; ++k)
      if (!(mat.emissive[k] >= 0.0f) || !(mat.emissive[k] <= kMaxLightValue))
        throw InputError(where, label + ": emitted radiance " + MessageNumber(mat.emissive[k]) +
                                    " is outside [0, 1e12]");
    if (!(mat.alphaCutoff >= 0.0f)) throw InputError(where, label + ": alphaCutoff must be >= 0");
  }
  for (size_t i = 0; i < scene.textures.size(); ++i) ValidateTexture(scene.textures[i], i, where);
  std::vector<BoxD> boxes(scene.meshes.size());
  for (size_t i = 0; i < scene.meshes.size(); ++i) boxes[i] = MeshBox(scene.meshes[i]);
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    if (inst.mesh >= scene.meshes.size())
      throw InputError(where, "instance " + std::to_string(i) + ": mesh " +
                                  std::to_string(inst.mesh) + " does not exist");
    if (!Finite(inst.worldFromObject))
      throw InputError(where, "instance " + std::to_string(i) + " (\"" + inst.name +
                                  "\"): non-finite transform");
    // Every consumer transforms points as affine (no divide by w): a projective matrix would be
    // drawn as something else than it says. glTF requires TRS-decomposable matrices.
    if (!Affine(inst.worldFromObject))
      throw InputError(where, "instance " + std::to_string(i) + " (\"" + inst.name +
                                  "\"): transform is not affine (its bottom row must be 0 0 0 1)");
    ValidateInstanceExtent(scene, i, boxes[inst.mesh], where);
  }
  for (const Camera& cam : scene.cameras) {
    const std::string label = "camera \"" + cam.name + "\"";
    if (!Finite(cam.worldFromView) || !Finite(cam.clipFromWorldGiven))
      throw InputError(where, label + ": non-finite matrix");
    if (!Affine(cam.worldFromView) || !(std::fabs(glm::determinant(dmat3(cam.worldFromView))) > 1e-12))
      throw InputError(where, label + ": its pose is not an invertible affine transform");
    const dvec3 position(cam.worldFromView[3]);
    if (!(glm::length(position) <= kMaxWorldDistance))
      throw InputError(where, label + ": position " + MessageNumber(glm::length(position)) +
                                  " m from the origin (limit 1e7 m)");
    if (cam.projection == Camera::Projection::Perspective &&
        !(cam.zNear >= kMinCameraNear && cam.zNear <= kMaxCameraNear))
      throw InputError(where, label + ": zNear " + MessageNumber(cam.zNear) + " m is outside [1e-6, 1e3] m");
    if (cam.projection == Camera::Projection::Orthographic) {
      for (const double e : {cam.xmag, cam.ymag})
        if (!(e >= kMinOrthoExtent && e <= kMaxOrthoExtent))
          throw InputError(where, label + ": orthographic extent " + MessageNumber(e) + " m is outside [1e-6, 2e7] m");
      if (!(cam.zFar - cam.zNear >= kMinOrthoExtent && cam.zFar <= kMaxOrthoExtent))
        throw InputError(where, label + ": orthographic depth range [" + MessageNumber(cam.zNear) + ", " +
                                    MessageNumber(cam.zFar) + "] m must be at least 1e-6 m deep and end within 2e7 m");
    }
    // A field of view that renders: below 0.01 degrees the projection's scale (1 / tan) leaves
    // float's range for the frame's matrices; at 180 the tangent is infinite.
    if (cam.projection == Camera::Projection::Perspective &&
        !(cam.vfovRadians >= kMinFovRadians && cam.vfovRadians <= kMaxFovRadians))
      throw InputError(where, label + ": vertical field of view " + std::to_string(cam.vfovRadians * 57.29577951308232) +
                                  " degrees, outside [0.01, 179] degrees");
    // Orthographic depth is linear, so a near plane at 0 is fine there (glTF allows it).
    if (cam.projection == Camera::Projection::Perspective &&
        (!(cam.zNear > 0.0) || !std::isfinite(cam.zNear)))
      throw InputError(where, label + ": zNear must be > 0");
    if (cam.projection == Camera::Projection::Orthographic &&
        (!(cam.zNear >= 0.0) || !std::isfinite(cam.zNear)))
      throw InputError(where, label + ": zNear must be >= 0");
    if (cam.projection == Camera::Projection::Orthographic &&
        (!(cam.zFar > cam.zNear) || !std::isfinite(cam.zFar) || !(cam.ymag > 0.0) ||
         !std::isfinite(cam.ymag) || !(cam.xmag > 0.0) || !std::isfinite(cam.xmag)))
      throw InputError(where, label + ": orthographic extents must be > 0 and zFar > zNear");
    if (!(cam.aspect >= 0.0) || !std::isfinite(cam.aspect))
      throw InputError(where, label + ": aspect must be >= 0");
  }
  if (scene.sun) {
    const Sun& s = *scene.sun;
    const float len = glm::length(s.directionToSun);
    if (!(std::fabs(len - 1.0f) <= kUnitNormalTolerance))
      throw InputError(where, "sun: direction is not a unit vector");
    for (int k = 0; k < 3; ++k)
      if (!(s.radiance[k] >= 0) || !(s.radiance[k] <= kMaxLightValue))
        throw InputError(where, "sun: radiance " + MessageNumber(s.radiance[k]) + " is outside [0, 1e12]");
    if (!(s.angularDiameterRadians > 0.0f) || !(s.angularDiameterRadians < 3.14159265f))
      throw InputError(where, "sun: angular diameter out of (0, pi)");
  }
  if (scene.sky) {
    for (const vec3& c : {scene.sky->zenith, scene.sky->horizon, scene.sky->ground})
      for (int k = 0; k < 3; ++k)
        if (!(c[k] >= 0.0f) || !(c[k] <= kMaxLightValue)) throw InputError(where, "sky: radiance must be in [0, 1e12]");
  }
  for (size_t i = 0; i < scene.lights.size(); ++i)
    if (const std::string e = ValidatePunctualLight(scene.lights[i]); !e.empty())
      throw InputError(where, "light " + std::to_string(i) + " (\"" + scene.lights[i].name + "\"): " + e);
}

bool HasDrawableTriangle(const Scene& scene) {
  for (const Instance& in : scene.instances) {
    const Mesh& mesh = scene.meshes[in.mesh];
    if (mesh.triangleCount() == 0 || glm::determinant(dmat3(in.worldFromObject)) == 0.0) continue;
    for (uint32_t t = 0; t < mesh.triangleCount(); ++t) {
      dvec3 p[3];
      for (int c = 0; c < 3; ++c) {
        const uint32_t v = mesh.indices[3 * t + uint32_t(c)];
        p[c] = dvec3(in.worldFromObject * glm::dvec4(mesh.px[v], mesh.py[v], mesh.pz[v], 1.0));
      }
      if (0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0])) > 1e-20) return true;
    }
  }
  return false;
}

bool IsAreaLight(const Scene& scene, uint32_t instance) {
  const Mesh& mesh = scene.meshes[scene.instances[instance].mesh];
  const Material& m = scene.materials[mesh.material];
  if (!(m.emissive.x > 0 || m.emissive.y > 0 || m.emissive.z > 0)) return false;
  if (mesh.triangleCount() == 0 || mesh.triangleCount() > kMaxAreaLightTriangles) return false;
  if (IsCutOutEverywhere(scene, mesh)) return false;
  return !(m.alphaMode == AlphaMode::Mask && SamplesBaseColorTexture(scene, mesh));
}

std::vector<AreaLight> FindAreaLights(const Scene& scene) {
  std::vector<AreaLight> lights;
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    if (!IsAreaLight(scene, i)) continue;
    const Instance& in = scene.instances[i];
    const Mesh& mesh = scene.meshes[in.mesh];
    const Material& m = scene.materials[mesh.material];
    AreaLight l;
    l.instance = i;
    l.radiance = m.emissive;
    l.twoSided = m.doubleSided;
    dvec3 centroid(0.0), normal(0.0);
    double area = 0;
    for (uint32_t t = 0; t < mesh.triangleCount(); ++t) {
      dvec3 p[3];
      for (int c = 0; c < 3; ++c) {
        const uint32_t v = mesh.indices[3 * t + uint32_t(c)];
        p[c] = dvec3(in.worldFromObject * glm::dvec4(mesh.px[v], mesh.py[v], mesh.pz[v], 1.0));
      }
      for (const dvec3& q : p) l.triangles.push_back(vec3(q));
      const dvec3 c = glm::cross(p[1] - p[0], p[2] - p[0]);
      const double a = 0.5 * glm::length(c);
      centroid += (p[0] + p[1] + p[2]) * (a / 3.0);
      normal += c * 0.5;
      area += a;
    }
    if (!(area > 0)) continue;
    l.centroid = vec3(centroid / area);
    const double nlen = glm::length(normal);
    l.normal = nlen > 0 ? vec3(normal / nlen) : vec3(0, 1, 0);
    l.area = float(area);
    lights.push_back(std::move(l));
  }
  return lights;
}

LightSetup LightSetup::FromScene(const Scene& scene) {
  LightSetup l;
  l.sun = scene.sun;
  l.sky = scene.sky;
  l.punctual = scene.lights;
  return l;
}

std::string ValidatePunctualLight(const PunctualLight& l) {
  for (int k = 0; k < 3; ++k)
    if (!(std::fabs(double(l.position[k])) <= kMaxWorldDistance)) return "position must be finite and within 1e7 m";
  for (int k = 0; k < 3; ++k)
    if (!(l.intensity[k] >= 0.0f) || !(l.intensity[k] <= kMaxLightValue)) return "intensity must be in [0, 1e12]";
  if (!(l.range >= 0.0f) || !std::isfinite(l.range)) return "range must be finite and >= 0 (0: infinite)";
  if (l.type == PunctualType::Spot) {
    const float len = glm::length(l.direction);
    if (!(std::fabs(len - 1.0f) <= kUnitNormalTolerance)) return "direction is not a unit vector";
    if (!(l.innerConeAngle >= 0.0f)) return "innerConeAngle must be >= 0";
    if (!(l.outerConeAngle > l.innerConeAngle)) return "outerConeAngle must be greater than innerConeAngle";
    if (!(l.outerConeAngle <= 1.5707964f)) return "outerConeAngle must be at most pi / 2";
  }
  return "";
}

bool SamplesBaseColorTexture(const Scene& scene, const Mesh& mesh) {
  const int t = scene.materials[mesh.material].baseColorTexture;
  return t >= 0 && size_t(t) < scene.textures.size() && !scene.textures[size_t(t)].mips.empty() && !mesh.u.empty();
}

bool IsCutOutEverywhere(const Scene& scene, const Mesh& mesh) {
  const Material& m = scene.materials[mesh.material];
  return m.alphaMode == AlphaMode::Mask && !SamplesBaseColorTexture(scene, mesh) && !(m.baseColorFactor.w >= m.alphaCutoff);
}

void GenerateMissingNormals(Mesh& mesh) {
  if (!mesh.nx.empty()) return;
  const size_t n = mesh.px.size();
  // Accumulated in double: the cross product of the two edges is twice the triangle's area along
  // its normal, so summing it weights every face by its area.
  std::vector<double> ax(n, 0.0), ay(n, 0.0), az(n, 0.0);
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t i0 = mesh.indices[t], i1 = mesh.indices[t + 1], i2 = mesh.indices[t + 2];
    if (i0 >= n || i1 >= n || i2 >= n) continue;  // ValidateScene reports it
    const double e1x = double(mesh.px[i1]) - mesh.px[i0], e1y = double(mesh.py[i1]) - mesh.py[i0],
                 e1z = double(mesh.pz[i1]) - mesh.pz[i0];
    const double e2x = double(mesh.px[i2]) - mesh.px[i0], e2y = double(mesh.py[i2]) - mesh.py[i0],
                 e2z = double(mesh.pz[i2]) - mesh.pz[i0];
    const double cx = e1y * e2z - e1z * e2y;
    const double cy = e1z * e2x - e1x * e2z;
    const double cz = e1x * e2y - e1y * e2x;
    for (uint32_t i : {i0, i1, i2}) {
      ax[i] += cx;
      ay[i] += cy;
      az[i] += cz;
    }
  }
  mesh.nx.resize(n);
  mesh.ny.resize(n);
  mesh.nz.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double len = std::sqrt(ax[i] * ax[i] + ay[i] * ay[i] + az[i] * az[i]);
    if (len > 0.0 && std::isfinite(len)) {
      mesh.nx[i] = float(ax[i] / len);
      mesh.ny[i] = float(ay[i] / len);
      mesh.nz[i] = float(az[i] / len);
    } else {
      // Unused or only in degenerate triangles: any unit vector keeps the contract.
      mesh.nx[i] = 0.0f;
      mesh.ny[i] = 1.0f;
      mesh.nz[i] = 0.0f;
    }
  }
}

void ComputeBounds(Mesh& mesh) {
  mesh.bounds = Bounds3{};
  for (size_t i = 0; i < mesh.px.size(); ++i)
    mesh.bounds.Extend(vec3(mesh.px[i], mesh.py[i], mesh.pz[i]));
}

void BuildMipChain(Texture& texture) {
  if (texture.mips.empty()) return;
  texture.mips.resize(1);
  const TextureMip& base = texture.mips[0];
  int w = base.width, h = base.height;
  if (w <= 0 || h <= 0 || base.texels.size() != size_t(w) * size_t(h)) return;

  // Linear RGBA of the current level, 4 floats per texel.
  std::vector<float> cur(size_t(w) * size_t(h) * 4);
  const float* toLinear = SrgbToLinearTable();
  for (size_t i = 0; i < base.texels.size(); ++i) {
    const uint32_t t = base.texels[i];
    for (int c = 0; c < 4; ++c) {
      const uint8_t code = uint8_t(t >> (8 * c));
      cur[4 * i + c] = (texture.srgb && c < 3) ? toLinear[code] : float(code) * (1.0f / 255.0f);
    }
  }
  auto encodeLinear = [](float x) -> uint32_t {
    if (!(x > 0.0f)) return 0;
    if (x >= 1.0f) return 255;
    return uint32_t(std::floor(x * 255.0f + 0.5f));
  };

  while (w > 1 || h > 1) {
    const int nw = std::max(1, w / 2), nh = std::max(1, h / 2);
    // A dimension of 1 stays 1: both taps then read the same row or column.
    const int dx = w > 1 ? 1 : 0, dy = h > 1 ? 1 : 0;
    std::vector<float> next(size_t(nw) * size_t(nh) * 4);
    TextureMip mip;
    mip.width = nw;
    mip.height = nh;
    mip.texels.resize(size_t(nw) * size_t(nh));
    for (int y = 0; y < nh; ++y) {
      const size_t r0 = size_t(2 * y) * size_t(w), r1 = size_t(2 * y + dy) * size_t(w);
      for (int x = 0; x < nw; ++x) {
        const size_t x0 = size_t(2 * x), x1 = size_t(2 * x + dx);
        const size_t o = (size_t(y) * size_t(nw) + size_t(x)) * 4;
        uint32_t packed = 0;
        for (int c = 0; c < 4; ++c) {
          const float a = cur[(r0 + x0) * 4 + c], b = cur[(r0 + x1) * 4 + c];
          const float d = cur[(r1 + x0) * 4 + c], e = cur[(r1 + x1) * 4 + c];
          const float v = ((a + b) + (d + e)) * 0.25f;
          next[o + c] = v;
          const uint32_t code = (texture.srgb && c < 3) ? LinearToSrgb(v) : encodeLinear(v);
          packed |= code << (8 * c);
        }
        mip.texels[size_t(y) * size_t(nw) + size_t(x)] = packed;
      }
    }
    texture.mips.push_back(std::move(mip));
    cur.swap(next);
    w = nw;
    h = nh;
  }
}

std::string ImageStructureProblem(const unsigned char* bytes, size_t size) {
  if (SniffImage(bytes, size) != ImageSignature::Png) return "";
  size_t at = 8;
  for (int chunk = 0;; ++chunk) {
    if (size - at < 12) return "PNG chunk " + std::to_string(chunk) + " is cut off (no IEND)";
    const uint32_t length = uint32_t(bytes[at]) << 24 | uint32_t(bytes[at + 1]) << 16 | uint32_t(bytes[at + 2]) << 8 |
                            uint32_t(bytes[at + 3]);
    if (length > size - at - 12)
      return "PNG chunk " + std::to_string(chunk) + " claims " + std::to_string(length) + " bytes, the file has " +
             std::to_string(size - at - 12) + " left";
    if (std::equal(bytes + at + 4, bytes + at + 8, "IEND")) return "";
    at += 12 + size_t(length);
  }
}

std::string ImageFileProblem(const unsigned char* bytes, size_t size, bool objFormats, bool tgaByName, int* width,
                             int* height) {
  *width = *height = 0;
  const ImageSignature format = SniffImage(bytes, size);
  if (!objFormats && format != ImageSignature::Png && format != ImageSignature::Jpeg)
    return "not a PNG or JPEG image (glTF's image formats)";
  if (objFormats && format == ImageSignature::Unknown && !tgaByName) return "not a PNG, JPEG, BMP or TGA image";
  if (std::string problem = ImageStructureProblem(bytes, size); !problem.empty()) return problem;
  if (size > size_t(INT32_MAX)) return "larger than 2 GiB";
  int w = 0, h = 0, channels = 0;
  if (!stbi_info_from_memory(bytes, int(size), &w, &h, &channels) || w <= 0 || h <= 0) return "";
  if (w > kMaxTextureSide || h > kMaxTextureSide)
    return std::to_string(w) + " x " + std::to_string(h) + " texels, more than " + std::to_string(kMaxTextureSide) +
           " on a side";
  *width = w;
  *height = h;
  return "";
}

uint64_t SceneGeometryKey(const Scene& scene) {
  Hasher k;
  k.String("gloam scene geometry 1");
  k.Value(uint64_t(scene.meshes.size()));
  for (const Mesh& m : scene.meshes) {
    for (const auto* v : {&m.px, &m.py, &m.pz}) k.Vector(*v);
    k.Vector(m.indices);
  }
  k.Value(uint64_t(scene.instances.size()));
  for (const Instance& in : scene.instances) {
    k.Value(in.mesh);
    k.Value(in.worldFromObject);
  }
  return k.h;
}

}  // namespace gloam
