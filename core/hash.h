// Integer hashes for random numbers that are functions of (pixel, sample, pass, ...) rather than
// of a generator's state, so any thread may compute any sample and results cannot depend on
// scheduling (the project's determinism rule). Header-only; thread-safe.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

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

// A content key of bytes (the bake cache's, the bake manifest's scene key): mixes them 8 at
// a time (splitmix64's finaliser per word), the length last. Not a cryptographic hash.
struct Hasher {
  uint64_t h = 0x6A09E667F3BCC908ull;
  void Bytes(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      uint64_t w;
      std::memcpy(&w, p + i, 8);
      h = Mix64(h ^ w) + 0x9E3779B97F4A7C15ull;
    }
    uint64_t tail = 0;
    std::memcpy(&tail, p + i, n - i);
    h = Mix64(h ^ tail ^ (uint64_t(n) << 56));
  }
  template <typename T>
  void Value(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    Bytes(&v, sizeof v);
  }
  template <typename T>
  void Vector(const std::vector<T>& v) {
    Value(uint64_t(v.size()));
    if (!v.empty()) Bytes(v.data(), v.size() * sizeof(T));
  }
  void String(const std::string& s) {
    Value(uint64_t(s.size()));
    Bytes(s.data(), s.size());
  }
};

}  // namespace gloam
