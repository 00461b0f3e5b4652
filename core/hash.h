// Integer hashes for random numbers that are functions of (pixel, sample, pass, ...) rather than
// of a generator's state, so any thread may compute any sample and results cannot depend on
// scheduling (the project's determinism rule). Header-only; thread-safe.
#pragma once
#include <cstdint>

namespace gloam {

// splitmix64's finaliser: a bijection of 64-bit integers with good avalanche.
constexpr uint64_t Mix64(uint64_t x) {
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBull;
  x ^= x >> 31;
  return x;
}

}  // namespace gloam
