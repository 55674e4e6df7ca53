// The kernel's AVX-512 variant with the hardware's gathers: CMakeLists.txt compiles this file
// with GCC tuning that lets the separations pass gather the particles' positions and radii
// (GCC's generic tuning emulates gathers by scalar loads, as pair_kernel_avx512.cpp does).
// On most hosts that is the faster variant, but not where the microcode mitigation of
// "Downfall" (gather data sampling) makes gathers several times slower; the engine times both
// and keeps the faster (engine.cpp). Both give the same bits.
#include "centridem/engine/pair_kernel_passes.hpp"

#if defined(CENTRIDEM_KERNEL_AVX512)
namespace centridem::kernel {

CENTRIDEM_AVX512_TARGET void evaluate_avx512_gather(const Particles& p, const Box& box, const contact::Material& mat,
                                                    const PairList& list, std::size_t first, std::size_t size,
                                                    ContactBatch& b) {
  passes::separations(p, box, list, first, size, b);
  compact_avx512(b, size);
  passes::contact_forces<true>(p, mat, b);
}

}  // namespace centridem::kernel
#endif
