// `centridem run CASE.toml --out DIR`: one chute case, its outputs and a summary.
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <optional>

#include "command.hpp"
#include "centridem/engine/pair_kernel.hpp"
#include "centridem/io/case.hpp"
#include "centridem/io/apparatus_outputs.hpp"
#include "centridem/io/collapse_outputs.hpp"
#include "centridem/io/folder_lock.hpp"
#include "centridem/io/outputs.hpp"
#include "centridem/io/vtu.hpp"
#include "centridem/parallel/split_engine.hpp"
#include "centridem/scenario/apparatus.hpp"
#include "centridem/scenario/column_collapse.hpp"
#include "centridem/study/case_info.hpp"
#include "centridem/study/chute_run.hpp"
#include "centridem/version.hpp"

namespace fs = std::filesystem;

namespace centridem::app {

namespace {

// A progress line: redrawn in place on a terminal; in a log, a line every 5% of the phase
// and at least every minute (the flow phase's 5% of the time limit can take an hour).
class ProgressPrinter {
 public:
  ProgressPrinter() : tty_(isatty(fileno(stderr)) != 0) {}
  void operator()(const run::Progress& p) {
    const double fraction = p.phase_duration > 0 ? std::min(1.0, p.time / p.phase_duration) : 0.0;
    const auto now = std::chrono::steady_clock::now();
    if (p.phase != phase_) {
      phase_ = p.phase;
      phase_start_ = now;
      phase_start_fraction_ = fraction;  // not 0 when a run resumes in the middle of a phase
      next_log_ = 0.0;
      if (tty_) std::fputc('\n', stderr);
    }
    // The rest of the phase at the pace since it began here (the end of the flow phase is
    // the time limit; the steady-state detector usually ends it sooner).
    const double elapsed = std::chrono::duration<double>(now - phase_start_).count();
    const double done = fraction - phase_start_fraction_;
    const std::string eta = done > 0 ? fmt::format("{:6.0f} s", elapsed * (1 - fraction) / done) : "     ? s";
    std::string line = p.unit == "s" ? fmt::format("{:<12} t = {:8.4f} s of {:g} s  {:5.1f}%  {:9.3g} steps/s  ETA {}",
                                                   p.phase, p.time, p.phase_duration, 100 * fraction,
                                                   p.steps_per_second, eta)
                                     : fmt::format("{:<12} {:.0f} of {:.0f} {}  {:5.1f}%  ETA {}", p.phase, p.time,
                                                   p.phase_duration, p.unit, 100 * fraction, eta);
    for (const run::Reading& r : p.readings) line += fmt::format("  {} = {:.4g} {}", r.name, r.value, r.unit);
    if (tty_) {
      fmt::print(stderr, "\r{}", line);
    } else if (fraction >= next_log_ || now - last_log_ >= log_every) {
      fmt::print(stderr, "{}\n", line);
      next_log_ = fraction + 0.05;
      last_log_ = now;
    }
  }
  ~ProgressPrinter() {
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  bool tty_;
  std::string phase_;
  std::chrono::steady_clock::time_point phase_start_{};
  double phase_start_fraction_ = 0.0;
  double next_log_ = 0.0;
  std::chrono::steady_clock::time_point last_log_{};
  static constexpr std::chrono::seconds log_every{60};
};

std::atomic<bool> stop_signal{false};
extern "C" void on_stop_signal(int) { stop_signal = true; }

// The VTU snapshots of a run: the particles' series (snapshots.pvd) and one series per body
// (NAME.pvd; an empty surface once the body is gone), under vtu/.
class SnapshotWriter {
 public:
  // Resumed, it goes on from the snapshots the run wrote before its stop.
  SnapshotWriter(const fs::path& out, bool resume)
      : out_(out), particles_(resume ? io::PvdCollection::continued(out / "snapshots.pvd") : io::PvdCollection(out / "snapshots.pvd")),
        resume_(resume) {}
  void operator()(const System& s) {
    const std::size_t k = particles_.entries().size();
    fs::create_directories(out_ / "vtu");
    const fs::path rel = fmt::format("vtu/snapshot-{:06d}.vtu", k);
    io::write_vtu(out_ / rel, s.particles, s.time, io::build_stamp());
    particles_.add(s.time, rel);
    particles_.write();
    if (bodies_.empty())
      for (const Body& b : s.bodies) {
        const fs::path pvd = out_ / fmt::format("{}.pvd", b.name);
        bodies_.push_back(resume_ ? io::PvdCollection::continued(pvd) : io::PvdCollection(pvd));
      }
    for (std::size_t i = 0; i < s.bodies.size(); ++i) {
      const Body& b = s.bodies[i];
      const fs::path body_rel = fmt::format("vtu/{}-{:06d}.vtu", b.name, k);
      io::write_surface_vtu(out_ / body_rel, b.motion.present(s.time) ? b.surface : geometry::Mesh{},
                            b.motion.displacement(s.time), s.time, io::build_stamp());
      bodies_[i].add(s.time, body_rel);
      bodies_[i].write();
    }
  }

