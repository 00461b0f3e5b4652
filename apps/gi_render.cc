#include "apps/gi_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "apps/options.h"
#include "core/color.h"
#include "io/io.h"
#include "lighting/gi_pass.h"
#include "lighting/gi_relight.h"

namespace gloam::cli {

const char* kGiOptionsHelp =
    "  --gi DIR             irradiance from the GI volume baked into DIR ('gloam bake'): the 'gi'\n"
    "                       EXR layer and FILE-gi.png; lit by the scene's sun and sky, or by\n"
    "  --sun-radiance R,G,B, --sun-diameter DEG, --sky R,G,B | 9 numbers, --no-sun, --no-sky\n"
    "                       (as for 'gloam reference'; the volume is relit, not re-baked)\n"
    "  --gi-radius R        metres around the camera whose cells are loaded (default 384, at\n"
    "                       most 16384)\n"
    "  --gi-time T          the time along the sun keyframes baked with --sun-keyframes\n"
    "                       (interpolated; clamped to the first and last)\n"
    "  --gi-components      also the layers sun_indirect, sky and local_indirect, named as the\n"
    "                       path-traced reference's ('gloam reference --pass irradiance')\n";

bool GiRenderOptions::Parse(ArgCursor& cursor) {
  const std::string& a = cursor.Arg();
  if (a == "--gi") {
    directory = cursor.Value();
  } else if (a == "--gi-radius") {
    radius = ParseNumbers(a, cursor.Value(), {1})[0];
    if (!(radius > 0 && radius <= 16384)) throw InputError(a, "expected a radius in (0, 16384] m");
  } else if (a == "--gi-components") {
    components = true;
  } else if (a == "--gi-time") {
    const double t = ParseNumbers(a, cursor.Value(), {1})[0];
    if (!std::isfinite(t)) throw InputError(a, "expected a finite time");
    time = float(t);
  } else if (a == "--sun-direction" || a == "--no-emission" || a == "--reflector") {
    throw InputError(a, a == "--sun-direction"   ? "the GI volume holds the sun's transport for the baked direction; re-bake for another"
                        : a == "--no-emission" ? "local light is baked into the GI volume; re-bake with --no-emission"
                                               : "reflector lights are baked into the GI volume; give them to 'gloam bake'");
  } else {
    return lights.Parse(cursor);
  }
  return true;
}

GiRenderer::GiRenderer(const GiRenderOptions& options, const Scene& scene, const FrameContext& frame)
    : options_(options), atlas_(options.directory) {
  if (!std::filesystem::is_directory(options.directory)) throw InputError(options.directory, "is not a folder");
  const dmat4 worldFromView = glm::inverse(frame.viewFromWorld);
  const vec3 camera(worldFromView[3]);
  atlas_.Update(camera, float(options.radius));
  if (atlas_.residentCount() == 0)
    throw InputError(options.directory, "holds no GI cell within " + std::to_string(int(options.radius)) +
                                            " m of the camera (bake the scene with 'gloam bake')");
  for (ivec3 key : atlas_.ResidentKeys()) components_ |= atlas_.CellAt(key)->components();
  const LightSetup lights = options.lights.Resolve(scene);
  if (lights.sun) {
    const double cosMax = std::cos(0.5 * double(lights.sun->angularDiameterRadians));
    lighting_.sunIlluminance = lights.sun->radiance * float(2.0 * 3.14159265358979323846 * (1.0 - cosMax));
  }
  if (lights.sky) ProjectSkyToSh(lights.sky->zenith, lights.sky->horizon, lights.sky->ground, lighting_.skySh);
  lighting_.time = options.time;
  // A light and the volume's components should agree; say so when they do not (the result is
  // still what the options ask for).
  if (lights.sky && !(components_ & kGiSkyTransport))
    notes_.push_back("the GI volume has no sky transport (bake with --sky): the sky adds no GI");
  if (!lights.sky && !options.lights.noSky && (components_ & kGiSkyTransport))
    notes_.push_back("the GI volume holds sky transport but the scene has no sky: give --sky, or its GI is dark");
  if (lights.sun && !(components_ & kGiSunTransport))
    notes_.push_back("the GI volume has no sun transport (bake with a sun): the sun adds no GI");
  if (!lights.sun && !options.lights.noSun && (components_ & kGiSunTransport))
    notes_.push_back("the GI volume holds sun transport but the scene has no sun: give --sun-radiance and --sun-direction");
}

void GiRenderer::Render(const GBuffer& gbuffer, const FrameContext& frame, GiRenderResult* out) {
  using Clock = std::chrono::steady_clock;
  out->lighting = lighting_;
  out->resident = atlas_.residentCount();
  out->components = components_;
  // Relights only when the lighting differs from the atlas's last (a still frame reuses it).
  auto pass = [&](const GiLighting& l, Plane<float> planes[3]) {
    const auto t0 = Clock::now();
    if (!atlas_.relit() || std::memcmp(&l, &litWith_, sizeof l) != 0) {
      atlas_.Relight(l);
      litWith_ = l;
    }
    const auto t1 = Clock::now();
    RenderGi(atlas_, gbuffer, frame, planes);
    const auto t2 = Clock::now();
    return std::pair(std::chrono::duration<double, std::milli>(t1 - t0).count(),
                     std::chrono::duration<double, std::milli>(t2 - t1).count());
  };
  const auto [relightMs, passMs] = pass(lighting_, out->total);
  out->relightMs = relightMs;
  out->passMs = passMs;
  out->bytes = atlas_.bytes();
  out->parts.clear();
  if (!options_.components) return;
  // Each light's part by relighting without the others: local alone (sun and sky off), then
  // local + sun; differences give the sun's and the sky's parts (exact but for the deringing
  // clamp at 0, which only acts where the SH turn negative).
  GiLighting localOnly = lighting_, localSun = lighting_;
  localOnly.sunIlluminance = vec3(0.0f);
  for (float& s : localOnly.skySh) s = 0.0f;
  for (float& s : localSun.skySh) s = 0.0f;
  Plane<float> a[3], b[3];
  pass(localOnly, a);
  pass(localSun, b);
  auto add = [&](const char* name, auto value) {
    std::unique_ptr<Plane<float>[]> p(new Plane<float>[3]);
    for (int c = 0; c < 3; ++c) {
      p[c].Allocate(gbuffer.width, gbuffer.height);
      for (int y = 0; y < gbuffer.height; ++y)
        for (int x = 0; x < gbuffer.width; ++x) p[c].at(x, y) = value(c, x, y);
    }
    out->parts.emplace_back(name, std::move(p));
  };
  if (components_ & kGiSunTransport) add("sun_indirect", [&](int c, int x, int y) { return b[c].at(x, y) - a[c].at(x, y); });
  if (components_ & kGiSkyTransport)
    add("sky", [&](int c, int x, int y) { return out->total[c].at(x, y) - b[c].at(x, y); });
  if (components_ & kGiLocalIrr) add("local_indirect", [&](int c, int x, int y) { return a[c].at(x, y); });
}

void WriteExposedPng(const std::string& path, const Plane<float> rgb[3], const GBuffer& gbuffer) {
  const int w = gbuffer.width, h = gbuffer.height;
  std::vector<float> peaks;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (gbuffer.coverage.at(x, y)) peaks.push_back(std::max({rgb[0].at(x, y), rgb[1].at(x, y), rgb[2].at(x, y)}));
  float scale = 1.0f;
  if (!peaks.empty()) {
    const size_t k = std::min(peaks.size() - 1, size_t(0.99 * double(peaks.size())));
    std::nth_element(peaks.begin(), peaks.begin() + std::ptrdiff_t(k), peaks.end());
    if (peaks[k] > 0) scale = 1.0f / peaks[k];
  }
  std::vector<uint8_t> pixels(size_t(w) * size_t(h) * 3, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (gbuffer.coverage.at(x, y))
        for (int c = 0; c < 3; ++c)
          pixels[(size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c)] = LinearToSrgb(rgb[c].at(x, y) * scale);
  WritePng(path, w, h, 3, pixels.data());
}

}  // namespace gloam::cli
