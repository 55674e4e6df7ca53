#pragma once
// What the step asks of a domain split (parallel/domain.hpp) when the engine holds one
// process's brick of a larger system: its own particles, and copies of the particles other
// processes own within a reach of its brick (ghosts), which the engine never moves and whose
// forces it does not keep. The pairs of an own particle with a ghost are computed on both
// sides, each keeping the force on its own particle; walls, bodies and the base act on own
// particles only.
#include <cstdint>
#include <vector>

#include "centridem/contact/laws.hpp"
#include "centridem/core/particles.hpp"

namespace centridem {

// Particles::fixed as a split uses it: bit 0 set, the particle never moves (the base); bit 1
// set, it is a copy of one another process owns. One process alone has only 0 and 1.
namespace particle_flags {
inline constexpr std::uint8_t fixed = 1, ghost = 2;
inline bool is_ghost(std::uint8_t flags) { return (flags & ghost) != 0; }
inline bool is_base(std::uint8_t flags) { return (flags & fixed) != 0; }
}  // namespace particle_flags

class Halo {
 public:
  virtual ~Halo() = default;
  // Every step after the particles moved (their opening half, PHYSICS.md section 3) and
  // before anything measures them, on every process together: whether they must migrate
  // now, because a pair of particles that are not in one process's brick and halo could
  // have come into contact otherwise. If not, the ghosts' positions, velocities and spins
  // are now their owners', in place; if so, the ghosts are left for the migration to remake.
  virtual bool exchange(Particles&) = 0;
  // Each particle to the process whose brick holds it now, with the contacts' states it is
  // in (`history`, by key, in and out); then the ghosts anew. `work` estimates each
  // particle's share of a step's cost, for balancing (empty: none). The particles' order is
  // the split's; the engine sorts them afterwards (and says so through permuted).
  virtual void migrate(Particles&, std::vector<contact::HistoryEntry>& history, const std::vector<double>& work) = 0;
  // Whether `holds` holds on any process (all together).
  virtual bool anywhere(bool holds) = 0;
  // The engine reordered the particles: the one now at i was at order[i].
  virtual void permuted(const std::vector<std::uint32_t>& order) = 0;
};

}  // namespace centridem
