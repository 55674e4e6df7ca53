#pragma once
// What a user checks before a long run (`centridem info`): derived material and time-step
// figures, the field, theory scales, the cost in steps and memory, and a timed estimate.
#include <string>

#include "centridem/io/case.hpp"

namespace centridem::study {

// Bytes of particle data per particle (the SoA arrays) plus the neighbour list estimate.
double memory_per_particle_bytes(double neighbors_per_particle);

std::string case_info_text(const io::Case&, bool calibrate);

}  // namespace centridem::study
