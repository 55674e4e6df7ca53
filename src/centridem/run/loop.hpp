#pragma once
// The one step loop every scenario's phases run in (placement aside, which has no steps):
// the engine stepped in chunks cut at its observers' events, with a progress report and a
// look at the stop request (SIGINT/SIGTERM) at least every progress_interval of wall time,
// whatever the phase and however small the time step. A scenario is a sequence of phases,
// each a set of observers: measurements, samples, snapshots, checkpoints and stop conditions.
#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "centridem/engine/stepper.hpp"

namespace centridem::run {

// One figure of a progress line: "u_surface" 1.23 "m/s".
struct Reading {
  std::string name;
  double value;
  std::string unit;
};

struct Progress {
  std::string phase;         // "compaction", "flow", "measurement", ...
  double time;               // s simulated in this phase
  double phase_duration;     // s expected for this phase (an upper bound while waiting)
  double steps_per_second;
  std::vector<Reading> readings;
  std::string unit = "s";    // of time and phase_duration ("particles" while placing them)
};

// Thrown when a stop was requested; the message says where and what was saved.
struct Interrupted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Sees the state at its events: phase steps k (the state after k steps of the phase).
class Observer {
 public:
  virtual ~Observer() = default;
  // The first phase step after k at which it wants to see the state.
  virtual long long next_event(long long k) const = 0;
  // At its event k. False ends the phase (a stop condition that holds).
  virtual bool observe(long long k) = 0;
};

// An observer made of two functions: `next` gives its next event after k, `at` is called
// there (and returns whether the phase goes on).
class Events final : public Observer {
 public:
  Events(std::function<long long(long long)> next, std::function<bool(long long)> at)
      : next_(std::move(next)), at_(std::move(at)) {}
  long long next_event(long long k) const override { return next_(k); }
  bool observe(long long k) override { return at_(k); }

 private:
  std::function<long long(long long)> next_;
  std::function<bool(long long)> at_;
};

// Events every `interval` phase steps (k = interval, 2 interval, ...).
inline Events every(long long interval, std::function<bool(long long)> at) {
  const long long n = interval < 1 ? 1 : interval;
  return Events([n](long long k) { return (k / n + 1) * n; }, std::move(at));
}

struct Phase {
  std::string name;
  double expected_duration = 0;  // s of simulated time, for the progress line
  long long max_steps = 0;       // it ends after this many phase steps at the latest
  long long first_step = 0;      // phase steps already done (a phase resumed from a checkpoint)
  std::vector<Observer*> observers;
  // The phase's clock (s), for the progress line; without it, phase steps times dt.
  std::function<double()> elapsed;
  // The figures of its progress line (the last sample's, typically).
  std::function<std::vector<Reading>()> readings;
  // The phase steps after which progress is reported, beside one every progress_interval of
  // wall time (a scenario's samples, say); without it, only those.
  std::function<bool(long long k)> report_at;
  // A stop was requested after phase step k: save what lets the run resume (a checkpoint)
  // and return what to tell the user about it. Without it the phase stops with nothing saved.
  std::function<std::string(long long k)> on_stop;
};

struct Hooks {
  std::function<void(const Progress&)> progress;
  std::function<bool()> stop_requested;
  double progress_interval = 2.0;  // s of wall time between two looks at progress and stop
};

class Loop {
 public:
  Loop(Stepper& engine, Hooks hooks) : engine_(engine), hooks_(std::move(hooks)) {}

  // Steps the engine through the phase until an observer ends it or max_steps; returns the
  // phase steps done. The chunks between events are cut by wall time only for the progress
  // report and the stop request, which read the state and change nothing: the run's bits do
  // not depend on how fast the host was. Throws Interrupted on a stop request.
  long long run(Phase& phase);

  // s of wall time spent inside Engine::run, all phases.
  double step_time() const { return step_time_; }
  Stepper& engine() { return engine_; }

 private:
  void report(const Phase&, long long k, double steps_per_second) const;
  double phase_time(const Phase&, long long k) const;  // s: phase.elapsed(), or k dt

  Stepper& engine_;
  Hooks hooks_;
  double step_time_ = 0;
};

}  // namespace centridem::run
