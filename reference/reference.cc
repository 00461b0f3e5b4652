// Embree-traced references (reference.h). Plain scalar code: it is the ground truth, not a
// kernel; rows are independent tasks and every random number is a hash of (pixel, sample, pass).
// Only the AO rays go to Embree 16 at a time, with the very results of one at a time.
#include "reference/reference.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "raster/setup.h"
#include "reference/sampling.h"

namespace gloam {

using namespace refdetail;

namespace {
constexpr uint64_t kPassAo = 0xA0A0A0A0ull;
}  // namespace

namespace {
// What the alpha filter and Shade need of a mesh. `texture` is set only when the rasterizer
// samples it too (the material has a loaded base colour texture and the mesh has uvs).
struct MeshMaterial {
  const Mesh* mesh = nullptr;
  const Material* material = nullptr;
  const raster::TexView* texture = nullptr;
};

// Base colour factor x vertex colour x texture at Embree's barycentrics (u, v) of a triangle.
vec4 BaseColorAt(const MeshMaterial& m, uint32_t prim, float u, float v) {
  const Mesh& mesh = *m.mesh;
  const uint32_t* tri = &mesh.indices[size_t(prim) * 3];
  const float w = 1.0f - u - v;
  vec4 c = m.material->baseColorFactor;
  if (!mesh.cr.empty())
    for (int k = 0; k < 3; ++k) {
      const std::vector<float>& ch = k == 0 ? mesh.cr : k == 1 ? mesh.cg : mesh.cb;
      c[k] *= w * ch[tri[0]] + u * ch[tri[1]] + v * ch[tri[2]];
    }
  if (m.texture) {
    const float tu = w * mesh.u[tri[0]] + u * mesh.u[tri[1]] + v * mesh.u[tri[2]];
    const float tv = w * mesh.v[tri[0]] + u * mesh.v[tri[1]] + v * mesh.v[tri[2]];
    const float inf = std::numeric_limits<float>::infinity();
    const float su = raster::WrapCoord(std::abs(tu) < inf ? tu : 0.0f, m.texture->wrapS);
    const float sv = raster::WrapCoord(std::abs(tv) < inf ? tv : 0.0f, m.texture->wrapT);
    float rgba[4];
    raster::Bilinear(*m.texture, 0, su, sv, rgba);
    for (int k = 0; k < 4; ++k) c[k] *= rgba[k];
  }
  return c;
}

// Embree filter for masked materials: a hit where alpha < cutoff is no hit. Any N (single rays
// and packets).
void AlphaFilter(const RTCFilterFunctionNArguments* args) {
  const MeshMaterial& m = *static_cast<const MeshMaterial*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
    const float u = RTCHitN_u(args->hit, args->N, i), v = RTCHitN_v(args->hit, args->N, i);
    if (!(BaseColorAt(m, prim, u, v).w >= m.material->alphaCutoff)) args->valid[i] = 0;
  }
}
}  // namespace

struct EmbreeScene::Impl {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<RTCScene> meshScenes;
  std::vector<glm::dmat3> normalFromObject;  // per instance
  std::vector<raster::TexView> texViews;
  std::vector<std::vector<uint32_t>> texStorage;
  std::vector<MeshMaterial> meshMaterials;  // per mesh; Embree holds pointers into it
};

