#include "centridem/engine/pair_kernel.hpp"

#include "centridem/engine/pair_kernel_passes.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace centridem::kernel {

namespace {

// One variant per instruction set; the AVX2 one is in pair_kernel_avx2.cpp, the AVX-512 ones
// in pair_kernel_avx512.cpp. No variant fuses multiply-adds (-ffp-contract=off), so all give
// the same bits.
void evaluate_baseline(const Particles& p, const Box& box, const contact::Material& mat, const PairList& list,
                       std::size_t first, std::size_t size, ContactBatch& b) {
  passes::evaluate(p, box, mat, list, first, size, b);
}

bool cpu_runs(Isa isa) {
  switch (isa) {
    case Isa::baseline: return true;
#if defined(CENTRIDEM_KERNEL_AVX2)
    case Isa::avx2: return __builtin_cpu_supports("avx2");
#endif
#if defined(CENTRIDEM_KERNEL_AVX512)
    case Isa::avx512:
    case Isa::avx512_gather:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw");
#endif
    default: return false;
  }
}

}  // namespace

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::baseline: return "baseline";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
    case Isa::avx512_gather: return "avx512-gather";
  }
  return "?";
}

std::vector<Isa> supported_isas() {
  std::vector<Isa> out;
  for (Isa isa : {Isa::baseline, Isa::avx2, Isa::avx512, Isa::avx512_gather})
    if (cpu_runs(isa)) out.push_back(isa);
  return out;
}

Isa best_isa() {
  static const Isa best = [] {
    const auto isas = supported_isas();
    if (const char* name = std::getenv("CENTRIDEM_KERNEL_ISA")) {
      for (Isa isa : isas)
        if (std::strcmp(name, isa_name(isa)) == 0) return isa;
      std::string known;
      for (Isa isa : isas) known += std::string(" ") + isa_name(isa);
      std::fprintf(stderr, "centridem: CENTRIDEM_KERNEL_ISA=%s is not one this build and CPU run (%s ); "
                           "choosing automatically\n", name, known.c_str());
    }
    return isas.back();
  }();
  return best;
}

std::vector<Isa> tuning_candidates() {
  if (std::getenv("CENTRIDEM_KERNEL_ISA")) return {best_isa()};
  const auto isas = supported_isas();
  if (isas.back() == Isa::avx512_gather) return {Isa::avx512_gather, Isa::avx512, Isa::avx2};
  return {isas.back()};
}

bool reads_spheres(Isa isa) { return isa == Isa::avx2; }

using simd::cpu_has_avx2;

// These two only move numbers: every variant gives the same bits, whichever the kernel runs.
void place_spheres(const Particles& p, std::size_t begin, std::size_t end, Sphere* spheres) {
#if defined(CENTRIDEM_KERNEL_AVX2)
  if (cpu_has_avx2()) return place_spheres_avx2(p, begin, end, spheres);
#endif
  passes::place_spheres(p, begin, end, spheres);
}

void take_sums(double* sums, std::size_t begin, std::size_t end, double* const* out, bool add) {
#if defined(CENTRIDEM_KERNEL_AVX2)
  if (cpu_has_avx2()) return take_sums_avx2(sums, begin, end, out, add);
#endif
  if (add) passes::take_sums<true>(sums, begin, end, out);
  else passes::take_sums<false>(sums, begin, end, out);
}

std::size_t shortlist(const Particles& p, const Box& box, const PairList& list, std::size_t first, std::size_t last,
                      double margin, [[maybe_unused]] bool spheres_placed, std::uint32_t* owners,
                      std::uint32_t* partners, double* damping_scale) {
#if defined(CENTRIDEM_KERNEL_AVX2)
  if (spheres_placed && cpu_has_avx2())
    return shortlist_avx2(box, list, first, last, margin, owners, partners, damping_scale);
#endif
  return passes::shortlist(p, box, list, first, last, margin, owners, partners, damping_scale);
}

void evaluate_batch(const Particles& p, const Box& box, const contact::Material& mat, const PairList& list,
                    std::size_t first, std::size_t size, ContactBatch& b, Isa isa) {
  switch (isa) {
#if defined(CENTRIDEM_KERNEL_AVX512)
    case Isa::avx512: return evaluate_avx512(p, box, mat, list, first, size, b);
    case Isa::avx512_gather: return evaluate_avx512_gather(p, box, mat, list, first, size, b);
#endif
#if defined(CENTRIDEM_KERNEL_AVX2)
    case Isa::avx2: return evaluate_avx2(p, box, mat, list, first, size, b);
#endif
    default: return evaluate_baseline(p, box, mat, list, first, size, b);
  }
}

void add_forces(const ContactBatch& b, double* sums, [[maybe_unused]] Isa isa) {
#if defined(CENTRIDEM_KERNEL_AVX512)
  if (isa == Isa::avx512 || isa == Isa::avx512_gather) return add_forces_avx512(b, sums);
#endif
#if defined(CENTRIDEM_KERNEL_AVX2)
  if (isa == Isa::avx2) return add_forces_avx2(b, sums);
#endif
  passes::add_forces(b, 0, sums);
}

}  // namespace centridem::kernel
