// The `centridem` command: thin subcommands over library calls.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "centridem/io/case.hpp"
#include "centridem/io/outputs.hpp"
#include "centridem/io/vtu.hpp"
#include "centridem/study/case_info.hpp"
#include "centridem/scenario/single_particle.hpp"
#include "centridem/study/chute_run.hpp"
#include "centridem/version.hpp"

namespace fs = std::filesystem;
using namespace centridem;

namespace {

// Exit codes: 0 success, 1 run-time failure, 2 bad input (nothing was written).
constexpr int exit_bad_input = 2;

// A progress line: redrawn in place on a terminal, a line every 5% in a log.
class ProgressPrinter {
 public:
  ProgressPrinter() : tty_(isatty(fileno(stderr)) != 0) {}
  void operator()(const study::Progress& p) {
    const double fraction = p.phase_duration > 0 ? std::min(1.0, p.time / p.phase_duration) : 0.0;
    const auto now = std::chrono::steady_clock::now();
    if (p.phase != phase_) {
      phase_ = p.phase;
      phase_start_ = now;
      next_log_ = 0.0;
      if (tty_) std::fputc('\n', stderr);
    }
    const double elapsed = std::chrono::duration<double>(now - phase_start_).count();
    const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0.0;
    const std::string line =
        fmt::format("{:<12} t = {:8.4f} s of {:g} s  {:5.1f}%  {:9.3g} steps/s  ETA {:6.0f} s  u_surface = {:.4g} m/s  KE = {:.3g} J",
                    p.phase, p.time, p.phase_duration, 100 * fraction, p.steps_per_second, eta, p.surface_velocity,
                    p.kinetic_energy);
    if (tty_) {
      fmt::print(stderr, "\r{}", line);
    } else if (fraction >= next_log_) {
      fmt::print(stderr, "{}\n", line);
      next_log_ = fraction + 0.05;
    }
  }
  ~ProgressPrinter() {
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  bool tty_;
  std::string phase_;
  std::chrono::steady_clock::time_point phase_start_{};
  double next_log_ = 0.0;
};

int run_plots(const fs::path& script, const fs::path& dir) {
  const fs::path tool = fs::path(CENTRIDEM_SOURCE_DIR) / "tools" / script;
  const std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}'", tool.string(), dir.string());
  const int rc = std::system(cmd.c_str());
  if (rc != 0) fmt::print(stderr, "warning: plotting failed ({}); the data files are complete\n", cmd);
  return rc;
}

int cmd_run(const fs::path& case_file, const std::vector<std::string>& sets, const fs::path& out, bool force) {
  const io::Case c = io::load_case(case_file, sets);
  try {
    io::prepare_output_folder(out, force);
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return exit_bad_input;
  }
  fmt::print("centridem {}: {} ({} flowing particles, {}, N = {:g})\n", version, case_file.string(),
             c.domain.flowing_particles, scenario_name(c.field.scenario), c.field.N);
  std::fflush(stdout);
  study::RunOptions opt;
  ProgressPrinter printer;
  opt.progress = [&](const study::Progress& p) { printer(p); };
  if (c.run.packing.empty()) opt.packing_cache = out / "packing.bin";
  opt.final_state = out / "state.bin";
  io::PvdCollection pvd(out / "snapshots.pvd");
  opt.snapshot = [&](const System& s) {
    const fs::path rel = fmt::format("vtu/snapshot-{:06d}.vtu", pvd.entries().size());
    fs::create_directories(out / "vtu");
    io::write_vtu(out / rel, s.particles, s.time, io::build_stamp());
    pvd.add(s.time, rel);
    pvd.write();
  };
  const study::ChuteResult r = study::run_chute(c, opt);
  io::write_run_outputs(out, c, r);
  if (c.output.plots) run_plots("plot_run.py", out);
  const double d = c.material.diameter;
  fmt::print("\nsummary ({}):\n", scenario_name(c.field.scenario));
  fmt::print("  H0 = {:.2f} d, h = {:.2f} d, phi* = {:.4f}\n", r.H0 / d, r.flow.h / d, r.flow.phi_star);
  fmt::print("  steady: {} at t = {:.4f} s; measured over {:g} s\n", r.steady ? "yes" : "NO (max_flow_time reached)",
             r.steady_time, c.run.measure_time);
  fmt::print("  surface velocity u(h) = {:.5g} m/s, u* = {:.5g} m/s, Fr = {:.4g}\n", r.surface_velocity, r.u_star, r.froude);
  fmt::print("  f_b/(m N g) = {:.4f}, mu_eff = {:.4f} (tan zeta = {:.4f})\n", r.basal_force_ratio, r.mu_eff,
             std::tan(c.field.slope_deg * M_PI / 180));
  fmt::print("  I_fit ({}) = {:.4g} +/- {:.2g}, R^2 = {:.4f}\n", r.headline_fit.model, r.headline_fit.I,
             r.headline_fit.I_error, r.headline_fit.r2);
  fmt::print("  {:.3g} particle-steps/s, wall time {:.1f} s\n", r.particle_steps_per_second, r.wall_time);
  fmt::print("outputs in {}/ (summary.json, profiles.csv, timeseries.csv, case.toml{})\n", out.string(),
             c.output.plots ? ", profiles.png, timeseries.png" : "");
  return 0;
}

int cmd_validate_single(const fs::path& out) {
  fs::create_directories(out);
  for (bool counter : {false, true}) {
    scenario::SingleParticleSetup setup;
    setup.counter_rotating = counter;
    setup.duration = counter ? 10 * 2 * M_PI / setup.omega : 1.0;
    const auto rows = scenario::run_single_particle(setup);
    std::string s = fmt::format("# {}\n# omega = {:g} rad/s, sense = {:+d}, r0 = {:g} m, box side {:g} m, mu_w = {:g}; "
                                "x, y relative to the axis; a_*_r over omega^2 r0\n",
                                io::build_stamp(), setup.omega, setup.sense, setup.r0, setup.box_side,
                                setup.wall_friction);
    s += "t,x,y,r,a_cf_r,a_co_r\n";
    for (const auto& r : rows) s += fmt::format("{:.6g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", r.t, r.x, r.y, r.r, r.a_cf_r, r.a_co_r);
    const fs::path file = out / (counter ? "single-particle-counter.csv" : "single-particle-rest.csv");
    io::write_file_atomic(file, s);
    const auto& last = rows.back();
    fmt::print("{}: {} samples to t = {:.3f} s; final r/r0 = {:.6f}\n", file.string(), rows.size(), last.t,
               last.r / setup.r0);
  }
  run_plots("plot_single_particle.py", out);
  fmt::print("plot: {}\n", (out / "single-particle.png").string());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"centridem: DEM granular chute flows in a centrifuge's rotating frame"};
  app.set_version_flag("--version", fmt::format("centridem {} (commit {})", version, git_commit));
  app.require_subcommand(1);