EmbreeScene::EmbreeScene(const Scene& scene) : impl_(std::make_unique<Impl>()), scene_(scene) {
  Impl& m = *impl_;
  m.device = rtcNewDevice(nullptr);
  if (!m.device) throw std::runtime_error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  m.meshScenes.assign(scene.meshes.size(), nullptr);
  raster::BuildTexViews(scene, m.texViews, m.texStorage);
  m.meshMaterials.resize(scene.meshes.size());
  for (size_t i = 0; i < scene.meshes.size(); ++i) {
    const Mesh& mesh = scene.meshes[i];
    MeshMaterial& mm = m.meshMaterials[i];
    mm.mesh = &mesh;
    mm.material = &scene.materials[mesh.material];
    if (SamplesBaseColorTexture(scene, mesh)) mm.texture = &m.texViews[size_t(mm.material->baseColorTexture)];
    RTCScene s = rtcNewScene(m.device);
    rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_HIGH);
    const bool masked = mm.material->alphaMode == AlphaMode::Mask;
    if (IsCutOutEverywhere(scene, mesh)) {
      rtcCommitScene(s);  // invisible, as in the rasterizer
      m.meshScenes[i] = s;
      continue;
    }
    RTCGeometry g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* v = static_cast<float*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertexCount()));
    for (uint32_t k = 0; k < mesh.vertexCount(); ++k) {
      v[3 * k] = mesh.px[k];
      v[3 * k + 1] = mesh.py[k];
      v[3 * k + 2] = mesh.pz[k];
    }
    unsigned* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangleCount()));
    for (size_t k = 0; k < mesh.indices.size(); ++k) idx[k] = mesh.indices[k];
    if (masked && mm.texture) {
      rtcSetGeometryUserData(g, &mm);
      rtcSetGeometryIntersectFilterFunction(g, AlphaFilter);
      rtcSetGeometryOccludedFilterFunction(g, AlphaFilter);
    }
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(s, g, 0);
    rtcReleaseGeometry(g);
    rtcCommitScene(s);
    m.meshScenes[i] = s;
  }
  m.top = rtcNewScene(m.device);
  rtcSetSceneBuildQuality(m.top, RTC_BUILD_QUALITY_HIGH);
  m.normalFromObject.resize(scene.instances.size());
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& in = scene.instances[i];
    RTCGeometry g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(g, m.meshScenes[in.mesh]);
    float xf[16];
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) xf[c * 4 + r] = float(in.worldFromObject[c][r]);
    rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, xf);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(m.top, g, i);  // geometry id = instance index
    rtcReleaseGeometry(g);
    m.normalFromObject[i] = glm::transpose(glm::inverse(glm::dmat3(in.worldFromObject)));
  }
  rtcCommitScene(m.top);
  if (rtcGetDeviceError(m.device) != RTC_ERROR_NONE) throw std::runtime_error("Embree: scene build failed");
}

EmbreeScene::~EmbreeScene() {
  Impl& m = *impl_;
  if (m.top) rtcReleaseScene(m.top);
  for (RTCScene s : m.meshScenes)
    if (s) rtcReleaseScene(s);
  if (m.device) rtcReleaseDevice(m.device);
}

