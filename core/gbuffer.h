// GBuffer: the contract between the rasterizer and every screen-space and lighting pass.
// Passes read it without including raster/.
//
// Conventions
// - Pixel (x, y): x to the right, y downwards, (0, 0) the top-left pixel; pixel centres at
//   (x + 0.5, y + 0.5). Planes are Plane<T> (planar, 64-byte-aligned rows, padded; see plane.h).
// - depth (float): reversed-Z NDC depth, z_clip / w_clip, in [0, 1]. 1 is the near plane, 0 is
//   infinitely far (perspective cameras use an infinite far plane, so depth = zNear / zDistance
//   where zDistance = -z_view is the distance along the view axis, in metres). 0 also means "no
//   geometry" (cleared). The depth test keeps the greater value; on ties the first triangle in
//   submission order wins. See FrameContext::ViewDistanceFromDepth.
// - normalX/Y/Z (float): unit shading normal in world space (right-handed, +Y up, glTF frame),
//   facing the camera's side for double-sided materials (glTF rule: back faces flip the normal).
//   0 where there is no geometry.
// - albedoR/G/B (float): linear base colour (factor x vertex colour x texture), in [0, 1].
// - roughness, metalness (float): glTF perceptual roughness and metalness, in [0, 1].
// - materialId (uint32): index into Scene::materials. instanceId (uint32): index into
//   Scene::instances. primitiveId (uint32): triangle index within the instance's mesh.
//   All three are kNoId where there is no geometry.
// - coverage (uint8): 1 where a triangle covers the pixel centre, 0 for sky/background.
// Not thread-safe; the rasterizer writes disjoint tiles from different threads.
#pragma once
#include <array>
#include <cstdint>

#include "core/plane.h"

namespace gloam {

constexpr uint32_t kNoId = 0xFFFFFFFFu;

struct GBuffer {
  int width = 0, height = 0;
  Plane<float> depth;
  Plane<float> normalX, normalY, normalZ;
  Plane<float> albedoR, albedoG, albedoB;
  Plane<float> roughness, metalness;
  Plane<uint32_t> materialId, instanceId, primitiveId;
  Plane<uint8_t> coverage;

  void Allocate(int w, int h) {
    width = w;
    height = h;
    for (Plane<float>* p : floatPlanes()) p->Allocate(w, h);
    for (Plane<uint32_t>* p : idPlanes()) p->Allocate(w, h);
    coverage.Allocate(w, h);
  }
  // Restores the cleared state: depth 0, attributes 0, ids kNoId, coverage 0.
  void Clear() {
    for (Plane<float>* p : floatPlanes()) p->Fill(0.0f);
    for (Plane<uint32_t>* p : idPlanes()) p->Fill(kNoId);
    coverage.Fill(0);
  }
  std::array<Plane<float>*, 9> floatPlanes() {
    return {&depth, &normalX, &normalY, &normalZ, &albedoR, &albedoG, &albedoB, &roughness, &metalness};
  }
  std::array<Plane<uint32_t>*, 3> idPlanes() { return {&materialId, &instanceId, &primitiveId}; }
};

// Checksums that prove what a frame drew (the CLI's --stats, the benchmarks, the peer
// comparison): the covered fraction, and sums over covered pixels of normal.z and depth, each
// row summed in double and the rows in order, so the sums are reproducible.
struct GBufferChecksums {
  double covered = 0, sumNormalZ = 0, sumDepth = 0;
};
inline GBufferChecksums ComputeChecksums(const GBuffer& gb) {
  GBufferChecksums c;
  uint64_t covered = 0;
  for (int y = 0; y < gb.height; ++y) {
    double nz = 0, d = 0;
    for (int x = 0; x < gb.width; ++x) {
      if (!gb.coverage.at(x, y)) continue;
      ++covered;
      nz += gb.normalZ.at(x, y);
      d += gb.depth.at(x, y);
    }
    c.sumNormalZ += nz;
    c.sumDepth += d;
  }
  c.covered = gb.width > 0 && gb.height > 0 ? double(covered) / (double(gb.width) * gb.height) : 0.0;
  return c;
}

}  // namespace gloam
