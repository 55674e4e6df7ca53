#pragma once
// A scenario's run over the processes of mpirun: process 0 runs the scenario as it would
// alone, on the whole system, through a SplitEngine; every other process serves it
// (serve_split) until process 0 is done (finish_split). Each request is collective: a
// SplitEngine's steps are the split's (parallel/domain.hpp) on every process, after which
// the whole state is gathered on process 0 (positions, velocities, spins, forces, clock), so
// that its measurements, outputs and checkpoints are the one-process run's. A refresh (the
// scenario changed the state) sends the whole state out again and splits it anew, with the
// contacts' states gathered first. Every process holds the bodies and walls; their forces
// are summed over the processes. A checkpoint also keeps each process's part
// (Stepper::split_state), so that a resume at the same process count goes on on the same
// bits. Built without MPI, there is one process and no split.
#include <array>
#include <functional>
#include <memory>

#include "centridem/engine/stepper.hpp"

namespace centridem::parallel {

struct SplitWorld {
  int rank = 0, size = 1;
  int local_size = 1;  // processes on this machine
};
// This program's processes: MPI initialised if mpirun launched it (and finalised at exit).
// The first call is collective: every process makes it, before any other of these.
SplitWorld split_world();

// On process 0: makes the SplitEngines of a run (skin: the Verlet skin, m), each process's
// engine with `threads` OpenMP threads (0: this machine's cores shared among its processes).
// What the split of a run did, summed over its splits (the first, and one more at every
// refresh or restore): `report` of split_engines is given it when a SplitEngine ends.
struct SplitReport {
  int processes = 1;
  std::array<int, 3> bricks{1, 1, 1};  // per axis, the last split's
  long long splits = 0;
  long long steps = 0, migrations = 0, rebalances = 0;  // rebalances: migrations that moved the planes
  double ghosts = 0;     // per own particle, over all processes, at the last split's end
  double imbalance = 1;  // the most loaded process's work over the mean, at the last migration
  double run_seconds = 0;       // wall time in the runs of steps
  double exchange_seconds = 0;  // of that, the largest process's in the split's calls (its waits included)
};

EngineMaker split_engines(int threads = 0, std::function<void(const SplitReport&)> report = {});
// On every other process: serves process 0's SplitEngines until finish_split.
void serve_split();
// On process 0, at the end, however the run ended: the others return from serve_split.
void finish_split();

}  // namespace centridem::parallel