namespace {
RTCRayHit MakeRay(vec3 o, vec3 d, float tnear, float tfar) {
  RTCRayHit rh;
  rh.ray.org_x = o.x, rh.ray.org_y = o.y, rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.time = 0;
  rh.ray.mask = ~0u;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

thread_local std::vector<EmbreeScene::LoggedRay>* tRayLog = nullptr;
}  // namespace

void EmbreeScene::LogRaysOnThisThread(std::vector<LoggedRay>* log) { tRayLog = log; }

EmbreeScene::Hit EmbreeScene::Intersect(vec3 origin, vec3 dir, float tnear, float tfar) const {
  if (tRayLog) tRayLog->push_back({origin, dir, tnear, tfar, false});
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh = MakeRay(origin, dir, tnear, tfar);
  rtcIntersect1(impl_->top, &ctx, &rh);
  Hit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.hit = true;
  h.t = rh.ray.tfar;
  h.instance = rh.hit.instID[0];
  h.primitive = rh.hit.primID;
  h.baryU = rh.hit.u;
  h.baryV = rh.hit.v;
  const Instance& in = scene_.instances[h.instance];
  const Mesh& mesh = scene_.meshes[in.mesh];
  h.material = mesh.material;
  const uint32_t* tri = &mesh.indices[size_t(h.primitive) * 3];
  const double u = rh.hit.u, v = rh.hit.v, w = 1.0 - u - v;
  // Geometric normal and the interpolated shading normal, in world space, from the mesh data.
  dvec3 p[3];
  for (int k = 0; k < 3; ++k)
    p[k] = dvec3(in.worldFromObject * glm::dvec4(mesh.px[tri[k]], mesh.py[tri[k]], mesh.pz[tri[k]], 1.0));
  dvec3 ng = glm::cross(p[1] - p[0], p[2] - p[0]);
  const dvec3 no = w * dvec3(mesh.nx[tri[0]], mesh.ny[tri[0]], mesh.nz[tri[0]]) +
                   u * dvec3(mesh.nx[tri[1]], mesh.ny[tri[1]], mesh.nz[tri[1]]) +
                   v * dvec3(mesh.nx[tri[2]], mesh.ny[tri[2]], mesh.nz[tri[2]]);
  dvec3 ns = impl_->normalFromObject[h.instance] * no;
  const double lg = glm::length(ng), ls = glm::length(ns);
  ng = lg > 0 ? ng / lg : dvec3(0, 0, 1);
  ns = ls > 0 ? ns / ls : ng;
  // Seen from behind: turn both to the viewer (glTF's double-sided rule; the rasterizer does so).
  if (glm::dot(ng, dvec3(dir)) > 0) {
    ng = -ng;
    ns = -ns;
    h.backFace = true;
  }
  h.position = vec3(w * p[0] + u * p[1] + v * p[2]);
  h.geometricNormal = vec3(ng);
  h.shadingNormal = vec3(ns);
  return h;
}

void* EmbreeScene::NativeScene() const { return impl_->top; }

EmbreeScene::Hit EmbreeScene::IntersectPrimary(vec3 origin, vec3 dir) const {
  float tnear = 0.0f;
  // Step past culled back faces; a bounded number of times, so a pathological stack of
  // coincident back faces cannot loop forever (it then shows the last one).
  for (int k = 0; k < 64; ++k) {
    const Hit h = Intersect(origin, dir, tnear, 1e30f);
    if (!h.hit || !h.backFace || scene_.materials[h.material].doubleSided) return h;
    tnear = std::nextafter(h.t, 1e30f);
  }
  return Intersect(origin, dir, tnear, 1e30f);
}

bool EmbreeScene::Unoccluded(vec3 origin, vec3 dir, float tnear, float tfar) const {
  if (tRayLog) tRayLog->push_back({origin, dir, tnear, tfar, true});
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray = MakeRay(origin, dir, tnear, tfar).ray;
  rtcOccluded1(impl_->top, &ctx, &ray);
  return ray.tfar >= 0.0f;  // Embree sets tfar to -inf on a hit
}

EmbreeScene::Surface EmbreeScene::Shade(const Hit& hit) const {
  const MeshMaterial& m = impl_->meshMaterials[scene_.instances[hit.instance].mesh];
  Surface s;
  s.baseColor = vec3(BaseColorAt(m, hit.primitive, hit.baryU, hit.baryV));
  s.roughness = m.material->roughness;
  s.metallic = m.material->metallic;
  s.emissive = m.material->emissive;
  s.doubleSided = m.material->doubleSided;
  return s;
}

float EmbreeScene::OcclusionDistance(vec3 origin, vec3 dir, float tnear, float tfar) const {
  if (tRayLog) tRayLog->push_back({origin, dir, tnear, tfar, false});
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh = MakeRay(origin, dir, tnear, tfar);
  rtcIntersect1(impl_->top, &ctx, &rh);
  return rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? -1.0f : rh.ray.tfar;
}

namespace {
// The pieces both AO paths share, so that they trace the same rays and sum the same values in
// the same order (bit-identical results).
struct AoFrame {
  vec3 origin, n, t, b;
};

AoFrame MakeAoFrame(vec3 p, vec3 n) {
  AoFrame f;
  f.n = n;
  Basis(n, &f.t, &f.b);
  // Offset against self-intersection, scaled with the distance from the origin (float spacing).
  const float eps = 1e-4f * (1.0f + std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}));
  f.origin = p + n * eps;
  return f;
}

// Sample s: cosine-weighted about n.
vec3 AoDirection(const AoFrame& f, uint64_t pixelKey, int s) {
  double u1, u2;
  Random2(pixelKey, uint32_t(s), kPassAo, &u1, &u2);
  const double r = std::sqrt(u1), phi = 2 * kPi * u2;
  const double lx = r * std::cos(phi), ly = r * std::sin(phi), lz = std::sqrt(std::max(0.0, 1.0 - u1));
  return glm::normalize(f.t * float(lx) + f.b * float(ly) + f.n * float(lz));
}

// 1 - f(d) hit for a hit distance d (negative: no hit).
double AoValue(float d, const AoDefinition& def) {
  if (!(d >= 0)) return 1.0;
  const double q = double(d) / def.radius;
  return 1.0 - (def.falloff ? 1.0 / (1.0 + q * q) : 1.0);
}

