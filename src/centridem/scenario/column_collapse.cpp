#include "centridem/scenario/column_collapse.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>

#include "centridem/core/constants.hpp"
#include "centridem/io/binary.hpp"
#include "centridem/io/checkpoint.hpp"
#include "centridem/scenario/apparatus.hpp"
#include "centridem/scenario/chute.hpp"
#include "centridem/scenario/placement.hpp"

namespace centridem::scenario {

namespace {
constexpr double profile_solid_fraction = 0.6;
// Where collapse_system puts the walls in System::walls: the floor, the back and far walls, a lid.
constexpr std::size_t back_wall = 1, far_wall = 2;

double mean_volume(const io::Case& c) {
  const double d = c.material.diameter, p = c.material.polydispersity;
  return std::numbers::pi / 6 * d * d * d * (1 + p * p);
}

double collapse_slope(const io::Case& c) { return c.collapse.slope_deg * std::numbers::pi / 180; }

// The collapse's own state between events besides the system and its result so far.
struct CollapseClock {
  double release = 0;          // s of System::time at the release
  long long release_step = 0;  // System::step there
  bool moved = false;          // the kinetic energy has risen a hundredfold above rest
};

// 02: a split run's per-process state (Stepper::split_state) at the end, empty on one process.
constexpr char checkpoint_magic[9] = "CDEMCC02";
constexpr char checkpoint_magic_01[9] = "CDEMCC01";

void put_profile(io::BinaryWriter& w, const DepositProfile& p) {
  w.put(p.time);
  w.put_vector(p.x);
  w.put_vector(p.h);
}
DepositProfile get_profile(io::BinaryReader& in) {
  DepositProfile p;
  p.time = in.get<double>();
  p.x = in.get_vector<double>();
  p.h = in.get_vector<double>();
  return p;
}

void save_checkpoint(const std::filesystem::path& file, const io::Case& c, const CollapseResult& r,
                     const CollapseClock& clock, const System& s, const std::vector<contact::HistoryEntry>& history,
                     const std::vector<char>& split_state) {
  io::BinaryWriter w;
  io::put_case(w, c);
  w.put(r.settle_time); w.put(r.settled); w.put(r.H0); w.put(r.aspect_ratio); w.put(r.flowing_particles);
  w.put<std::uint64_t>(r.timeseries.size());
  for (const CollapseRow& row : r.timeseries) {
    w.put(row.t); w.put(row.kinetic_energy); w.put(row.front); w.put(row.height); w.put(row.gate_force);
    w.put(row.back_wall_force); w.put(row.far_wall_force);
    w.put_vector(row.body_forces);
  }
  w.put<std::uint64_t>(r.profiles.size());
  for (const DepositProfile& p : r.profiles) put_profile(w, p);
  w.put(clock);
  io::put_state(w, s, history);
  w.put_vector(split_state);
  w.write(file, checkpoint_magic);
}

void load_checkpoint(const std::filesystem::path& file, const io::Case& c, CollapseResult& r, CollapseClock& clock,
                     System& s, std::vector<char>& split_state) {
  io::BinaryReader in(file, {checkpoint_magic, checkpoint_magic_01});
  io::check_case(in, c, file);
  r.settle_time = in.get<double>(); r.settled = in.get<bool>(); r.H0 = in.get<double>();
  r.aspect_ratio = in.get<double>(); r.flowing_particles = in.get<long long>();
  r.timeseries.resize(in.get<std::uint64_t>());
  for (CollapseRow& row : r.timeseries) {
    row.t = in.get<double>(); row.kinetic_energy = in.get<double>(); row.front = in.get<double>();
    row.height = in.get<double>(); row.gate_force = in.get<Vec3>();
    row.back_wall_force = in.get<Vec3>(); row.far_wall_force = in.get<Vec3>();
    row.body_forces = in.get_vector<Vec3>();
  }
  r.profiles.resize(in.get<std::uint64_t>());
  for (DepositProfile& p : r.profiles) p = get_profile(in);
  clock = in.get<CollapseClock>();
  bool consistent = io::get_state(in, s) && !r.timeseries.empty() && !r.profiles.empty();
  split_state = in.version() == 0 ? in.get_vector<char>() : std::vector<char>{};
  consistent = consistent && in.at_end();
  for (const CollapseRow& row : r.timeseries) consistent = consistent && row.body_forces.size() == c.bodies.size();
  if (!consistent) throw std::runtime_error(file.string() + " is inconsistent (its sizes do not fit the case)");
}

}  // namespace

Vec3 collapse_reference_point(const io::Case& c) {
  const CollapseLayout l = collapse_layout(c);
  return {0.5 * l.column_length, 0.0, 0.5 * l.width};
}

double collapse_radius(const io::Case& c) {
  return collapse_layout(c).target_height * std::exp(c.field.log_R_over_H0);
}

double lube_runout(double a) {
  if (a <= 1.8) return 1.2 * a;
  if (a >= 2.8) return 1.9 * std::pow(a, 2.0 / 3.0);
  const double lo = 1.2 * 1.8, hi = 1.9 * std::pow(2.8, 2.0 / 3.0);
  return lo + (hi - lo) * (a - 1.8) / (2.8 - 1.8);
}

CollapseLayout collapse_layout(const io::Case& c) {
  const auto& k = c.collapse;
  const double d = c.material.diameter;
  CollapseLayout l{};
  l.diameter = d;
  l.floor_top = k.floor == "rough" ? c.domain.base_thickness_d * d : 0.0;
  l.column_length = k.column_length_d * d;
  l.target_height = k.aspect_ratio * l.column_length;
  l.width = k.width_d * d;
  l.particles = std::max<long long>(
      1, std::llround(profile_solid_fraction * l.column_length * l.target_height * l.width / mean_volume(c)));
  const double fill = static_cast<double>(l.particles) * mean_volume(c) / (c.domain.insertion_fraction * l.column_length * l.width);
  l.fill_top = l.floor_top + fill + d;
  l.box_height = l.fill_top + 2 * d;
  l.floor_length = k.floor_length_d > 0 ? k.floor_length_d * d
                                        : l.column_length * (1 + 2 * lube_runout(k.aspect_ratio)) + 10 * d;
  return l;
}

DepositProfile deposit_profile(const Particles& p, const CollapseLayout& l, double time) {
  const double d = l.diameter;
  const auto bins = static_cast<std::size_t>(std::ceil(l.floor_length / d));
  DepositProfile out{time, std::vector<double>(bins), std::vector<double>(bins, 0.0)};
  for (std::size_t b = 0; b < bins; ++b) out.x[b] = (static_cast<double>(b) + 0.5) * d;
  const double per_volume = 1.0 / (profile_solid_fraction * d * l.width);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    const auto b = static_cast<std::size_t>(std::clamp(p.x[i] / d, 0.0, static_cast<double>(bins - 1)));
    out.h[b] += 4.0 / 3.0 * std::numbers::pi * p.radius[i] * p.radius[i] * p.radius[i] * per_volume;
  }
  return out;
}

