#include "centridem/study/case_info.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "centridem/contact/contact_law.hpp"
#include "centridem/core/constants.hpp"
#include "centridem/parallel/bricks.hpp"
#include "centridem/scenario/apparatus.hpp"
#include "centridem/scenario/chute.hpp"
#include "centridem/scenario/column_collapse.hpp"
#include "centridem/theory/mu_i.hpp"

namespace centridem::study {

double memory_per_particle_bytes(double list_entries, int threads) {
  const double particles = 19 * 8 + 1 + 4;  // 19 double arrays, the fixed flag, the id
  const double grid = 4 * 8 + 4 + 4 + 1;     // its copies of x, y, z, radius; cell, member, flag
  // Positions at the list's build and at the shortlists', their two profiles' offsets, the
  // sphere records, the list's offsets.
  const double references = 3 * 8 + 3 * 8 + 2 * 3 * 8 + 4 * 8 + 4;
  // Per entry: owner, partner and damping scale in the list and again in the shortlists, and
  // the build's scratch partner.
  const double per_entry = 2 * (4 + 4 + 8) + 4;
  return particles + grid + references + per_entry * list_entries + 6 * 8 * threads;
}

namespace {

bool finite_experiment(const io::Case& c) { return c.run.experiment != "chute"; }

constexpr double settled_fraction_guess = 0.6;

// The chute's settled height: the flowing volume at the solid fraction guessed (measured at
// run time).
double settled_height_estimate(const io::Case& c) {
  const double d = c.material.diameter, p = c.material.polydispersity;
  const double volume = c.domain.flowing_particles * std::numbers::pi / 6 * d * d * d * (1 + p * p);
  return volume / (settled_fraction_guess * c.domain.length_x_d * d * c.domain.length_z_d * d);
}

// The finite experiments' settling: from the free fall of their placement to run.settle_max_time.
double settle_free_fall(const io::Case& c) {
  const double g = c.field.N * standard_gravity;
  if (c.run.experiment == "column-collapse") {
    const auto l = scenario::collapse_layout(c);
    return std::sqrt(2 * (l.fill_top - l.floor_top) / g);
  }
  if (!c.apparatus.settle) return 0.0;
  return std::sqrt(2 * (c.apparatus.hi[1] - c.apparatus.lo[1]) / g);
}

System built_sample(const io::Case& c) {
  if (c.run.experiment == "column-collapse") return scenario::build_collapse(c);
  if (c.run.experiment == "apparatus") return scenario::build_apparatus(c);
  return scenario::build_chute(c);
}

}  // namespace

RunCost run_cost(const io::Case& c) {
  const double dt = scenario::case_time_step(c);
  if (finite_experiment(c)) {
    const bool collapse = c.run.experiment == "column-collapse";
    const bool settles = collapse || c.apparatus.settle;
    const double settle_min = settles ? std::min(settle_free_fall(c), c.run.settle_max_time) : 0.0;
    const double settle_max = settles ? c.run.settle_max_time : 0.0;
    // A collapse stops once at rest, at the latest at collapse.max_time; an apparatus runs to its end.
    const double run_min = collapse ? 0.0 : c.apparatus.end_time;
    const double run_max = collapse ? c.collapse.max_time : c.apparatus.end_time;
    return {(settle_min + run_min) / dt, (settle_max + run_max) / dt};
  }
  const auto layout = scenario::chute_layout(c);
  const double g = standard_gravity * std::cos(scenario::slope_radians(c));
  const double free_fall = std::sqrt(2 * (layout.fill_top - layout.base_top) / g);
  const double flow_time = (c.run.steady == "fixed" ? c.run.steady_time : c.run.max_flow_time) + c.run.measure_time;
  const double compaction_min = c.run.packing.empty() ? std::min(free_fall, c.run.settle_max_time) : 0.0;
  const double compaction_max = c.run.packing.empty() ? c.run.settle_max_time : 0.0;
  const double flow_min = c.run.steady == "fixed" ? flow_time : c.run.measure_time;
  return {(compaction_min + flow_min) / dt, (compaction_max + flow_time) / dt};
}

WallTimeEstimate estimate_wall_time(const io::Case& c) {
  if (c.run.threads > 0) omp_set_num_threads(static_cast<int>(c.run.threads));
  System sys = built_sample(c);
  Engine engine(sys, c.run.skin_d * c.material.diameter);
  engine.run(20);
  const long long steps = 200;
  const auto t0 = std::chrono::steady_clock::now();
  engine.run(steps);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double per_step = seconds / steps;
  const RunCost cost = run_cost(c);
  // A pour-only apparatus starts empty: its cost is that of the particles it will hold, unknown here.
  return {per_step, static_cast<double>(sys.particles.size()) * steps / seconds, cost.steps_min * per_step * 1.5,
          cost.steps_max * per_step * 3};
}

std::string duration_text(double seconds) {
  if (seconds < 120) return fmt::format("{:.0f} s", seconds);
  if (seconds < 7200) return fmt::format("{:.0f} min", seconds / 60);
  if (seconds < 2 * 86400) return fmt::format("{:.1f} h", seconds / 3600);
  if (seconds < 2 * 365.25 * 86400) return fmt::format("{:.0f} days", seconds / 86400);
  return fmt::format("{:.2g} years", seconds / (365.25 * 86400));
}

namespace {

std::string material_text(const io::Case& c) {
  const auto& m = c.material;
  const double d = m.diameter, p = m.polydispersity;
  const double tc = io::lightest_pair_collision_time(c);
  const double dt = scenario::case_time_step(c);
  std::string s;
  s += fmt::format("material\n  particle mass       {:.4g} / {:.4g} / {:.4g} kg (d(1-p), d, d(1+p))\n",
                   sphere_mass(0.5 * d * (1 - p), m.density), sphere_mass(0.5 * d, m.density),
                   sphere_mass(0.5 * d * (1 + p), m.density));
  s += fmt::format("  alpha_n             {:.6f} (restitution {:g})\n", contact::damping_ratio_from_restitution(m.restitution),
                   m.restitution);
  s += fmt::format("contact law           {}{}\n", c.contact.model,
                   c.contact.rolling == "none" ? "" : fmt::format(", rolling resistance {} (mu_r = {:g})", c.contact.rolling,
                                                                  c.contact.rolling_friction));
  if (c.contact.model == "hertz-mindlin")
    s += fmt::format("  t_c                 {:.4g} s (lightest pair, Hertzian at the impact speed {:.3g} m/s)\n", tc,
                     io::impact_velocity(c));
  else
    s += fmt::format("  t_c                 {:.4g} s (lightest pair)\n", tc);
  s += fmt::format("  dt                  {:.4g} s = t_c / {:.1f}\n", dt, tc / dt);
  return s;
}

std::string calibration_text(const io::Case& c) {
  const WallTimeEstimate w = estimate_wall_time(c);
  std::string s = fmt::format("  calibration         {:.3g} s per step ({:.3g} particle-steps/s, loose initial placement)\n",
                              w.seconds_per_step, w.particle_steps_per_second);
  s += fmt::format("  wall time estimate  {} to {} (a settled sample has ~3x the contacts)\n", duration_text(w.seconds_min),
                   duration_text(w.seconds_max));
  return s;
}

std::string field_text(const io::Case& c, double radius) {
  std::string s = fmt::format("field {}\n  N                   {:g}\n", scenario_name(c.field.scenario), c.field.N);
  if (c.field.scenario != Scenario::ng) {
    const double omega = std::sqrt(c.field.N * standard_gravity / radius);
    s += fmt::format("  R                   {:.4g} m to the model's reference point\n", radius);
    s += fmt::format("  omega               {:.5g} rad/s ({:.4g} rpm), sense {:+d}\n", omega, omega * 30 / std::numbers::pi,
                     c.field.sense);
  }
  return s;
}

std::string finite_experiment_text(const io::Case& c, bool calibrate) {
  const double d = c.material.diameter;
  std::string s = fmt::format("case {}\n", c.file.string()) + material_text(c);
  double radius = 0;
  if (c.run.experiment == "column-collapse") {
    const auto l = scenario::collapse_layout(c);
    s += fmt::format("column collapse\n  column              L0 = {:g} d, H0 = {:.1f} d aimed at (a = {:g}), {:g} d wide (periodic)\n",
                     l.column_length / d, l.target_height / d, c.collapse.aspect_ratio, l.width / d);
    s += fmt::format("  particles           {} on a {} floor\n", l.particles, c.collapse.floor);
    s += fmt::format("  floor               {:.1f} d from the back wall to the far wall\n", l.floor_length / d);
    radius = scenario::collapse_radius(c);
    s += "  body gate           2 triangles\n";
  } else {
    const auto& a = c.apparatus;
    s += fmt::format("apparatus\n  box                 {:.4g} x {:.4g} x {:.4g} m ({:.1f} x {:.1f} x {:.1f} d); faces {} / {} / {}\n",
                     a.hi[0] - a.lo[0], a.hi[1] - a.lo[1], a.hi[2] - a.lo[2], (a.hi[0] - a.lo[0]) / d,
                     (a.hi[1] - a.lo[1]) / d, (a.hi[2] - a.lo[2]) / d, a.boundary[0], a.boundary[1], a.boundary[2]);
    for (std::size_t k = 0; k < c.regions.size(); ++k) {
      const io::RegionSpec& r = c.regions[k];
      s += fmt::format("  region {:<12} {}\n", k + 1,
                       r.kind == "fill"   ? fmt::format("fill, {} particles", r.count)
                       : r.kind == "pour" ? fmt::format("pour, {:g} particles/s from t = {:g} s{}", r.rate, r.start,
                                                        r.count > 0 ? fmt::format(", {} at most", r.count) : "")
                                          : fmt::format("outlet, from t = {:g} s", r.start));
    }
    radius = a.radius;
  }
  for (const Body& b : scenario::case_bodies(c, {}))
    s += fmt::format("  body {:<14} {} triangles\n", b.name, b.surface.triangles.size());
  s += field_text(c, radius);
  const RunCost cost = run_cost(c);
  s += fmt::format("cost\n  steps               {:.3g} to {:.3g} (settling, then the experiment{})\n", cost.steps_min,
                   cost.steps_max, c.run.experiment == "column-collapse" ? " until at rest or collapse.max_time" : "");
  // The most particles the run holds: the column and a rough floor's (about 15% more), or the
  // fill and all that may be poured.
  double most = 0;
  if (c.run.experiment == "column-collapse") {
    most = static_cast<double>(scenario::collapse_layout(c).particles) * (c.collapse.floor == "rough" ? 1.15 : 1.0);
  } else {
    for (const io::RegionSpec& r : c.regions)
      if (r.kind == "fill") most += static_cast<double>(r.count);
      else if (r.kind == "pour")
        most += r.count > 0 ? static_cast<double>(r.count)
                            : r.rate * (std::min(r.stop, c.apparatus.end_time) - std::min(r.start, c.apparatus.end_time));
  }
  const int threads = c.run.threads > 0 ? static_cast<int>(c.run.threads)
                                        : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const double bytes = memory_per_particle_bytes(4.5, threads);
  s += fmt::format("  memory              {:.1f} MB for up to {:.3g} particles ({:.0f} bytes each in the engine's arrays, {} threads)\n",
                   most * bytes / 1e6, most, bytes, threads);
  if (calibrate) s += calibration_text(c);
  return s;
}

}  // namespace

SplitPreview preview_split(const io::Case& c, int processes) {
  if (processes < 1) throw std::invalid_argument("a split needs at least one process");
  System sys = built_sample(c);
  Particles& p = sys.particles;
  SplitPreview v;
  v.processes = processes;
  if (!finite_experiment(c)) {
    // The loose placement squeezed down to the bed's estimated height.
    const auto layout = scenario::chute_layout(c);
    const double squeeze = settled_height_estimate(c) / (layout.fill_top - layout.base_top);
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!p.fixed[i] && p.y[i] > layout.base_top) p.y[i] = layout.base_top + squeeze * (p.y[i] - layout.base_top);
    v.squeezed = true;
  }
  v.halo = parallel::halo_reach(p, c.run.skin_d * c.material.diameter);
  v.particles = p.size();
  if (p.size() == 0) return v;
  v.most_processes = parallel::most_bricks(processes, p, sys.box, v.halo);
  if (v.most_processes < processes) return v;
  v.bricks = parallel::first_bricks(processes, p, sys.box, v.halo, {0, 0, 0}, true);
  v.counts = parallel::count_split(v.bricks, p, v.halo);
  return v;
}

