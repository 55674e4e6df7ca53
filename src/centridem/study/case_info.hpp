#pragma once
// What a user checks before a long run (`centridem info`): derived material and time-step
// figures, the field, theory scales, the cost in steps and memory, and a timed estimate.
#include <string>

#include "centridem/io/case.hpp"
#include "centridem/parallel/bricks.hpp"

namespace centridem::study {

// Bytes per particle of the engine's arrays for a half list of `list_entries` pairs per
// particle and a team of `threads`: the particles' own arrays, the search grid's copies, the
// list and its shortlists, the reference positions and profiles of the rebuild tests, the
// sphere records and each thread's force buffer. Vectors' spare capacity and the allocator's
// overhead come on top (bench_from_state measures the whole: docs/performance.md).
double memory_per_particle_bytes(double list_entries, int threads);

// The steps a run of the case takes: at least (compaction until the placement has fallen,
// a fixed flow or else the measurement alone) and at most (compaction and flow to their time
// limits, and the measurement); no compaction when the case loads a packing.
struct RunCost {
  double steps_min, steps_max;
};
RunCost run_cost(const io::Case&);

// The wall time (s) of a run of the case on this host and thread count, from 200 timed steps
// of its freshly placed sample: the loose placement has about a third of a flowing sample's
// contacts, so the range is the cost's, at 1.5x and 3x the calibrated time per step.
struct WallTimeEstimate {
  double seconds_per_step, particle_steps_per_second;
  double seconds_min, seconds_max;
};
WallTimeEstimate estimate_wall_time(const io::Case&);

// "45 s", "12 min", "3.5 h", "40 days", "1.2e+03 years".
std::string duration_text(double seconds);

std::string case_info_text(const io::Case&, bool calibrate);

// How a run of the case would split over `processes` (mpirun -np P): the split's first bricks
// (parallel::first_bricks) of the freshly placed sample, a chute's squeezed down to its
// estimated settled height H0 (the flow starts from the compacted bed), and what each process
// would hold (parallel::count_split).
struct SplitPreview {
  int processes = 1;
  int most_processes = 1;  // the most the sample can be cut into, if fewer than `processes`
  bool squeezed = false;   // a chute's placement, at H0
  double halo = 0;         // m: 2 r_max + skin
  std::size_t particles = 0;
  parallel::Bricks bricks;
  parallel::SplitCounts counts;
};
SplitPreview preview_split(const io::Case&, int processes);
std::string split_text(const SplitPreview&, double diameter);

}  // namespace centridem::study