AoEstimate AoFromSums(double sum, double sum2, int spp) {
  AoEstimate e;
  e.value = sum / spp;
  const double var = spp > 1 ? std::max(0.0, (sum2 - sum * sum / spp) / (spp - 1)) : 0.0;
  e.stderr = std::sqrt(var / spp);
  return e;
}

// Fewer live rays than this are faster one at a time. Packets against single rays, whole
// reference: the built-in room 0.83x at 1 spp, 0.92x at 2, 1.06x at 4; San Miguel 0.95x at 4,
// 0.97x at 5, 1.04x at 6, 1.09x at 8.
constexpr int kMinPacketRays = 6;
}  // namespace

// 16 rays of one point per rtcIntersect16 (a partial packet is masked, one of fewer than
// kMinPacketRays traced singly). Embree's default (incoherent) packet traversal gives the hits of
// rtcIntersect1 bit for bit: seen with Embree 3.13.5's AVX-512 kernels, not promised by its API,
// so the tests check it against EstimateAoSingleRays. Its coherent mode does not (on San Miguel
// it finds self-hits at t ~ 1e-9 that single rays miss, at grazing directions), and it is slower
// on these rays anyway: a third (room) to a half (San Miguel) of the incoherent packets' rate.
AoEstimate EstimateAo(const EmbreeScene& scene, vec3 p, vec3 n, const AoDefinition& def, int spp, uint64_t pixelKey) {
  if (spp < kMinPacketRays) return EstimateAoSingleRays(scene, p, n, def, spp, pixelKey);  // skips the packet's set-up
  const AoFrame f = MakeAoFrame(p, n);
  RTCScene top = static_cast<RTCScene>(scene.NativeScene());
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit16 rh;  // RTCRay16 is declared 64-byte aligned, as rtcIntersect16 requires
  alignas(64) int valid[16];
  for (int k = 0; k < 16; ++k) {
    rh.ray.org_x[k] = f.origin.x, rh.ray.org_y[k] = f.origin.y, rh.ray.org_z[k] = f.origin.z;
    rh.ray.dir_x[k] = n.x, rh.ray.dir_y[k] = n.y, rh.ray.dir_z[k] = n.z;  // masked lanes: a sane ray
    rh.ray.time[k] = 0;
    rh.ray.mask[k] = ~0u;
    rh.ray.id[k] = 0;
    rh.ray.flags[k] = 0;
  }
  double sum = 0, sum2 = 0;
  auto add = [&](double value) {
    sum += value;
    sum2 += value * value;
  };
  for (int s0 = 0; s0 < spp; s0 += 16) {
    const int count = std::min(16, spp - s0);
    if (count < kMinPacketRays) {
      for (int k = 0; k < count; ++k) {
        const vec3 dir = AoDirection(f, pixelKey, s0 + k);
        add(AoValue(scene.OcclusionDistance(f.origin, dir, 0.0f, float(def.maxDistance)), def));
      }
      continue;
    }
    for (int k = 0; k < 16; ++k) {
      valid[k] = k < count ? -1 : 0;
      if (k < count) {
        const vec3 dir = AoDirection(f, pixelKey, s0 + k);
        rh.ray.dir_x[k] = dir.x, rh.ray.dir_y[k] = dir.y, rh.ray.dir_z[k] = dir.z;
      }
      rh.ray.tnear[k] = 0.0f;
      rh.ray.tfar[k] = float(def.maxDistance);
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, top, &ctx, &rh);
    for (int k = 0; k < count; ++k)
      add(AoValue(rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID ? -1.0f : rh.ray.tfar[k], def));
  }
  return AoFromSums(sum, sum2, spp);
}

AoEstimate EstimateAoSingleRays(const EmbreeScene& scene, vec3 p, vec3 n, const AoDefinition& def, int spp,
                                uint64_t pixelKey) {
  const AoFrame f = MakeAoFrame(p, n);
  double sum = 0, sum2 = 0;
  for (int s = 0; s < spp; ++s) {
    const vec3 dir = AoDirection(f, pixelKey, s);
    const double value = AoValue(scene.OcclusionDistance(f.origin, dir, 0.0f, float(def.maxDistance)), def);
    sum += value;
    sum2 += value * value;
  }
  return AoFromSums(sum, sum2, spp);
}

