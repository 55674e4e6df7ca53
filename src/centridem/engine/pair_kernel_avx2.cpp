// The kernel's AVX2 variant: 4 pairs per instruction. Like the AVX-512 variants
// (pair_kernel_avx512.cpp), it compacts the contacts to the front of the batch, so that the
// contact law reads its inputs in order instead of through b.entry, and adds the forces to
// the particles as records after a transpose. AVX2 has no compress instruction: a table of
// the 16 permutations that move a block of 4 entries' chosen lanes to its front does it.
#include <immintrin.h>

#include <cstdint>
#include <cstring>

#include "centridem/engine/pair_kernel_passes.hpp"

#if defined(CENTRIDEM_KERNEL_AVX2)

namespace centridem::kernel {

namespace {

// For each 4-bit mask of a block's entries in contact: the 32-bit lanes that bring their
// doubles (lanes 2e and 2e + 1 for entry e) to the front, in order, and the 32-bit indices
// (lane e) likewise. Lanes past the mask's count are don't-cares (they repeat entry 0).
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
constexpr CompressTable compress_table = make_compress_table();

// out[q] = (a[q], b[q], c[q], d[q]) for four rows of four.
CENTRIDEM_AVX2_TARGET inline void transpose(__m256d a, __m256d b, __m256d c, __m256d d, __m256d* out) {
  const __m256d ab_lo = _mm256_unpacklo_pd(a, b), ab_hi = _mm256_unpackhi_pd(a, b);
  const __m256d cd_lo = _mm256_unpacklo_pd(c, d), cd_hi = _mm256_unpackhi_pd(c, d);
  out[0] = _mm256_permute2f128_pd(ab_lo, cd_lo, 0x20);
  out[1] = _mm256_permute2f128_pd(ab_hi, cd_hi, 0x20);
  out[2] = _mm256_permute2f128_pd(ab_lo, cd_lo, 0x31);
  out[3] = _mm256_permute2f128_pd(ab_hi, cd_hi, 0x31);
}

// out[q] = (a[q], b[q]) for two rows of four.
CENTRIDEM_AVX2_TARGET inline void pairs(__m256d a, __m256d b, __m128d* out) {
  const __m256d lo = _mm256_unpacklo_pd(a, b), hi = _mm256_unpackhi_pd(a, b);
  out[0] = _mm256_castpd256_pd128(lo);
  out[1] = _mm256_castpd256_pd128(hi);
  out[2] = _mm256_extractf128_pd(lo, 1);
  out[3] = _mm256_extractf128_pd(hi, 1);
}

}  // namespace

// Moves the columns of the entries in contact to the front of the batch, in order, and sets
// b.entry and b.count as the portable compaction does. Each block of 4 is loaded before
// anything is stored over it, and the stores of a block end inside it: compacting in place is
// safe.
CENTRIDEM_AVX2_TARGET void compact_avx2(ContactBatch& b, std::size_t size) {
  double* const columns[] = {b.dx, b.dy, b.dz, b.dist2, b.damping_n, b.damping_t};
  std::uint32_t* const indices[] = {b.i, b.j};
  std::size_t m = 0;
  for (std::size_t s = 0; s < size; s += 4) {
    std::int32_t touching4;
    std::memcpy(&touching4, b.touching + s, sizeof touching4);
    // Bytes 0 or 1: 0 - t sets the sign bit of each byte in contact.
    const int signs = _mm_movemask_epi8(_mm_sub_epi8(_mm_setzero_si128(), _mm_cvtsi32_si128(touching4)));
    const unsigned valid = size - s >= 4 ? 0xfu : (1u << (size - s)) - 1u;
    const unsigned k = static_cast<unsigned>(signs) & valid;
    const __m256i move_doubles = _mm256_load_si256(reinterpret_cast<const __m256i*>(compress_table.doubles[k]));
    const __m128i move_words = _mm_load_si128(reinterpret_cast<const __m128i*>(compress_table.words[k]));
    for (double* column : columns) {
      const __m256 v = _mm256_castpd_ps(_mm256_loadu_pd(column + s));
      _mm256_storeu_pd(column + m, _mm256_castps_pd(_mm256_permutevar8x32_ps(v, move_doubles)));
    }
    for (std::uint32_t* column : indices) {
      const __m128 v = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(column + s)));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(column + m), _mm_castps_si128(_mm_permutevar_ps(v, move_words)));
    }
    const __m128i entries = _mm_add_epi32(_mm_set1_epi32(static_cast<int>(s)), _mm_setr_epi32(0, 1, 2, 3));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(b.entry + m),
                     _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(entries), move_words)));
    m += static_cast<std::size_t>(__builtin_popcount(k));
  }
  b.count = m;
}

// add_forces: the same additions in the same order as the portable loop, but four contacts'
// columns are first transposed into records (force and the torque's x; the torque's y and z),
// so that each particle's addition is two vector operations instead of six scalar ones.
CENTRIDEM_AVX2_TARGET void add_forces_avx2(const ContactBatch& c, double* f) {
  std::size_t k = 0;
  for (; k + 4 <= c.count; k += 4) {
    // For j: -fx -fy -fz, f_j - F being f_j + (-F) exactly with -F the sign flipped (not
    // 0 - F, which differs for F = +0).
    const __m256d sign = _mm256_set1_pd(-0.0);
    const __m256d fx = _mm256_loadu_pd(c.fx + k), fy = _mm256_loadu_pd(c.fy + k), fz = _mm256_loadu_pd(c.fz + k);
    __m256d head_i[4], head_j[4];
    __m128d tail_i[4], tail_j[4];
    transpose(fx, fy, fz, _mm256_loadu_pd(c.tix + k), head_i);
    pairs(_mm256_loadu_pd(c.tiy + k), _mm256_loadu_pd(c.tiz + k), tail_i);
    transpose(_mm256_xor_pd(fx, sign), _mm256_xor_pd(fy, sign), _mm256_xor_pd(fz, sign), _mm256_loadu_pd(c.tjx + k),
              head_j);
    pairs(_mm256_loadu_pd(c.tjy + k), _mm256_loadu_pd(c.tjz + k), tail_j);
    for (int q = 0; q < 4; ++q) {
      double* fi = f + 6 * static_cast<std::size_t>(c.contact_i[k + q]);
      double* fj = f + 6 * static_cast<std::size_t>(c.contact_j[k + q]);
      _mm256_storeu_pd(fi, _mm256_add_pd(_mm256_loadu_pd(fi), head_i[q]));
      _mm_storeu_pd(fi + 4, _mm_add_pd(_mm_loadu_pd(fi + 4), tail_i[q]));
      _mm256_storeu_pd(fj, _mm256_add_pd(_mm256_loadu_pd(fj), head_j[q]));
      _mm_storeu_pd(fj + 4, _mm_add_pd(_mm_loadu_pd(fj + 4), tail_j[q]));
    }
  }
  passes::add_forces(c, k, f);
}

CENTRIDEM_AVX2_TARGET void evaluate_avx2(const Particles& p, const Box& box, const contact::Material& mat,
                                         const PairList& list, std::size_t first, std::size_t size, ContactBatch& b) {
  passes::separations(p, box, list, first, size, b);
  compact_avx2(b, size);
  passes::contact_forces<true>(p, mat, b);
}

}  // namespace centridem::kernel
#endif
