// The kernel's AVX-512 variant (GCC only): 8 pairs per instruction. CMakeLists.txt lets GCC
// use the hardware's gathers in this file (its generic tuning emulates them with scalar
// loads). On the development machine that makes the whole step about 11% faster than the
// AVX2 variant, while gathers in the AVX2 one, or AVX-512 without them, are slower
// (docs/performance.md). The target names only instruction sets, so that the contact law's
// inline functions are inlined into it.
#include "centridem/engine/pair_kernel_passes.hpp"

#if defined(CENTRIDEM_KERNEL_AVX512)
namespace centridem::kernel {

__attribute__((target("avx512f,avx512dq,avx512vl,avx512bw,prefer-vector-width=512"))) void evaluate_avx512(
    const Particles& p, const Box& box, const contact::Material& mat, const PairList& list, std::size_t first,
    std::size_t size, ContactBatch& b) {
  passes::evaluate(p, box, mat, list, first, size, b);
}

}  // namespace centridem::kernel
#endif