double front_position(const DepositProfile& profile, double d) {
  for (std::size_t b = profile.h.size(); b-- > 0;)
    if (profile.h[b] >= 0.5 * d) return profile.x[b] + 0.5 * d;
  return 0.0;
}

double deposit_height(const DepositProfile& profile) {
  return profile.h.empty() ? 0.0 : *std::max_element(profile.h.begin(), profile.h.end());
}

System collapse_system(const io::Case& c) {
  const CollapseLayout l = collapse_layout(c);
  System s;
  s.box.lo = {0, 0, 0};
  s.box.hi = {l.floor_length, l.box_height, l.width};
  s.box.periodic = {false, false, true};
  // The floor (under the rough layer, if any), the back and far walls, a lid.
  s.walls = {{{0, 0, 0}, {0, 1, 0}, true},
             {{0, 0, 0}, {1, 0, 0}, false},
             {{l.floor_length, 0, 0}, {-1, 0, 0}, false},
             {{0, l.box_height, 0}, {0, -1, 0}, false}};
  const double alpha_n = contact::damping_ratio_from_restitution(c.material.restitution);
  s.material = {c.material.stiffness, alpha_n, c.material.tangential_damping, c.material.friction};
  s.wall_material = {c.material.stiffness, alpha_n, c.material.tangential_damping, c.material.wall_friction};
  s.law = contact_law(c);
  const Vec3 g_extra{c.field.g_extra[0], c.field.g_extra[1], c.field.g_extra[2]};
  s.field = c.field.scenario == Scenario::ng
                ? uniform_field(c.field.N, collapse_slope(c), g_extra)
                : rotating_field(c.field.scenario, c.field.N, collapse_radius(c), collapse_slope(c), c.field.sense,
                                 collapse_reference_point(c), g_extra);
  s.dt = case_time_step(c);
  // The gate across the box at x = L0, from the floor to above the placement.
  Body gate;
  gate.name = "gate";
  const double gate_top = l.box_height;
  gate.surface = rectangle({l.column_length, 0.5 * gate_top, 0.5 * l.width}, {0, 0.5 * gate_top, 0}, {0, 0, 0.5 * l.width});
  gate.material = s.wall_material;
  gate.reference = {l.column_length, 0, 0.5 * l.width};
  s.bodies.push_back(gate);
  // The case's own bodies (a barrier in the runout, say), after the gate; their clock starts at
  // the release.
  for (Body& b : case_bodies(c, s.wall_material, Motion::never)) s.bodies.push_back(std::move(b));
  return s;
}

