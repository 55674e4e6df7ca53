#pragma once
// What the scenarios ask of whatever steps their system: the engine alone (Engine), or the
// engine split over several processes (parallel::SplitEngine), which looks the same from
// process 0. A scenario that takes a Stepper runs either way.
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "centridem/contact/laws.hpp"
#include "centridem/engine/pair_kernel.hpp"
#include "centridem/engine/system.hpp"

namespace centridem {

struct ContactSample;

class Stepper {
 public:
  virtual ~Stepper() = default;
  // The system stepped: after run() it holds the state reached (forces included).
  virtual System& system() = 0;
  virtual const System& system() const = 0;
  virtual void run(long long steps) = 0;
  // After the system was changed from outside (particles, velocities, field, clock): the
  // forces anew, the contacts' states kept.
  virtual void refresh() = 0;
  // Sorts the particles in space (cache locality); the forces stay valid.
  virtual void reorder() = 0;
  // N: the force on the base from the last force computation; its sum over the steps since
  // the last take; that sum as it stands, and its restoration (a checkpoint's).
  virtual Vec3 base_force() const = 0;
  virtual Vec3 take_base_force_sum() = 0;
  virtual Vec3 base_force_sum() const = 0;
  virtual void set_base_force_sum(const Vec3&) = 0;
  // The force (N) the particles exert on body k of System::bodies, its torque (N m) about the
  // body's reference point, and the force on plane wall k of System::walls: from the last
  // force computation.
  virtual Vec3 body_force(std::size_t k) const = 0;
  virtual Vec3 body_torque(std::size_t k) const = 0;
  virtual Vec3 wall_force(std::size_t k) const = 0;
  // The contacts of the current state, each pair once (indices into system().particles).
  virtual std::size_t contact_count() const = 0;
  virtual std::vector<ContactSample> contacts() const = 0;
  // The contacts' states under their keys, sorted, each once: what a checkpoint stores.
  virtual std::vector<contact::HistoryEntry> history() const = 0;
  // What a checkpoint keeps beside the whole system so that a run resumed on as many
  // processes goes on on the same bits: a split's per-process state (each process's
  // particles in its order, its ghosts, planes and anchors, contact states and basal force
  // sum). Empty for the engine alone, whose whole system is all there is.
  virtual std::vector<char> split_state() const { return {}; }
  // Takes up split_state() of the same step, after the system was restored from the same
  // checkpoint; false (nothing changed) if it is empty, of another process count or another
  // step: the run then goes on from the whole system, split anew.
  virtual bool restore_split_state(const std::vector<char>&) { return false; }
  // The contact kernel's variant in use (process 0's).
  virtual kernel::Isa kernel_isa() const = 0;
};

// What makes the stepper of a scenario's system, with Verlet skin `skin` (m): a split's
// (parallel/split_engine.hpp); an empty one means the engine alone (make_stepper).
using EngineMaker = std::function<std::unique_ptr<Stepper>(System& system, double skin)>;

}  // namespace centridem
