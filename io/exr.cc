// EXR files through OpenEXR 3.1. Writing hands OpenEXR the planes' own memory with their row
// stride (no copy); the file goes through a std::ofstream we own so that errors OpenEXR hits while
// finishing the file in its destructor (which it swallows) still show up as a failed stream.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStdIO.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <utility>

#include "core/error.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "io/io.h"

namespace gloam {
namespace {

// Images larger than this per side are refused on reading: a corrupt header must not make us
// allocate terabytes. 64k x 64k is far beyond any frame Gloam renders or compares.
constexpr int64_t kMaxReadSide = 1 << 16;

template <typename T>
Imf::Slice SliceOf(Imf::PixelType type, const Plane<T>& plane, const Imath::Box2i& dataWindow) {
  // Slice::Make computes the base pointer for a data window not at the origin without forming an
  // out-of-range pointer ourselves.
  return Imf::Slice::Make(type, plane.data(), dataWindow, sizeof(T), sizeof(T) * size_t(plane.rowStride()));
}

// The file's structure, checked before OpenEXR reads it: OpenEXR 3.1 trusts an attribute's
// byte size (a 1 KB file claiming a 2 GB string made it allocate and fill 2 GB, seconds per file)
// and sizes its chunk offset table from the data window and tiles before anything else is
// checked. Layout (OpenEXR's "file layout"): magic, version word (low byte 2; flags 0x200 tiled,
// 0x400 long names, 0x800 deep, 0x1000 multi-part), then per part a header of attributes
// (name\0 type\0 int32 size, value), ended by an empty name; a multi-part list ends with an empty
// header. Every attribute must fit in the file, and each part's chunk offset table (8 bytes a
// chunk, at least as many chunks as its data window needs) must fit in what follows the headers.
void CheckExrStructure(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open: " + ErrnoText(errno));
  in.seekg(0, std::ios::end);
  const int64_t fileSize = int64_t(in.tellg());
  in.seekg(0);
  auto fail = [&](const std::string& what) { throw InputError(path, "not a readable EXR: " + what); };
  auto readBytes = [&](void* out, size_t n) {
    if (!in.read(static_cast<char*>(out), std::streamsize(n))) fail("truncated header");
  };
  uint32_t magic = 0, version = 0;
  readBytes(&magic, 4);
  if (magic != 20000630u) fail("bad magic number");
  readBytes(&version, 4);
  if ((version & 0xFF) != 2) fail("file format version " + std::to_string(version & 0xFF) + ", not 2");
  const bool tiledFile = version & 0x200, longNames = version & 0x400, multiPart = version & 0x1000;
  if (version & 0x800) fail("deep data is not supported");
  const size_t maxName = longNames ? 255 : 31;
  auto readName = [&](std::string* name) {
    name->clear();
    for (char c; ;) {
      readBytes(&c, 1);
      if (c == '\0') return;
      if (name->size() == maxName) fail("an attribute name or type longer than " + std::to_string(maxName) + " bytes");
      name->push_back(c);
    }
  };
  struct Part {
    bool hasWindow = false, tiled = false;
    int64_t width = 0, height = 0, tileX = 0, tileY = 0, chunkCount = -1;
    int compression = 0;
  };
  std::vector<Part> parts;
  for (;;) {
    Part part;
    part.tiled = tiledFile;
    int attributes = 0;
    std::string name, type;
    for (;; ++attributes) {
      readName(&name);
      if (name.empty()) break;
      if (attributes == 100000) fail("more than 100000 attributes in a header");
      readName(&type);
      int32_t size = 0;
      readBytes(&size, 4);
      const int64_t at = int64_t(in.tellg());
      if (size < 0 || size > fileSize - at)
        fail("attribute \"" + name + "\" claims " + std::to_string(size) + " bytes, the file has " +
             std::to_string(fileSize - at) + " left");
      // OpenEXR reads a value of a known type by the type's own size, whatever the attribute
      // says, and a channel list up to its empty name: a size that disagrees makes it read the
      // next attributes from inside this one (a 257-byte lineOrder led to a 1.7 GB "string": a
      // fuzz finding). Both must agree with the declared size.
      static const std::pair<const char*, int> kFixed[] = {
          {"box2i", 16}, {"box2f", 16}, {"int", 4},      {"float", 4},   {"double", 8},     {"v2i", 8},
          {"v2f", 8},    {"v2d", 16},   {"v3i", 12},     {"v3f", 12},    {"v3d", 24},       {"m33f", 36},
          {"m33d", 72},  {"m44f", 64},  {"m44d", 128},   {"compression", 1}, {"lineOrder", 1}, {"envmap", 1},
          {"deepImageState", 1}, {"tiledesc", 9}, {"chromaticities", 32}, {"keycode", 28}, {"timecode", 8},
          {"rational", 8}};
      for (const auto& [fixedType, fixedSize] : kFixed)
        if (type == fixedType && size != fixedSize)
          fail("attribute \"" + name + "\" of type " + type + " has " + std::to_string(size) + " bytes, not " +
               std::to_string(fixedSize));
      if (type == "chlist") {
        std::string list(size_t(size), '\0');  // size checked against the file above
        readBytes(list.data(), list.size());
        size_t pos = 0;
        while (pos < list.size() && list[pos] != '\0') {
          const size_t end = list.find('\0', pos);
          if (end == std::string::npos || end - pos > 255 || end + 1 + 16 > list.size())
            fail("attribute \"" + name + "\": a channel list entry runs past its " + std::to_string(size) + " bytes");
          pos = end + 1 + 16;  // name, then pixel type, linear flag, reserved, x and y sampling
        }
        if (pos + 1 != list.size())
          fail("attribute \"" + name + "\": a channel list of " + std::to_string(size) + " bytes does not end where it says");
        continue;
      }
      if (name == "dataWindow" && type == "box2i" && size == 16) {
        int32_t box[4];
        readBytes(box, 16);
        part.hasWindow = true;
        part.width = int64_t(box[2]) - box[0] + 1;
        part.height = int64_t(box[3]) - box[1] + 1;
      } else if (name == "tiles" && type == "tiledesc" && size == 9) {
        uint32_t tile[2];
        readBytes(tile, 8);
        part.tileX = tile[0];
        part.tileY = tile[1];
        in.seekg(1, std::ios::cur);
      } else if (name == "compression" && type == "compression" && size == 1) {
        unsigned char c = 0;
        readBytes(&c, 1);
        part.compression = c;
      } else if (name == "chunkCount" && type == "int" && size == 4) {
        int32_t n = 0;
        readBytes(&n, 4);
        part.chunkCount = n;
      } else if (name == "type" && type == "string") {
        std::string t(size_t(size), '\0');  // size checked against the file above
        readBytes(t.data(), t.size());
        if (t == "tiledimage") part.tiled = true;
        if (t == "deepscanline" || t == "deeptile") fail("deep data is not supported");
      } else {
        in.seekg(size, std::ios::cur);
      }
    }
    if (!part.hasWindow) fail("a header without a dataWindow");
    if (part.width <= 0 || part.height <= 0 || part.width > kMaxReadSide || part.height > kMaxReadSide)
      throw InputError(path, "unsupported data window " + std::to_string(part.width) + " x " + std::to_string(part.height));
    parts.push_back(part);
    if (!multiPart) break;
    if (in.peek() == 0) break;  // the empty header ending the list
    if (parts.size() == 1024) fail("more than 1024 parts");
  }
  int64_t chunks = 0;
  for (const Part& p : parts) {
    // Scan lines per chunk of each compression (OpenEXR's table): none, RLE, ZIPS 1; ZIP, PXR24
    // 16; PIZ, B44, B44A, DWAA 32; DWAB 256.
    static const int kLinesPerChunk[10] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
    int64_t need = 0;
    if (p.tiled) {
      // OpenEXR allocates a whole tile per read: an 8 x 8 image with 8388672 x 64 tiles took
      // 2 GB (a fuzz finding). A tile larger than the image's own power-of-two size is pointless.
      const int64_t most = 2 * std::max(p.width, p.height);
      if (p.tileX <= 0 || p.tileY <= 0 || p.tileX > std::max<int64_t>(most, 64) || p.tileY > std::max<int64_t>(most, 64))
        fail("tiles of " + std::to_string(p.tileX) + " x " + std::to_string(p.tileY) + " for an image of " +
             std::to_string(p.width) + " x " + std::to_string(p.height));
      need = ((p.width + p.tileX - 1) / p.tileX) * ((p.height + p.tileY - 1) / p.tileY);  // level 0 alone
    } else {
      const int lines = p.compression >= 0 && p.compression < 10 ? kLinesPerChunk[p.compression] : 1;
      need = (p.height + lines - 1) / lines;
    }
    if (p.chunkCount >= 0) need = std::max<int64_t>(need, p.chunkCount);
    chunks += need;
  }
  const int64_t rest = fileSize - int64_t(in.tellg());
  if (chunks > rest / 8)
    fail(std::to_string(chunks) + " chunks need an offset table of " + std::to_string(chunks * 8) + " bytes, the file has " +
         std::to_string(rest) + " after its headers");
}

// Opens `path` for reading and checks what every reader needs: it exists, it is an image we can
// hold, every channel is full resolution.
struct OpenedExr {
  std::unique_ptr<Imf::InputFile> file;
  Imath::Box2i dw;
  int width = 0, height = 0;
};

OpenedExr OpenExr(const std::string& path) {
  CheckRegularFile(path);  // core/input_file.h: exists, regular (a FIFO would block)
  CheckExrStructure(path);
  OpenedExr r;
  r.file = std::make_unique<Imf::InputFile>(path.c_str());
  r.dw = r.file->header().dataWindow();
  const int64_t w = int64_t(r.dw.max.x) - r.dw.min.x + 1, h = int64_t(r.dw.max.y) - r.dw.min.y + 1;
  if (w <= 0 || h <= 0 || w > kMaxReadSide || h > kMaxReadSide)
    throw InputError(path, "unsupported data window " + std::to_string(w) + " x " + std::to_string(h));
  r.width = int(w);
  r.height = int(h);
  for (auto it = r.file->header().channels().begin(); it != r.file->header().channels().end(); ++it) {
    if (it.channel().xSampling != 1 || it.channel().ySampling != 1)
      throw InputError(path, std::string("channel ") + it.name() + " is subsampled (not supported)");
  }
  return r;
}

// Reads the pixels of the slices inserted in `fb`, refusing files whose pixel data is incomplete
// (OpenEXR would otherwise leave the missing lines at the fill value).
void ReadPixels(const std::string& path, OpenedExr& exr, const Imf::FrameBuffer& fb) {
  if (!exr.file->isComplete()) throw InputError(path, "incomplete pixel data (truncated file?)");
  exr.file->setFrameBuffer(fb);
  exr.file->readPixels(exr.dw.min.y, exr.dw.max.y);
}

// Wraps OpenEXR (Iex::BaseExc derives from std::exception) and allocation failures into
// InputError naming the file.
template <class Fn>
auto WithInputErrors(const std::string& path, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, e.what());
  }
}

}  // namespace

