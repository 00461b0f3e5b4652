// Scene: the immutable per-frame input. Built by the loaders (glTF, OBJ), the built-in scene and
// the parametric test scenes; read by the rasterizer (and later by the baker and the reference).
//
// Conventions
// - World space: right-handed, +Y up, metres (glTF frame). Object space: the mesh's own frame;
//   Instance::worldFromObject takes it to world space.
// - Meshes store positions, normals and uvs as separate SoA streams (one float array per
//   component), indices as uint32 triangles (3 per triangle). Normals are unit length (the loaders
//   generate missing ones: area-weighted face normals averaged per vertex). uv may be empty (a
//   mesh without TEXCOORD_0): then the texture is not sampled (uv = 0). color (RGB, linear) may be
//   empty: white.
// - Triangles are counter-clockwise when seen from their front side (glTF rule).
// - Instancing: several Instances may share one Mesh; the mesh data is never duplicated.
//   Each mesh has one material (a glTF mesh with k primitives becomes k Meshes).
// - Textures are RGBA8 with every mip level down to 1x1 made at load. `srgb` says whether texel
//   values are sRGB-encoded (glTF base colour textures are); the sampler decodes them to linear.
// Thread safety: immutable after loading; any number of threads may read it.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/math.h"
#include "scene/lights.h"