void refdetail::PixelRay(const FrameContext& frame, const dmat4& worldFromClip, int x, int y, vec3* origin, vec3* dir) {
  const double ndcX = (x + 0.5) / frame.width * 2 - 1, ndcY = 1 - (y + 0.5) / frame.height * 2;
  // Reversed Z: depth 1 is the near plane; depth 0.5 lies beyond it on the same pixel ray.
  const glm::dvec4 a = worldFromClip * glm::dvec4(ndcX, ndcY, 1.0, 1.0);
  const glm::dvec4 c = worldFromClip * glm::dvec4(ndcX, ndcY, 0.5, 1.0);
  const dvec3 o = dvec3(a) / a.w, f = dvec3(c) / c.w;
  *origin = vec3(o);
  *dir = vec3(glm::normalize(f - o));
}

void refdetail::ForEachRow(int height, const std::function<void(int)>& traceRow, const std::function<void(double)>& progress) {
  std::atomic<int> rowsDone{0};
  auto body = [&](int y) {
    SetEmbreeFloatModes();
    traceRow(y);
    rowsDone.fetch_add(1, std::memory_order_relaxed);
  };
  if (!progress) {
    tbb::parallel_for(0, height, body);
    return;
  }
  std::atomic<bool> finished{false};
  std::thread worker([&] {
    tbb::parallel_for(0, height, body);
    finished = true;
  });
  while (!finished) {
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    progress(double(rowsDone.load()) / height);
  }
  worker.join();
  progress(1.0);
}

namespace {
void AllocateImage(const FrameContext& frame, int spp, ReferenceImage* out) {
  out->width = frame.width;
  out->height = frame.height;
  out->spp = spp;
  out->value.Allocate(frame.width, frame.height);
  out->stderr.Allocate(frame.width, frame.height);
  out->coverage.Allocate(frame.width, frame.height);
}
}  // namespace

void RenderAoReference(const EmbreeScene& scene, const FrameContext& frame, const AoDefinition& def, int spp,
                       ReferenceImage* out, const std::function<void(double)>& progress) {
  AllocateImage(frame, spp, out);
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  ForEachRow(frame.height, [&](int y) {
    for (int x = 0; x < frame.width; ++x) {
      vec3 o, dir;
      PixelRay(frame, worldFromClip, x, y, &o, &dir);
      const EmbreeScene::Hit h = scene.IntersectPrimary(o, dir);
      float value = 0, err = 0;
      if (h.hit) {
        const AoEstimate e = EstimateAo(scene, h.position, h.shadingNormal, def, spp, uint64_t(y) * frame.width + x);
        value = float(e.value);
        err = float(e.stderr);
      }
      out->value.at(x, y) = value;
      out->stderr.at(x, y) = err;
      out->coverage.at(x, y) = h.hit ? 1 : 0;
    }
  }, progress);
}

void RenderSunVisibilityReference(const EmbreeScene& scene, const FrameContext& frame, const Sun& sun, int spp,
                                  ReferenceImage* out, const std::function<void(double)>& progress) {
  AllocateImage(frame, spp, out);
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  const vec3 l = glm::normalize(sun.directionToSun);
  vec3 t, b;
  Basis(l, &t, &b);
  const double cosMax = std::cos(0.5 * double(sun.angularDiameterRadians));
  ForEachRow(frame.height, [&](int y) {
    for (int x = 0; x < frame.width; ++x) {
      vec3 o, dir;
      PixelRay(frame, worldFromClip, x, y, &o, &dir);
      const EmbreeScene::Hit h = scene.IntersectPrimary(o, dir);
      double sum = 0, sum2 = 0;
      if (h.hit && glm::dot(h.shadingNormal, l) > 0) {
        const vec3 origin = h.position + h.geometricNormal * (1e-4f * (1.0f + std::max({std::abs(h.position.x),
                                                                                        std::abs(h.position.y),
                                                                                        std::abs(h.position.z)})));
        for (int s = 0; s < spp; ++s) {
          double u1, u2;
          Random2(uint64_t(y) * uint64_t(frame.width) + uint64_t(x), uint32_t(s), 0x5A11D15Cull, &u1, &u2);
          const double c = 1.0 - u1 * (1.0 - cosMax), sn = std::sqrt(std::max(0.0, 1.0 - c * c)), phi = 2 * kPi * u2;
          const vec3 w = glm::normalize(t * float(sn * std::cos(phi)) + b * float(sn * std::sin(phi)) + l * float(c));
          const double v = scene.Unoccluded(origin, w, 0.0f, std::numeric_limits<float>::infinity()) ? 1.0 : 0.0;
          sum += v;
          sum2 += v * v;
        }
      }
      const double mean = sum / spp;
      const double var = spp > 1 ? std::max(0.0, (sum2 - sum * mean) / (spp - 1)) : 0.0;
      out->value.at(x, y) = float(mean);
      out->stderr.at(x, y) = float(std::sqrt(var / spp));
      out->coverage.at(x, y) = h.hit ? 1 : 0;
    }
  }, progress);
}

