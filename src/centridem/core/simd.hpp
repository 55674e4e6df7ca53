#pragma once
// What the hand-vectorised passes share (the contact kernel's AVX2 variant, the list build's
// candidate test): the target attribute that compiles a function for AVX2 inside a portable
// build, the run-time check that the CPU has it, and the tables that pack a vector's chosen
// lanes to its front, which AVX2 (unlike AVX-512) has no instruction for.
#include <cstdint>

#if defined(__x86_64__)
#define CENTRIDEM_HAS_AVX2_TARGET 1
#define CENTRIDEM_AVX2_TARGET __attribute__((target("avx2")))
#endif

namespace centridem::simd {

inline bool cpu_has_avx2() {
#if defined(CENTRIDEM_HAS_AVX2_TARGET)
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

// For each 4-bit mask of the lanes to keep: the 32-bit lanes that bring their doubles (lanes
// 2e and 2e + 1 for entry e) to the front, in order, and the 32-bit indices (lane e) likewise
// (for vpermps and vpermilps). Lanes past the mask's count are don't-cares (they repeat entry 0).
struct CompressTable {
  alignas(32) std::int32_t doubles[16][8];
  alignas(16) std::int32_t words[16][4];
};
constexpr CompressTable make_compress_table() {
  CompressTable t{};
  for (int mask = 0; mask < 16; ++mask) {
    int n = 0;
    for (int e = 0; e < 4; ++e) {
      if (!(mask >> e & 1)) continue;
      t.doubles[mask][2 * n] = 2 * e;
      t.doubles[mask][2 * n + 1] = 2 * e + 1;
      t.words[mask][n] = e;
      ++n;
    }
  }
  return t;
}
inline constexpr CompressTable compress_table = make_compress_table();

}  // namespace centridem::simd
