#pragma once
// What the command line gives a finite experiment (the column collapse, the apparatus) to
// report through: progress, the stop request, snapshots.
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>

#include "centridem/engine/stepper.hpp"
#include "centridem/engine/system.hpp"
#include "centridem/run/loop.hpp"

namespace centridem::scenario {

struct ExperimentOptions {
  std::function<void(const run::Progress&)> progress;
  std::function<bool()> stop_requested;  // obeyed in every phase; nothing is saved
  // Called at t = 0, every output.vtu_interval after it (if > 0) and at the end, with the
  // state (its bodies where they are at s.time: Body::motion).
  std::function<void(const System&)> snapshot;
  // Checkpoints: written at t = 0 (the release), every checkpoint_wall_interval s of wall time
  // at a sample, and at a stop; `resume` continues from `checkpoint` (or from its .prev if it
  // is damaged) on the same bits.
  std::filesystem::path checkpoint;
  double checkpoint_wall_interval = 600;
  bool resume = false;
  // What steps the system; none: the engine alone (parallel::split_engines spreads the run
  // over MPI processes).
  EngineMaker make_engine;
};

// A finite experiment's checkpoints, from ExperimentOptions: `save(file)` writes one.
class Checkpoints {
 public:
  Checkpoints(const ExperimentOptions& opt, std::function<void(const std::filesystem::path&)> save)
      : opt_(opt), save_(std::move(save)) {}
  bool on() const { return !opt_.checkpoint.empty(); }
  // Writes one now (when checkpoints are on).
  void now() {
    if (!on()) return;
    save_(opt_.checkpoint);
    last_ = std::chrono::steady_clock::now();
  }
  // Writes one if checkpoint_wall_interval of wall time has passed since the last.
  void if_due() {
    if (on() && std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count() > opt_.checkpoint_wall_interval)
      now();
  }
  // A phase's on_stop: a checkpoint, and what to tell the user (`where`: "t = 0.12 s of the
  // experiment"); none without checkpoints.
  std::function<std::string(long long)> on_stop(std::function<std::string()> where) {
    if (!on()) return {};
    return [this, where = std::move(where)](long long) {
      now();
      return "interrupted at " + where() + "; checkpoint written";
    };
  }

 private:
  const ExperimentOptions& opt_;
  std::function<void(const std::filesystem::path&)> save_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace centridem::scenario