System build_collapse(const io::Case& c, const run::Hooks& hooks) {
  const CollapseLayout l = collapse_layout(c);
  const double d = l.diameter, p = c.material.polydispersity;
  System s = collapse_system(c);
  std::mt19937_64 rng(static_cast<std::uint64_t>(c.run.seed));
  auto radius = [&] { return draw_radius(d, p, rng); };
  Placer placer(s.box, d * (1 + p));
  if (c.collapse.floor == "rough") add_rough_layer(s.particles, placer, rng, radius, l.floor_length, l.width, l.floor_top, c.material.density);
  PlacementWatch watch(hooks, l.particles);
  for (long long placed = 0; placed < l.particles;) {
    watch.at(placed);
    const double r = radius();
    if (!place_sphere(s.particles, placer, rng, r, {r, l.floor_top + r, 0.0},
                      {l.column_length - 2 * r, l.fill_top - l.floor_top - 2 * r, l.width}, c.material.density))
      throw io::CaseError(fmt::format("{}: could place only {} of the column's {} particles without overlap at solid "
                                      "fraction {:g}; lower domain.insertion_fraction",
                                      c.file.string(), placed, l.particles, c.domain.insertion_fraction));
    ++placed;
  }
  return s;
}

namespace {

// At the release the gate goes at once, or rises at gate_speed until clear of the column, and
// the case's bodies' clocks start.
void release_bodies(System& s, const io::Case& c, const CollapseLayout& l, double release) {
  Body& gate = s.bodies.front();
  if (c.collapse.gate == "lifted") {
    gate.motion.velocity = {0, c.collapse.gate_speed, 0};
    gate.motion.start = release;
    gate.motion.stop = release + l.box_height / c.collapse.gate_speed;
    gate.motion.removed_at = gate.motion.stop;
  } else {
    gate.motion.removed_at = release;
  }
  for (std::size_t k = 0; k < c.bodies.size(); ++k) s.bodies[k + 1].motion = body_motion(c.bodies[k], release);
}

}  // namespace

