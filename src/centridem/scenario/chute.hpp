#pragma once
// The chute sample of PHYSICS.md section 4: a rough base of fixed particles, flowing
// particles placed at random without overlap, compaction under (0, -g cos zeta, 0).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <random>

#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/run/loop.hpp"
#include "centridem/scenario/placement.hpp"

namespace centridem::scenario {

struct ChuteLayout {
  double diameter;      // m
  double base_top;      // y_b, m
  double fill_top;      // top of the random placement region, m
  Vec3 base_centre;     // C = (Lx/2, 0, Lz/2), m
};

ChuteLayout chute_layout(const io::Case&);
double slope_radians(const io::Case&);

// Box, walls, material, time step and the compaction field, with no particles yet
// (for a run that loads a saved packing).
System chute_system(const io::Case&);
// chute_system plus the rough base and the randomly placed flowing particles at rest.
// Throws io::CaseError when the particles cannot be placed. Reports progress ("placement",
// in particles) and obeys a stop request (run::Interrupted) through the hooks.
System build_chute(const io::Case&, const run::Hooks& = {});

// Time step of the case: run.dt, or run.dt_fraction of the shortest collision time.
double case_time_step(const io::Case&);
// The case's contact law (its [contact] keys) as the engine takes it.
contact::Law contact_law(const io::Case&);

struct SettleResult {
  double time;             // s of compaction
  double kinetic_energy;   // J per flowing particle at the end
  bool converged;
};
// When a sample placed at rest has settled: once the top of the placement has had time to
// fall (free_fall, s), the kinetic energy per flowing particle (J) below kinetic_energy,
// checked every 1e-3 s; at max_time (s) at the latest.
struct RestCheck {
  double free_fall, kinetic_energy, max_time;
};
// Steps the engine until the sample is at rest, in a run::Loop phase "compaction" (progress and
// stop requests through the hooks; nothing is saved on a stop). `check` is called at each check.
SettleResult settle_to_rest(Stepper&, const RestCheck&, const run::Hooks& = {}, const std::function<void()>& check = {});

// Compacts until the kinetic energy per flowing particle is below settle_tolerance m g d
// (checked every 1e-3 s once the free fall of the placement region is over), in a run::Loop
// phase "compaction" with the hooks' progress and stop request (nothing is saved on a stop:
// run::Interrupted). `check` is called at each check (a health check, say).
SettleResult settle(Stepper&, const io::Case&, const run::Hooks& = {}, const std::function<void()>& check = {});

double kinetic_energy_per_flowing_particle(const Particles&);

// The case's flow field, R = H0 exp(log_R_over_H0) in the rotating scenarios.
Field flow_field(const io::Case&, double H0);
// Switches the settled sample to that field.
void apply_flow_field(System&, const io::Case&, double H0);

// A packing or flowing state, bit for bit: positions, velocities, spins, radii, masses and
// fixed flags. Format: 8 bytes "CDEMPK02", uint64 n, then n doubles each of x, y, z, vx, vy,
// vz, wx, wy, wz, radius, mass, then n bytes of fixed flags (native byte order); then, for a
// law with contact history, 8 bytes "CDEMHI01", uint64 count and count contact::HistoryEntry.
// `history` (Engine::history()) goes with it, its keys turned to the particles' places in the
// file, which load_packing makes their ids; files without it (and older ones) load with none.
void save_packing(const System&, const std::filesystem::path&, const std::vector<contact::HistoryEntry>& history = {});
void load_packing(System&, const std::filesystem::path&);

}  // namespace centridem::scenario
