#pragma once
// One chute case from start to result: sample (built or loaded), compaction, H0, the
// field switched on, flow until steady, averaged measurements, theory fits.
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/measure/profiles.hpp"
#include "centridem/run/loop.hpp"
#include "centridem/study/chute_result.hpp"
#include "centridem/theory/mu_i.hpp"

namespace centridem::study {

BodyForceBalance body_force_balance(const io::Case&, double H0, const Vec3& centre, const Vec3& velocity);
// The flowing particles' centre of mass (m, their positions in the box, as the field sees
// them) and mean velocity (m/s).
std::pair<Vec3, Vec3> flowing_centre(const Particles&);

struct RunOptions {
  std::filesystem::path packing_cache;  // save the settled packing here; "" = don't
  std::filesystem::path final_state;    // save the flowing state at the end here; "" = don't
  // Stop once the packing is settled (and saved to packing_cache): the result then has the
  // compaction's figures only.
  bool packing_only = false;
  std::function<void(const run::Progress&)> progress;
  // Called every output.vtu_interval of flow time (and at t = 0) with the current state.
  std::function<void(const System&)> snapshot;
  // Checkpoints (io/binary.hpp format, the previous one kept as .prev): at the start of the
  // flow and of the measurement, on a stop request, and at the first sample after
  // checkpoint_wall_interval seconds of wall time or checkpoint_time_interval seconds of
  // simulated time (0: no such limit) since the last one. "" = none.
  std::filesystem::path checkpoint;
  double checkpoint_wall_interval = 600.0;  // s of wall time
  double checkpoint_time_interval = 0.0;    // s of simulated time
  bool resume = false;                      // continue from `checkpoint`
  // Polled between chunks of steps (run::Loop: at least every few seconds of wall time, in
  // every phase); when it returns true the run stops, writes a checkpoint in the flow and the
  // measurement, and throws run::Interrupted (SIGINT/SIGTERM handling lives in the caller).
  std::function<bool()> stop_requested;
  // What steps the system (the engine over `system` with Verlet skin `skin`, m); none: the
  // engine alone. parallel::SplitEngine spreads the run over MPI processes.
  EngineMaker make_engine;
};

// Thrown when the state has gone unphysical (NaN, overlaps too deep, a particle out of the
// box); the message names the step, the particle and the likely cause. Checkpoints written
// before stay.
struct BlowUp : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Checks a state for the signs of a numerical blow-up; throws BlowUp. max_overlap is a
// fraction of the mean diameter d; contacts come from Engine::contacts().
void check_health(const System&, const std::vector<ContactSample>& contacts, double d, double max_overlap);
// The kinetic energy per flowing particle (J) between two samples of the time series: growth
// by more than kinetic_growth_limit in one sample, once above `scale` (m N g d of the mean
// particle, which a flow starting from rest passes long before it grows that fast), is the
// exponential runaway of an unstable integration, not physics. Throws BlowUp naming the step
// and the fastest particle.
inline constexpr double kinetic_growth_limit = 100.0;
void check_kinetic_energy(const System&, double previous, double current, double scale);

ChuteResult run_chute(const io::Case&, const RunOptions&);

}  // namespace centridem::study
