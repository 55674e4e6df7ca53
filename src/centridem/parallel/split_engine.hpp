#pragma once
// A scenario's run over the processes of mpirun: process 0 runs the scenario as it would
// alone, on the whole system, through a SplitEngine; every other process serves it
// (serve_split) until process 0 is done (finish_split). Each request is collective: a
// SplitEngine's steps are the split's (parallel/domain.hpp) on every process, after which
// the whole state is gathered on process 0 (positions, velocities, spins, forces, clock), so
// that its measurements, outputs and checkpoints are the one-process run's. A refresh (the
// scenario changed the state) sends the whole state out again and splits it anew, with the
// contacts' states gathered first. A checkpoint also keeps each process's part
// (Stepper::split_state), so that a resume at the same process count goes on on the same
// bits. Built without MPI, there is one process and no split.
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
EngineMaker split_engines(int threads = 0);
// On every other process: serves process 0's SplitEngines until finish_split.
void serve_split();
// On process 0, at the end, however the run ended: the others return from serve_split.
void finish_split();

}  // namespace centridem::parallel
