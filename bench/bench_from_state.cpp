// Times the engine's step loop from a flowing state of the study, such as a finished case's
// state.bin under docs/results/paper/: the developed flow the sweeps spend their time in
// (bench_whole_run times a young flow grown from rest).
//
//   build/bench_from_state STATE [STEPS [REPEATS [KEY=VALUE...]]]
//   OMP_NUM_THREADS=1 build/bench_from_state docs/results/paper/ng_N50/state.bin 1500 5
//
// The case is the study's default with field.N=50 and the given KEY=VALUE overrides (e.g.
// field.scenario=centrifugal+coriolis field.log_R_over_H0=4 run.skin_d=0.3); PACKING (default:
// the paper sweep's packing) gives H0, on which the field depends. Each repeat starts from a
// copy of the state and prints one line:
//   ns_per_particle_step VALUE builds LIST_BUILDS shortlists SHORTLISTS kernel ISA
//   list_pairs P shortlisted S contacts C bytes_per_particle B history_bytes_per_particle H
// (wall time of Engine::run over the flowing particles; P, S and C per flowing particle at
// the end, each pair counted once; B the heap the repeat's System and Engine hold after the
// run, per particle, base included (H: the part the contact history holds, Engine::history_bytes),
// from glibc's count of the bytes allocated in its main
// arena and by mmap: exact on one thread; other threads' own arenas are left out). To compare two builds, run them in
// turn, several times each: a shared host's speed can drift by +-20% over minutes.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "centridem/engine/engine.hpp"
#include "centridem/engine/pair_kernel.hpp"
#include "centridem/io/case.hpp"
#include "centridem/scenario/chute.hpp"

namespace {
std::size_t heap_bytes() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace centridem;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s STATE [STEPS [REPEATS [KEY=VALUE...]]]\n", argv[0]);
    return 2;
  }
  try {
    const long long steps = argc > 2 ? std::stoll(argv[2]) : 1500;
    const int repeats = argc > 3 ? std::stoi(argv[3]) : 3;
    if (steps <= 0 || repeats <= 0) throw std::invalid_argument("STEPS and REPEATS must be positive");
    const bench::FlowingState f = bench::flowing_state(argv[1], {argv + 4, argv + std::max(argc, 4)}, "bench_from_state");
    const io::Case& c = f.c;
    const System& start = f.start;
    const double flowing = static_cast<double>(start.particles.flowing_count());
    for (int r = 0; r < repeats; ++r) {
      const std::size_t heap_before = heap_bytes();
      System s = start;
      Engine engine(s, c.run.skin_d * c.material.diameter);
      engine.reorder();  // in this build's spatial order from the first step
      const auto t0 = std::chrono::steady_clock::now();
      engine.run(steps);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double heap = static_cast<double>(heap_bytes() - heap_before);
      std::printf("ns_per_particle_step %.2f builds %zu shortlists %zu kernel %s list_pairs %.2f shortlisted %.2f contacts %.2f "
                  "bytes_per_particle %.0f history_bytes_per_particle %.0f\n",
                  1e9 * seconds / (static_cast<double>(steps) * flowing), engine.neighbors().builds(), engine.shortlists(),
                  kernel::isa_name(engine.kernel_isa()), static_cast<double>(engine.neighbors().pair_count()) / flowing,
                  static_cast<double>(engine.shortlist_entries()) / flowing,
                  static_cast<double>(engine.contact_count()) / flowing, heap / static_cast<double>(s.particles.size()),
                  static_cast<double>(engine.history_bytes()) / static_cast<double>(s.particles.size()));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_from_state: %s\n", e.what());
    return 2;
  }
  return 0;
}
