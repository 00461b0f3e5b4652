// glTF 2.0 (.gltf and .glb) loading through tinygltf 2.7 (Debian's shared build: the header is
// included without TINYGLTF_IMPLEMENTATION; JSON and stb_image live in the libraries).
//
// Conventions
// - The default scene's node hierarchy is walked in document order (pre-order, children in
//   order). Node transforms (matrix, or T * R * S) are composed in double; Instance and camera
//   poses are those world matrices.
// - Instancing: one gloam Mesh per (glTF mesh, primitive) pair, created on first use; every node
//   using that glTF mesh gets Instances referring to the same Meshes.
// - Materials map one to one onto Scene::materials (same index); primitives without one get a
//   default material (glTF defaults) appended after them. Textures are made per (glTF texture,
//   colour encoding) on first use.
// - tinygltf does not bounds-check buffer views, so every byte range is checked here before it
//   is read: the .glb container (before tinygltf sees it), image buffer views (in our image
//   callback, which decodes to RGBA8 with stb_image), and every accessor.
// - sRGB: baseColorTexture is sRGB-encoded by the glTF rule. A material whose extras carry
//   "baseColorTexture_pbrt_linear": true (../shared/scenes/san-miguel, whose texels are linear
//   reflectance as pbrt reads them) gets a linear (srgb = false) texture instead.
// core/math.h configures GLM (GLM_FORCE_XYZW_ONLY), so it comes before any other GLM header.
#include "core/math.h"
#include <glm/gtc/quaternion.hpp>
#include <stb/stb_image.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>

#include "core/error.h"
#include "core/input_file.h"
#include "scene/gltf_json_check.h"
#include "scene/load.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

// tinygltf's file system (buffer and image URIs) through core/input_file.h's rules. A refusal
// is kept in `problem` (tinygltf's own message would be "file not found") and thrown after.
struct GltfFiles {
  std::string folder, path;  // the scene's folder and file
  std::optional<InputError> problem;  // the first refusal
  double reserved = 0;       // bytes the scene's images and meshes need so far
  const tinygltf::Model* model = nullptr;
};
bool GltfFileExists(const std::string& file, void* user) {
  GltfFiles& f = *static_cast<GltfFiles*>(user);
  // tinygltf looks for a file in the scene's folder, then in the current directory ("."): only
  // the first is the scene's file; the second would make the result depend on where gloam runs.
  const bool inFolder = file.size() > f.folder.size() + 1 && file.compare(0, f.folder.size(), f.folder) == 0 &&
                        file[f.folder.size()] == '/';
  if (!inFolder) return false;
  try {
    const std::string uri = file.substr(f.folder.size() + 1);
    ResolveInside(f.folder, uri, f.path, "a file it names");
  } catch (const InputError& e) {
    if (!f.problem) f.problem = e;
    return false;
  }
  std::error_code ec;
  if (!fs::exists(file, ec)) return false;  // tinygltf names it, and the loader after it
  try {
    CheckRegularFile(file);
    return true;
  } catch (const InputError& e) {
    if (!f.problem) f.problem = InputError(f.path, e.what());
    return false;
  }
}
std::string GltfExpandPath(const std::string& path, void*) { return path; }  // no ~ or $VAR expansion
bool GltfReadFile(std::vector<unsigned char>* out, std::string* err, const std::string& file, void* user) {
  GltfFiles& f = *static_cast<GltfFiles*>(user);
  if (!GltfFileExists(file, user)) {
    if (err && f.problem) *err += std::string(f.problem->what()) + "\n";
    return false;
  }
  try {
    *out = ReadInputFile(file);
    return true;
  } catch (const InputError& e) {
    if (!f.problem) f.problem = e;
    if (err) *err += std::string(e.what()) + "\n";
    return false;
  }
}
bool GltfWriteFile(std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }

uint32_t ReadU32(const unsigned char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);  // glb is little-endian, as is every target of this project
  return v;
}

// Checks the .glb container (header and chunk table) so that tinygltf only ever sees chunks
// that lie inside the file, and drops chunks of unknown types, which the glTF spec says a loader
// must ignore (tinygltf 2.7 takes the chunk after JSON as BIN whatever its type): `b` is then
// rewritten as header, JSON, first BIN. Returns the byte count tinygltf should read.
size_t CheckGlbContainer(std::vector<unsigned char>& b, const std::string& path) {
  if (b.size() < 12)
    throw InputError(path, "truncated .glb: " + std::to_string(b.size()) +
                               " bytes, shorter than the 12-byte header");
  if (std::memcmp(b.data(), "glTF", 4) != 0)
    throw InputError(path, "not a binary glTF file (bad magic)");
  const uint32_t version = ReadU32(&b[4]), length = ReadU32(&b[8]);
  if (version != 2)
    throw InputError(path, "unsupported .glb version " + std::to_string(version));
  if (length > b.size())
    throw InputError(path, "truncated .glb: header says " + std::to_string(length) +
                               " bytes, file has " + std::to_string(b.size()));
  size_t offset = 12;
  int chunk = 0;
  size_t jsonAt = 0, binAt = 0;  // chunk offsets (0: none)
  bool unknown = false;
  while (offset < length) {
    if (length - offset < 8)
      throw InputError(path, "truncated .glb: chunk " + std::to_string(chunk) +
                                 " header is incomplete");
    const uint32_t chunkLength = ReadU32(&b[offset]), chunkType = ReadU32(&b[offset + 4]);
    if (chunkLength > length - offset - 8)
      throw InputError(path, "truncated .glb: chunk " + std::to_string(chunk) + " needs " +
                                 std::to_string(chunkLength) + " bytes, " +
                                 std::to_string(length - offset - 8) + " remain");
    if (chunk == 0 && chunkType != 0x4E4F534Au)  // "JSON"
      throw InputError(path, "invalid .glb: the first chunk is not JSON");
    if (chunk == 0) jsonAt = offset;
    else if (chunkType == 0x004E4942u && binAt == 0) binAt = offset;  // "BIN\0"
    else unknown = true;  // an unknown type, or a second BIN (the spec allows one)
    offset += 8 + size_t(chunkLength);
    ++chunk;
  }
  if (chunk == 0) throw InputError(path, "truncated .glb: no JSON chunk");
  if (!unknown) return length;
  std::vector<unsigned char> kept(b.begin(), b.begin() + 12);
  for (const size_t at : {jsonAt, binAt}) {
    if (at == 0) continue;
    kept.insert(kept.end(), b.begin() + long(at), b.begin() + long(at + 8 + ReadU32(&b[at])));
  }
  const uint32_t keptLength = uint32_t(kept.size());
  std::memcpy(&kept[8], &keptLength, 4);
  b = std::move(kept);
  return keptLength;
}