CollapseResult run_collapse(const io::Case& c, const ExperimentOptions& opt) {
  if (c.run.threads > 0) omp_set_num_threads(static_cast<int>(c.run.threads));
  const auto t_start = std::chrono::steady_clock::now();
  const run::Hooks hooks{opt.progress, opt.stop_requested};
  CollapseResult r;
  r.layout = collapse_layout(c);
  const CollapseLayout& l = r.layout;
  const double d = l.diameter;
  CollapseClock clock;
  System s = opt.resume ? collapse_system(c) : build_collapse(c, hooks);
  std::optional<io::HeldForces> held;
  std::vector<char> split_state;
  if (opt.resume) {
    io::load_checkpoint_or_previous(
        opt.checkpoint, [&](const std::filesystem::path& f) { load_checkpoint(f, c, r, clock, s, split_state); },
        [&] {
          r = CollapseResult{};
          r.layout = collapse_layout(c);
          s = collapse_system(c);
          split_state.clear();
        });
    held.emplace(s.particles);
    release_bodies(s, c, l, clock.release);
  }
  r.dt = s.dt;
  for (const io::BodySpec& b : c.bodies) r.bodies.push_back(b.name);
  const std::unique_ptr<Stepper> stepper = make_stepper(opt.make_engine, s, c.run.skin_d * d);
  Stepper& engine = *stepper;
  const double g = c.field.N * standard_gravity;
  const double m_g_d = sphere_mass(0.5 * d, c.material.density) * g * d;
  auto snapshot = [&] {
    if (opt.snapshot) opt.snapshot(s);
  };
  if (held) {
    held->restore(s.particles);
    engine.restore_split_state(split_state);
  } else {
    r.flowing_particles = static_cast<long long>(s.particles.flowing_count());
    engine.reorder();
    // Settled behind the gate, in the field it will collapse in.
    const SettleResult settled = settle_to_rest(
        engine, {std::sqrt(2 * (l.fill_top - l.floor_top) / g), c.run.settle_tolerance * m_g_d, c.run.settle_max_time},
        hooks);
    r.settle_time = settled.time;
    r.settled = settled.converged;
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
      s.particles.set_velocity(i, {});
      s.particles.set_spin(i, {});
    }
    clock.release = s.time;
    clock.release_step = s.step;
    release_bodies(s, c, l, clock.release);
    engine.refresh();
    DepositProfile initial = deposit_profile(s.particles, l, 0.0);
    r.H0 = deposit_height(initial);
    r.aspect_ratio = r.H0 / l.column_length;
    r.profiles.push_back(std::move(initial));
    snapshot();
  }
  const Body& gate = s.bodies.front();

  const double rest = c.collapse.rest_energy * m_g_d;
  auto sample = [&] {
    const double t = s.time - clock.release;
    const DepositProfile now = deposit_profile(s.particles, l, t);
    const double ke = kinetic_energy_per_flowing_particle(s.particles);
    CollapseRow row{t, ke, front_position(now, d), deposit_height(now), engine.body_force(0),
                    engine.wall_force(back_wall), engine.wall_force(far_wall), {}};
    for (std::size_t k = 1; k < s.bodies.size(); ++k) row.body_forces.push_back(engine.body_force(k));
    r.timeseries.push_back(std::move(row));
    // At rest once it has flowed: the kinetic energy first rises well above the threshold.
    clock.moved = clock.moved || ke > 100 * rest;
    r.at_rest = clock.moved && ke < rest && !gate.motion.present(s.time);
    return !r.at_rest;
  };
  Checkpoints checkpoints(opt, [&](const std::filesystem::path& f) { save_checkpoint(f, c, r, clock, s, engine.history(), engine.split_state());
  });
  if (!held) {
    sample();
    checkpoints.now();  // a stop from here on resumes after the settling
  }
  const long long sample_steps = std::max<long long>(1, std::llround(c.output.timeseries_interval / s.dt));
  run::Events sampler = run::every(sample_steps, [&](long long) {
    const bool go_on = sample();
    if (go_on) checkpoints.if_due();
    return go_on;
  });
  run::Events profiler = run::every(std::llround(c.collapse.profile_interval / s.dt), [&](long long) {
    r.profiles.push_back(deposit_profile(s.particles, l, s.time - clock.release));
    return true;
  });
  run::Events vtu = run::every(std::llround(c.output.vtu_interval / s.dt), [&](long long) {
    snapshot();
    return true;
  });
  run::Phase phase;
  phase.name = "collapse";
  phase.expected_duration = c.collapse.max_time;
  phase.max_steps = std::llround(c.collapse.max_time / s.dt);
  phase.first_step = s.step - clock.release_step;
  phase.observers = {&sampler, &profiler};
  if (c.output.vtu_interval > 0) phase.observers.push_back(&vtu);
  phase.elapsed = [&] { return s.time - clock.release; };
  phase.readings = [&] {
    const CollapseRow& row = r.timeseries.back();
    return std::vector<run::Reading>{{"front", row.front / d, "d"}, {"H", row.height / d, "d"}, {"KE", row.kinetic_energy, "J"}};
  };
  phase.report_at = [&](long long k) { return k % sample_steps == 0; };
  phase.on_stop = checkpoints.on_stop([&] { return fmt::format("t = {:.5g} s after the release", s.time - clock.release); });
  run::Loop loop(engine, hooks);
  const long long first_step = s.step;
  loop.run(phase);

  r.final_time = s.time - clock.release;
  DepositProfile last = deposit_profile(s.particles, l, r.final_time);
  r.runout_length = front_position(last, d);
  r.final_height = deposit_height(last);
  r.profiles.push_back(std::move(last));
  r.runout = (r.runout_length - l.column_length) / l.column_length;
  r.height_ratio = r.final_height / l.column_length;
  r.lube_runout = lube_runout(r.aspect_ratio);
  snapshot();
  r.steps = s.step;
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  // This process's steps (a resumed run did the others before).
  r.particle_steps_per_second =
      static_cast<double>(s.step - (held ? first_step : 0)) * static_cast<double>(r.flowing_particles) / r.wall_time;
  return r;
}

}  // namespace centridem::scenario