void RenderAoHeightfieldReference(const GBuffer& gb, const FrameContext& frame, const AoDefinition& def, int spp,
                                  ReferenceImage* out, const std::function<void(double)>& progress) {
  AllocateImage(frame, spp, out);
  const int w = gb.width, h = gb.height;
  const dmat4 worldFromClip = glm::inverse(frame.clipFromWorld);
  // One vertex per covered pixel, at its surface point.
  Scene hf;
  hf.name = "depth height field";
  hf.materials.push_back(Material{});
  Mesh mesh;
  std::vector<int32_t> vertexOf(size_t(w) * h, -1);
  std::vector<vec3> position(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!gb.coverage.at(x, y)) continue;
      const double ndcX = (x + 0.5) / w * 2 - 1, ndcY = 1 - (y + 0.5) / h * 2;
      const glm::dvec4 p = worldFromClip * glm::dvec4(ndcX, ndcY, double(gb.depth.at(x, y)), 1.0);
      const vec3 pw = vec3(dvec3(p) / p.w);
      position[size_t(y) * w + x] = pw;
      vertexOf[size_t(y) * w + x] = int32_t(mesh.vertexCount());
      mesh.px.push_back(pw.x), mesh.py.push_back(pw.y), mesh.pz.push_back(pw.z);
      mesh.nx.push_back(0), mesh.ny.push_back(1), mesh.nz.push_back(0);  // unused by the AO rays
    }
  auto tri = [&](int32_t a, int32_t b, int32_t c) {
    mesh.indices.push_back(uint32_t(a));
    mesh.indices.push_back(uint32_t(b));
    mesh.indices.push_back(uint32_t(c));
  };
  for (int y = 0; y + 1 < h; ++y)
    for (int x = 0; x + 1 < w; ++x) {
      const int32_t v00 = vertexOf[size_t(y) * w + x], v10 = vertexOf[size_t(y) * w + x + 1];
      const int32_t v01 = vertexOf[size_t(y + 1) * w + x], v11 = vertexOf[size_t(y + 1) * w + x + 1];
      const int covered = (v00 >= 0) + (v10 >= 0) + (v01 >= 0) + (v11 >= 0);
      if (covered == 4) {
        tri(v00, v01, v11);
        tri(v00, v11, v10);
      } else if (covered == 3) {
        int32_t v[3], n = 0;
        for (int32_t k : {v00, v01, v11, v10})
          if (k >= 0) v[n++] = k;
        tri(v[0], v[1], v[2]);
      }
    }
  ComputeBounds(mesh);
  hf.meshes.push_back(std::move(mesh));
  hf.instances.push_back(Instance{0, dmat4(1.0), "height field"});
  const EmbreeScene scene(hf);
  ForEachRow(h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      float value = 0, err = 0;
      const bool covered = gb.coverage.at(x, y) != 0;
      if (covered) {
        vec3 n(gb.normalX.at(x, y), gb.normalY.at(x, y), gb.normalZ.at(x, y));
        if (!(glm::dot(n, n) > 0.25f)) n = vec3(0, 1, 0);  // a degenerate normal: any hemisphere
        const AoEstimate e = EstimateAo(scene, position[size_t(y) * w + x], n, def, spp, uint64_t(y) * w + x);
        value = float(e.value);
        err = float(e.stderr);
      }
      out->value.at(x, y) = value;
      out->stderr.at(x, y) = err;
      out->coverage.at(x, y) = covered ? 1 : 0;
    }
  }, progress);
}

}  // namespace gloam