std::string split_text(const SplitPreview& v, double diameter) {
  std::string s = fmt::format("split over {} processes (mpirun -np {}; the placed sample{})\n", v.processes, v.processes,
                              v.squeezed ? " squeezed to H0" : "");
  if (v.particles == 0) return s + "  nothing to split    the sample starts empty: the split is made as particles come in\n";
  if (v.most_processes < v.processes)
    return s + fmt::format("  cannot split        no grid of {} bricks at least two halos ({:.1f} d) thick: {} processes at most\n",
                           v.processes, 2 * v.halo / diameter, v.most_processes);
  const auto& b = v.bricks;
  std::string planes;
  for (int a : b.cut_axes()) {
    std::string at;
    // A periodic axis has as many planes as bricks, from bounds[0]; a bounded one the inner ones.
    for (int k = b.box.periodic[a] ? 0 : 1; k < b.count[a]; ++k)
      at += fmt::format("{}{:.1f}", at.empty() ? "" : ", ", (b.bounds[a][k] - component(b.box.lo, a)) / diameter);
    planes += fmt::format("{}{} at {} d", planes.empty() ? "" : "; ", "xyz"[a], at);
  }
  const parallel::SplitCounts& n = v.counts;
  const auto [own_min, own_max] = std::minmax_element(n.own.begin(), n.own.end());
  const auto [ghost_min, ghost_max] = std::minmax_element(n.ghosts.begin(), n.ghosts.end());
  double ghosts = 0;
  for (const std::size_t g : n.ghosts) ghosts += static_cast<double>(g);
  const double ghost_share = ghosts / static_cast<double>(v.particles);
  const double bytes = memory_per_particle_bytes(4.5, 1);
  s += fmt::format("  bricks              {} x {} x {}, planes {} (at the quantiles of the particles)\n", b.count[0],
                   b.count[1], b.count[2], planes.empty() ? "none" : planes);
  s += fmt::format("  per process         {} to {} particles, {} to {} ghosts within {:.2f} d ({:.1f}% of the particles)\n",
                   *own_min, *own_max, *ghost_min, *ghost_max, v.halo / diameter, 100 * ghost_share);
  s += fmt::format("  ghosts' update      {} to {} messages per step, {:.1f} kB at most\n",
                   *std::min_element(n.peers.begin(), n.peers.end()), *std::max_element(n.peers.begin(), n.peers.end()),
                   static_cast<double>(*std::max_element(n.update_bytes.begin(), n.update_bytes.end())) / 1e3);
  s += fmt::format("  memory              {:.1f} MB at most per process in the engine's arrays ({:.0f} bytes per particle "
                   "or ghost, 1 thread); process 0 also holds the whole\n",
                   static_cast<double>(*own_max + *ghost_max) * bytes / 1e6, bytes);
  // docs/performance.md, "Past this machine": below about 2,000 particles per process, or with
  // ghosts near half of them, the split's exchanges take much of each step.
  const bool too_few = *own_min < 2000 || static_cast<double>(*ghost_max) > 0.5 * static_cast<double>(*own_min);
  s += too_few ? "  verdict             too few particles per process for the split to pay (under about 2,000, or "
                 "ghosts over half of them): fewer processes may run as fast\n"
               : "  verdict             enough particles per process for the split to pay\n";
  return s;
}

