// Ground truth for Gloam's passes, ray traced with Embree 3 on the very triangles, instances and
// cameras the rasterizer draws. The per-frame renderer never links this module (nor Embree).
//
// Conventions: world space and cameras as in core/camera.h. Primary rays start on the near plane
// through pixel centres (x + 0.5, y + 0.5), like the rasterizer's samples, so a reference pixel
// shows the surface the G-buffer holds there. Random numbers are hashed from (pixel, sample,
// pass): the output is identical for any thread count.
//
// Ambient obscurance (the definition Gloam's AO pass uses, ../shared/design/technique.md §2.5 and
// §4): V(p) = (1/pi) Integral_hemisphere(n) [1 - f(d_hit(w)) hit(w)] (n . w) dw with the falloff
// f(d) = 1 / (1 + (d / radius)^2), or f = 1 without falloff. n is the shading normal turned to
// face the camera. Estimated with cosine-weighted directions: V = mean over samples of
// 1 - f(d) hit. Occlusion rays ignore hits beyond maxDistance (infinite by default).
//
// Thread safety: an EmbreeScene is immutable after construction; any number of threads may
// trace against it.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/gbuffer.h"
#include "core/plane.h"
#include "scene/scene.h"

namespace gloam {

class EmbreeScene {
 public:
  // One Embree mesh scene per Mesh, one Embree instance per Instance (not flattened copies).
  explicit EmbreeScene(const Scene& scene);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  struct Hit {
    bool hit = false;
    bool backFace = false;  // the ray met the triangle's back (clockwise) side
    float t = 0;
    uint32_t instance = 0, primitive = 0, material = 0;
    float baryU = 0, baryV = 0;  // Embree's barycentrics: weights of vertices 1 and 2
    // World space, unit normals, both turned to face the ray's origin (glTF's double-sided rule;
    // the rasterizer flips back-facing normals the same way).
    vec3 position{0}, shadingNormal{0}, geometricNormal{0};
  };
  // Closest hit along origin + t dir, t in (tnear, tfar). Alpha cut-outs (AlphaMode::Mask) are
  // tested at every hit, as the rasterizer does (there with trilinear filtering, here bilinear on
  // the full-resolution level).
  Hit Intersect(vec3 origin, vec3 dir, float tnear, float tfar) const;
  // The camera's ray: like Intersect, but back faces of single-sided materials are skipped, as the
  // rasterizer culls them, so the hit is the surface the G-buffer shows.
  Hit IntersectPrimary(vec3 origin, vec3 dir) const;
  // Distance to the first hit within (tnear, tfar), or a negative value for none.
  float OcclusionDistance(vec3 origin, vec3 dir, float tnear, float tfar) const;
  // True when nothing lies between origin and origin + tfar dir (any hit: cheaper than the distance).
  bool Unoccluded(vec3 origin, vec3 dir, float tnear, float tfar) const;

  // The material at a hit, as the rasterizer shades it: base colour = factor x vertex colour x
  // texture (bilinear, full-resolution level, linear RGB), roughness and metallic factors,
  // emitted radiance (Material::emissive).
  struct Surface {
    vec3 baseColor{1.0f};
    float roughness = 1, metallic = 0;
    vec3 emissive{0.0f};
    bool doubleSided = false;
  };
  Surface Shade(const Hit& hit) const;
  const Scene& scene() const { return scene_; }
  // The Embree RTCScene (as void*, so this header needs no Embree): for benchmarks that trace
  // raw rays beside the reference's own.
  void* NativeScene() const;
  // Benchmarks: while a log is installed on the calling thread (null removes it), Intersect,
  // OcclusionDistance and Unoccluded append their rays to it, so raw Embree can replay the very
  // rays a workload traced (perf/bake_bench.cc). It allocates: not for rendering.
  struct LoggedRay {
    vec3 origin, dir;
    float tnear, tfar;
    bool anyHit;  // Unoccluded's (rtcOccluded1), else closest hit (rtcIntersect1)
  };
  static void LogRaysOnThisThread(std::vector<LoggedRay>* log);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const Scene& scene_;
};

struct AoDefinition {
  bool falloff = true;
  double radius = 2.0;  // metres: f(d) = 1 / (1 + (d / radius)^2)
  double maxDistance = 1e30;
};

struct AoEstimate {
  double value = 1;   // the mean of the samples
  double stderr = 0;  // standard error of the mean
};

// V(p) at a surface point with unit normal n, from `spp` cosine-weighted rays hashed from
// (pixelKey, sample). The origin is offset along n against self-intersection.
AoEstimate EstimateAo(const EmbreeScene& scene, vec3 p, vec3 n, const AoDefinition& def, int spp, uint64_t pixelKey);
// The same estimate traced one ray at a time (OcclusionDistance) where EstimateAo traces 16-ray
// packets: the scalar reference the packet path must match bit for bit.
AoEstimate EstimateAoSingleRays(const EmbreeScene& scene, vec3 p, vec3 n, const AoDefinition& def, int spp,
                                uint64_t pixelKey);

struct ReferenceImage {
  int width = 0, height = 0, spp = 0;
  Plane<float> value;   // the estimate; 0 where the primary ray hits nothing
  Plane<float> stderr;  // per-pixel standard error of the estimate
  Plane<uint8_t> coverage;
};

// The AO reference of the camera view. `progress`, when given, is called with the fraction of
// rows done (from the calling thread only, at most a few times a second).
void RenderAoReference(const EmbreeScene& scene, const FrameContext& frame, const AoDefinition& def, int spp,
                       ReferenceImage* out, const std::function<void(double)>& progress = {});

// The sun's visibility at the camera view's surface points (the shadow maps' ground truth): the
// fraction of the sun's disc (Sun::angularDiameterRadians around directionToSun) seen from the
// hit, from `spp` directions uniform in the disc's cone, hashed from (pixel, sample); 0 where the
// shading normal faces away from the sun (n . l <= 0), as the frame's lookup defines it, and
// where nothing is hit. Occluders are every triangle, both sides, alpha cut-outs tested.
void RenderSunVisibilityReference(const EmbreeScene& scene, const FrameContext& frame, const Sun& sun, int spp,
                                  ReferenceImage* out, const std::function<void(double)>& progress = {});

// AO against the depth buffer seen as a height field (technique.md §4, reference (2) of LSAO): the
// G-buffer's surface points (from its reversed-Z depth) are joined into a mesh, two triangles per
// 2x2 block of covered pixels (one where three are covered), including across depth
// discontinuities, so everything behind the depth buffer is solid, as screen-space AO assumes.
// Each covered pixel is then estimated like the 3D reference, from its own point and G-buffer
// normal. Comparing the two references isolates the screen-space assumption from an AO pass's
// own approximations.
void RenderAoHeightfieldReference(const GBuffer& gbuffer, const FrameContext& frame, const AoDefinition& def, int spp,
                                  ReferenceImage* out, const std::function<void(double)>& progress = {});

}  // namespace gloam
