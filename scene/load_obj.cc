// OBJ + MTL loading through tinyobjloader (Debian's float build).
//
// Conventions
// - The OBJ frame is taken as the glTF frame (right-handed, +Y up); no transform is applied. Each
//   (shape, material) group becomes one Mesh with one identity Instance.
// - Polygons are fan-triangulated here (0, i, i+1), which keeps their winding. tinyobjloader's own
//   triangulation is not used because it reads positions through unchecked face indices; here
//   every index is checked before use.
// - Vertices are welded by their (position, normal, uv) index triplet, in first-use order, so
//   unused OBJ vertices are dropped and the result does not depend on hashing order.
// - OBJ uv has v = 0 at the bottom of the image; Mesh::v is glTF's (0 at the top): v = 1 - vt.
// - MTL: Kd -> baseColorFactor, map_Kd -> sRGB texture (path relative to the MTL's folder),
//   Ke -> emissive, Ns -> roughness = sqrt(2 / (Ns + 2)) clamped to [0, 1] (the usual mapping of
//   a Phong exponent to a microfacet width), metallic 0, single-sided. d / Tr are ignored: OBJ
//   transparency is too loosely defined to map onto alphaMode, so everything is opaque.
// - Numbers are read strictly before tinyobjloader sees the text (it turns "nan" or "x" into 0):
//   every component of v, vn and vt, and of the MTL's Kd, Ka, Ks, Ke, Tf, Ns, Ni, d and Tr, must
//   be a finite number, with at least the components the statement needs, Kd in [0, 1] and Ke in
//   [0, 1e12]; anything else is an error naming the file and the line.
// - Like every loader, the result is validated (ValidateScene) before it is returned.
#include <stb/stb_image.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <unordered_map>

#include "core/error.h"
#include "core/input_file.h"
#include "scene/load.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

// The strict number check above, over the whole text of an OBJ (mtl = false) or MTL file.
// tinyobjloader ends a line at "\n", "\r\n" or a lone "\r"; Gloam's own line checks split at
// "\n". A lone "\r" becomes "\n", so both see the same lines (a "vw" line after a lone "\r"
// slipped past the check below: a fuzz finding).
void NormalizeLineEnds(std::string& text) {
  for (size_t i = 0; i < text.size(); ++i)
    if (text[i] == '\r' && (i + 1 == text.size() || text[i + 1] != '\n')) text[i] = '\n';
}

// What an OBJ holds, counted by CheckNumbers: the memory estimate before tinyobjloader parses.
struct ObjCounts {
  uint64_t vertices = 0, normals = 0, texcoords = 0, corners = 0, faces = 0;
};

