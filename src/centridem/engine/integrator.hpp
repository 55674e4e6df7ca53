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
// Velocities turned about e_z by the angle whose cosine and sine are (cv, sv), spins by (cw, sw).
void rotate(Particles&, double cv, double sv, double cw, double sw, std::size_t begin, std::size_t end);
// x += dt v, wrapped into the periodic box.
void drift(Particles&, const Box&, double dt, std::size_t begin, std::size_t end);

}  // namespace centridem::integrator