void WriteExr(const std::string& path, const std::vector<ExrLayer>& layers) {
  if (layers.empty()) throw InputError(path, "no channels to write");
  int width = -1, height = -1;
  std::set<std::string> names;
  for (const ExrLayer& l : layers) {
    if (l.name.empty()) throw InputError(path, "empty channel name");
    if (!names.insert(l.name).second) throw InputError(path, "duplicate channel " + l.name);
    if ((l.plane == nullptr) == (l.planeU32 == nullptr))
      throw InputError(path, "channel " + l.name + " must have exactly one plane");
    const int w = l.plane ? l.plane->width() : l.planeU32->width();
    const int h = l.plane ? l.plane->height() : l.planeU32->height();
    if (width < 0) {
      width = w;
      height = h;
    } else if (w != width || h != height) {
      throw InputError(path, "channel " + l.name + " is " + std::to_string(w) + " x " + std::to_string(h) +
                                 ", others are " + std::to_string(width) + " x " + std::to_string(height));
    }
  }
  if (width <= 0 || height <= 0) throw InputError(path, "empty image (EXR needs at least 1 x 1)");

  Imf::Header header(width, height);
  header.compression() = Imf::ZIP_COMPRESSION;
  Imf::FrameBuffer fb;
  const Imath::Box2i& dw = header.dataWindow();
  for (const ExrLayer& l : layers) {
    if (l.plane) {
      header.channels().insert(l.name, Imf::Channel(Imf::FLOAT));
      fb.insert(l.name, SliceOf(Imf::FLOAT, *l.plane, dw));
    } else {
      header.channels().insert(l.name, Imf::Channel(Imf::UINT));
      fb.insert(l.name, SliceOf(Imf::UINT, *l.planeU32, dw));
    }
  }

  WriteAtomically(path, [&](const std::string& temp) {
    std::ofstream os(temp, std::ios::binary | std::ios::trunc);
    if (!os) throw InputError(path, "cannot create " + temp + ": " + ErrnoText(errno));
    {
      Imf::StdOFStream stream(os, temp.c_str());
      Imf::OutputFile file(stream, header);
      file.setFrameBuffer(fb);
      file.writePixels(height);
    }  // the destructor writes the line offset table
    os.close();
    if (os.fail()) throw InputError(path, "write failed (disk full?)");
  });
}

