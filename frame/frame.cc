// The lit frame's orchestration (frame.h).
#include "frame/frame.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "core/error.h"
#include "core/trace.h"
#include "lighting/gi_atlas.h"
#include "lighting/gi_pass.h"
#include "lighting/gi_relight.h"
#include "lighting/shade.h"
#include "lighting/tonemap.h"
#include "simd/math_scalar.h"
#include "raster/fixed_point.h"

namespace gloam {

namespace {
struct ViewName {
  FrameView view;
  const char* name;
};
constexpr ViewName kViews[] = {
    {FrameView::Final, "final"},
    {FrameView::Direct, "direct"},
    {FrameView::IndirectDiffuse, "indirect-diffuse"},
    {FrameView::SsDiffuse, "ss-diffuse"},
    {FrameView::IndirectSpecular, "indirect-specular"},
    {FrameView::Emission, "emission"},
    {FrameView::Gi, "gi"},
    {FrameView::Ao, "ao"},
    {FrameView::SunVisibility, "shadow"},
    {FrameView::Albedo, "albedo"},
    {FrameView::Normal, "normal"},
};
}  // namespace

bool ParseFrameView(const std::string& text, FrameView* view) {
  for (const ViewName& v : kViews)
    if (text == v.name) {
      *view = v.view;
      return true;
    }
  return false;
}

const char* FrameViewName(FrameView view) {
  for (const ViewName& v : kViews)
    if (v.view == view) return v.name;
  return "?";
}

FrameSettings FrameSettings::GBufferOnly(const Camera& camera, int width, int height) {
  FrameSettings s;
  s.camera = camera;
  s.width = width;
  s.height = height;
  s.ao = s.gi = s.direct = s.shadows = s.emission = s.specular = false;
  s.lights = LightSetup{};
  s.lights.emission = false;
  return s;
}

std::string FrameSettings::Validate() const {
  if (width < 1 || height < 1 || width > raster::kMaxImageSize || height > raster::kMaxImageSize)
    return "the image size must be from 1 to " + std::to_string(raster::kMaxImageSize) + " a side";
  if (ao) {
    if (const std::string e = lsao.Validate(); !e.empty()) return "AO: " + e;
    if (horizonSlices < 0 || horizonSlices > 256 || horizonSteps < 0 || horizonSteps > 1024) return "AO: bad horizon-marching counts";
  }
  if (direct && shadows)
    if (const std::string e = shadow.Validate(); !e.empty()) return "shadows: " + e;
  if (exposureEv && !(*exposureEv >= kMinExposureEv && *exposureEv <= kMaxExposureEv))
    return "the exposure must be from -40 to 40 EV";
  if (gi && !(giRadius > 0 && giRadius <= 16384)) return "the GI radius must be in (0, 16384] m";
  if (!std::isfinite(giTime)) return "the GI time must be finite";
  if (ssDiffuseSlices < 0 || ssDiffuseSlices > 256) return "the screen-space diffuse reference takes 1 to 256 slices";
  if (!(ssClamp >= 0.0f && ssClamp <= 1e6f)) return "the screen-space diffuse's clamp must be in [0, 1e6] medians";
  return "";
}

const Plane<float>* FrameOutputs::Find(const std::string& name) const {
  for (const FramePlane& p : planes)
    if (p.name == name) return p.plane;
  return nullptr;
}

struct FrameRenderer::Impl {
  Bounds3 bounds;  // world bounds of the instances (the cascades' extent along the sun)
  Rasterizer raster;
  GBuffer gbuffer;
  DepthTarget depth;  // FrameSettings::depthOnly
  // Sun shadows: this frame's cascades (those no pixel picks are not drawn), their atlas and the
  // visibility plane.
  Plane<float> sunAtlas, sunVisibility;
  SunCascades drawn;
  // The scene's area lights (FindAreaLights), and the local lights' maps.
  std::vector<AreaLight> areaLights;
  Plane<float> localAtlas;
  std::vector<ShadowMapView> localViews;
  // AO.
  Lsao lsao;
  Plane<float> ao;
  Plane<uint32_t> litDiffuse;  // the screen-space diffuse's lit buffer (RGBE), compose weight, E_ss
  Plane<float> diffuseWeight[3], ssDiffuse[3];
  // GI.
  std::unique_ptr<GiAtlas> atlas;
  std::string atlasDirectory;
  GiBakeManifest manifest;  // the folder's, when it has one
  bool hasManifest = false, volumeChecked = false;
  GiLighting litWith;
  bool atlasRelit = false, relitReference = false;
  uint32_t giComponents = 0;
  Plane<float> gi[3], giSpecular[3];
  std::vector<std::pair<std::string, std::unique_ptr<Plane<float>[]>>> giParts;
  // Shading and display.
  Plane<float> finalRgb[3];
  Plane<float> comps[6][3];  // direct, sun_direct, local_direct, indirect_diffuse, indirect_specular, emission
  Plane<float> viewRgb[3];   // linear views (AO, albedo, normal, shadow)
  Plane<float> split[2][3];  // frame_direct, frame_indirect (irradiance), with components
  bool allocatedOnce = false;
  int lastWidth = 0, lastHeight = 0;
  std::vector<std::string> notesGiven;