// In an OBJ it also turns "vw" lines into comments: tinyobjloader's skin weights (not part of
// OBJ; Gloam draws no skins) cast their floats to int unchecked (undefined behaviour for 1e380:
// a fuzz finding).
ObjCounts CheckNumbers(std::string& text, const std::string& path, bool mtl) {
  ObjCounts counts;
  if (const size_t nul = text.find('\0'); nul != std::string::npos)
    throw InputError(path, "line " + std::to_string(1 + std::count(text.begin(), text.begin() + long(nul), '\n')) +
                               ": a NUL byte: binary data, not a text " + (mtl ? "MTL" : "OBJ") + " file");
  size_t begin = 0;
  for (int line = 1; begin < text.size(); ++line) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::istringstream in(text.substr(begin, end - begin));
    const size_t lineBegin = begin;
    begin = end + 1;
    std::string keyword;
    if (!(in >> keyword) || keyword[0] == '#') continue;
    if (!mtl && keyword == "vw") {
      text[text.find_first_not_of(" \t\v\f", lineBegin)] = '#';
      continue;
    }
    if (!mtl && (keyword == "f" || keyword == "l" || keyword == "p")) {
      // Indices as written: tinyobjloader wraps one beyond int32 (4294967299 becomes 3).
      std::string token;
      ++counts.faces;
      while (in >> token && token[0] != '#') {
        ++counts.corners;
        size_t from = 0;
        for (int part = 0; part < 3 && from <= token.size(); ++part) {
          size_t to = token.find('/', from);
          if (to == std::string::npos) to = token.size();
          const std::string index = token.substr(from, to - from);
          from = to + 1;
          if (index.empty() && part > 0) continue;  // v//vn, v/vt/
          char* stop = nullptr;
          errno = 0;
          const long long value = std::strtoll(index.c_str(), &stop, 10);
          if (index.empty() || stop != index.c_str() + index.size() || errno == ERANGE || value == 0 ||
              value > INT32_MAX || value < -INT32_MAX)
            throw InputError(path, "line " + std::to_string(line) + ": \"" + keyword + "\" index \"" + index +
                                       "\" is not an index (a non-zero integer from -2147483647 to 2147483647)");
        }
      }
      continue;
    }
    int need = -1, most = 0;  // components
    if (!mtl) {
      if (keyword == "v") need = 3, most = 7;  // x y z [w] or x y z r g b
      else if (keyword == "vn") need = 3, most = 3;
      else if (keyword == "vt") need = 1, most = 3;
    } else {
      if (keyword == "Kd" || keyword == "Ka" || keyword == "Ks" || keyword == "Ke" || keyword == "Tf") need = 1, most = 3;
      else if (keyword == "Ns" || keyword == "Ni" || keyword == "d" || keyword == "Tr") need = 1, most = 1;
    }
    if (need < 0) continue;
    if (!mtl) (keyword == "v" ? counts.vertices : keyword == "vn" ? counts.normals : counts.texcoords) += 1;
    std::string token;
    int count = 0;
    while (in >> token) {
      if (token[0] == '#') break;
      if (mtl && count == 0 && token == "spectral") break;  // a spectral curve file: not a number
      if (mtl && count == 0 && token == "xyz") continue;     // CIE XYZ components follow
      double x = 0;
      if (!ParseDecimal(token, &x) || std::abs(x) > 3.4e38)  // core/input_file.h; float's range
        throw InputError(path, "line " + std::to_string(line) + ": \"" + keyword + "\" component \"" + token +
                                   "\" is not a finite number");
      // The ranges of what Gloam reads (the glTF material's): a reflectance in [0, 1], an
      // emission in [0, kMaxLightValue].
      if (mtl && keyword == "Kd" && !(x >= 0.0 && x <= 1.0))
        throw InputError(path, "line " + std::to_string(line) + ": \"Kd\" component " + token +
                                   " is outside [0, 1] (a diffuse reflectance)");
      if (mtl && keyword == "Ke" && !(x >= 0.0 && x <= kMaxLightValue))
        throw InputError(path, "line " + std::to_string(line) + ": \"Ke\" component " + token +
                                   " is outside [0, 1e12] (an emitted radiance)");
      ++count;
    }
    if (count < need || count > most)
      throw InputError(path, "line " + std::to_string(line) + ": \"" + keyword + "\" has " + std::to_string(count) +
                                 " components, expected " +
                                 (need == most ? std::to_string(need) : std::to_string(need) + " to " + std::to_string(most)));
  }
  return counts;
}

// Resolves mtllib names against the OBJ's folder and remembers which MTL each material came
// from (its textures are relative to that MTL) and which MTL files are missing.
class MtlReader : public tinyobj::MaterialReader {
 public:
  MtlReader(fs::path objFolder, std::string objPath) : objFolder_(std::move(objFolder)), objPath_(std::move(objPath)) {}

  bool operator()(const std::string& matId, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* matMap, std::string* warn,
                  std::string* err) override {
    // core/input_file.h's rules: inside the OBJ's folder, a regular file (throws InputError).
    const fs::path mtlPath = ResolveInside(objFolder_.string(), matId, objPath_, "mtllib");
    std::error_code ec;
    if (!fs::exists(mtlPath, ec)) {
      missing.push_back(mtlPath.string());
      return false;
    }
    const std::vector<unsigned char> bytes = ReadInputFile(mtlPath.string());
    std::string text(bytes.begin(), bytes.end());
    NormalizeLineEnds(text);
    CheckNumbers(text, mtlPath.string(), true);
    std::istringstream in(text);
    tinyobj::MaterialStreamReader stream(in);
    const bool ok = stream(matId, materials, matMap, warn, err);
    materialFolder.resize(materials->size(), mtlPath.parent_path());
    materialFile.resize(materials->size(), mtlPath.string());
    return ok;
  }

  std::vector<std::string> missing;
  std::vector<fs::path> materialFolder;
  std::vector<std::string> materialFile;

 private:
  fs::path objFolder_;
  std::string objPath_;
};

struct Corner {
  int v, vn, vt;
  bool operator==(const Corner& o) const { return v == o.v && vn == o.vn && vt == o.vt; }
};
struct CornerHash {
  size_t operator()(const Corner& c) const {
    uint64_t h = uint64_t(uint32_t(c.v)) * 0x9E3779B97F4A7C15ull;
    h ^= uint64_t(uint32_t(c.vn)) + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
    h ^= uint64_t(uint32_t(c.vt)) + 0x85EBCA77C2B2AE63ull + (h << 6) + (h >> 2);
    return size_t(h);
  }
};

