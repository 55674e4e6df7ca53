#pragma once
// What a user checks before a long run (`centridem info`): derived material and time-step
// figures, the field, theory scales, the cost in steps and memory, and a timed estimate.
#include <string>

#include "centridem/io/case.hpp"

namespace centridem::study {

// Bytes per particle of the engine's arrays for a half list of `list_entries` pairs per
// particle and a team of `threads`: the particles' own arrays, the search grid's copies, the
// list and its shortlists, the reference positions and profiles of the rebuild tests, the
// sphere records and each thread's force buffer. Vectors' spare capacity and the allocator's
// overhead come on top (bench_from_state measures the whole: docs/performance.md).
double memory_per_particle_bytes(double list_entries, int threads);

std::string case_info_text(const io::Case&, bool calibrate);

}  // namespace centridem::study