  void Note(FrameOutputs* out, const std::string& n) {
    if (std::find(notesGiven.begin(), notesGiven.end(), n) != notesGiven.end()) return;
    notesGiven.push_back(n);
    out->notes.push_back(n);
  }
};

FrameRenderer::FrameRenderer(const Scene& scene) : scene_(scene), impl_(std::make_unique<Impl>()) {
  impl_->areaLights = FindAreaLights(scene);
  for (const Instance& in : scene.instances) {
    const Mesh& m = scene.meshes[in.mesh];
    if (m.bounds.Empty()) continue;
    for (int c = 0; c < 8; ++c) {
      const glm::dvec4 p = in.worldFromObject * glm::dvec4(c & 1 ? m.bounds.hi.x : m.bounds.lo.x, c & 2 ? m.bounds.hi.y : m.bounds.lo.y,
                                                          c & 4 ? m.bounds.hi.z : m.bounds.lo.z, 1.0);
      impl_->bounds.Extend(vec3(p));
    }
  }
}

FrameRenderer::~FrameRenderer() = default;

namespace {

// Whether a cube face of a one-sided area light's maps (eye at `eye`) looks only behind every
// one of its triangles: its frustum's 4 corner rays all point to the back of each.
bool BehindOneSidedLight(const AreaLight& light, const ShadowMapView& view, vec3 eye) {
  if (light.twoSided) return false;
  const dmat4 worldFromClip = glm::inverse(view.clipFromWorldD);
  for (int c = 0; c < 4; ++c) {
    const glm::dvec4 h = worldFromClip * glm::dvec4(c & 1 ? 1.0 : -1.0, c & 2 ? 1.0 : -1.0, 0.5, 1.0);
    const dvec3 ray = dvec3(h) / h.w - dvec3(eye);
    for (size_t t = 0; t + 2 < light.triangles.size(); t += 3) {
      const dvec3 a(light.triangles[t]), b(light.triangles[t + 1]), cc(light.triangles[t + 2]);
      if (glm::dot(ray, glm::cross(b - a, cc - a)) > 0) return false;
    }
  }
  return true;
}

void Resize(Plane<float>* p, int w, int h) {
  if (p->width() != w || p->height() != h) p->Allocate(w, h);
}

}  // namespace

void FrameRenderer::Render(const FrameSettings& s, FrameOutputs* out) {
  if (const std::string e = s.Validate(); !e.empty()) throw InputError("frame settings", e);
  Impl& m = *impl_;
  out->planes.clear();
  out->counters.clear();
  out->notes.clear();
  out->times = PassTimes();
  out->firstFrame = !m.allocatedOnce || m.lastWidth != s.width || m.lastHeight != s.height;
  m.allocatedOnce = true;
  m.lastWidth = s.width;
  m.lastHeight = s.height;
  PassTimes& times = out->times;
  const int w = s.width, h = s.height;
  const FrameContext frame = FrameContext::Make(s.camera, w, h, s.frameIndex);
  auto counter = [&](const std::string& name, double v) { out->counters.emplace_back(name, v); };

  // Depth alone.
  RasterOptions ropts;
  ropts.depthOnly = s.depthOnly;
  if (s.depthOnly) {
    if (m.depth.width != w || m.depth.height != h) m.depth.Allocate(w, h);
    if (s.reference) {
      ScopedPassTimer t(&times, "raster(reference)");
      RasterizeReference(scene_, frame, ropts, m.gbuffer, &out->raster);
      for (int y = 0; y < h; ++y) std::copy_n(m.gbuffer.depth.row(y), w, m.depth.depth.row(y));
    } else {
      m.raster.RenderDepth(scene_, frame, ropts, m.depth, &out->raster, &times);
    }
    out->gbuffer = nullptr;
    out->planes.push_back({"depth", &m.depth.depth});
    out->display.clear();
    return;
  }

  // G-buffer.
  if (s.reference) {
    ScopedPassTimer t(&times, "raster(reference)");
    RasterizeReference(scene_, frame, ropts, m.gbuffer, &out->raster);
  } else {
    m.raster.Render(scene_, frame, ropts, m.gbuffer, &out->raster, &times);
  }
  out->gbuffer = &m.gbuffer;
  const GBuffer& gb = m.gbuffer;

  // Sun shadows.
  const Sun* sun = s.direct && s.lights.sun ? &*s.lights.sun : nullptr;
  const bool sunShadows = sun && s.shadows;
  m.drawn = SunCascades{};
  const ShadowFilter sunFilter =
      MakeShadowFilter(s.shadow, s.shadow.penumbra, sun ? float(std::tan(double(sun->angularDiameterRadians))) : 0.0f);
  if (sunShadows) {
    // The cascades, and the texels of each that this frame's pixels read: a cascade is drawn
    // only there (the rasterizer's scissor, which also culls the instances outside it), and not
    // at all when no pixel picks it.
    TexelRect need[kMaxSunCascades];
    {
      ScopedPassTimer t(&times, "shadow.fit");
      m.drawn = FitSunCascades(frame, m.bounds, sun->directionToSun, s.shadow);
      SunReceiverBounds(gb, frame, m.drawn, sun->directionToSun, need, s.reference);
    }
    const int res = m.drawn.resolution, reach = ShadowLookupReach(sunFilter);
    if (m.drawn.count > 0 && (m.sunAtlas.width() != res || m.sunAtlas.height() < res * m.drawn.count))
      m.sunAtlas.Allocate(res, res * s.shadow.cascades);
    RasterOptions so;
    so.depthOnly = true;
    so.cullBackFaces = false;
    int drawnCount = 0;
    for (int k = 0; k < m.drawn.count; ++k) {
      if (need[k].Empty()) continue;
      ++drawnCount;
      const std::string name = "shadow.cascade" + std::to_string(k);
      ScopedPassTimer t(&times, name);
      Camera cam;
      cam.name = name;
      cam.projection = Camera::Projection::Matrix;
      cam.clipFromWorldGiven = m.drawn.views[k].clipFromWorldD;
      const FrameContext cf = FrameContext::Make(cam, res, res);
      so.scissor.x0 = std::max(0, need[k].x0 - reach);
      so.scissor.y0 = std::max(0, need[k].y0 - reach);
      so.scissor.x1 = std::min(res, need[k].x1 + reach + 2);
      so.scissor.y1 = std::min(res, need[k].y1 + reach + 2);
      RasterStats st;
      m.raster.RenderDepth(scene_, cf, so, DepthView{m.sunAtlas.row(k * res), res, res, m.sunAtlas.rowStride()}, &st);
      counter(name + ".instances", double(st.instancesDrawn));
      counter(name + ".triangles_in", double(st.trianglesIn));
      counter(name + ".triangles_set_up", double(st.trianglesSetUp));
      counter(name + ".texels", double(so.scissor.x1 - so.scissor.x0) * double(so.scissor.y1 - so.scissor.y0));
    }
    counter("shadow.cascades_drawn", drawnCount);
  }
  // The GI volume's cells (streamed before the lights: what it holds decides who lights the area
  // lights' direct light).
  const bool gi = s.gi && !s.giDirectory.empty();
  bool volumeHoldsAreaDirect = false;
  if (gi) {
    if (!m.atlas || m.atlasDirectory != s.giDirectory) {
      ScopedPassTimer t(&times, "gi.load");
      if (!std::filesystem::is_directory(s.giDirectory)) throw InputError(s.giDirectory, "is not a folder");
      m.atlas = std::make_unique<GiAtlas>(s.giDirectory);
      m.atlasDirectory = s.giDirectory;
      m.atlasRelit = false;
      // The bake's manifest (lighting/gi_atlas.h): a volume must be whole and of one bake.
      m.hasManifest = ReadGiManifest(s.giDirectory, &m.manifest);
      if (m.hasManifest && !m.manifest.complete)
        throw InputError(s.giDirectory, "holds an incomplete bake (its bake.manifest says so: the bake was interrupted or "
                                        "--cells baked part of it): run 'gloam bake' again, which keeps the finished cells");
      if (m.hasManifest && m.manifest.sceneKey != 0 && m.manifest.sceneKey != SceneGeometryKey(scene_))
        throw InputError(s.giDirectory, "was baked from another scene (its geometry differs from " + scene_.name +
                                            "'s): bake this scene into a folder of its own");
      m.volumeChecked = false;
    }
    if (!m.hasManifest)
      m.Note(out, "the GI folder " + s.giDirectory + " has no bake.manifest (an older bake?): its cells are not checked "
                  "for completeness or for coming from one bake");
    {
      ScopedPassTimer t(&times, "gi.stream");
      const GiAtlas::UpdateResult changed = m.atlas->Update(CameraPosition(frame), float(s.giRadius));
      if (m.hasManifest && (!m.volumeChecked || !changed.loaded.empty() || !changed.dropped.empty())) {
        m.volumeChecked = true;
        const vec3 camera = CameraPosition(frame);
        std::error_code ec;
        for (const ivec3& key : m.manifest.cells)
          if (CellWithin(key, camera, float(s.giRadius)) &&
              !std::filesystem::exists(std::filesystem::path(s.giDirectory) / GiCellFileName(key), ec))
            throw InputError(s.giDirectory, "misses " + GiCellFileName(key) + ", a cell of its bake within " +
                                                std::to_string(int(s.giRadius)) + " m of the camera: run 'gloam bake' again");
        for (ivec3 key : m.atlas->ResidentKeys()) {
          const bool listed = std::find(m.manifest.cells.begin(), m.manifest.cells.end(), key) != m.manifest.cells.end();
          if (!listed || m.atlas->CellAt(key)->bakeKey() != m.manifest.key)
            throw InputError(s.giDirectory, GiCellFileName(key) + (listed ? " was made by another bake (its key differs from "
                                                                            "the manifest's)"
                                                                          : " is not part of its bake (a cell of an earlier one)") +
                                                ": the folder mixes bakes; bake into an empty folder, or run 'gloam bake --force'");
        }
      }
    }
    if (m.atlas->residentCount() == 0)
      throw InputError(s.giDirectory, "holds no GI cell within " + std::to_string(int(s.giRadius)) +
                                          " m of the camera (bake the scene with 'gloam bake')");
    m.giComponents = 0;
    for (ivec3 key : m.atlas->ResidentKeys()) {
      m.giComponents |= m.atlas->CellAt(key)->components();
      if (!(m.atlas->CellAt(key)->flags() & kGiFlagAreaLightsApart)) volumeHoldsAreaDirect = true;
    }
  }
  // Local lights (punctual and area lights): the brightest few get maps.
  std::vector<ShadeLight> lights;
  std::vector<ShadeAreaLight> areaLights;
  if (s.direct) {
    for (const PunctualLight& l : s.lights.punctual) lights.push_back(MakeShadeLight(l));
    // A volume baked with their direct light in it (gloam bake --no-area-lights) lights them.
    if (s.emission && s.lights.emission && !m.areaLights.empty()) {
      if (!volumeHoldsAreaDirect)
        for (const AreaLight& l : m.areaLights) areaLights.push_back(MakeShadeAreaLight(l));
      if (volumeHoldsAreaDirect && s.lights.areaLights)
        m.Note(out, "the GI volume holds the area lights' direct light (baked with --no-area-lights): it lights them");
      if (!volumeHoldsAreaDirect && !s.lights.areaLights)
        m.Note(out, "the GI volume leaves the area lights' direct light to the frame: they are drawn analytically");
    }
  }
  ShadowAtlasView localAtlasView;
  if ((!lights.empty() || !areaLights.empty()) && s.shadows && s.shadow.localShadows > 0) {
    ScopedPassTimer t(&times, "shadow.local");
    const vec3 eye = vec3(glm::inverse(frame.viewFromWorld)[3]);
    // (-luminous intensity / max(1 m, distance)^2, index): punctual lights first, then area
    // lights (intensity L A along their normal), so ties keep that order.
    std::vector<std::pair<double, int>> rank;
    auto score = [&](vec3 intensity, vec3 position) {
      const double d = std::max(1.0, double(glm::length(position - eye)));
      return -(0.2126 * intensity.x + 0.7152 * intensity.y + 0.0722 * intensity.z) / (d * d);
    };
    const int punctualCount = int(s.lights.punctual.size());
    for (int i = 0; i < punctualCount; ++i)
      rank.emplace_back(score(s.lights.punctual[size_t(i)].intensity, s.lights.punctual[size_t(i)].position), i);
    for (size_t i = 0; i < areaLights.size(); ++i)
      rank.emplace_back(score(m.areaLights[i].radiance * m.areaLights[i].area, m.areaLights[i].centroid), punctualCount + int(i));
    std::sort(rank.begin(), rank.end());  // brightest first, index order on ties
    const int res = s.shadow.localResolution;
    std::vector<int> chosen;
    int maps = 0;
    for (size_t r = 0; r < rank.size() && int(r) < s.shadow.localShadows; ++r) {
      const int li = rank[r].second;
      if (li < punctualCount) {
        const PunctualLight& l = s.lights.punctual[size_t(li)];
        const int n = l.type == PunctualType::Spot && double(l.outerConeAngle) <= kMaxSingleMapSpotAngle ? 1 : 6;
        lights[size_t(li)].firstMap = maps;
        lights[size_t(li)].maps = n;
        maps += n;
      } else {
        ShadeAreaLight& a = areaLights[size_t(li - punctualCount)];
        a.firstMap = maps;
        a.filter = MakeShadowFilter(s.shadow, s.shadow.penumbra, 0.0f);
        a.filter.lightDiameter = 2.0f * std::sqrt(a.area / 3.14159265f);
        a.filter.maxPenumbraTexels = s.shadow.areaMaxPenumbraTexels;
        maps += 6;
      }
      chosen.push_back(li);
    }
    if (m.localAtlas.width() != res || m.localAtlas.height() < res * maps) m.localAtlas.Allocate(res, res * maps);
    m.localViews.assign(size_t(maps), ShadowMapView{});
    uint64_t tris = 0;
    int skippedFaces = 0;
    for (int li : chosen) {
      RasterOptions so;
      so.depthOnly = true;
      so.cullBackFaces = false;
      PunctualLight l;
      int firstMap = 0;
      double zNear = 0.02;
      int extraTexels = 0;
      if (li < punctualCount) {
        l = s.lights.punctual[size_t(li)];
        firstMap = lights[size_t(li)].firstMap;
        if (l.range > 0) zNear = std::min(0.02, 0.01 * double(l.range));
      } else {
        // A point just in front of the light, which its own instance does not occlude.
        const AreaLight& a = m.areaLights[size_t(li - punctualCount)];
        const ShadeAreaLight& sa = areaLights[size_t(li - punctualCount)];
        l.position = a.centroid + a.normal * sa.shadowOffset;
        firstMap = sa.firstMap;
        so.skipInstance = a.instance;
        if (sa.filter.penumbra) extraTexels = int(std::ceil(0.5f * sa.filter.maxPenumbraTexels)) + 1;
      }
      ShadowMapView views[6];
      FrameContext frames[6];
      const int n = LocalShadowViews(l, res, zNear, views, frames, extraTexels);
      for (int k = 0; k < n; ++k) {
        const int map = firstMap + k;
        m.localViews[size_t(map)] = views[k];
        if (li >= punctualCount && BehindOneSidedLight(m.areaLights[size_t(li - punctualCount)], views[k], l.position)) {
          // No receiver this face sees can see the light's front: nothing drawn (all lit).
          for (int y = 0; y < res; ++y) std::fill_n(m.localAtlas.row(map * res + y), res, 0.0f);
          ++skippedFaces;
          continue;
        }
        RasterStats st;
        m.raster.RenderDepth(scene_, frames[k], so, DepthView{m.localAtlas.row(map * res), res, res, m.localAtlas.rowStride()}, &st);
        tris += st.trianglesSetUp;
      }
    }
    localAtlasView = {m.localAtlas.data(), m.localAtlas.rowStride(), res, maps};
    counter("shadow.local_lights", double(chosen.size()));
    counter("shadow.local_maps", maps);
    counter("shadow.local_maps_behind_lights", skippedFaces);
    counter("shadow.local_triangles_set_up", double(tris));
  }
  counter("shade.area_lights", double(areaLights.size()));
  if (sunShadows) {
    ScopedPassTimer t(&times, "shadow.lookup");
    const ShadowAtlasView av{m.sunAtlas.data(), m.sunAtlas.rowStride(), m.drawn.resolution, m.drawn.count};
    SunShadowPassStats st;
    RenderSunVisibility(gb, frame, m.drawn, av, sunFilter, sun->directionToSun, &m.sunVisibility, &st, s.reference);
    counter("shadow.lookups", double(st.lookups));
    counter("shadow.wide_penumbra", double(st.wide));
    out->planes.push_back({"sun_visibility", &m.sunVisibility});
  }

  // AO, and with it the screen-space diffuse's occluders (when LSAO's settings allow them:
  // LsaoSettings::Validate has the rule).
  LsaoSettings withDiffuse = s.lsao;
  withDiffuse.diffuse = true;
  const bool ssOn = s.ao && s.ssDiffuse && s.horizonSlices == 0 && withDiffuse.Validate().empty();
  if (s.ao && s.ssDiffuse && !ssOn)
    m.Note(out, (s.horizonSlices > 0 ? std::string("the screen-space diffuse needs LSAO, not the horizon baseline")
                                     : withDiffuse.Validate()) + ": it is off");
  if (s.ao) {
    if (s.horizonSlices > 0) {
      ScopedPassTimer t(&times, "ao.horizon");
      RenderHorizonAo(gb, frame, s.lsao, s.horizonSlices, s.horizonSteps, &m.ao, s.reference);
    } else {
      LsaoStats st;
      LsaoSettings ls = s.lsao;
      ls.diffuse = ssOn;
      {
        TraceSpan span("pass", "lsao");
        m.lsao.Run(gb, frame, ls, &m.ao, &st, s.reference);
      }
      times.Add("lsao.setup", st.setupMs);
      times.Add("lsao.sweep", st.sweepMs);
      times.Add("lsao.gather", st.gatherMs);
      times.Add("lsao.filter", st.filterMs);
      counter("lsao.lines", double(st.lines));
      counter("lsao.line_samples", double(st.lineSamples));
    }
    out->planes.push_back({"ao", &m.ao});
  }

  if (gi) {
    GiLighting lighting;
    if (s.lights.sun) {
      // The bake's unit: sun radiance x the disc's solid angle (lighting/bake/bake.h).
      const double cosMax = std::cos(0.5 * double(s.lights.sun->angularDiameterRadians));
      lighting.sunIlluminance = s.lights.sun->radiance * float(2.0 * 3.14159265358979323846 * (1.0 - cosMax));
    }
    if (s.lights.sky) ProjectSkyToSh(s.lights.sky->zenith, s.lights.sky->horizon, s.lights.sky->ground, lighting.skySh);
    lighting.time = s.giTime;
    if (s.lights.sky && !(m.giComponents & kGiSkyTransport))
      m.Note(out, "the GI volume has no sky transport (bake with --sky): the sky adds no GI");
    if (!s.lights.sky && (m.giComponents & kGiSkyTransport))
      m.Note(out, "the GI volume holds sky transport but the frame has no sky: give --sky, or its GI is dark");
    if (s.lights.sun && !(m.giComponents & kGiSunTransport))
      m.Note(out, "the GI volume has no sun transport (bake with a sun): the sun adds no GI");
    if (!s.lights.sun && (m.giComponents & kGiSunTransport))
      m.Note(out, "the GI volume holds sun transport but the frame has no sun: its GI is dark");
    auto relight = [&](const GiLighting& l) {
      if (!m.atlasRelit || !m.atlas->relit() || std::memcmp(&l, &m.litWith, sizeof l) != 0 || m.relitReference != s.reference) {
        ScopedPassTimer t(&times, "gi.relight");
        m.atlas->Relight(l, s.reference);
        m.litWith = l;
        m.atlasRelit = true;
        m.relitReference = s.reference;
      }
    };
    relight(lighting);
    GiPassStats st;
    {
      ScopedPassTimer t(&times, "gi");
      RenderGi(*m.atlas, gb, frame, m.gi, &st, s.reference, s.specular ? m.giSpecular : nullptr);
    }
    counter("gi.resident_cells", double(m.atlas->residentCount()));
    counter("gi.bytes", double(m.atlas->bytes()));
    counter("gi.pixels", double(st.covered));
    for (int k = 0; k < 3; ++k) out->planes.push_back({std::string("gi.") + "RGB"[k], &m.gi[k]});
    if (s.specular)
      for (int k = 0; k < 3; ++k) out->planes.push_back({std::string("gi_specular.") + "RGB"[k], &m.giSpecular[k]});
    m.giParts.clear();
    if (s.giComponents) {
      // Each light's part by relighting without the others (exact but for the deringing clamp).
      ScopedPassTimer t(&times, "gi.components");
      GiLighting localOnly = lighting, localSun = lighting;
      localOnly.sunIlluminance = vec3(0.0f);
      for (float& x : localOnly.skySh) x = 0.0f;
      for (float& x : localSun.skySh) x = 0.0f;
      Plane<float> a[3], b[3];
      relight(localOnly);
      RenderGi(*m.atlas, gb, frame, a, nullptr, s.reference);
      relight(localSun);
      RenderGi(*m.atlas, gb, frame, b, nullptr, s.reference);
      relight(lighting);
      auto add = [&](const char* name, auto value) {
        std::unique_ptr<Plane<float>[]> p(new Plane<float>[3]);
        for (int c = 0; c < 3; ++c) {
          p[c].Allocate(w, h);
          for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) p[c].at(x, y) = value(c, x, y);
        }
        m.giParts.emplace_back(name, std::move(p));
      };
      if (m.giComponents & kGiSunTransport) add("sun_indirect", [&](int c, int x, int y) { return b[c].at(x, y) - a[c].at(x, y); });
      if (m.giComponents & kGiSkyTransport) add("sky", [&](int c, int x, int y) { return m.gi[c].at(x, y) - b[c].at(x, y); });
      if (m.giComponents & kGiLocalIrr) add("local_indirect", [&](int c, int x, int y) { return a[c].at(x, y); });
      for (const auto& [name, planes] : m.giParts)
        for (int c = 0; c < 3; ++c) out->planes.push_back({name + "." + "RGB"[c], &planes[c]});
    }
  } else if (s.gi) {
    m.Note(out, "no GI volume: the frame has no indirect light (give --gi DIR, or let gloam render bake one)");
  }