Texture LoadTextureFile(const std::string& path, const std::string& usedBy) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "texture file not found (" + usedBy + ")");
  CheckRegularFile(path);
  // Read once (the file's size within the budget), checked, then decoded from memory.
  const std::vector<unsigned char> bytes = ReadInputFile(path);
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  int w = 0, h = 0, n = 0;
  // PNG, JPEG, BMP or TGA (by name: it has no signature), its chunks and size (scene/scene.h).
  if (const std::string problem = ImageFileProblem(bytes.data(), bytes.size(), true, ext == ".tga", &w, &h);
      !problem.empty())
    throw InputError(path, problem + " (" + usedBy + ")");
  // Its size before decoding: stb's RGBA8, the texture and its mips.
  if (w > 0)
    CheckAllocation(double(w) * double(h) * 4.0 * (1.0 + 4.0 / 3.0), path,
                    "the texture (" + std::to_string(w) + " x " + std::to_string(h) + " texels, " + usedBy + ")");
  const int length = int(bytes.size());  // within 2 GiB: ImageFileProblem
  unsigned char* data = stbi_load_from_memory(bytes.data(), length, &w, &h, &n, 4);
  if (!data) {
    const char* why = stbi_failure_reason();
    throw InputError(path, "cannot decode texture (" + usedBy + "): " + (why ? why : "unknown"));
  }
  Texture t;
  t.name = path;
  t.srgb = true;
  TextureMip mip;
  mip.width = w;
  mip.height = h;
  mip.texels.resize(size_t(w) * size_t(h));
  for (size_t i = 0; i < mip.texels.size(); ++i)
    mip.texels[i] = uint32_t(data[4 * i]) | uint32_t(data[4 * i + 1]) << 8 |
                    uint32_t(data[4 * i + 2]) << 16 | uint32_t(data[4 * i + 3]) << 24;
  stbi_image_free(data);
  t.mips.push_back(std::move(mip));
  BuildMipChain(t);
  return t;
}

float RoughnessFromShininess(float ns) {
  const float d = ns + 2.0f;
  if (!(d > 0.0f)) return 1.0f;
  const float r = std::sqrt(2.0f / d);
  return std::isfinite(r) ? std::clamp(r, 0.0f, 1.0f) : 1.0f;
}

}  // namespace