 private:
  fs::path out_;
  io::PvdCollection particles_;
  std::vector<io::PvdCollection> bodies_;
  bool resume_;
};

// Under mpirun with more than one process: the engines of a run split over them, said with
// how to stop it (mpirun does not pass Ctrl-C on: a clean stop is a signal to process 0).
EngineMaker split_if_launched(const io::Case& c) {
  const parallel::SplitWorld world = parallel::split_world();
  if (world.size <= 1) return {};
  fmt::print("split over {} processes (mpirun); to stop with a checkpoint: kill -TERM {}\n", world.size, ::getpid());
  std::fflush(stdout);
  return parallel::split_engines(static_cast<int>(c.run.threads), [](const parallel::SplitReport& r) {
    if (r.steps == 0) return;
    fmt::print("\nsplit over {} processes, bricks {}x{}x{} ({} split{} of the whole): {} migrations in {} steps, {} "
               "moving the planes; ghosts {:.1f}% of the particles, work imbalance {:.3f} at the last migration; "
               "{:.0f}% of the steps' wall time in the split's exchanges and waits\n",
               r.processes, r.bricks[0], r.bricks[1], r.bricks[2], r.splits, r.splits == 1 ? "" : "s", r.migrations,
               r.steps, r.rebalances, 100 * r.ghosts, r.imbalance,
               r.run_seconds > 0 ? 100 * r.exchange_seconds / r.run_seconds : 0.0);
    std::fflush(stdout);
  });
}

// The command that resumes the run in `out`, with the launcher it was started with.
std::string resume_command(const fs::path& out) {
  const parallel::SplitWorld world = parallel::split_world();
  return (world.size > 1 ? fmt::format("mpirun -np {} ", world.size) : std::string()) + "centridem run --resume " +
         out.string();
}

// Progress, the stop signals, the checkpoints and (with output.vtu_interval > 0) the
// snapshots of a finite experiment.
scenario::ExperimentOptions experiment_options(const io::Case& c, const fs::path& out, ProgressPrinter& printer,
                                               bool resume, double checkpoint_interval) {
  scenario::ExperimentOptions opt;
  opt.progress = [&printer](const run::Progress& p) { printer(p); };
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  opt.stop_requested = [] { return stop_signal.load(); };
  if (c.output.vtu_interval > 0) {
    auto writer = std::make_shared<SnapshotWriter>(out, resume);
    opt.snapshot = [writer](const System& s) { (*writer)(s); };
  }
  opt.checkpoint = out / "checkpoint.bin";
  opt.checkpoint_wall_interval = checkpoint_interval;
  opt.resume = resume;
  opt.make_engine = split_if_launched(c);
  return opt;
}

// A stopped finite experiment: how to resume it, or that there is nothing to resume from.
int report_interruption(const run::Interrupted& e, const fs::path& out, const fs::path& checkpoint) {
  if (fs::exists(checkpoint))
    fmt::print(stderr, "\n{}\nresume with: {}\n", e.what(), resume_command(out));
  else
    fmt::print(stderr, "\n{}\nno checkpoint yet (the first is written at t = 0, after the settling): run the case "
                       "again to start over\n", e.what());
  return exit_interrupted;
}

// A column collapse (run.experiment = "column-collapse"): its outputs and snapshots.
int run_collapse_case(const io::Case& c, const fs::path& out, bool resume, double checkpoint_interval) {
  ProgressPrinter printer;
  const scenario::ExperimentOptions opt = experiment_options(c, out, printer, resume, checkpoint_interval);
  scenario::CollapseResult r;
  try {
    r = scenario::run_collapse(c, opt);
  } catch (const study::BlowUp& e) {
    fmt::print(stderr, "\nerror: the run blew up: {}\n", e.what());
    return 1;
  } catch (const run::Interrupted& e) {
    return report_interruption(e, out, opt.checkpoint);
  }
  io::write_collapse_outputs(out, c, r);
  if (c.output.plots) run_plot_script("plot_collapse.py", out.string());
  const double d = r.layout.diameter;
  fmt::print("\nsummary (column collapse, {} gate, {} floor, N = {:g}, {}):\n", c.collapse.gate, c.collapse.floor,
             c.field.N, c.contact.model);
  fmt::print("  column: L0 = {:.1f} d, H0 = {:.1f} d (a = {:.3f}; {:g} asked), {} particles, settled in {:.3f} s{}\n",
             r.layout.column_length / d, r.H0 / d, r.aspect_ratio, c.collapse.aspect_ratio, r.flowing_particles,
             r.settle_time, r.settled ? "" : " (NOT settled: run.settle_max_time reached)");
  fmt::print("  deposit after {:.3f} s ({}): L_inf = {:.1f} d, H_inf = {:.1f} d\n", r.final_time,
             r.at_rest ? "at rest" : "NOT at rest: collapse.max_time reached", r.runout_length / d, r.final_height / d);
  fmt::print("  (L_inf - L0)/L0 = {:.3f} (Lube et al. 2005: {:.3f}), H_inf/L0 = {:.3f}\n", r.runout, r.lube_runout,
             r.height_ratio);
  fmt::print("  {:.3g} particle-steps/s, wall time {:.1f} s\n", r.particle_steps_per_second, r.wall_time);
  fmt::print("outputs in {}/ (summary.json, timeseries.csv, profiles.csv, case.toml{}{})\n", out.string(),
             c.output.plots ? ", collapse.png" : "", c.output.vtu_interval > 0 ? ", snapshots.pvd, one NAME.pvd per body" : "");
  return 0;
}

// An apparatus (run.experiment = "apparatus"): its outputs and snapshots.
int run_apparatus_case(const io::Case& c, const fs::path& out, bool resume, double checkpoint_interval) {
  ProgressPrinter printer;
  const scenario::ExperimentOptions opt = experiment_options(c, out, printer, resume, checkpoint_interval);
  scenario::ApparatusResult r;
  try {
    r = scenario::run_apparatus(c, opt);
  } catch (const run::Interrupted& e) {
    return report_interruption(e, out, opt.checkpoint);
  }
  io::write_apparatus_outputs(out, c, r);
  if (c.output.plots) run_plot_script("plot_apparatus.py", out.string());
  fmt::print("\nsummary (apparatus, {}, N = {:g}, {}):\n", scenario_name(c.field.scenario), c.field.N, c.contact.model);
  fmt::print("  {} particles filled{}, {} poured, {} removed, {} left after {:.3f} s\n", r.filled,
             r.filled == 0 || !c.apparatus.settle ? ""
             : r.settled ? fmt::format(" and settled in {:.3f} s", r.settle_time)
                         : " (NOT settled: run.settle_max_time reached)",
             r.poured, r.removed, r.final_particles, r.final_time);
  for (std::size_t k = 0; k < r.bodies.size(); ++k) {
    const Vec3 f = r.timeseries.back().force[k];
    fmt::print("  {}: largest force {:.4g} N, last ({:.4g}, {:.4g}, {:.4g}) N\n", r.bodies[k],
               scenario::peak_force(r, k).force, f.x, f.y, f.z);
  }
  fmt::print("  {:.3g} particle-steps/s, wall time {:.1f} s\n", r.particle_steps_per_second, r.wall_time);
  fmt::print("outputs in {}/ (summary.json, timeseries.csv, case.toml{}{})\n", out.string(),
             c.output.plots ? ", timeseries.png" : "", c.output.vtu_interval > 0 ? ", snapshots.pvd, one NAME.pvd per body" : "");
  return 0;
}

int cmd_run(fs::path case_file, const std::vector<std::string>& sets, fs::path out, bool force,
            const fs::path& resume_dir, double checkpoint_interval, double checkpoint_every) {
  // Under mpirun: process 0 runs the case, split over all processes; the others serve it.
  const parallel::SplitWorld world = parallel::split_world();
  if (world.rank != 0) {
    // A stop request is process 0's to handle (it writes the checkpoint, with the others'
    // help); mpirun sends it to every process.
    std::signal(SIGINT, SIG_IGN);
    std::signal(SIGTERM, SIG_IGN);
    parallel::serve_split();
    return 0;
  }
  struct Finish {
    bool split;
    ~Finish() {
      if (split) parallel::finish_split();
    }
  } finish{world.size > 1};
  const bool resume = !resume_dir.empty();
  if (resume) {
    // The case as it was run, written at the start: overrides were applied then.
    if (!sets.empty() || !case_file.empty())
      throw io::CaseError("--resume takes the case from DIR/case.toml: give no case file and no --set");
    out = resume_dir;
    case_file = out / "case.toml";
    if (!fs::exists(out / "checkpoint.bin"))
      throw io::CaseError(fmt::format("{}: no checkpoint.bin to resume from", out.string()));
  } else if (case_file.empty()) {
    throw io::CaseError("run: give a case file (or --resume DIR)");
  }
  const io::Case c = io::load_case(case_file, sets);
  // Held to the end of the run: a second run in this folder (--force, --resume, a sweep's)
  // is refused before it writes anything. Taken before the folder's other checks, so that a
  // run in a busy folder is told who is busy there.
  std::optional<io::FolderLock> lock;
  if (fs::is_directory(out)) lock.emplace(out, io::run_lock_name, "run");
  if (!resume) {
    try {
      io::prepare_output_folder(out, force);
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return exit_bad_input;
    }
  }
  if (!lock) lock.emplace(out, io::run_lock_name, "run");
  if (!resume) io::write_case_file(out / "case.toml", c);
  if (c.run.experiment == "column-collapse")
    fmt::print("centridem {}: {} (column collapse, N = {:g}; contact kernel {})\n", version, case_file.string(), c.field.N,
               kernel::isa_name(kernel::best_isa()));
  else if (c.run.experiment == "apparatus")
    fmt::print("centridem {}: {} (apparatus, {} bodies, {} regions, N = {:g}; contact kernel {})\n", version,
               case_file.string(), c.bodies.size(), c.regions.size(), c.field.N, kernel::isa_name(kernel::best_isa()));
  else
    fmt::print("centridem {}: {} ({} flowing particles, {}, N = {:g}; contact kernel {})\n", version,
               case_file.string(), c.domain.flowing_particles, scenario_name(c.field.scenario), c.field.N,
               kernel::isa_name(kernel::best_isa()));
  if (!resume) {
    // What `centridem info` estimates, so that a case that would run for a year says so
    // before it starts rather than sitting silently in its compaction.
    const study::WallTimeEstimate w = study::estimate_wall_time(c);
    fmt::print("estimated wall time {} to {} ({:.3g} particle-steps/s on this host; `centridem info` has the detail){}\n",
               study::duration_text(w.seconds_min), study::duration_text(w.seconds_max), w.particle_steps_per_second,
               world.size > 1 ? fmt::format("\n  (for one process: over {} it is shorter, by less than {}x; "
                                            "docs/performance.md has what a split gains)", world.size, world.size)
                              : "");
    std::fflush(stdout);
    if (w.seconds_min > 86400)
      fmt::print(stderr, "warning: this run will take more than a day ({} at the least). If that is not meant, "
                         "check material.stiffness and run.dt_fraction (the time step), run.settle_max_time and "
                         "the run's time limits; Ctrl-C stops it cleanly.\n", study::duration_text(w.seconds_min));
    else if (w.seconds_max > 86400)
      fmt::print(stderr, "warning: this run may take more than a day (up to {}, if the settling and the run go to "
                         "their time limits).\n", study::duration_text(w.seconds_max));
  }
  std::fflush(stdout);
  if (c.run.experiment == "column-collapse") return run_collapse_case(c, out, resume, checkpoint_interval);
  if (c.run.experiment == "apparatus") return run_apparatus_case(c, out, resume, checkpoint_interval);
  study::RunOptions opt;
  opt.make_engine = split_if_launched(c);
  ProgressPrinter printer;
  opt.progress = [&](const run::Progress& p) { printer(p); };
  if (c.run.packing.empty()) opt.packing_cache = out / "packing.bin";
  opt.final_state = out / "state.bin";
  opt.checkpoint = out / "checkpoint.bin";
  opt.checkpoint_wall_interval = checkpoint_interval;
  opt.checkpoint_time_interval = checkpoint_every;
  opt.resume = resume;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  opt.stop_requested = [] { return stop_signal.load(); };
  SnapshotWriter snapshots(out, resume);
  opt.snapshot = [&](const System& s) { snapshots(s); };
  study::ChuteResult r;
  try {
    r = study::run_chute(c, opt);
  } catch (const study::BlowUp& e) {
    fmt::print(stderr, "\nerror: the run blew up: {}\nthe last good checkpoint is {}\n", e.what(),
               (out / "checkpoint.bin").string());
    return 1;
  } catch (const run::Interrupted& e) {
    if (fs::exists(out / "checkpoint.bin"))
      fmt::print(stderr, "\n{}\nresume with: {}\n", e.what(), resume_command(out));
    else
      fmt::print(stderr, "\n{}\nno checkpoint yet (one is written when the flow starts): run the case again to "
                         "start over\n", e.what());
    return exit_interrupted;
  }
  io::write_run_outputs(out, c, r);
  if (c.output.plots) run_plot_script("plot_run.py", out.string());
  const double d = c.material.diameter;
  fmt::print("\nsummary ({}):\n", scenario_name(c.field.scenario));
  fmt::print("  H0 = {:.2f} d, h = {:.2f} d, phi* = {:.4f}\n", r.H0 / d, r.flow.h / d, r.flow.phi_star);
  fmt::print("  measured over {:g} s from t = {:.4f} s: {}\n", c.run.measure_time, r.steady_time,
             study::measurement_start_text(c, r));
  fmt::print("  surface velocity u(h) = {:.5g} m/s, u* = {:.5g} m/s, Fr = {:.4g}\n", r.surface_velocity, r.u_star, r.froude);
  fmt::print("  f_b/(m N g) = {:.4f}, mu_eff = {:.4f} (tan zeta = {:.4f})\n", r.basal_force_ratio, r.mu_eff,
             std::tan(c.field.slope_deg * std::numbers::pi / 180));
  fmt::print("  I_fit ({}) = {:.4g} +/- {:.2g}, R^2 = {:.4f}\n", r.headline_fit.model, r.headline_fit.I,
             r.headline_fit.I_error, r.headline_fit.r2);
  fmt::print("  {:.3g} particle-steps/s, wall time {:.1f} s\n", r.particle_steps_per_second, r.wall_time);
  fmt::print("outputs in {}/ (summary.json, profiles.csv, timeseries.csv, case.toml{})\n", out.string(),
             c.output.plots ? ", profiles.png, timeseries.png" : "");
  return 0;
}

}  // namespace

Action add_run_command(CLI::App& cli) {
  struct Options {
    fs::path case_file, out = "runs/out", resume;
    std::vector<std::string> sets;
    bool force = false;
    double checkpoint_interval = 600, checkpoint_every = 0;
  };
  auto o = std::make_shared<Options>();
  auto* run = cli.add_subcommand("run", "run a chute case");
  run->add_option("case", o->case_file, "case file (TOML)")->check(CLI::ExistingFile);
  run->add_option("--out", o->out, "output folder (refused if not empty, unless --force)");
  run->add_option("--set", o->sets, "override a key: --set field.N=20 (repeatable)");
  run->add_flag("--force", o->force, "overwrite the results in a non-empty output folder");
  run->add_option("--resume", o->resume, "continue the interrupted run in this folder from its checkpoint")
      ->check(CLI::ExistingDirectory);
  run->add_option("--checkpoint-interval", o->checkpoint_interval, "wall seconds between checkpoints (default 600)")
      ->check(seconds_check(false));
  run->add_option("--checkpoint-every", o->checkpoint_every,
                  "also a checkpoint every this many seconds of simulated time (default: off)")
      ->check(seconds_check(false));
  return [o, run]() -> int {
    return *run ? cmd_run(o->case_file, o->sets, o->out, o->force, o->resume, o->checkpoint_interval,
                          o->checkpoint_every) : -1;
  };
}

int run_plot_script(const char* script, const std::string& folder) {
  const fs::path tool = fs::path(CENTRIDEM_SOURCE_DIR) / "tools" / script;
  const std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}'", tool.string(), folder);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) fmt::print(stderr, "warning: plotting failed ({}); the data files are complete\n", cmd);
  return rc;
}

}  // namespace centridem::app