// tinygltf image callback: decodes to RGBA8, after checking that an embedded image's buffer
// view lies inside its buffer (tinygltf hands us a pointer it has not checked).
bool DecodeImage(tinygltf::Image* image, const int imageIndex, std::string* err, std::string*,
                 int reqWidth, int reqHeight, const unsigned char* bytes, int size,
                 void* userData) {
  GltfFiles& files = *static_cast<GltfFiles*>(userData);
  const tinygltf::Model* model = files.model;
  const std::string& named = image->uri.empty() ? image->name : image->uri;
  const std::string label = "image " + std::to_string(imageIndex) + " (\"" +
                            (named.rfind("data:", 0) == 0 ? std::string("a data URI") : named.substr(0, 200)) + "\")";
  if (image->bufferView >= 0) {
    if (size_t(image->bufferView) >= model->bufferViews.size()) {
      *err += label + ": buffer view " + std::to_string(image->bufferView) + " does not exist\n";
      return false;
    }
    const tinygltf::BufferView& bv = model->bufferViews[size_t(image->bufferView)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= model->buffers.size()) {
      *err += label + ": buffer " + std::to_string(bv.buffer) + " does not exist\n";
      return false;
    }
    const size_t bufferSize = model->buffers[size_t(bv.buffer)].data.size();
    if (bv.byteOffset > bufferSize || bv.byteLength > bufferSize - bv.byteOffset ||
        bv.byteLength > size_t(INT32_MAX)) {
      *err += label + ": buffer view " + std::to_string(image->bufferView) +
              " lies outside its buffer\n";
      return false;
    }
    size = int(bv.byteLength);
  }
  if (size <= 0 || bytes == nullptr) {
    *err += label + ": no image data\n";
    return false;
  }
  int w = 0, h = 0, comp = 0;
  std::string problem = ImageFileProblem(bytes, size_t(size), false, false, &w, &h);  // scene/scene.h
  // Its size before decoding: stb's RGBA8, tinygltf's copy, the texture and its mips.
  if (problem.empty() && w > 0) {
    files.reserved += double(w) * double(h) * 4.0 * (2.0 + 4.0 / 3.0);
    problem = AllocationProblem(files.reserved, std::to_string(w) + " x " + std::to_string(h) +
                                                    " texels (with the scene's earlier images)");
  }
  if (!problem.empty()) {
    *err += label + ": " + problem + "\n";
    if (!files.problem) files.problem = InputError(files.path, label + ": " + problem);
    return false;
  }
  unsigned char* data = stbi_load_from_memory(bytes, size, &w, &h, &comp, 4);
  if (!data) {
    const char* why = stbi_failure_reason();
    *err += label + ": cannot decode image (" + (why ? why : "unknown format") + ")\n";
    return false;
  }
  if (w < 1 || h < 1 || (reqWidth > 0 && reqWidth != w) || (reqHeight > 0 && reqHeight != h)) {
    stbi_image_free(data);
    *err += label + ": invalid image size\n";
    return false;
  }
  image->width = w;
  image->height = h;
  image->component = 4;
  image->bits = 8;
  image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image.assign(data, data + size_t(w) * size_t(h) * 4);
  stbi_image_free(data);
  return true;
}

dmat4 LocalFromNode(const tinygltf::Node& n, const std::string& path, size_t ni) {
  const std::string label = "node " + std::to_string(ni) + " (\"" + n.name + "\")";
  if (!n.matrix.empty()) {
    if (n.matrix.size() != 16) throw InputError(path, label + ": matrix needs 16 numbers");
    dmat4 m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = n.matrix[size_t(c * 4 + r)];
    return m;
  }
  dmat4 t(1.0), r(1.0), s(1.0);
  if (!n.translation.empty()) {
    if (n.translation.size() != 3)
      throw InputError(path, label + ": translation needs 3 numbers");
    t = glm::translate(dmat4(1.0), dvec3(n.translation[0], n.translation[1], n.translation[2]));
  }
  if (!n.rotation.empty()) {
    if (n.rotation.size() != 4) throw InputError(path, label + ": rotation needs 4 numbers");
    glm::dquat q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);  // glTF: x y z w
    const double len = glm::length(q);
    if (!(len > 0.0) || !std::isfinite(len))
      throw InputError(path, label + ": rotation is not a valid quaternion");
    r = glm::mat4_cast(q / len);
  }
  if (!n.scale.empty()) {
    if (n.scale.size() != 3) throw InputError(path, label + ": scale needs 3 numbers");
    s = glm::scale(dmat4(1.0), dvec3(n.scale[0], n.scale[1], n.scale[2]));
  }
  return t * r * s;
}