Scene LoadObj(const std::string& path) {
  CheckRegularFile(path);
  const std::vector<unsigned char> bytes = ReadInputFile(path);
  std::string text(bytes.begin(), bytes.end());
  NormalizeLineEnds(text);
  const ObjCounts counts = CheckNumbers(text, path, false);
  // What parsing and converting it hold at once, from the counts (measured: 52 MB of "f 1 2 3"
  // took 2.5 GB): tinyobjloader's attributes (12, 12 and 8 bytes), its per-corner index (12)
  // and per-face records (9), and Gloam's mesh: per corner up to one vertex (48 bytes with its
  // dedup entry) and its index (4).
  CheckAllocation(double(counts.vertices) * 12 + double(counts.normals) * 12 + double(counts.texcoords) * 8 +
                      double(counts.corners) * (12 + 48 + 4) + double(counts.faces) * 9 + double(bytes.size()),
                  path,
                  std::to_string(counts.vertices) + " vertices and " + std::to_string(counts.corners) +
                      " face corners (parsed and converted)");
  std::istringstream in(text);
  const fs::path objPath(path);

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> objMaterials;
  std::string warn, err;
  MtlReader mtl(objPath.parent_path(), path);
  bool ok = false;
  try {
    ok = tinyobj::LoadObj(&attrib, &shapes, &objMaterials, &warn, &err, &in, &mtl,
                          /*triangulate=*/false, /*default_vcols_fallback=*/false);
  } catch (const InputError&) {
    throw;  // the MTL reader's, naming its file
  } catch (const std::exception& e) {
    throw InputError(path, std::string("OBJ parser failed: ") + e.what());
  }
  if (!mtl.missing.empty())
    throw InputError(path, "material library \"" + mtl.missing.front() + "\" not found");
  if (!ok || !err.empty())
    throw InputError(path, "OBJ parse error: " + (err.empty() ? std::string("unknown") : err));
  // The parser's warnings are printed once the scene has loaded: a file that fails gets only
  // Gloam's one error line.
  const std::string parserWarnings = warn;

  const size_t nv = attrib.vertices.size() / 3, nn = attrib.normals.size() / 3,
               nt = attrib.texcoords.size() / 2;
  const bool hasColors = !attrib.colors.empty() && attrib.colors.size() == attrib.vertices.size();

  Scene scene;
  scene.name = path;

  // Materials, in MTL order; textures shared by resolved path.
  std::map<std::string, int> textureByPath;
  for (size_t i = 0; i < objMaterials.size(); ++i) {
    const tinyobj::material_t& om = objMaterials[i];
    Material m;
    m.name = om.name;
    m.baseColorFactor = vec4(om.diffuse[0], om.diffuse[1], om.diffuse[2], 1.0f);
    m.emissive = vec3(om.emission[0], om.emission[1], om.emission[2]);
    m.metallic = 0.0f;
    m.roughness = RoughnessFromShininess(om.shininess);
    m.doubleSided = false;
    if (!om.diffuse_texname.empty()) {
      std::string name = om.diffuse_texname;
      std::replace(name.begin(), name.end(), '\\', '/');  // files written on Windows
      const fs::path folder =
          i < mtl.materialFolder.size() ? mtl.materialFolder[i] : objPath.parent_path();
      const std::string mtlFile = i < mtl.materialFile.size() ? mtl.materialFile[i] : path;
      const fs::path texPath = ResolveInside(folder.string(), name, mtlFile, "map_Kd of material \"" + om.name + "\"");
      const std::string key = texPath.lexically_normal().string();
      auto it = textureByPath.find(key);
      if (it == textureByPath.end()) {
        Texture t = LoadTextureFile(key, "map_Kd of material \"" + om.name + "\" in " + mtlFile);
        if (om.diffuse_texopt.clamp) t.wrapS = t.wrapT = WrapMode::ClampToEdge;
        it = textureByPath.emplace(key, int(scene.textures.size())).first;
        scene.textures.push_back(std::move(t));
      }
      m.baseColorTexture = it->second;
    }
    scene.materials.push_back(std::move(m));
  }
  int defaultMaterial = -1;
  auto materialIndex = [&](int objId) -> uint32_t {
    if (objId >= 0 && size_t(objId) < objMaterials.size()) return uint32_t(objId);
    if (defaultMaterial < 0) {
      Material m;
      m.name = "default";
      m.metallic = 0.0f;  // OBJ surfaces are dielectric; glTF's metallic default does not apply
      defaultMaterial = int(scene.materials.size());
      scene.materials.push_back(m);
    }
    return uint32_t(defaultMaterial);
  };

  for (size_t si = 0; si < shapes.size(); ++si) {
    const tinyobj::mesh_t& sm = shapes[si].mesh;
    const std::string shapeLabel = "shape " + std::to_string(si) + " (\"" + shapes[si].name + "\")";
    if (sm.material_ids.size() != sm.num_face_vertices.size())
      throw InputError(path, shapeLabel + ": inconsistent face data");
    // Face start offsets; a face of more than 255 corners overflows tinyobj's counter.
    std::vector<size_t> faceStart(sm.num_face_vertices.size() + 1, 0);
    for (size_t f = 0; f < sm.num_face_vertices.size(); ++f)
      faceStart[f + 1] = faceStart[f] + sm.num_face_vertices[f];
    if (faceStart.back() != sm.indices.size())
      throw InputError(path, shapeLabel + ": face corner count does not match (a face with more "
                                          "than 255 corners?)");

    // Groups by material in first-appearance order.
    std::vector<int> groupMaterials;
    std::vector<std::vector<size_t>> groupFaces;
    for (size_t f = 0; f < sm.num_face_vertices.size(); ++f) {
      const int id = sm.material_ids[f];
      auto g = std::find(groupMaterials.begin(), groupMaterials.end(), id);
      if (g == groupMaterials.end()) {
        groupMaterials.push_back(id);
        groupFaces.emplace_back();
        g = groupMaterials.end() - 1;
      }
      groupFaces[size_t(g - groupMaterials.begin())].push_back(f);
    }

    for (size_t gi = 0; gi < groupMaterials.size(); ++gi) {
      Mesh mesh;
      mesh.material = materialIndex(groupMaterials[gi]);
      mesh.name = shapes[si].name;
      if (groupMaterials.size() > 1 || mesh.name.empty())
        mesh.name += (mesh.name.empty() ? "" : "/") + scene.materials[mesh.material].name;

      std::unordered_map<Corner, uint32_t, CornerHash> weld;
      std::vector<float> gx, gy, gz;  // given normals, NaN where the corner has none
      std::vector<uint8_t> hasUv;
      bool anyMissingNormal = false, anyUv = false;
      auto vertexOf = [&](size_t corner, size_t face) -> uint32_t {
        const tinyobj::index_t& ix = sm.indices[corner];
        const std::string where = shapeLabel + ", face " + std::to_string(face) + ": ";
        if (ix.vertex_index < 0 || size_t(ix.vertex_index) >= nv)
          throw InputError(path, where + "vertex index " +
                                     std::to_string(int64_t(ix.vertex_index) + 1) +
                                     " out of range (" + std::to_string(nv) + " vertices)");
        if (ix.normal_index < -1 || (ix.normal_index >= 0 && size_t(ix.normal_index) >= nn))
          throw InputError(path, where + "normal index " +
                                     std::to_string(int64_t(ix.normal_index) + 1) +
                                     " out of range (" + std::to_string(nn) + " normals)");
        if (ix.texcoord_index < -1 || (ix.texcoord_index >= 0 && size_t(ix.texcoord_index) >= nt))
          throw InputError(path, where + "texcoord index " +
                                     std::to_string(int64_t(ix.texcoord_index) + 1) +
                                     " out of range (" + std::to_string(nt) + " texcoords)");
        const Corner key{ix.vertex_index, ix.normal_index, ix.texcoord_index};
        auto [it, inserted] = weld.emplace(key, uint32_t(mesh.px.size()));
        if (!inserted) return it->second;
        const size_t v = size_t(key.v);
        mesh.px.push_back(attrib.vertices[3 * v]);
        mesh.py.push_back(attrib.vertices[3 * v + 1]);
        mesh.pz.push_back(attrib.vertices[3 * v + 2]);
        if (hasColors) {
          mesh.cr.push_back(attrib.colors[3 * v]);
          mesh.cg.push_back(attrib.colors[3 * v + 1]);
          mesh.cb.push_back(attrib.colors[3 * v + 2]);
        }
        const float nan = std::nanf("");
        float x = nan, y = nan, z = nan;
        if (key.vn >= 0) {
          x = attrib.normals[3 * size_t(key.vn)];
          y = attrib.normals[3 * size_t(key.vn) + 1];
          z = attrib.normals[3 * size_t(key.vn) + 2];
          const float len = std::sqrt(x * x + y * y + z * z);
          if (len > 0.0f && std::isfinite(len)) {
            x /= len;
            y /= len;
            z /= len;
          } else {
            x = y = z = nan;  // unusable: replaced by a generated normal
          }
        }
        if (std::isnan(x)) anyMissingNormal = true;
        gx.push_back(x);
        gy.push_back(y);
        gz.push_back(z);
        if (key.vt >= 0) {
          anyUv = true;
          mesh.u.push_back(attrib.texcoords[2 * size_t(key.vt)]);
          mesh.v.push_back(1.0f - attrib.texcoords[2 * size_t(key.vt) + 1]);
        } else {
          mesh.u.push_back(0.0f);
          mesh.v.push_back(0.0f);
        }
        return it->second;
      };

      for (size_t f : groupFaces[gi]) {
        const size_t first = faceStart[f], count = faceStart[f + 1] - first;
        if (count < 3) continue;
        const uint32_t a = vertexOf(first, f);
        uint32_t b = vertexOf(first + 1, f);
        for (size_t k = 2; k < count; ++k) {
          const uint32_t c = vertexOf(first + k, f);
          mesh.indices.insert(mesh.indices.end(), {a, b, c});
          b = c;
        }
      }
      if (mesh.indices.empty()) continue;
      if (!anyUv) {
        mesh.u.clear();
        mesh.v.clear();
      }
      if (anyMissingNormal) GenerateMissingNormals(mesh);
      if (!anyMissingNormal) {
        mesh.nx = std::move(gx);
        mesh.ny = std::move(gy);
        mesh.nz = std::move(gz);
      } else {
        for (size_t i = 0; i < mesh.px.size(); ++i)
          if (!std::isnan(gx[i])) {
            mesh.nx[i] = gx[i];
            mesh.ny[i] = gy[i];
            mesh.nz[i] = gz[i];
          }
      }
      ComputeBounds(mesh);
      Instance inst;
      inst.mesh = uint32_t(scene.meshes.size());
      inst.name = mesh.name;
      scene.instances.push_back(inst);
      scene.meshes.push_back(std::move(mesh));
    }
  }
  ValidateScene(scene, path);
  if (!parserWarnings.empty()) std::cerr << path << ": warning: " << parserWarnings;
  return scene;
}

}  // namespace gloam