void WriteGBufferExr(const std::string& path, const GBuffer& g, const std::vector<ExrLayer>& extra) {
  // coverage is uint8 in the G-buffer; EXR has no 8-bit type, so it is widened to float 0/1.
  Plane<float> coverage(g.width, g.height);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) coverage.at(x, y) = g.coverage.at(x, y) ? 1.0f : 0.0f;
  std::vector<ExrLayer> layers = {
      {"depth", &g.depth},          {"normal.X", &g.normalX},     {"normal.Y", &g.normalY},
      {"normal.Z", &g.normalZ},     {"albedo.R", &g.albedoR},     {"albedo.G", &g.albedoG},
      {"albedo.B", &g.albedoB},     {"roughness", &g.roughness},  {"metalness", &g.metalness},
      {"materialId", nullptr, &g.materialId}, {"instanceId", nullptr, &g.instanceId},
      {"primitiveId", nullptr, &g.primitiveId}, {"coverage", &coverage},
  };
  for (const ExrLayer& l : extra) {
    const int w = l.plane ? l.plane->width() : l.planeU32 ? l.planeU32->width() : -1;
    const int h = l.plane ? l.plane->height() : l.planeU32 ? l.planeU32->height() : -1;
    if (w != g.width || h != g.height) throw InputError(path, "layer '" + l.name + "' does not match the G-buffer's size");
    layers.push_back(l);
  }
  WriteExr(path, layers);
}

