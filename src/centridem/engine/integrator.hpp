#pragma once
// The per-particle stages of the time step (PHYSICS.md section 3) over a block [begin, end)
// of particles: plain loops over the arrays that the compiler vectorises. Fixed particles
// are left as they are (by selects rather than skips, which would stop the vectorisation).
#include <cstddef>

#include "centridem/core/box.hpp"
#include "centridem/core/particles.hpp"
#include "centridem/field/field.hpp"

namespace centridem::integrator {

// v += h (F/m + a(x)), w += h T/I.
void kick(Particles&, const Field&, double h, std::size_t begin, std::size_t end);
// The step up to the new forces, in one pass: kick(dt/2), turn, drift(dt) wrapped into the
// periodic box, turn. With close_previous, the previous step's closing kick(dt/2) first, in
// the same pass, with the same bits as kick() then opening().
void opening(Particles&, const Field&, const Box&, double dt, std::size_t begin, std::size_t end,
             bool close_previous = false);

}  // namespace centridem::integrator
