// `centridem validate single-particle`: the rotating-frame check of the study's Fig. 4.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "command.hpp"
#include "centridem/io/outputs.hpp"
#include "centridem/scenario/single_particle.hpp"

namespace fs = std::filesystem;

namespace centridem::app {

namespace {

int cmd_validate_single(const fs::path& out) {
  fs::create_directories(out);
  for (bool counter : {false, true}) {
    scenario::SingleParticleSetup setup;
    setup.counter_rotating = counter;
    setup.duration = counter ? 10 * 2 * std::numbers::pi / setup.omega : 1.0;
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
  run_plot_script("plot_single_particle.py", out.string());
  fmt::print("plot: {}\n", (out / "single-particle.png").string());
  return 0;
}

}  // namespace

Action add_validate_command(CLI::App& cli) {
  auto out = std::make_shared<fs::path>("runs/validate");
  auto* validate = cli.add_subcommand("validate", "validation cases with known answers");
  validate->require_subcommand(1);
  auto* single = validate->add_subcommand("single-particle", "one particle in the rotating frame (study Fig. 4)");
  single->add_option("--out", *out, "output folder");
  return [out, single]() -> int { return *single ? cmd_validate_single(*out) : -1; };
}

}  // namespace centridem::app