const Plane<float>* ExrImage::Find(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return &planes[i];
  return nullptr;
}

ExrImage ReadExr(const std::string& path) {
  return WithInputErrors(path, [&] {
    OpenedExr exr = OpenExr(path);
    ExrImage image;
    image.width = exr.width;
    image.height = exr.height;
    const Imf::ChannelList& channels = exr.file->header().channels();
    for (auto it = channels.begin(); it != channels.end(); ++it) image.names.emplace_back(it.name());
    if (image.names.empty()) throw InputError(path, "no channels");
    CheckAllocation(double(exr.width) * double(exr.height) * 4.0 * double(image.names.size()), path,
                    std::to_string(image.names.size()) + " channels of " + std::to_string(exr.width) + " x " +
                        std::to_string(exr.height));
    for (size_t i = 0; i < image.names.size(); ++i) image.planes.emplace_back(exr.width, exr.height);
    // Slices are inserted after all planes exist: the vector must not reallocate under them.
    // OpenEXR converts HALF and UINT channels to the FLOAT slices.
    Imf::FrameBuffer fb;
    for (size_t i = 0; i < image.names.size(); ++i)
      fb.insert(image.names[i], SliceOf(Imf::FLOAT, image.planes[i], exr.dw));
    ReadPixels(path, exr, fb);
    return image;
  });
}

Plane<uint32_t> ReadExrUint(const std::string& path, const std::string& channel) {
  return WithInputErrors(path, [&] {
    OpenedExr exr = OpenExr(path);
    const Imf::Channel* c = exr.file->header().channels().findChannel(channel);
    if (!c) throw InputError(path, "no channel " + channel);
    if (c->type != Imf::UINT) throw InputError(path, "channel " + channel + " is not UINT");
    CheckAllocation(double(exr.width) * double(exr.height) * 4.0, path,
                    "channel " + channel + " of " + std::to_string(exr.width) + " x " + std::to_string(exr.height));
    Plane<uint32_t> plane(exr.width, exr.height);
    Imf::FrameBuffer fb;
    fb.insert(channel, SliceOf(Imf::UINT, plane, exr.dw));
    ReadPixels(path, exr, fb);
    return plane;
  });
}

}  // namespace gloam