// One accessor, checked against its buffer view and buffer; components decoded to float.
struct AccessorView {
  const unsigned char* base = nullptr;  // nullptr: no buffer view, every value is 0 (glTF rule)
  size_t stride = 0, count = 0;
  int components = 0, componentType = 0;
  bool normalized = false;

  float Get(size_t i, int c) const {
    if (!base) return 0.0f;
    const unsigned char* p = base + i * stride;
    switch (componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float f;
        std::memcpy(&f, p + 4 * c, 4);
        return f;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
        const float v = float(p[c]);
        return normalized ? v / 255.0f : v;
      }
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const float v = float(int8_t(p[c]));
        return normalized ? std::max(v / 127.0f, -1.0f) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t u;
        std::memcpy(&u, p + 2 * c, 2);
        return normalized ? float(u) / 65535.0f : float(u);
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t s;
        std::memcpy(&s, p + 2 * c, 2);
        return normalized ? std::max(float(s) / 32767.0f, -1.0f) : float(s);
      }
      default: {  // UNSIGNED_INT (checked when the view was made)
        uint32_t u;
        std::memcpy(&u, p + 4 * c, 4);
        return float(u);
      }
    }
  }
  uint32_t GetIndex(size_t i) const {
    const unsigned char* p = base + i * stride;
    switch (componentType) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return p[0];
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t u;
        std::memcpy(&u, p, 2);
        return u;
      }
      default: {
        uint32_t u;
        std::memcpy(&u, p, 4);
        return u;
      }
    }
  }
};

class GltfLoader {
 public:
  // reserved: the bytes the scene's images need (DecodeImage's count); meshes add theirs.
  GltfLoader(tinygltf::Model& model, std::string path, double reserved)
      : model_(model), path_(std::move(path)) {
    reserved_ = reserved;
  }

