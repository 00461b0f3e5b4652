// Internal to lighting/: the display transform's rows (tonemap.h). ToneRowScalar (tonemap.cc)
// and ToneRow (tonemap_kernels.cc, Highway) give the same bytes.
#pragma once
#include <cstdint>

#include "lighting/tonemap.h"

namespace gloam::tone_detail {

constexpr int kSrgbTableSize = 4096;
// code[i]: LinearToSrgb(i / 4096); mid[c]: the linear value where code c + 1 begins (mid[255] =
// +inf). The code of x in [i / 4096, (i + 1) / 4096) is code[i] + (x >= mid[code[i]]).
struct SrgbTables {
  int32_t code[kSrgbTableSize + 1];
  float mid[256];
  // binMid[i] = mid[code[i]]: the kernel's two gathers then do not wait on each other.
  float binMid[kSrgbTableSize + 1];
};
const SrgbTables& Tables();

struct ToneContext {
  int width = 0;
  int stride = 0;
  const float *r = nullptr, *g = nullptr, *b = nullptr;
  float scale = 1;
  bool toneMap = true;
  uint8_t* out = nullptr;  // rows of width x 3 bytes
};
void ToneRowScalar(const ToneContext& c, int y);
void ToneRow(const ToneContext& c, int y);  // Highway

}  // namespace gloam::tone_detail