namespace gloam {

enum class WrapMode : uint8_t { Repeat, ClampToEdge, MirroredRepeat };

struct TextureMip {
  int width = 0, height = 0;
  std::vector<uint32_t> texels;  // RGBA8, R in the lowest byte, rows top to bottom, no padding
};

// The largest texture side Gloam loads (the largest a D3D12 or Vulkan GPU must sample): a file
// that claims more is refused before it is decoded, however few bytes it has.
constexpr int kMaxTextureSide = 16384;

// The largest light magnitude Gloam accepts, for emitted radiance (emissive x strength), the sun's
// and the sky's radiance and a punctual light's intensity (candela). Products the passes form
// (radiance x solid angle x texel count, squared errors) must stay inside float's range: a 3e38
// emitter made NaN pixels. The sun's disc is about 1.6e9 in the same units, so no real scene
// comes near.
constexpr double kMaxLightValue = 1e12;
// Material factors within their ranges by this much (exporters round): glTF's [0, 1].
constexpr double kFactorTolerance = 1e-4;
// Camera limits: a perspective near plane from 1 micrometre to 1 km (below, float depth = zNear /
// distance underflows; above, nothing nearer than a kilometre is drawn), orthographic extents and
// depth ranges from 1 micrometre to the world's 2e7 m.
constexpr double kMinCameraNear = 1e-6, kMaxCameraNear = 1e3;
constexpr double kMinOrthoExtent = 1e-6, kMaxOrthoExtent = 2e7;

// An image file's format by its signature (the first bytes): glTF's images must be PNG or JPEG,
// an OBJ's textures PNG, JPEG, BMP or TGA (which has none). stb_image would also decode PNM and
// PSD, and a truncated PNM (19 bytes claiming 16384 x 16384) from nothing.
enum class ImageSignature { Unknown, Png, Jpeg, Bmp };
inline ImageSignature SniffImage(const unsigned char* bytes, size_t size) {
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (size >= 8 && std::equal(kPng, kPng + 8, bytes)) return ImageSignature::Png;
  if (size >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return ImageSignature::Jpeg;
  if (size >= 2 && bytes[0] == 'B' && bytes[1] == 'M') return ImageSignature::Bmp;
  return ImageSignature::Unknown;
}
// "" when a PNG's chunk table lies inside its bytes (every chunk's length within what is left,
// up to IEND), else what is wrong. stb_image sizes its buffer from a chunk's length before it
// reads: a 142-byte file claiming a 1.6 GB IDAT made it allocate 1.6 GB (a fuzz finding).
// Other formats: "".
std::string ImageStructureProblem(const unsigned char* bytes, size_t size);
// Every check of an image file before it is decoded, for both loaders: its signature (PNG or
// JPEG; with `objFormats` also BMP, and anything when `tgaByName`), its PNG chunk table, and its
// size (set in *width, *height; 0 when stb_image cannot tell) at most kMaxTextureSide a side.
// "" when it may be decoded, else what is wrong.
std::string ImageFileProblem(const unsigned char* bytes, size_t size, bool objFormats, bool tgaByName, int* width,
                             int* height);

struct Texture {
  std::string name;  // the file or glTF image name, for error messages
  bool srgb = true;
  WrapMode wrapS = WrapMode::Repeat, wrapT = WrapMode::Repeat;
  std::vector<TextureMip> mips;  // mips[0] is the full image; each next level halves, to 1x1
};

enum class AlphaMode : uint8_t { Opaque, Mask, Blend };

struct Material {
  std::string name;
  vec4 baseColorFactor{1.0f};       // linear RGBA
  int baseColorTexture = -1;        // index into Scene::textures, or -1
  float metallic = 1.0f;            // glTF defaults
  float roughness = 1.0f;
  vec3 emissive{0.0f};              // linear radiance factor
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;         // Mask: texels with alpha < cutoff are discarded
  bool doubleSided = false;         // false: back faces are culled
};

struct Mesh {
  std::string name;
  std::vector<float> px, py, pz;  // positions, object space
  std::vector<float> nx, ny, nz;  // unit normals, object space
  std::vector<float> u, v;        // TEXCOORD_0 (glTF convention: v = 0 at the image's top row)
  std::vector<float> cr, cg, cb;  // optional vertex colour, linear
  std::vector<uint32_t> indices;  // 3 per triangle, each < vertexCount()
  uint32_t material = 0;          // index into Scene::materials
  Bounds3 bounds;                 // object-space bounds of the positions

  uint32_t vertexCount() const { return uint32_t(px.size()); }
  uint32_t triangleCount() const { return uint32_t(indices.size() / 3); }
};

struct Instance {
  uint32_t mesh = 0;
  dmat4 worldFromObject{1.0};
  std::string name;  // the glTF node's name, if any
};

// A process-wide counter: every new Scene, and every TexturesChanged(), takes the next value.
uint64_t NextTextureVersion();

struct Scene {
  std::string name;  // the file it came from, or the built-in scene's name
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Instance> instances;
  std::vector<Camera> cameras;  // from the file and from cameras.json beside it
  std::optional<Sun> sun;  // from cameras.json, or the first glTF directional light (lights.h)
  std::optional<Sky> sky;
  std::vector<PunctualLight> lights;  // glTF KHR_lights_punctual point and spot lights, world space
  // Identifies the texture contents: renderers may keep derived copies of the textures (the
  // rasterizer flattens the mip chains) and rebuild them only when this changes. A copy of a
  // Scene keeps its version (same contents); code that edits textures in place, or adds or
  // removes them, must call TexturesChanged().
  uint64_t textureVersion = NextTextureVersion();
  void TexturesChanged() { textureVersion = NextTextureVersion(); }

  uint64_t InstancedTriangleCount() const;
  uint64_t UniqueTriangleCount() const;
};

// Checks what every consumer relies on: indices in range, finite positions no farther than 1e7 m
// from the origin in world space, unit normals, material and texture indices in range, material
// factors in glTF's ranges (colours, metallic and roughness in [0, 1], vertex colours too;
// emission in [0, kMaxLightValue]), affine instance transforms, cameras inside the world with
// near planes and extents inside the limits above, light values within kMaxLightValue. Throws
// InputError(where, ...) on the first problem.
void ValidateScene(const Scene& scene, const std::string& where);

// Whether any instance has a triangle of world-space area above 1e-20 m^2 (a zero scale, a zero
// determinant or positions that all coincide leave none). Returns at the first one it finds.
bool HasDrawableTriangle(const Scene& scene);

// Whether a mesh's base colour texture is sampled: its material names a loaded texture and the
// mesh has uvs. The rasterizer and the ray-traced reference decide alike with this.
bool SamplesBaseColorTexture(const Scene& scene, const Mesh& mesh);
// glTF alpha is the base colour factor's alpha times the texture's. A masked material without a
// sampled texture has one constant alpha; below its cutoff the mesh exists nowhere (not drawn,
// not hit, not a light).
bool IsCutOutEverywhere(const Scene& scene, const Mesh& mesh);

// Generates area-weighted vertex normals where a mesh has none (nx empty).
void GenerateMissingNormals(Mesh& mesh);
// Recomputes Mesh::bounds from the positions.
void ComputeBounds(Mesh& mesh);
// The content key of what the scene's instances draw: every mesh's positions and indices and
// every instance's mesh and transform (core/hash.h's Hasher). The bake manifest records it, so
// `render --gi` can tell a volume baked from another scene (lighting/gi_manifest.h). Materials
// and lights are not in it: the volume is relit for other lights.
uint64_t SceneGeometryKey(const Scene& scene);
// Builds mips[1..] from mips[0] with a 2x2 box filter in linear space (sRGB decoded and
// re-encoded when srgb); odd sizes round down, to 1x1.
void BuildMipChain(Texture& texture);

}  // namespace gloam
