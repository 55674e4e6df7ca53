// The kernel's AVX-512 variant (GCC only): 8 pairs per instruction. Two things make it faster
// than the AVX2 one (docs/performance.md):
// - CMakeLists.txt lets GCC use the hardware's gathers in this file (its generic tuning
//   emulates them with scalar loads);
// - the contacts are compacted with the compress instructions, a few per 8 entries, so that
//   the contact law reads its inputs in order instead of gathering them through b.entry.
// The target names only instruction sets, so that the contact law's inline functions are
// inlined into it.
#include "centridem/engine/pair_kernel_passes.hpp"

#if defined(CENTRIDEM_KERNEL_AVX512)
#include <immintrin.h>

namespace centridem::kernel {

#define CENTRIDEM_AVX512_TARGET __attribute__((target("avx512f,avx512dq,avx512vl,avx512bw,prefer-vector-width=512")))

namespace {

// Moves the columns of the entries in contact to the front of the batch, in order, and sets
// b.entry and b.count as the portable compaction does. Each block of 8 is loaded before
// anything is stored over it, and the stores of a block end inside it: compacting in place is
// safe. (Compressing into a register and storing all 8 lanes avoids the memory form of the
// instruction, which is slow on some CPUs.)
CENTRIDEM_AVX512_TARGET void compact_in_place(ContactBatch& b, std::size_t size) {
  double* const columns[] = {b.dx, b.dy, b.dz, b.dist2, b.damping_n, b.damping_t};
  std::uint32_t* const indices[] = {b.i, b.j};
  std::size_t m = 0;
  for (std::size_t s = 0; s < size; s += 8) {
    const __m128i touching = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(b.touching + s));
    const unsigned valid = size - s >= 8 ? 0xffu : (1u << (size - s)) - 1u;
    const __mmask8 k = static_cast<__mmask8>(_mm_test_epi8_mask(touching, touching) & valid);
    for (double* column : columns)
      _mm512_storeu_pd(column + m, _mm512_maskz_compress_pd(k, _mm512_loadu_pd(column + s)));
    for (std::uint32_t* column : indices) {
      const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(column + s));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(column + m), _mm256_maskz_compress_epi32(k, v));
    }
    const __m256i entries = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(s)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(b.entry + m), _mm256_maskz_compress_epi32(k, entries));
    m += static_cast<std::size_t>(__builtin_popcount(k));
  }
  b.count = m;
}

}  // namespace

CENTRIDEM_AVX512_TARGET void evaluate_avx512(const Particles& p, const Box& box, const contact::Material& mat,
                                             const PairList& list, std::size_t first, std::size_t size,
                                             ContactBatch& b) {
  passes::separations(p, box, list, first, size, b);
  compact_in_place(b, size);
  passes::contact_forces<true>(p, mat, b);
}

}  // namespace centridem::kernel
#endif