  // Shading and compose.
  const bool components = s.components || (s.view != FrameView::Final && s.view != FrameView::Gi && s.view != FrameView::Ao &&
                                            s.view != FrameView::SunVisibility && s.view != FrameView::Albedo && s.view != FrameView::SsDiffuse &&
                                            s.view != FrameView::Normal);
  {
    ScopedPassTimer t(&times, "shade");
    ShadeInputs in;
    in.gbuffer = &gb;
    in.frame = frame;
    in.sun = sun;
    in.sunVisibility = sunShadows ? &m.sunVisibility : nullptr;
    in.sky = s.lights.sky ? &*s.lights.sky : nullptr;
    in.lights = lights;
    in.areaLights = areaLights;
    in.localAtlas = localAtlasView;
    in.localViews = m.localViews.data();
    in.localFilter = MakeShadowFilter(s.shadow, false, 0.0f);
    in.ao = s.ao ? &m.ao : nullptr;
    if (gi)
      for (int k = 0; k < 3; ++k) {
        in.gi[k] = &m.gi[k];
        if (s.specular) in.giSpecular[k] = &m.giSpecular[k];
      }
    if (s.emission && s.lights.emission) {
      in.emission.resize(scene_.materials.size() * 3);
      for (size_t i = 0; i < scene_.materials.size(); ++i)
        for (int k = 0; k < 3; ++k) in.emission[3 * i + size_t(k)] = scene_.materials[i].emissive[k];
    }
    for (int k = 0; k < 3; ++k) in.out[k] = &m.finalRgb[k];
    in.components = components;
    for (int k = 0; k < 3; ++k) {
      in.direct[k] = &m.comps[0][k];
      in.sunDirect[k] = &m.comps[1][k];
      in.localDirect[k] = &m.comps[2][k];
      in.indirectDiffuse[k] = &m.comps[3][k];
      in.indirectSpecular[k] = &m.comps[4][k];
      in.emitted[k] = &m.comps[5][k];
    }
    if (ssOn)
    {
      in.litDiffuse = &m.litDiffuse;
      for (int k = 0; k < 3; ++k) in.diffuseWeight[k] = &m.diffuseWeight[k];
    }
    ShadeStats st;
    RenderShade(in, &st, s.reference);
    counter("shade.pixels", double(st.shaded));
    counter("shade.light_samples", double(st.lightSamples));
  }
  if (ssOn) {
    // E_ss from this frame's lit buffer, composed as the volume's light is: L += w_d E_ss.
    LsaoStats st;
    {
      TraceSpan span("pass", "lsao.diffuse");
      Plane<float>* ss[3] = {&m.ssDiffuse[0], &m.ssDiffuse[1], &m.ssDiffuse[2]};
      if (s.ssDiffuseSlices > 0) {
        const auto t0 = std::chrono::steady_clock::now();
        RenderScreenSpaceDiffuseReference(gb, frame, s.lsao, s.ssDiffuseSlices, m.litDiffuse, ss);
        st.diffuseMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      } else {
        float maxLit = 0.0f;
        if (s.ssClamp > 0.0f) {
          const double median = MedianLog2(w, h, &gb.coverage, [&](int x, int y) {
            float rgb[3];
            scalar::DecodeRgbe(m.litDiffuse.at(x, y), rgb);
            return std::max(std::max(rgb[0], rgb[1]), rgb[2]);
          });
          if (!std::isnan(median)) maxLit = float(double(s.ssClamp) * std::exp2(median));
          counter("ss_diffuse.clamp", maxLit);
        }
        m.lsao.ResolveDiffuse(m.litDiffuse, ss, &st, s.reference, maxLit);
      }
    }
    times.Add(s.ssDiffuseSlices > 0 ? "ss_diffuse.reference" : "lsao.diffuse", st.diffuseMs);
    ScopedPassTimer t(&times, "compose.ss");
    for (int k = 0; k < 3; ++k) {
      const Plane<float>& e = m.ssDiffuse[k];
      const Plane<float>& wd = m.diffuseWeight[k];
      Plane<float>& fin = m.finalRgb[k];
      Plane<float>* ind = components ? &m.comps[3][k] : nullptr;
      tbb::parallel_for(0, h, [&](int y) {
        for (int x = 0; x < w; ++x) {
          const float add = wd.at(x, y) * e.at(x, y);
          fin.at(x, y) = fin.at(x, y) + add;
          if (ind) ind->at(x, y) = ind->at(x, y) + add;
        }
      });
    }
    for (int k = 0; k < 3; ++k) out->planes.push_back({std::string("ss_diffuse.") + "RGB"[k], &m.ssDiffuse[k]});
  }
  for (int k = 0; k < 3; ++k) out->planes.push_back({std::string("final.") + "RGB"[k], &m.finalRgb[k]});
  if (components) {
    const char* names[6] = {"direct", "sun_direct", "local_direct", "indirect_diffuse", "indirect_specular", "emission"};
    for (int c = 0; c < 6; ++c)
      for (int k = 0; k < 3; ++k) out->planes.push_back({std::string(names[c]) + "." + "RGB"[k], &m.comps[c][k]});
    // The irradiance split of `gloam reference --pass irradiance`: frame_direct (the sun, the
    // punctual and the area lights) and frame_indirect (AO x the volume's irradiance).
    for (int k = 0; k < 3; ++k) {
      Resize(&m.split[0][k], w, h);
      Resize(&m.split[1][k], w, h);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          m.split[0][k].at(x, y) = m.comps[1][k].at(x, y) + m.comps[2][k].at(x, y);
          m.split[1][k].at(x, y) = (gi ? (s.ao ? m.ao.at(x, y) : 1.0f) * m.gi[k].at(x, y) : 0.0f) +
                                   (ssOn ? m.ssDiffuse[k].at(x, y) : 0.0f);
        }
    }
    for (int k = 0; k < 3; ++k) out->planes.push_back({std::string("frame_direct.") + "RGB"[k], &m.split[0][k]});
    for (int k = 0; k < 3; ++k) out->planes.push_back({std::string("frame_indirect.") + "RGB"[k], &m.split[1][k]});
  }

  // Display.
  {
    ScopedPassTimer t(&times, "tonemap");
    const Plane<float>* shown = m.finalRgb;
    DisplayMode mode = DisplayMode::ToneMapped;
    auto linearView = [&](auto value) {
      for (int k = 0; k < 3; ++k) Resize(&m.viewRgb[k], w, h);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int k = 0; k < 3; ++k) m.viewRgb[k].at(x, y) = value(k, x, y);
      shown = m.viewRgb;
      mode = DisplayMode::Linear;
    };
    switch (s.view) {
      case FrameView::Final: break;
      case FrameView::Direct: shown = m.comps[0]; break;
      case FrameView::IndirectDiffuse: shown = m.comps[3]; break;
      case FrameView::SsDiffuse:
        if (ssOn) shown = m.ssDiffuse;
        else linearView([](int, int, int) { return 0.0f; });
        break;
      case FrameView::IndirectSpecular: shown = m.comps[4]; break;
      case FrameView::Emission: shown = m.comps[5]; break;
      case FrameView::Gi:
        if (gi) shown = m.gi;
        else linearView([](int, int, int) { return 0.0f; });
        break;
      case FrameView::Ao:
        linearView([&](int, int x, int y) { return s.ao ? m.ao.at(x, y) : 1.0f; });
        break;
      case FrameView::SunVisibility:
        linearView([&](int, int x, int y) { return sunShadows ? m.sunVisibility.at(x, y) : (sun ? 1.0f : 0.0f); });
        break;
      case FrameView::Albedo: {
        const Plane<float>* a[3] = {&gb.albedoR, &gb.albedoG, &gb.albedoB};
        linearView([&](int k, int x, int y) { return a[k]->at(x, y); });
        break;
      }
      case FrameView::Normal: {
        const Plane<float>* n[3] = {&gb.normalX, &gb.normalY, &gb.normalZ};
        linearView([&](int k, int x, int y) { return gb.coverage.at(x, y) ? n[k]->at(x, y) * 0.5f + 0.5f : 0.0f; });
        break;
      }
    }
    // One exposure for the final image and its terms (so the terms add up on screen); the
    // volume's irradiance gets its own.
    float ev = 0;
    if (s.exposureEv) ev = *s.exposureEv;
    else if (s.view == FrameView::Gi && gi) ev = AutoExposureEv(m.gi, &gb.coverage);
    else ev = AutoExposureEv(m.finalRgb, &gb.coverage);
    out->exposureEv = ev;
    ToneMapToSrgb(shown, mode == DisplayMode::ToneMapped ? ExposureScale(ev) : 1.0f, mode, &out->display, s.reference);
  }
  if (!sun && s.lights.punctual.empty() && !s.lights.sky && !(s.lights.emission && s.emission))
    m.Note(out, "the frame has no light: it is black but for what the GI volume holds");
}

}  // namespace gloam