std::string case_info_text(const io::Case& c, bool calibrate) {
  if (finite_experiment(c)) return finite_experiment_text(c, calibrate);
  const double d = c.material.diameter;
  const auto layout = scenario::chute_layout(c);
  const double phi_guess = settled_fraction_guess;
  const double H0 = settled_height_estimate(c);
  const double slope = scenario::slope_radians(c);
  theory::FlowParams fp{H0, d, phi_guess, slope, c.field.N * standard_gravity, 0.0, c.field.sense};
  const bool rotating = c.field.scenario != Scenario::ng;
  const double R = H0 * std::exp(c.field.log_R_over_H0);
  const double omega = rotating ? std::sqrt(c.field.N * standard_gravity / R) : 0.0;
  fp.omega = c.field.scenario == Scenario::centrifugal_coriolis ? omega : 0.0;
  const double free_fall = std::sqrt(2 * (layout.fill_top - layout.base_top) / (standard_gravity * std::cos(slope)));
  const double flow_time = (c.run.steady == "fixed" ? c.run.steady_time : c.run.max_flow_time) + c.run.measure_time;
  const RunCost cost = run_cost(c);
  const double steps_min = cost.steps_min, steps_max = cost.steps_max;
  const double n_total = static_cast<double>(c.domain.flowing_particles) * 1.15;  // + base particles, roughly

  std::string s;
  s += fmt::format("case {}\n", c.file.string()) + material_text(c);
  s += fmt::format("sample\n  box                 {:g} d x {:g} d (periodic), top wall at {:g} d\n", c.domain.length_x_d,
                   c.domain.length_z_d, c.domain.top_wall_d);
  s += fmt::format("  flowing particles   {} (+ a base {:g} d thick)\n", c.domain.flowing_particles, c.domain.base_thickness_d);
  s += fmt::format("  initial placement   up to {:.1f} d above the base (solid fraction {:g}), free fall {:.4f} s\n",
                   (layout.fill_top - layout.base_top) / d, c.domain.insertion_fraction, free_fall);
  s += fmt::format("  H0 (estimate)       {:.1f} d (at phi = {:g}; measured after compaction)\n", H0 / d, phi_guess);
  s += fmt::format("field {}\n  N                   {:g}\n  slope               {:g} deg\n", scenario_name(c.field.scenario),
                   c.field.N, c.field.slope_deg);
  if (rotating) {
    s += fmt::format("  R                   {:.4g} m (log(R/H0) = {:g}, R/H0 = {:.4g})\n", R, c.field.log_R_over_H0,
                     std::exp(c.field.log_R_over_H0));
    s += fmt::format("  omega               {:.5g} rad/s ({:.4g} rpm), sense {:+d}\n", omega, omega * 30 / std::numbers::pi,
                     c.field.sense);
  }
  s += fmt::format("theory (estimated h = H0, phi = {:g})\n  u*                  {:.4g} m/s\n", phi_guess, theory::u_star(fp));
  s += fmt::format("  u(h) Bagnold, I=0.1 {:.4g} m/s\n", theory::surface_velocity_bagnold(0.1, fp));
  if (fp.omega > 0) s += fmt::format("  u_co/u*             {:.4g}\n", theory::coriolis_ratio(fp));
  s += fmt::format("cost\n  steps               {:.3g} to {:.3g} (compaction + flow up to {:g} s + measurement)\n",
                   steps_min, steps_max, flow_time);
  // About 4.4 list entries per particle in the study's flows, with the default skin.
  const int threads = c.run.threads > 0 ? static_cast<int>(c.run.threads)
                                        : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const double bytes = memory_per_particle_bytes(4.5, threads);
  s += fmt::format("  memory              {:.1f} MB ({:.0f} bytes per particle in the engine's arrays, {} threads)\n",
                   n_total * bytes / 1e6, bytes, threads);
  if (calibrate) s += calibration_text(c);
  return s;
}

}  // namespace centridem::study
