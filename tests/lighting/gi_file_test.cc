// The cell file: field offsets, layout, checksum, round trip, and the validator rejecting broken
// files with a message naming the file and the problem.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>

#include "core/error.h"
#include "lighting/gi_atlas.h"
#include "lighting/gi_irradiance.h"
#include "lighting/gi_lookup.h"
#include "tests/lighting/gi_test_util.h"

namespace gloam {
namespace {

TEST(GiFile, HeaderFieldOffsets) {
  EXPECT_EQ(sizeof(GiCellHeader), 256u);
  EXPECT_EQ(offsetof(GiCellHeader, magic), 0u);
  EXPECT_EQ(offsetof(GiCellHeader, version), 8u);
  EXPECT_EQ(offsetof(GiCellHeader, headerBytes), 12u);
  EXPECT_EQ(offsetof(GiCellHeader, totalBytes), 16u);
  EXPECT_EQ(offsetof(GiCellHeader, checksum), 24u);
  EXPECT_EQ(offsetof(GiCellHeader, cellKey), 32u);
  EXPECT_EQ(offsetof(GiCellHeader, cellSize), 44u);
  EXPECT_EQ(offsetof(GiCellHeader, origin), 48u);
  EXPECT_EQ(offsetof(GiCellHeader, levelSize), 60u);
  EXPECT_EQ(offsetof(GiCellHeader, topOrigin), 72u);
  EXPECT_EQ(offsetof(GiCellHeader, topDims), 84u);
  EXPECT_EQ(offsetof(GiCellHeader, numNodes), 96u);
  EXPECT_EQ(offsetof(GiCellHeader, numLeaves), 100u);
  EXPECT_EQ(offsetof(GiCellHeader, componentMask), 104u);
  EXPECT_EQ(offsetof(GiCellHeader, sunKeyframes), 108u);
  EXPECT_EQ(offsetof(GiCellHeader, planeStride), 112u);
  EXPECT_EQ(offsetof(GiCellHeader, flags), 116u);
  EXPECT_EQ(offsetof(GiCellHeader, delta1), 120u);
  EXPECT_EQ(offsetof(GiCellHeader, delta2), 124u);
  EXPECT_EQ(offsetof(GiCellHeader, budget), 128u);
  EXPECT_EQ(offsetof(GiCellHeader, droppedSubdivisions), 132u);
  EXPECT_EQ(offsetof(GiCellHeader, sunTimes), 136u);
  EXPECT_EQ(offsetof(GiCellHeader, nodesOffset), 168u);
  EXPECT_EQ(offsetof(GiCellHeader, componentOffset), 176u);
  EXPECT_EQ(offsetof(GiCellHeader, bakeKey), 216u);
  EXPECT_EQ(offsetof(GiCellHeader, reserved), 224u);
}

TEST(GiFile, HashDetectsEverySingleBitFlipAndIsPinned) {
  std::vector<uint8_t> d(1003);
  for (size_t i = 0; i < d.size(); ++i) d[i] = uint8_t(test::Hash32(uint32_t(i)));
  const uint64_t h = GloamHash64(d.data(), d.size());
  for (size_t i = 0; i < d.size(); ++i)
    for (int b = 0; b < 8; ++b) {
      d[i] ^= uint8_t(1 << b);
      ASSERT_NE(GloamHash64(d.data(), d.size()), h) << i << " " << b;
      d[i] ^= uint8_t(1 << b);
    }
  // Length matters even when the tail bytes are zero (they are padded into the last word).
  std::vector<uint8_t> z(16, 0);
  EXPECT_NE(GloamHash64(z.data(), 15), GloamHash64(z.data(), 16));
  // The function is part of the format: pin one value.
  const uint8_t abc[3] = {'a', 'b', 'c'};
  EXPECT_EQ(GloamHash64(abc, 3), 0x1aad38d169e10495ull);
}

test::TestCell FloorCell() { return test::MakeCell(test::FloorScene(), ivec3(0), test::HashValue); }

TEST(GiFile, LayoutIsAlignedAndAbsentComponentsHaveNoBytes) {
  const test::TestCell c = FloorCell();
  const GiCellHeader& h = c.view.header();
  const uint64_t numData = c.tree.numData(), stride = (numData + 63) / 64 * 64;
  EXPECT_EQ(h.planeStride, stride);
  EXPECT_EQ(h.nodesOffset, 256u);
  EXPECT_EQ(h.componentOffset[0], (256 + 12 * uint64_t(h.numNodes) + 63) / 64 * 64);
  EXPECT_EQ(h.componentOffset[1], h.componentOffset[0] + 12 * stride * 2);
  EXPECT_EQ(h.componentOffset[2], h.componentOffset[1] + 24 * stride * 2);
  EXPECT_EQ(h.componentOffset[3], h.componentOffset[2] + 48 * stride * 2);
  EXPECT_EQ(h.totalBytes, h.componentOffset[3] + 8 * stride);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(c.buffer.data()) % 64, 0u);
  for (int p = 0; p < 12; ++p) EXPECT_EQ(reinterpret_cast<uintptr_t>(c.view.ShPlane(0, p)) % 64, 0u);
  // Only LocalIrr: the file ends after its 12 planes.
  const CellBuffer only = LinearizeCell(c.tree, test::MakePayload(c.tree, kGiLocalIrr, 0, test::HashValue));
  const CellView v(only);
  EXPECT_EQ(only.size(), h.componentOffset[0] + 12 * stride * 2);
  EXPECT_EQ(v.ShPlane(1, 0), nullptr);
  EXPECT_EQ(v.ShPlane(2, 0), nullptr);
  EXPECT_EQ(v.ProbePlane(0), nullptr);
  EXPECT_EQ(v.header().componentOffset[1], 0u);
  EXPECT_EQ(ValidateCell(only.data(), only.size()), "");
  // Payload values land in their planes at their data index.
  const std::vector<DataPoint> pts = ListDataPoints(c.tree);
  for (uint32_t i = 0; i < numData; i += 97)
    EXPECT_EQ(c.view.ShPlane(2, 47)[i], FloatToHalf(test::HashValue(12 + 24 + 47, pts[i].level, pts[i].v)));
  EXPECT_EQ(c.view.ProbePlane(5)[3], uint8_t((5 * numData + 3) * 7));
}

TEST(GiFile, RoundTripKeepsBytesAndLookups) {
  const test::TestCell c = FloorCell();
  ASSERT_EQ(ValidateCell(c.buffer.data(), c.buffer.size()), "");
  const std::string path = (test::ScratchDir("gi_file") / "cell_0_0_0.gi").string();
  WriteCellFile(path, c.buffer);
  const CellBuffer back = ReadCellFile(path);
  ASSERT_EQ(back.size(), c.buffer.size());
  EXPECT_EQ(std::memcmp(back.data(), c.buffer.data(), back.size()), 0);
  const CellView v(back);
  const SingleCellResolver r0(c.view), r1(v);
  for (uint32_t k = 0; k < 2000; ++k) {
    const vec3 p(18 + 28 * (test::Hash32(3 * k) % 10000) / 1e4f, 7 + 7 * (test::Hash32(3 * k + 1) % 10000) / 1e4f,
                 18 + 28 * (test::Hash32(3 * k + 2) % 10000) / 1e4f);
    const GiLookup a = Lookup(c.view, p), b = Lookup(v, p);
    EXPECT_EQ(a.level, b.level);
    EXPECT_EQ(a.index, b.index);
    const vec3 n(0, 1, 0);
    const GiSample sa = Sample(r0, p, &n), sb = Sample(r1, p, &n);
    EXPECT_EQ(std::memcmp(&sa, &sb, sizeof sa), 0);
  }
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

// Writes `bytes` (edited by `edit`, the checksum recomputed when `reChecksum`) and expects
// ReadCellFile to throw naming the file and containing `problem`.
void ExpectRejected(const CellBuffer& good, const std::function<void(std::vector<uint8_t>&)>& edit, bool reChecksum,
                    const std::string& problem, const std::string& name) {
  std::vector<uint8_t> bytes(good.data(), good.data() + good.size());
  edit(bytes);
  if (reChecksum && bytes.size() >= 256) {
    const uint64_t sum = GloamHash64(bytes.data() + 32, bytes.size() - 32);
    std::memcpy(bytes.data() + 24, &sum, 8);
  }
  const std::string path = (test::ScratchDir("gi_reject") / (name + ".gi")).string();
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  }
  try {
    ReadCellFile(path);
    ADD_FAILURE() << name << ": accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(problem), std::string::npos) << name << ": " << msg;
  }
}

template <class T>
void Poke(std::vector<uint8_t>& b, size_t offset, T value) {
  std::memcpy(b.data() + offset, &value, sizeof value);
}

TEST(GiFile, ValidatorRejectsBrokenFilesWithClearMessages) {
  const test::TestCell c = FloorCell();
  const CellBuffer& g = c.buffer;
  const GiCellHeader& h = c.view.header();
  ExpectRejected(g, [](auto& b) { b.resize(b.size() - 100); }, false, "truncated: the file has", "truncated");
  ExpectRejected(g, [](auto& b) { b.resize(100); }, false, "less than the 256-byte header", "truncated_header");
  ExpectRejected(g, [](auto& b) { b.clear(); }, false, "truncated: 0 bytes", "empty");
  ExpectRejected(g, [](auto& b) { b.push_back(0); }, false, "trailing bytes", "trailing");
  ExpectRejected(g, [](auto& b) { b[b.size() / 2] ^= 0x10; }, false, "checksum mismatch", "flipped_byte");
  ExpectRejected(g, [](auto& b) { b[40] ^= 1; }, false, "checksum mismatch", "flipped_header_byte");
  ExpectRejected(g, [](auto& b) { b[1] = 'X'; }, false, "bad magic", "magic");
  ExpectRejected(g, [](auto& b) { Poke<uint32_t>(b, 8, 1); }, false, "format version 1, this reader reads version 3",
                 "version");
  ExpectRejected(g, [&](auto& b) { Poke<uint64_t>(b, 176, h.totalBytes + 64); }, true,
                 "component LocalIrr offset", "offset_out_of_range");
  ExpectRejected(g, [&](auto& b) { Poke<uint64_t>(b, 176, h.totalBytes + 64); }, true, "is out of range",
                 "offset_out_of_range2");
  ExpectRejected(g, [&](auto& b) { Poke<uint64_t>(b, 184, h.componentOffset[1] + 2); }, true,
                 "component SunTransport offset " + std::to_string(h.componentOffset[1] + 2) + " is not 64-byte aligned",
                 "offset_misaligned");
  ExpectRejected(g, [&](auto& b) { Poke<uint64_t>(b, 184, h.componentOffset[1] + 64); }, true, "arrays overlap or gap",
                 "offset_overlap");
  ExpectRejected(g, [&](auto& b) { Poke<uint64_t>(b, 168, 320); }, true, "nodes offset 320, expected 256", "nodes_offset");
  // The first top node with children pointing one index further: not breadth-first.
  uint32_t tn = 0;
  while (c.tree.nodes[tn].childMask == 0) ++tn;
  const std::string tns = std::to_string(tn);
  const size_t node = 256 + 12 * size_t(tn) + 8;
  const uint32_t off = c.tree.nodes[tn].offsetTerminal;
  ExpectRejected(g, [&](auto& b) { Poke<uint32_t>(b, node, off + 1); }, true, "node " + tns + " child block offset", "child_offset");
  ExpectRejected(g, [&](auto& b) { Poke<uint32_t>(b, node, off | 0x80000000u); }, true, "top-grid node " + tns + " is terminal",
                 "terminal");
  // An L1 node's mask gaining a bit: its leaves run past numLeaves.
  const size_t last = 256 + 12 * (size_t(h.numNodes) - 1);
  ExpectRejected(g, [&](auto& b) { b[last] ^= 0x80; }, true, "beyond the end of its range", "leaf_range");
  // A top node losing a child: the counts no longer add up to numNodes.
  ExpectRejected(g, [&](auto& b) {
    uint64_t m;
    std::memcpy(&m, b.data() + 256 + 12 * size_t(tn), 8);
    Poke<uint64_t>(b, 256 + 12 * size_t(tn), m & (m - 1));
  }, true, "not breadth-first", "lost_child");
  ExpectRejected(g, [&](auto& b) { Poke<uint32_t>(b, 100, h.numLeaves + 1); }, true, "the header's counts say", "num_leaves");
  ExpectRejected(g, [&](auto& b) { Poke<int32_t>(b, 88, 17); }, true, "does not fit the cell", "top_dims");
  ExpectRejected(g, [&](auto& b) { Poke<uint16_t>(b, h.componentOffset[2] + 2 * (h.planeStride * 5 + 7), 0x7E00); },
                 true, "SkyTransport plane 5 data index 7 is not finite", "nan");
  ExpectRejected(g, [&](auto& b) { Poke<float>(b, 140, 1.0f); }, true, "sun keyframe time 1", "sun_times");
  ExpectRejected(g, [&](auto& b) { b[250] = 1; }, true, "reserved header bytes", "reserved");
  // An 8 GiB cell file (sparse, so the test writes nothing) is refused before it is read, not
  // allocated until the machine runs out of memory; a FIFO is refused, not waited on.
  {
    const std::string dir = test::ScratchDir("gi-file-hostile").string();
    const std::string huge = dir + "/cell_0_0_0.gloamgi";
    std::FILE* f = std::fopen(huge.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(ftruncate(fileno(f), off_t(8) << 30), 0);
    std::fclose(f);
    try {
      ReadCellFile(huge);
      ADD_FAILURE() << "an 8 GiB cell file was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("larger than any cell file"), std::string::npos) << e.what();
    }
    const std::string fifo = dir + "/cell_1_0_0.gloamgi";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    try {
      ReadCellFile(fifo);
      ADD_FAILURE() << "a FIFO was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
    }
  }
  try {
    ReadCellFile("/nonexistent-gloam-dir/cell.gi");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-gloam-dir/cell.gi: file not found"), std::string::npos) << e.what();
  }
}

// Clearance: the last component, 6 binary16 planes; negative or non-finite values are rejected.
TEST(GiFile, ClearanceIsTheLastComponentAndMustBeFiniteAndNonNegative) {
  const test::TestCell c = test::MakeCell(test::FloorScene(), ivec3(0), test::HashValue, TreeBuildSettings{},
                                          test::kTestComponents | kGiClearance);
  const GiCellHeader& h = c.view.header();
  const uint64_t stride = h.planeStride;
  EXPECT_EQ(h.componentOffset[kGiClearanceBit], h.componentOffset[3] + 8 * stride);
  EXPECT_EQ(h.totalBytes, h.componentOffset[kGiClearanceBit] + 6 * stride * 2);
  for (int p = 0; p < 6; ++p) EXPECT_EQ(reinterpret_cast<uintptr_t>(c.view.ClearancePlane(p)) % 64, 0u);
  EXPECT_EQ(ValidateCell(c.buffer.data(), c.buffer.size()), "");
  const std::vector<DataPoint> pts = ListDataPoints(c.tree);
  for (uint32_t i = 0; i < c.tree.numData(); i += 101) {
    const float u = std::min(std::max((test::HashValue(1003, pts[i].level, pts[i].v) + 10.0f) / 20.0f, 0.0f), 1.0f);
    EXPECT_EQ(c.view.ClearancePlane(3)[i], FloatToHalf(1.25f * u * kGiLevelSize[pts[i].level]));
  }
  EXPECT_EQ(FloorCell().view.ClearancePlane(0), nullptr);
  const uint64_t at = h.componentOffset[kGiClearanceBit] + 2 * (stride * 4 + 9);
  ExpectRejected(c.buffer, [&](auto& b) { Poke<uint16_t>(b, at, 0xBC00); }, true,
                 "Clearance plane 4 data index 9 is negative", "clearance_negative");
  ExpectRejected(c.buffer, [&](auto& b) { Poke<uint16_t>(b, at, 0x7C00); }, true,
                 "Clearance plane 4 data index 9 is not finite", "clearance_inf");
  // -0 is a clearance of 0: accepted.
  std::vector<uint8_t> minusZero(c.buffer.data(), c.buffer.data() + c.buffer.size());
  Poke<uint16_t>(minusZero, at, 0x8000);
  const uint64_t sum = GloamHash64(minusZero.data() + 32, minusZero.size() - 32);
  std::memcpy(minusZero.data() + 24, &sum, 8);
  EXPECT_EQ(ValidateCell(minusZero.data(), minusZero.size()), "");
}

// Byte edits all over the header and the nodes, with the checksum made to match: the validator
// rejects them or, when it accepts one (a field nothing relies on, or an edit that happens to
// stay canonical), lookups on it stay in bounds.
TEST(GiFile, ValidatorSurvivesEditsWithMatchingChecksums) {
  const test::TestCell c = FloorCell();
  const size_t nodesEnd = 256 + 12 * size_t(c.view.numNodes());
  int accepted = 0, rejected = 0;
  for (uint32_t k = 0; k < 6000; ++k) {
    CellBuffer b(c.buffer.size());
    std::memcpy(b.data(), c.buffer.data(), b.size());
    const size_t at = k < 4480 ? 32 + k / 20 : 256 + test::Hash32(k) % (nodesEnd - 256);
    b.data()[at] = uint8_t(test::Hash32(k * 31 + 7) | (k % 20 == 0 ? 0x80 : 0));
    const uint64_t sum = GloamHash64(b.data() + 32, b.size() - 32);
    std::memcpy(b.data() + 24, &sum, 8);
    if (!ValidateCell(b.data(), b.size()).empty()) {
      ++rejected;
      continue;
    }
    ++accepted;
    const CellView v(b);
    const SingleCellResolver r(v);
    for (uint32_t j = 0; j < 20; ++j) {
      const vec3 p(float(test::Hash32(j) % 128), float(test::Hash32(j + 99) % 128), float(test::Hash32(j + 7) % 128));
      Lookup(v, p);
      Sample(r, p, nullptr);
    }
    // The code that indexes most: the atlas's rebuild (bricks, fills), relighting and the SIMD
    // sampler, at fractional points inside and around the cell; it must agree with the scalar
    // sampler and stay finite.
    if (accepted % 4 == 0) {
      GiAtlas atlas;
      CellBuffer copy(b.size());
      std::memcpy(copy.data(), b.data(), b.size());
      atlas.AddCell(std::move(copy));
      GiLighting l;
      l.sunIlluminance = vec3(1.0f, 2.0f, 3.0f);
      for (int q = 0; q < 12; ++q) l.skySh[q] = 0.1f * float(q + 1);
      atlas.Relight(l);
      constexpr size_t kN = 48;
      float px[kN], py[kN], pz[kN], nx[kN], ny[kN], nz[kN], out[3][kN];
      for (size_t j = 0; j < kN; ++j) {
        const uint32_t h = test::Hash32(uint32_t(k * 977 + j));
        px[j] = -4.0f + 136.0f * float(h & 0xFFFF) / 65536.0f;
        py[j] = -4.0f + 136.0f * float(test::Hash32(h) & 0xFFFF) / 65536.0f;
        pz[j] = -4.0f + 136.0f * float(test::Hash32(h + 1) & 0xFFFF) / 65536.0f;
        const vec3 n = glm::normalize(vec3(float(int(h % 7) - 3), 1.0f, float(int(h % 5) - 2)));
        nx[j] = n.x, ny[j] = n.y, nz[j] = n.z;
      }
      SampleIrradianceBatch(atlas.flat(), kN, px, py, pz, nx, ny, nz, out[0], out[1], out[2]);
      for (size_t j = 0; j < kN; ++j) {
        const vec3 n(nx[j], ny[j], nz[j]);
        const GiIrradiance e = SampleIrradiance(atlas, atlas, vec3(px[j], py[j], pz[j]), &n);
        for (int c = 0; c < 3; ++c) {
          ASSERT_TRUE(std::isfinite(out[c][j])) << "edit " << k;
          ASSERT_EQ(out[c][j], e.rgb[c]) << "edit " << k << ", point " << j;
        }
      }
    }
  }
  std::printf("[ edits ] %d rejected, %d accepted\n", rejected, accepted);
  EXPECT_GT(rejected, 4000);
}

}  // namespace
}  // namespace gloam