  Scene Load() {
    // glTF 1.0 files parse as JSON too, into a model with nothing Gloam can read right.
    const std::string& version = model_.asset.version;
    if (version.size() < 2 || version[0] != '2' || version[1] != '.')
      Fail("asset.version is \"" + version + "\"; Gloam reads glTF 2.x");
    for (const std::string& ext : model_.extensionsRequired)
      if (ext != "KHR_materials_emissive_strength" && ext != "KHR_mesh_quantization" && ext != "KHR_lights_punctual")
        Fail("requires extension " + ext + ", which is not supported");
    scene_.name = path_;
    for (size_t i = 0; i < model_.materials.size(); ++i) scene_.materials.push_back(MakeMaterial(i));
    WalkNodes();
    return std::move(scene_);
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const { throw InputError(path_, what); }
  // Adds what `field` makes the scene allocate to its total and checks the total against the
  // memory budget, before allocating.
  void Reserve(double bytes, const std::string& field) {
    reserved_ += bytes;
    CheckAllocation(reserved_, path_, field + " (with the scene's earlier data)");
  }
  double reserved_ = 0;
  bool hasDirectional_ = false;

  void WalkNodes() {
    std::vector<int> roots;
    if (!model_.scenes.empty()) {
      int s = model_.defaultScene >= 0 ? model_.defaultScene : 0;
      if (size_t(s) >= model_.scenes.size())
        Fail("default scene " + std::to_string(s) + " does not exist");
      roots = model_.scenes[size_t(s)].nodes;
    } else {
      // No scene: show every root node rather than nothing.
      std::vector<char> isChild(model_.nodes.size(), 0);
      for (const tinygltf::Node& n : model_.nodes)
        for (int c : n.children)
          if (c >= 0 && size_t(c) < model_.nodes.size()) isChild[size_t(c)] = 1;
      for (size_t i = 0; i < model_.nodes.size(); ++i)
        if (!isChild[i]) roots.push_back(int(i));
    }
    // Iterative, and every node visited at most once: a cycle or a shared child is an error,
    // never a hang.
    std::vector<char> visited(model_.nodes.size(), 0);
    struct Item {
      int node;
      dmat4 parentWorld;
    };
    std::vector<Item> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, dmat4(1.0)});
    while (!stack.empty()) {
      const Item item = stack.back();
      stack.pop_back();
      if (item.node < 0 || size_t(item.node) >= model_.nodes.size())
        Fail("node " + std::to_string(item.node) + " does not exist");
      const size_t ni = size_t(item.node);
      if (visited[ni])
        Fail("node " + std::to_string(ni) +
             " is reached twice (a cycle, or a node with two parents)");
      visited[ni] = 1;
      const tinygltf::Node& node = model_.nodes[ni];
      const dmat4 world = item.parentWorld * LocalFromNode(node, path_, ni);
      if (node.mesh >= 0) AddInstances(node, ni, world);
      if (node.camera >= 0) AddCamera(node, ni, world);
      if (const auto e = node.extensions.find("KHR_lights_punctual"); e != node.extensions.end()) AddLight(node, ni, world, e->second);
      for (auto c = node.children.rbegin(); c != node.children.rend(); ++c)
        stack.push_back({*c, world});
    }
  }

  void AddInstances(const tinygltf::Node& node, size_t ni, const dmat4& world) {
    if (size_t(node.mesh) >= model_.meshes.size())
      Fail("node " + std::to_string(ni) + ": mesh " + std::to_string(node.mesh) +
           " does not exist");
    const tinygltf::Mesh& gm = model_.meshes[size_t(node.mesh)];
    for (size_t p = 0; p < gm.primitives.size(); ++p) {
      const int m = MeshFor(size_t(node.mesh), p);
      if (m < 0) continue;
      Instance inst;
      inst.mesh = uint32_t(m);
      inst.worldFromObject = world;
      inst.name = node.name;
      scene_.instances.push_back(std::move(inst));
    }
  }

  // KHR_lights_punctual: the node's light at the node's origin, shining along its -Z axis. Point
  // and spot lights become Scene::lights; a directional light becomes the scene's sun (a disc of
  // 0.533 degrees whose illuminance is the light's intensity in lux, colour included), unless a
  // cameras.json gives one.
  void AddLight(const tinygltf::Node& node, size_t ni, const dmat4& world, const tinygltf::Value& ext) {
    const std::string nodeLabel = "node " + std::to_string(ni) + " (\"" + node.name + "\")";
    if (!ext.IsObject() || !ext.Has("light") || !ext.Get("light").IsInt())
      Fail(nodeLabel + ": KHR_lights_punctual needs an integer \"light\"");
    const int li = ext.Get("light").GetNumberAsInt();
    if (li < 0 || size_t(li) >= model_.lights.size())
      Fail(nodeLabel + ": light " + std::to_string(li) + " does not exist");
    const tinygltf::Light& gl = model_.lights[size_t(li)];
    const std::string label = "light " + std::to_string(li) + " (\"" + gl.name + "\") on " + nodeLabel;
    vec3 color(1.0f);
    if (!gl.color.empty()) {
      if (gl.color.size() != 3) Fail(label + ": color needs 3 numbers");
      for (int k = 0; k < 3; ++k) {
        if (!(gl.color[size_t(k)] >= 0.0) || !(gl.color[size_t(k)] <= 1e30)) Fail(label + ": color must be finite and >= 0");
        color[k] = float(gl.color[size_t(k)]);
      }
    }
    if (!(gl.intensity >= 0.0) || !(gl.intensity < 1e30)) Fail(label + ": intensity must be finite and >= 0");
    if (!(gl.range >= 0.0) || !(gl.range < 1e30)) Fail(label + ": range must be finite and > 0");
    // 0 is "no range" (infinite) in the light's float: a given range must not round to it.
    if (gl.range > 0.0 && !(gl.range >= 1e-6)) Fail(label + ": range " + MessageNumber(gl.range) + " m is below 1e-6 m");
    if (!(gl.intensity <= kMaxLightValue)) Fail(label + ": intensity " + MessageNumber(gl.intensity) + " is above 1e12");
    // Position and direction from the node's world transform; its axes must not collapse.
    for (int c = 0; c < 3; ++c) {
      const double len = glm::length(dvec3(world[c]));
      if (!(len > 1e-12) || !std::isfinite(len)) Fail(label + ": the node's transform is degenerate");
    }
    const dvec3 axisZ = dvec3(world[2]);
    if (!(std::fabs(glm::determinant(dmat3(world))) > 1e-30)) Fail(label + ": the node's transform is degenerate");
    const vec3 direction = vec3(-glm::normalize(axisZ));
    const vec3 rgb = color * float(gl.intensity);
    if (gl.type == "directional") {
      if (hasDirectional_) Fail(label + ": only one directional light is supported (it is the scene's sun)");
      hasDirectional_ = true;
      Sun sun;
      sun.directionToSun = -direction;
      sun.angularDiameterRadians = float(0.533 * 3.14159265358979323846 / 180.0);
      const double s = std::sin(0.5 * double(sun.angularDiameterRadians));
      sun.radiance = vec3(dvec3(rgb) / (3.14159265358979323846 * s * s));
      scene_.sun = sun;
      return;
    }
    PunctualLight l;
    l.name = !gl.name.empty() ? gl.name : !node.name.empty() ? node.name : "light " + std::to_string(li);
    l.position = vec3(dvec3(world[3]));
    l.direction = direction;
    l.intensity = rgb;
    l.range = float(gl.range);
    if (gl.type == "point") {
      l.type = PunctualType::Point;
    } else if (gl.type == "spot") {
      l.type = PunctualType::Spot;
      const double inner = gl.spot.innerConeAngle, outer = gl.spot.outerConeAngle;
      if (!(inner >= 0.0)) Fail(label + ": spot.innerConeAngle must be >= 0");
      if (!(outer > inner)) Fail(label + ": spot.outerConeAngle must be greater than innerConeAngle");
      if (!(outer <= 1.5707963267948966)) Fail(label + ": spot.outerConeAngle must be at most pi / 2");
      l.innerConeAngle = float(inner);
      l.outerConeAngle = float(outer);
    } else {
      Fail(label + ": unknown type \"" + gl.type + "\" (point, spot or directional)");
    }
    if (const std::string e = ValidatePunctualLight(l); !e.empty()) Fail(label + ": " + e);
    scene_.lights.push_back(std::move(l));
  }

  void AddCamera(const tinygltf::Node& node, size_t ni, const dmat4& world) {
    if (size_t(node.camera) >= model_.cameras.size())
      Fail("node " + std::to_string(ni) + ": camera " + std::to_string(node.camera) +
           " does not exist");
    const tinygltf::Camera& gc = model_.cameras[size_t(node.camera)];
    Camera cam;
    cam.name = !node.name.empty() ? node.name
               : !gc.name.empty() ? gc.name
                                  : "camera " + std::to_string(node.camera);
    // The view frame is the node's frame without its scale (glTF: cameras ignore scale).
    dmat4 pose = world;
    for (int c = 0; c < 3; ++c) {
      const double len = glm::length(dvec3(pose[c]));
      if (!(len > 0.0) || !std::isfinite(len))
        Fail("camera node " + std::to_string(ni) + " (\"" + node.name +
             "\") has a degenerate transform");
      pose[c] /= len;
    }
    cam.worldFromView = pose;
    if (gc.type == "perspective") {
      cam.projection = Camera::Projection::Perspective;
      cam.vfovRadians = gc.perspective.yfov;
      cam.zNear = gc.perspective.znear;
      cam.aspect = gc.perspective.aspectRatio > 0.0 ? gc.perspective.aspectRatio : 0.0;
    } else if (gc.type == "orthographic") {
      cam.projection = Camera::Projection::Orthographic;
      cam.xmag = gc.orthographic.xmag;
      cam.ymag = gc.orthographic.ymag;
      cam.zNear = gc.orthographic.znear;
      cam.zFar = gc.orthographic.zfar;
      if (cam.ymag > 0.0 && cam.xmag > 0.0) cam.aspect = cam.xmag / cam.ymag;
    } else {
      Fail("camera " + std::to_string(node.camera) + ": unknown type \"" + gc.type + "\"");
    }
    scene_.cameras.push_back(std::move(cam));
  }

  AccessorView View(int index, const std::string& what) const {
    if (index < 0 || size_t(index) >= model_.accessors.size())
      Fail(what + ": accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = model_.accessors[size_t(index)];
    const std::string label = what + " (accessor " + std::to_string(index) + ")";
    if (a.sparse.isSparse) Fail(label + ": sparse accessors are not supported");
    AccessorView v;
    v.components = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    const int componentSize = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
    if (v.components <= 0 || componentSize <= 0 ||
        a.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE)
      Fail(label + ": invalid type or component type");
    v.componentType = a.componentType;
    v.normalized = a.normalized;
    v.count = a.count;
    const size_t elementSize = size_t(v.components) * size_t(componentSize);
    if (a.bufferView < 0) return v;  // all zeros
    if (size_t(a.bufferView) >= model_.bufferViews.size())
      Fail(label + ": buffer view " + std::to_string(a.bufferView) + " does not exist");
    const tinygltf::BufferView& bv = model_.bufferViews[size_t(a.bufferView)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size())
      Fail(label + ": buffer " + std::to_string(bv.buffer) + " does not exist");
    const std::vector<unsigned char>& data = model_.buffers[size_t(bv.buffer)].data;
    if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset)
      Fail(label + ": buffer view " + std::to_string(a.bufferView) + " (offset " +
           std::to_string(bv.byteOffset) + ", length " + std::to_string(bv.byteLength) +
           ") lies outside its buffer of " + std::to_string(data.size()) + " bytes");
    v.stride = bv.byteStride ? bv.byteStride : elementSize;
    if (v.stride < elementSize)
      Fail(label + ": byteStride " + std::to_string(v.stride) + " is smaller than an element");
    if (v.count > 0) {
      // Last byte read: byteOffset + stride * (count - 1) + elementSize, without overflow.
      const size_t limit = bv.byteLength;
      bool inside = a.byteOffset <= limit && elementSize <= limit - a.byteOffset;
      if (inside) {
        const size_t room = limit - a.byteOffset - elementSize;
        inside = (v.count - 1) <= room / v.stride;
      }
      if (!inside)
        Fail(label + ": " + std::to_string(v.count) + " elements at offset " +
             std::to_string(a.byteOffset) + " with stride " + std::to_string(v.stride) +
             " run past the end of buffer view " + std::to_string(a.bufferView) + " (" +
             std::to_string(bv.byteLength) + " bytes)");
    }
    v.base = data.data() + bv.byteOffset + a.byteOffset;
    return v;
  }

  int MeshFor(size_t gm, size_t p) {
    const auto key = std::make_pair(gm, p);
    if (auto it = meshOf_.find(key); it != meshOf_.end()) return it->second;
    const int made = MakeMesh(gm, p);
    meshOf_[key] = made;
    return made;
  }

  // Returns -1 for a primitive that is skipped (points, lines).
  int MakeMesh(size_t gmi, size_t pi) {
    const tinygltf::Mesh& gm = model_.meshes[gmi];
    const tinygltf::Primitive& prim = gm.primitives[pi];
    const std::string label = "mesh " + std::to_string(gmi) + " (\"" + gm.name +
                              "\") primitive " + std::to_string(pi);
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode > TINYGLTF_MODE_TRIANGLE_FAN)
      Fail(label + ": mode " + std::to_string(mode) + " is not a glTF primitive mode (0 to 6)");
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
        mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      std::cerr << path_ << ": warning: " << label << " has mode " << mode
                << " (points or lines); skipped\n";
      return -1;
    }

    Mesh mesh;
    mesh.name = gm.name.empty() ? "mesh " + std::to_string(gmi) : gm.name;
    if (gm.primitives.size() > 1) mesh.name += "#" + std::to_string(pi);

    const auto attr = [&](const char* name) {
      const auto it = prim.attributes.find(name);
      return it == prim.attributes.end() ? -1 : it->second;
    };
    const int posIndex = attr("POSITION");
    if (posIndex < 0) Fail(label + ": no POSITION attribute");
    const AccessorView pos = View(posIndex, label + " POSITION");
    if (pos.components != 3) Fail(label + " POSITION: must be VEC3");
    const size_t n = pos.count;
    if (n > size_t(UINT32_MAX)) Fail(label + ": too many vertices");
    // Position, normal, uv and colour planes, and the rasterizer's transformed copy.
    Reserve(double(n) * 64.0, label + " POSITION, " + std::to_string(n) + " vertices");
    mesh.px.resize(n);
    mesh.py.resize(n);
    mesh.pz.resize(n);
    for (size_t i = 0; i < n; ++i) {
      mesh.px[i] = pos.Get(i, 0);
      mesh.py[i] = pos.Get(i, 1);
      mesh.pz[i] = pos.Get(i, 2);
      if (!std::isfinite(mesh.px[i]) || !std::isfinite(mesh.py[i]) || !std::isfinite(mesh.pz[i]))
        Fail(label + ": vertex " + std::to_string(i) + " has a non-finite position");
    }

    const auto checkCount = [&](const AccessorView& v, const char* name) {
      if (v.count != n)
        Fail(label + ": " + name + " has " + std::to_string(v.count) +
             " elements but POSITION has " + std::to_string(n));
    };
    bool someNormalsUnusable = false;
    if (const int ni = attr("NORMAL"); ni >= 0) {
      const AccessorView nv = View(ni, label + " NORMAL");
      if (nv.components != 3) Fail(label + " NORMAL: must be VEC3");
      checkCount(nv, "NORMAL");
      mesh.nx.resize(n);
      mesh.ny.resize(n);
      mesh.nz.resize(n);
      for (size_t i = 0; i < n; ++i) {
        float x = nv.Get(i, 0), y = nv.Get(i, 1), z = nv.Get(i, 2);
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
          Fail(label + ": vertex " + std::to_string(i) + " has a non-finite normal");
        const float len = std::sqrt(x * x + y * y + z * z);
        if (len > 0.0f) {
          x /= len;
          y /= len;
          z /= len;
        } else {
          x = y = z = std::nanf("");  // replaced by a generated normal below
          someNormalsUnusable = true;
        }
        mesh.nx[i] = x;
        mesh.ny[i] = y;
        mesh.nz[i] = z;
      }
    }
    if (const int ti = attr("TEXCOORD_0"); ti >= 0) {
      const AccessorView tv = View(ti, label + " TEXCOORD_0");
      if (tv.components != 2) Fail(label + " TEXCOORD_0: must be VEC2");
      checkCount(tv, "TEXCOORD_0");
      mesh.u.resize(n);
      mesh.v.resize(n);
      for (size_t i = 0; i < n; ++i) {
        mesh.u[i] = tv.Get(i, 0);
        mesh.v[i] = tv.Get(i, 1);
        if (!std::isfinite(mesh.u[i]) || !std::isfinite(mesh.v[i]))
          Fail(label + ": vertex " + std::to_string(i) + " has a non-finite TEXCOORD_0");
      }
    }
    if (const int ci = attr("COLOR_0"); ci >= 0) {
      const AccessorView cv = View(ci, label + " COLOR_0");
      if (cv.components != 3 && cv.components != 4) Fail(label + " COLOR_0: must be VEC3 or VEC4");
      checkCount(cv, "COLOR_0");
      mesh.cr.resize(n);
      mesh.cg.resize(n);
      mesh.cb.resize(n);
      for (size_t i = 0; i < n; ++i) {
        mesh.cr[i] = cv.Get(i, 0);
        mesh.cg[i] = cv.Get(i, 1);
        mesh.cb[i] = cv.Get(i, 2);
        if (!std::isfinite(mesh.cr[i]) || !std::isfinite(mesh.cg[i]) || !std::isfinite(mesh.cb[i]))
          Fail(label + ": vertex " + std::to_string(i) + " has a non-finite COLOR_0");
      }
    }

    // Corner list, then triangles by mode.
    std::vector<uint32_t> corners;
    if (prim.indices >= 0) {
      const AccessorView iv = View(prim.indices, label + " indices");
      if (iv.components != 1 || !iv.base ||
          (iv.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
           iv.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
           iv.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
        Fail(label + " indices: must be SCALAR u8, u16 or u32 in a buffer view");
      Reserve(double(iv.count) * 8.0, label + " indices, " + std::to_string(iv.count) + " of them");
      corners.resize(iv.count);
      for (size_t i = 0; i < iv.count; ++i) {
        corners[i] = iv.GetIndex(i);
        if (corners[i] >= n)
          Fail(label + ": index " + std::to_string(i) + " = " + std::to_string(corners[i]) +
               " >= vertex count " + std::to_string(n));
      }
    } else {
      corners.resize(n);
      for (size_t i = 0; i < n; ++i) corners[i] = uint32_t(i);
    }
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (corners.size() % 3 != 0)
        Fail(label + ": " + std::to_string(corners.size()) +
             " triangle corners, not a multiple of 3");
      mesh.indices = std::move(corners);
    } else if (corners.size() >= 3) {
      // glTF 2.0 section 3.7.2.1: strip triangle i = (i, i + 1 + i % 2, i + 2 - i % 2);
      // fan triangle i = (i + 1, i + 2, 0).
      mesh.indices.reserve((corners.size() - 2) * 3);
      for (size_t i = 0; i + 2 < corners.size(); ++i) {
        if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
          mesh.indices.insert(mesh.indices.end(), {corners[i], corners[i + 1 + i % 2],
                                                   corners[i + 2 - i % 2]});
        } else {
          mesh.indices.insert(mesh.indices.end(), {corners[i + 1], corners[i + 2], corners[0]});
        }
      }
    }

    if (mesh.nx.empty()) {
      GenerateMissingNormals(mesh);
    } else if (someNormalsUnusable) {
      Mesh generated;
      generated.px = mesh.px;
      generated.py = mesh.py;
      generated.pz = mesh.pz;
      generated.indices = mesh.indices;
      GenerateMissingNormals(generated);
      for (size_t i = 0; i < n; ++i)
        if (std::isnan(mesh.nx[i])) {
          mesh.nx[i] = generated.nx[i];
          mesh.ny[i] = generated.ny[i];
          mesh.nz[i] = generated.nz[i];
        }
    }

    if (prim.material >= 0) {
      if (size_t(prim.material) >= scene_.materials.size())
        Fail(label + ": material " + std::to_string(prim.material) + " does not exist");
      mesh.material = uint32_t(prim.material);
    } else {
      mesh.material = DefaultMaterial();
    }
    ComputeBounds(mesh);
    scene_.meshes.push_back(std::move(mesh));
    return int(scene_.meshes.size() - 1);
  }

  uint32_t DefaultMaterial() {
    if (defaultMaterial_ < 0) {
      Material m;  // white, glTF defaults
      m.name = "default";
      defaultMaterial_ = int(scene_.materials.size());
      scene_.materials.push_back(m);
    }
    return uint32_t(defaultMaterial_);
  }

  Material MakeMaterial(size_t mi) {
    const tinygltf::Material& gm = model_.materials[mi];
    const std::string label = "material " + std::to_string(mi) + " (\"" + gm.name + "\")";
    const tinygltf::PbrMetallicRoughness& pbr = gm.pbrMetallicRoughness;
    Material m;
    m.name = gm.name;
    if (pbr.baseColorFactor.size() != 4) Fail(label + ": baseColorFactor needs 4 numbers");
    m.baseColorFactor = vec4(float(pbr.baseColorFactor[0]), float(pbr.baseColorFactor[1]),
                             float(pbr.baseColorFactor[2]), float(pbr.baseColorFactor[3]));
    m.metallic = float(pbr.metallicFactor);
    m.roughness = float(pbr.roughnessFactor);
    // The spec's ranges, named by their glTF fields (ValidateScene checks the result again).
    auto unit = [&](const char* field, double x) {
      if (!(x >= 0.0 && x <= 1.0)) Fail(label + ": " + field + " " + MessageNumber(x) + " is outside [0, 1]");
    };
    for (int k = 0; k < 4; ++k) unit("pbrMetallicRoughness.baseColorFactor", pbr.baseColorFactor[size_t(k)]);
    unit("pbrMetallicRoughness.metallicFactor", pbr.metallicFactor);
    unit("pbrMetallicRoughness.roughnessFactor", pbr.roughnessFactor);
    if (!(gm.alphaCutoff >= 0.0)) Fail(label + ": alphaCutoff " + MessageNumber(gm.alphaCutoff) + " must be >= 0");
    if (gm.emissiveFactor.size() != 3) Fail(label + ": emissiveFactor needs 3 numbers");
    for (int k = 0; k < 3; ++k) unit("emissiveFactor", gm.emissiveFactor[size_t(k)]);
    m.emissive = vec3(float(gm.emissiveFactor[0]), float(gm.emissiveFactor[1]),
                      float(gm.emissiveFactor[2]));
    if (const auto e = gm.extensions.find("KHR_materials_emissive_strength");
        e != gm.extensions.end() && e->second.Has("emissiveStrength")) {
      const tinygltf::Value& s = e->second.Get("emissiveStrength");
      if (!s.IsNumber()) Fail(label + ": emissiveStrength is not a number");
      if (!(s.GetNumberAsDouble() >= 0.0) || !(s.GetNumberAsDouble() <= kMaxLightValue))
        Fail(label + ": emissiveStrength " + MessageNumber(s.GetNumberAsDouble()) + " is outside [0, 1e12]");
      // Material::emissive is the emitted radiance, so the strength is folded in.
      m.emissive *= float(s.GetNumberAsDouble());
    }
    if (gm.alphaMode.empty() || gm.alphaMode == "OPAQUE") m.alphaMode = AlphaMode::Opaque;
    else if (gm.alphaMode == "MASK") m.alphaMode = AlphaMode::Mask;
    else if (gm.alphaMode == "BLEND") m.alphaMode = AlphaMode::Blend;
    else Fail(label + ": unknown alphaMode \"" + gm.alphaMode + "\"");
    m.alphaCutoff = float(gm.alphaCutoff);
    m.doubleSided = gm.doubleSided;
    if (pbr.baseColorTexture.index >= 0) {
      if (pbr.baseColorTexture.texCoord != 0)
        std::cerr << path_ << ": warning: " << label << " samples TEXCOORD_"
                  << pbr.baseColorTexture.texCoord << "; TEXCOORD_0 is used\n";
      bool linear = false;
      if (gm.extras.IsObject() && gm.extras.Has("baseColorTexture_pbrt_linear")) {
        const tinygltf::Value& f = gm.extras.Get("baseColorTexture_pbrt_linear");
        linear = f.IsBool() && f.Get<bool>();
      }
      m.baseColorTexture = TextureFor(pbr.baseColorTexture.index, !linear, label);
    }
    return m;
  }

  int TextureFor(int ti, bool srgb, const std::string& usedBy) {
    const auto key = std::make_pair(ti, srgb);
    if (auto it = textureOf_.find(key); it != textureOf_.end()) return it->second;
    if (ti < 0 || size_t(ti) >= model_.textures.size())
      Fail(usedBy + ": texture " + std::to_string(ti) + " does not exist");
    const tinygltf::Texture& gt = model_.textures[size_t(ti)];
    if (gt.source < 0 || size_t(gt.source) >= model_.images.size())
      Fail("texture " + std::to_string(ti) + " (used by " + usedBy + ") has no valid image");
    tinygltf::Image& img = model_.images[size_t(gt.source)];
    const std::string imageName = !img.uri.empty() ? img.uri : !img.name.empty() ? img.name
                                  : "image " + std::to_string(gt.source);
    Texture t;
    t.name = imageName;
    t.srgb = srgb;
    if (gt.sampler >= 0) {
      if (size_t(gt.sampler) >= model_.samplers.size())
        Fail("texture " + std::to_string(ti) + ": sampler " + std::to_string(gt.sampler) +
             " does not exist");
      const tinygltf::Sampler& s = model_.samplers[size_t(gt.sampler)];
      t.wrapS = Wrap(s.wrapS);
      t.wrapT = Wrap(s.wrapT);
    }
    TextureMip mip;
    if (auto done = textureFromImage_.find(gt.source); done != textureFromImage_.end()) {
      mip = scene_.textures[size_t(done->second)].mips[0];
    } else {
      if (img.image.empty() || img.width <= 0 || img.height <= 0 || img.component != 4 ||
          img.bits != 8 || img.image.size() != size_t(img.width) * size_t(img.height) * 4)
        Fail("texture image \"" + imageName + "\" (image " + std::to_string(gt.source) +
             ", used by " + usedBy + ") is missing or could not be decoded");
      mip.width = img.width;
      mip.height = img.height;
      mip.texels.resize(size_t(img.width) * size_t(img.height));
      const unsigned char* d = img.image.data();
      for (size_t i = 0; i < mip.texels.size(); ++i)
        mip.texels[i] = uint32_t(d[4 * i]) | uint32_t(d[4 * i + 1]) << 8 |
                        uint32_t(d[4 * i + 2]) << 16 | uint32_t(d[4 * i + 3]) << 24;
      // Freed as soon as converted, so decoded images and textures do not both peak at once.
      std::vector<unsigned char>().swap(img.image);
      textureFromImage_[gt.source] = int(scene_.textures.size());
    }
    t.mips.push_back(std::move(mip));
    BuildMipChain(t);
    textureOf_[key] = int(scene_.textures.size());
    scene_.textures.push_back(std::move(t));
    return textureOf_[key];
  }

  static WrapMode Wrap(int mode) {
    switch (mode) {
      case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return WrapMode::ClampToEdge;
      case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return WrapMode::MirroredRepeat;
      default: return WrapMode::Repeat;
    }
  }

  tinygltf::Model& model_;
  std::string path_;
  Scene scene_;
  std::map<std::pair<size_t, size_t>, int> meshOf_;
  std::map<std::pair<int, bool>, int> textureOf_;
  std::map<int, int> textureFromImage_;  // image -> first texture made from it
  int defaultMaterial_ = -1;
};

}  // namespace

