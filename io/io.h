// Image files: the only users of OpenEXR and OpenImageIO.
// Every function throws InputError naming the file on failure; none leaves a partial file behind
// (images are written to a temporary name in the same folder, then renamed).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/gbuffer.h"
#include "core/plane.h"

namespace gloam {

// One named float layer of an EXR: a name like "depth", "normal.X", "albedo.R" and its plane.
struct ExrLayer {
  std::string name;
  const Plane<float>* plane = nullptr;   // exactly one of plane / planeU32 is set
  const Plane<uint32_t>* planeU32 = nullptr;  // written as UINT channels
};

// Writes a multi-channel scanline EXR (ZIP compression) with the given channels, all of the same
// size. Float planes are written as FLOAT (32-bit), id planes as UINT.
void WriteExr(const std::string& path, const std::vector<ExrLayer>& layers);

// Every G-buffer plane as a named layer: depth, normal.X/Y/Z, albedo.R/G/B, roughness, metalness,
// materialId, instanceId, primitiveId, coverage (as float 0/1).
// `extra` layers (e.g. a pass's output, same size) are written after the G-buffer's.
void WriteGBufferExr(const std::string& path, const GBuffer& gbuffer, const std::vector<ExrLayer>& extra = {});

// A float image read back from an EXR: channel names and planes.
struct ExrImage {
  int width = 0, height = 0;
  std::vector<std::string> names;   // in the file's channel order (OpenEXR sorts them by name)
  std::vector<Plane<float>> planes;  // UINT channels are converted to float
  const Plane<float>* Find(const std::string& name) const;
};
ExrImage ReadExr(const std::string& path);
// One UINT channel read exactly (ReadExr's float conversion loses ids above 2^24). Throws
// InputError when the channel is missing or is not UINT.
Plane<uint32_t> ReadExrUint(const std::string& path, const std::string& channel);

// 8-bit PNG writing through OpenImageIO. rgb is interleaved, width * height * channels bytes.
void WritePng(const std::string& path, int width, int height, int channels, const uint8_t* pixels);

// An 8-bit PNG read back (straight alpha: the file's own bytes), interleaved, rows top to bottom.
// Throws InputError naming the file when it cannot be read or is not 8-bit.
struct Png8 {
  int width = 0, height = 0, channels = 0;
  std::vector<uint8_t> pixels;
};
Png8 ReadPng(const std::string& path);

// Previews a person can look at:
// depth: depth of covered pixels normalised to their min..max range (near = bright, a single
// depth value is white), grayscale, sky black;
// normals: world normal * 0.5 + 0.5; albedo: sRGB-encoded base colour.
void WriteDepthPng(const std::string& path, const GBuffer& gbuffer);
// The same of a depth target alone (covered where depth > 0).
void WriteDepthPng(const std::string& path, const Plane<float>& depth);
void WriteNormalPng(const std::string& path, const GBuffer& gbuffer);
void WriteAlbedoPng(const std::string& path, const GBuffer& gbuffer);
// A grey preview of a plane of values in [0, 1] (clamped), encoded as sRGB (e.g. an AO plane).
void WriteUnitPlanePng(const std::string& path, const Plane<float>& plane);

}  // namespace gloam
