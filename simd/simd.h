// The SIMD layer: Google Highway with dynamic dispatch. Kernels are written once in a
// per-target namespace (hwy/foreach_target.h + HWY_EXPORT) and called through
// HWY_DYNAMIC_DISPATCH once per pass. Gloam compiles AVX3 (AVX-512), AVX2, SSE4 and the portable
// fallback (EMU128; with GCC < 12.3, which Highway 1.0.3 finds EMU128-broken, the one-lane
// HWY_SCALAR). SSSE3 is disabled in cmake/GloamFlags.cmake.
//
// Determinism rules for every kernel (they make all targets give the same bits):
// - only IEEE-exact lane operations: Add, Sub, Mul, Div, Sqrt, Min/Max, Floor, comparisons,
//   integer and bit operations, conversions of exactly representable values;
// - never MulAdd/NegMulAdd (fused on AVX2/AVX3, not on SSE4/EMU128), ApproximateReciprocal,
//   ApproximateReciprocalSqrt, or hwy/contrib/math (it uses MulAdd);
// - every SIMD expression has a scalar twin written with the same operation order (see
//   simd/math_scalar.h and the reference rasterizer), compiled with -ffp-contract=off.
#pragma once
#include <cstdint>
#include <string>

namespace gloam {

// The SIMD target a pass runs on. Best = the best the CPU supports among those compiled.
enum class Isa { Best, Avx3, Avx2, Sse4, Scalar };

// Restricts dynamic dispatch to `isa` (and below if that is what the CPU has). Returns false and
// leaves dispatch unchanged when the CPU cannot run it. Affects every later dispatch in the
// process (it calls hwy::SetSupportedTargetsForTest).
bool SelectIsa(Isa isa);
// Parses best|avx3|avx2|sse4|scalar; returns false for anything else.
bool ParseIsa(const std::string& text, Isa* isa);
// The name of the target dispatch picks now (e.g. "AVX3", "AVX2", "SSE4", "EMU128").
std::string CurrentTargetName();
// All targets compiled into this binary that this CPU supports, best first.
std::string SupportedTargetNames();

}  // namespace gloam
