// The kernel's AVX-512 variants (GCC only): 8 pairs per instruction. Three things make them
// faster than the AVX2 one (docs/performance.md):
// - the contacts are compacted with the compress instructions, a few per 8 entries, so that
//   the contact law reads its inputs in order instead of gathering them through b.entry;
// - the forces are added to the particles as records, after an 8 x 8 transpose;
// - in pair_kernel_avx512_gather.cpp, CMakeLists.txt lets GCC use the hardware's gathers
//   (its generic tuning emulates them with scalar loads, as in this file). Which of the two
//   is faster depends on the host (the engine picks by timing both, engine.cpp).
// The target names only instruction sets, so that the contact law's inline functions are
// inlined into it.
#include "centridem/engine/pair_kernel_passes.hpp"

#if defined(CENTRIDEM_KERNEL_AVX512)
#include <immintrin.h>

namespace centridem::kernel {

// Moves the columns of the entries in contact to the front of the batch, in order, and sets
// b.entry and b.count as the portable compaction does. Each block of 8 is loaded before
// anything is stored over it, and the stores of a block end inside it: compacting in place is
// safe. (Compressing into a register and storing all 8 lanes avoids the memory form of the
// instruction, which is slow on some CPUs.)
CENTRIDEM_AVX512_TARGET void compact_avx512(ContactBatch& b, std::size_t size) {
  double* const columns[] = {b.dx, b.dy, b.dz, b.dist2, b.damping_scale};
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

namespace {

// out[q][r] = rows[r][q] for an 8 x 8 block of doubles.
CENTRIDEM_AVX512_TARGET inline void transpose(const __m512d* r, double (*out)[8]) {
  // Interleave pairs of rows (shuffle 0x00 / 0xff: the unpacks, which GCC 12 warns about
  // spuriously), then 128-bit lanes, then 256-bit halves.
  const __m512d t0 = _mm512_shuffle_pd(r[0], r[1], 0x00), t1 = _mm512_shuffle_pd(r[0], r[1], 0xff);
  const __m512d t2 = _mm512_shuffle_pd(r[2], r[3], 0x00), t3 = _mm512_shuffle_pd(r[2], r[3], 0xff);
  const __m512d t4 = _mm512_shuffle_pd(r[4], r[5], 0x00), t5 = _mm512_shuffle_pd(r[4], r[5], 0xff);
  const __m512d t6 = _mm512_shuffle_pd(r[6], r[7], 0x00), t7 = _mm512_shuffle_pd(r[6], r[7], 0xff);
  const __m512i lo = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13), hi = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  const __m512d u0 = _mm512_permutex2var_pd(t0, lo, t2), u1 = _mm512_permutex2var_pd(t1, lo, t3);
  const __m512d u2 = _mm512_permutex2var_pd(t0, hi, t2), u3 = _mm512_permutex2var_pd(t1, hi, t3);
  const __m512d u4 = _mm512_permutex2var_pd(t4, lo, t6), u5 = _mm512_permutex2var_pd(t5, lo, t7);
  const __m512d u6 = _mm512_permutex2var_pd(t4, hi, t6), u7 = _mm512_permutex2var_pd(t5, hi, t7);
  const __m512i a = _mm512_setr_epi64(0, 1, 2, 3, 8, 9, 10, 11), b = _mm512_setr_epi64(4, 5, 6, 7, 12, 13, 14, 15);
  _mm512_store_pd(out[0], _mm512_permutex2var_pd(u0, a, u4));
  _mm512_store_pd(out[1], _mm512_permutex2var_pd(u1, a, u5));
  _mm512_store_pd(out[2], _mm512_permutex2var_pd(u2, a, u6));
  _mm512_store_pd(out[3], _mm512_permutex2var_pd(u3, a, u7));
  _mm512_store_pd(out[4], _mm512_permutex2var_pd(u0, b, u4));
  _mm512_store_pd(out[5], _mm512_permutex2var_pd(u1, b, u5));
  _mm512_store_pd(out[6], _mm512_permutex2var_pd(u2, b, u6));
  _mm512_store_pd(out[7], _mm512_permutex2var_pd(u3, b, u7));
}

}  // namespace

// add_forces: the same additions in the same order as the portable loop, but eight contacts'
// columns are first transposed into records (force, torque) on the stack, so that each
// particle's addition is two vector operations instead of six scalar ones.
CENTRIDEM_AVX512_TARGET void add_forces_avx512(const ContactBatch& c, double* f) {
  std::size_t k = 0;
  for (; k + 8 <= c.count; k += 8) {
    // Rows: fx fy fz tix tiy tiz for i; -fx -fy -fz tjx tjy tjz for j: f_j - F is f_j + (-F)
    // exactly, with -F the sign flipped (not 0 - F, which differs for F = +0).
    const __m512d fx = _mm512_loadu_pd(c.fx + k), fy = _mm512_loadu_pd(c.fy + k), fz = _mm512_loadu_pd(c.fz + k);
    const __m512d zero = _mm512_setzero_pd();
    const __m512d rows_i[8] = {fx, fy, fz, _mm512_loadu_pd(c.tix + k), _mm512_loadu_pd(c.tiy + k),
                               _mm512_loadu_pd(c.tiz + k), zero, zero};
    const __m512d sign = _mm512_set1_pd(-0.0);
    const __m512d rows_j[8] = {_mm512_xor_pd(fx, sign), _mm512_xor_pd(fy, sign), _mm512_xor_pd(fz, sign),
                               _mm512_loadu_pd(c.tjx + k), _mm512_loadu_pd(c.tjy + k), _mm512_loadu_pd(c.tjz + k),
                               zero, zero};
    alignas(64) double rec_i[8][8], rec_j[8][8];
    transpose(rows_i, rec_i);
    transpose(rows_j, rec_j);
    for (int q = 0; q < 8; ++q) {
      double* fi = f + 6 * static_cast<std::size_t>(c.contact_i[k + q]);
      double* fj = f + 6 * static_cast<std::size_t>(c.contact_j[k + q]);
      _mm256_storeu_pd(fi, _mm256_add_pd(_mm256_loadu_pd(fi), _mm256_load_pd(rec_i[q])));
      _mm_storeu_pd(fi + 4, _mm_add_pd(_mm_loadu_pd(fi + 4), _mm_load_pd(rec_i[q] + 4)));
      _mm256_storeu_pd(fj, _mm256_add_pd(_mm256_loadu_pd(fj), _mm256_load_pd(rec_j[q])));
      _mm_storeu_pd(fj + 4, _mm_add_pd(_mm_loadu_pd(fj + 4), _mm_load_pd(rec_j[q] + 4)));
    }
  }
  passes::add_forces(c, k, f);
}

CENTRIDEM_AVX512_TARGET void evaluate_avx512(const Particles& p, const Box& box, const contact::Material& mat,
                                             const PairList& list, std::size_t first, std::size_t size,
                                             ContactBatch& b) {
  passes::separations(p, box, list, first, size, b);
  compact_avx512(b, size);
  passes::contact_forces<true>(p, mat, b);
}

}  // namespace centridem::kernel
#endif