Scene LoadGltf(const std::string& path) {
  std::vector<unsigned char> bytes = ReadInputFile(path);
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".glb" && !binary) CheckGlbContainer(bytes, path);  // throws a clear message
  const size_t length = binary ? CheckGlbContainer(bytes, path) : bytes.size();
  if (length > size_t(UINT32_MAX)) throw InputError(path, "file larger than 4 GiB");

  // JSON nesting, before tinygltf's recursive conversion sees it (15,000 nested arrays in
  // `extras` overflowed its stack).
  const unsigned char* json = bytes.data();
  size_t jsonSize = length;
  if (binary) {
    json = bytes.data() + 20;
    jsonSize = ReadU32(&bytes[12]);
  }
  if (JsonNestingDepth(reinterpret_cast<const char*>(json), jsonSize, kMaxJsonNesting) > kMaxJsonNesting)
    throw InputError(path, "its JSON nests arrays and objects more than " + std::to_string(kMaxJsonNesting) +
                               " levels deep (glTF needs about 10)");
  CheckGltfIntegerFields(reinterpret_cast<const char*>(json), jsonSize, path);

  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  std::string baseDir = fs::path(path).parent_path().string();
  if (baseDir.empty()) baseDir = ".";
  GltfFiles files;
  files.folder = baseDir;
  files.path = path;
  files.model = &model;
  loader.SetImageLoader(&DecodeImage, &files);
  loader.SetFsCallbacks(tinygltf::FsCallbacks{&GltfFileExists, &GltfExpandPath, &GltfReadFile, &GltfWriteFile, &files});
  bool ok = false;
  try {
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                              unsigned(length), baseDir)
                : loader.LoadASCIIFromString(&model, &err, &warn,
                                             reinterpret_cast<const char*>(bytes.data()),
                                             unsigned(length), baseDir);
  } catch (const std::exception& e) {
    throw InputError(path, std::string("glTF parser failed: ") + e.what());
  }
  while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
  // A refused file is an error even where tinygltf only warns (a missing image).
  if (files.problem) throw *files.problem;
  if (!ok) throw InputError(path, "invalid glTF: " + (err.empty() ? std::string("unknown error") : err));
  Scene scene = GltfLoader(model, path, files.reserved).Load();
  ValidateScene(scene, path);
  // tinygltf's warnings once the scene has loaded: a file that fails gets only Gloam's one line.
  if (!warn.empty()) std::cerr << path << ": warning: " << warn << (warn.back() == '\n' ? "" : "\n");
  return scene;
}

}  // namespace gloam
