#include "simd/simd.h"

#include <hwy/highway.h>
#include <hwy/targets.h>

namespace gloam {

namespace {
int64_t TargetBit(Isa isa) {
  switch (isa) {
    case Isa::Avx3: return HWY_AVX3;
    case Isa::Avx2: return HWY_AVX2;
    case Isa::Sse4: return HWY_SSE4;
    // The portable fallback: EMU128, or HWY_SCALAR where Highway deems EMU128 broken (GCC < 12.3).
    case Isa::Scalar: return (HWY_TARGETS & HWY_EMU128) ? HWY_EMU128 : HWY_SCALAR;
    case Isa::Best: return 0;
  }
  return 0;
}
}  // namespace

bool SelectIsa(Isa isa) {
  hwy::SetSupportedTargetsForTest(0);  // back to what the CPU supports
  if (isa == Isa::Best) return true;
  const int64_t bit = TargetBit(isa);
  const int64_t supported = hwy::SupportedTargets();
  if ((supported & bit) == 0 || (HWY_TARGETS & bit) == 0) return false;
  // Keep `bit` and every worse target, drop the better ones (lower bits are better).
  const int64_t keep = supported & ~(bit - 1);
  hwy::SetSupportedTargetsForTest(keep);
  return true;
}

bool ParseIsa(const std::string& text, Isa* isa) {
  if (text == "best") *isa = Isa::Best;
  else if (text == "avx3") *isa = Isa::Avx3;
  else if (text == "avx2") *isa = Isa::Avx2;
  else if (text == "sse4") *isa = Isa::Sse4;
  else if (text == "scalar") *isa = Isa::Scalar;
  else return false;
  return true;
}

std::string CurrentTargetName() {
  const int64_t t = hwy::SupportedTargets() & HWY_TARGETS;
  return hwy::TargetName(t & -t);
}

std::string SupportedTargetNames() {
  std::string s;
  for (int64_t t : hwy::SupportedAndGeneratedTargets()) {
    if (!s.empty()) s += " ";
    s += hwy::TargetName(t);
  }
  return s;
}

}  // namespace gloam