  fs::path case_file, out = "runs/out";
  std::vector<std::string> sets;
  bool force = false;
  auto* run = app.add_subcommand("run", "run a chute case");
  run->add_option("case", case_file, "case file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("--out", out, "output folder (refused if not empty, unless --force)");
  run->add_option("--set", sets, "override a key: --set field.N=20 (repeatable)");
  run->add_flag("--force", force, "overwrite the results in a non-empty output folder");

  auto* info = app.add_subcommand("info", "derived quantities of a case, and an estimated wall time");
  info->add_option("case", case_file, "case file (TOML)")->required()->check(CLI::ExistingFile);
  info->add_option("--set", sets, "override a key (repeatable)");
  bool no_calibration = false;
  info->add_flag("--no-calibration", no_calibration, "skip the short timing run");

  auto* validate = app.add_subcommand("validate", "validation cases with known answers");
  validate->require_subcommand(1);
  auto* single = validate->add_subcommand("single-particle", "one particle in the rotating frame (study Fig. 4)");
  fs::path validate_out = "runs/validate";
  single->add_option("--out", validate_out, "output folder");

  auto* keys = app.add_subcommand("keys", "list every case-file key (unit, default, allowed range)");
  bool markdown = false;
  keys->add_flag("--markdown", markdown, "as the Markdown tables of docs/case-file.md");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*run) return cmd_run(case_file, sets, out, force);
    if (*info) {
      const io::Case c = io::load_case(case_file, sets);
      fmt::print("{}", study::case_info_text(c, !no_calibration));
      return 0;
    }
    if (*single) return cmd_validate_single(validate_out);
    if (*keys) {
      if (markdown) {
        fmt::print("{}", io::case_keys_markdown());
      } else {
        for (const auto& k : io::case_keys())
          fmt::print("{:<28} {:<8} {:<7} default {:<24} allowed {}\n", k.key, k.type, k.unit, k.default_value, k.range);
      }
      return 0;
    }
  } catch (const io::CaseError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return exit_bad_input;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
