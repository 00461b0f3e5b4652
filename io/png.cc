// PNG files through OpenImageIO 2.4, and the 8-bit previews a person looks at. The PNG writer is
// chosen by format name, not by the file's extension, because the data goes to a temporary name.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/color.h"
#include "core/error.h"
#include "core/output_file.h"
#include "io/io.h"

namespace gloam {
namespace {

// [0, 1] -> 0..255, nearest code; NaN and negatives give 0. Written out (no lround) so the
// result does not depend on the rounding mode.
uint8_t UnitToByte(float v) {
  if (!(v > 0.0f)) return 0;
  if (v >= 1.0f) return 255;
  return uint8_t(v * 255.0f + 0.5f);
}

void CheckGBuffer(const std::string& path, const GBuffer& g) {
  if (g.width <= 0 || g.height <= 0) throw InputError(path, "empty G-buffer");
  if (g.coverage.width() != g.width || g.coverage.height() != g.height)
    throw InputError(path, "G-buffer planes are not allocated at its size");
}

}  // namespace

Png8 ReadPng(const std::string& path) {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) throw InputError(path, "cannot read the PNG: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (in->format_name() != std::string("png") || spec.format != OIIO::TypeDesc::UINT8)
    throw InputError(path, "not an 8-bit PNG");
  Png8 png;
  png.width = spec.width;
  png.height = spec.height;
  png.channels = spec.nchannels;
  png.pixels.resize(size_t(png.width) * size_t(png.height) * size_t(png.channels));
  if (!in->read_image(0, 0, 0, png.channels, OIIO::TypeDesc::UINT8, png.pixels.data()))
    throw InputError(path, "cannot read the PNG: " + in->geterror());
  return png;
}

void WritePng(const std::string& path, int width, int height, int channels, const uint8_t* pixels) {
  if (width <= 0 || height <= 0) throw InputError(path, "empty image");
  if (channels < 1 || channels > 4) throw InputError(path, "PNG needs 1 to 4 channels");
  if (!pixels) throw InputError(path, "no pixels");
  WriteAtomically(path, [&](const std::string& temp) {
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create("png");
    if (!out) throw InputError(path, "OpenImageIO has no PNG writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    // Our 4th channel is straight (unassociated) alpha, as PNG stores it; without this OIIO
    // would treat the colours as premultiplied and divide them by alpha.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (!out->open(temp, spec)) throw InputError(path, "cannot create " + temp + ": " + out->geterror());
    const bool wrote = out->write_image(OIIO::TypeDesc::UINT8, pixels);
    const bool closed = out->close();  // always close, so the temp file can be removed
    if (!wrote || !closed) throw InputError(path, "write failed: " + out->geterror());
  });
}

namespace {

// The depth preview over the pixels `covered` accepts.
template <class Covered>
void DepthPng(const std::string& path, const Plane<float>& depth, Covered covered) {
  const int w = depth.width(), h = depth.height();
  // Range over covered pixels only: sky (depth 0) would otherwise pin the far end.
  float lo = INFINITY, hi = -INFINITY;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float d = depth.at(x, y);
      if (!covered(x, y) || !std::isfinite(d)) continue;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  // Reversed Z: greater depth is nearer, so (d - lo) / (hi - lo) is 1 (white) at the nearest
  // surface. A single depth value (hi == lo) shows as white, like the nearest surface.
  const float range = hi - lo;
  std::vector<uint8_t> pixels(size_t(w) * h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!covered(x, y)) continue;
      const float d = depth.at(x, y);
      pixels[size_t(y) * w + x] = range > 0.0f ? UnitToByte((d - lo) / range) : (std::isfinite(d) ? 255 : 0);
    }
  WritePng(path, w, h, 1, pixels.data());
}

}  // namespace

void WriteDepthPng(const std::string& path, const GBuffer& g) {
  CheckGBuffer(path, g);
  DepthPng(path, g.depth, [&](int x, int y) { return g.coverage.at(x, y) != 0; });
}

void WriteDepthPng(const std::string& path, const Plane<float>& depth) {
  DepthPng(path, depth, [&](int x, int y) { return depth.at(x, y) > 0.0f; });
}

void WriteNormalPng(const std::string& path, const GBuffer& g) {
  CheckGBuffer(path, g);
  std::vector<uint8_t> pixels(size_t(g.width) * g.height * 3, 0);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      if (!g.coverage.at(x, y)) continue;
      uint8_t* p = &pixels[(size_t(y) * g.width + x) * 3];
      p[0] = UnitToByte(g.normalX.at(x, y) * 0.5f + 0.5f);
      p[1] = UnitToByte(g.normalY.at(x, y) * 0.5f + 0.5f);
      p[2] = UnitToByte(g.normalZ.at(x, y) * 0.5f + 0.5f);
    }
  WritePng(path, g.width, g.height, 3, pixels.data());
}

void WriteAlbedoPng(const std::string& path, const GBuffer& g) {
  CheckGBuffer(path, g);
  std::vector<uint8_t> pixels(size_t(g.width) * g.height * 3, 0);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      if (!g.coverage.at(x, y)) continue;
      uint8_t* p = &pixels[(size_t(y) * g.width + x) * 3];
      p[0] = LinearToSrgb(g.albedoR.at(x, y));
      p[1] = LinearToSrgb(g.albedoG.at(x, y));
      p[2] = LinearToSrgb(g.albedoB.at(x, y));
    }
  WritePng(path, g.width, g.height, 3, pixels.data());
}

void WriteUnitPlanePng(const std::string& path, const Plane<float>& plane) {
  std::vector<uint8_t> pixels(size_t(plane.width()) * plane.height(), 0);
  for (int y = 0; y < plane.height(); ++y)
    for (int x = 0; x < plane.width(); ++x) pixels[size_t(y) * plane.width() + x] = LinearToSrgb(plane.at(x, y));
  WritePng(path, plane.width(), plane.height(), 1, pixels.data());
}

}  // namespace gloam
