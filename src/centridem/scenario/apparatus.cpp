#include "centridem/scenario/apparatus.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <optional>
#include <sstream>
#include <utility>

#include "centridem/core/constants.hpp"
#include "centridem/io/binary.hpp"
#include "centridem/io/checkpoint.hpp"
#include "centridem/scenario/chute.hpp"
#include "centridem/scenario/placement.hpp"

namespace centridem::scenario {

namespace {

Vec3 vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

bool acting(const io::RegionSpec& r, double t) { return t >= r.start && t < r.stop; }

// The origin and extent (m) of the centres a sphere of radius r may have in the region: a
// radius inside its faces (none across a region thinner than the sphere).
std::pair<Vec3, Vec3> centres_in(const io::RegionSpec& region, double r) {
  const Vec3 extent = vec(region.hi) - vec(region.lo) - Vec3{2 * r, 2 * r, 2 * r};
  return {vec(region.lo) + Vec3{r, r, r}, {std::max(0.0, extent.x), std::max(0.0, extent.y), std::max(0.0, extent.z)}};
}

// What the experiment carries from event to event besides the system: its clock's origin, each
// pour region's count so far, the pouring's random draws.
struct ExchangeState {
  double release = 0;            // s of System::time at t = 0
  long long release_step = 0;    // System::step at t = 0
  std::vector<long long> poured_by;
  std::mt19937_64 rng;
};

// 02: a split run's per-process state (Stepper::split_state) at the end, empty on one process.
constexpr char checkpoint_magic[9] = "CDEMAP02";
constexpr char checkpoint_magic_01[9] = "CDEMAP01";

void save_checkpoint(const std::filesystem::path& file, const io::Case& c, const ApparatusResult& r,
                     const ExchangeState& x, const System& s, const std::vector<contact::HistoryEntry>& history,
                     const std::vector<char>& split_state) {
  io::BinaryWriter w;
  io::put_case(w, c);
  w.put(r.filled); w.put(r.settle_time); w.put(r.settled); w.put(r.poured); w.put(r.removed);
  w.put<std::uint64_t>(r.timeseries.size());
  for (const ApparatusRow& row : r.timeseries) {
    w.put(row.t); w.put(row.particles); w.put(row.poured); w.put(row.removed); w.put(row.kinetic_energy);
    w.put_vector(row.force);
    w.put_vector(row.torque);
    w.put_vector(row.wall_force);
  }
  w.put(x.release); w.put(x.release_step);
  w.put_vector(x.poured_by);
  std::ostringstream rng;
  rng << x.rng;
  w.put_string(rng.str());
  io::put_state(w, s, history);
  w.put_vector(split_state);
  w.write(file, checkpoint_magic);
}

// Restores what save_checkpoint wrote, the forces too, so that the next step is the one an
// uninterrupted run would take.
void load_checkpoint(const std::filesystem::path& file, const io::Case& c, ApparatusResult& r, ExchangeState& x,
                     System& s, std::vector<char>& split_state) {
  io::BinaryReader in(file, {checkpoint_magic, checkpoint_magic_01});
  io::check_case(in, c, file);
  r.filled = in.get<long long>(); r.settle_time = in.get<double>(); r.settled = in.get<bool>();
  r.poured = in.get<long long>(); r.removed = in.get<long long>();
  r.timeseries.resize(in.get<std::uint64_t>());
  for (ApparatusRow& row : r.timeseries) {
    row.t = in.get<double>(); row.particles = in.get<long long>(); row.poured = in.get<long long>();
    row.removed = in.get<long long>(); row.kinetic_energy = in.get<double>();
    row.force = in.get_vector<Vec3>();
    row.torque = in.get_vector<Vec3>();
    row.wall_force = in.get_vector<Vec3>();
  }
  x.release = in.get<double>(); x.release_step = in.get<long long>();
  x.poured_by = in.get_vector<long long>();
  std::istringstream rng(in.get_string());
  rng >> x.rng;
  bool consistent = io::get_state(in, s) && !rng.fail() && x.poured_by.size() == c.regions.size() &&
                    !r.timeseries.empty();
  split_state = in.version() == 0 ? in.get_vector<char>() : std::vector<char>{};
  consistent = consistent && in.at_end();
  for (const ApparatusRow& row : r.timeseries)
    consistent = consistent && row.force.size() == c.bodies.size() && row.wall_force.size() == s.walls.size();
  if (!consistent) throw std::runtime_error(file.string() + " is inconsistent (its sizes do not fit the case)");
}

}  // namespace

Motion body_motion(const io::BodySpec& b, double t0) {
  Motion m;
  if (b.move_stop > b.move_start) {
    m.velocity = vec(b.velocity);
    m.start = t0 + b.move_start;
    m.stop = t0 + b.move_stop;
  } else {
    m.stop = m.start;  // at rest
  }
  m.removed_at = t0 + b.removed_at;
  return m;
}

BodyClearance::BodyClearance(const std::vector<Body>& bodies, double largest_radius) {
  for (const Body& b : bodies) grids_.push_back(surface_grid(b.surface, largest_radius));
}

bool BodyClearance::clear(const System& s, const Vec3& x, double r) {
  for (std::size_t k = 0; k < s.bodies.size(); ++k) {
    const Body& b = s.bodies[k];
    if (!b.motion.present(s.time)) continue;
    touching_.clear();
    surface_contacts(b.surface, b.motion.displacement(s.time), x, r, touching_, grids_[k] ? &*grids_[k] : nullptr);
    if (!touching_.empty()) return false;
  }
  return true;
}

std::vector<Body> case_bodies(const io::Case& c, const contact::Material& material, double clock_zero) {
  std::vector<Body> bodies;
  for (const io::BodySpec& spec : c.bodies) {
    Body b;
    b.name = spec.name;
    if (spec.shape == "rectangle") {
      b.surface = rectangle(vec(spec.centre), vec(spec.half_u), vec(spec.half_v));
    } else if (spec.shape == "box") {
      b.surface = open_box(vec(spec.lo), vec(spec.hi));
    } else if (spec.shape == "cylinder") {
      b.surface = cylinder(vec(spec.base), vec(spec.axis), spec.radius, spec.sagitta > 0 ? spec.sagitta : spec.radius / 100);
    } else {
      b.surface = geometry::read_stl(spec.file, spec.scale);
      for (geometry::Triangle& t : b.surface.triangles)
        for (Vec3* v : {&t.a, &t.b, &t.c}) *v = *v + vec(spec.offset);
    }
    b.material = material;
    if (spec.friction >= 0) b.material.friction = spec.friction;
    b.motion = body_motion(spec, clock_zero);
    b.reference = vec(spec.reference);
    bodies.push_back(std::move(b));
  }
  return bodies;
}

std::vector<std::string> apparatus_wall_names(const io::Case& c) {
  std::vector<std::string> names;
  for (int k = 0; k < 3; ++k)
    if (c.apparatus.boundary[k] == "wall")
      for (const char* side : {"lo", "hi"}) names.push_back(fmt::format("wall_{}_{}", "xyz"[k], side));
  return names;
}

System apparatus_system(const io::Case& c) {
  const io::Apparatus& a = c.apparatus;
  System s;
  s.box.lo = vec(a.lo);
  s.box.hi = vec(a.hi);
  for (int k = 0; k < 3; ++k) {
    s.box.periodic[k] = a.boundary[k] == "periodic";
    if (a.boundary[k] != "wall") continue;
    Vec3 normal{};
    (k == 0 ? normal.x : k == 1 ? normal.y : normal.z) = 1;
    s.walls.push_back({s.box.lo, normal});
    s.walls.push_back({s.box.hi, -1.0 * normal});
  }
  const double alpha_n = contact::damping_ratio_from_restitution(c.material.restitution);
  s.material = {c.material.stiffness, alpha_n, c.material.tangential_damping, c.material.friction};
  s.wall_material = {c.material.stiffness, alpha_n, c.material.tangential_damping, c.material.wall_friction};
  s.law = contact_law(c);
  const double slope = a.slope_deg * std::numbers::pi / 180;
  const Vec3 g_extra = vec(c.field.g_extra);
  s.field = c.field.scenario == Scenario::ng
                ? uniform_field(c.field.N, slope, g_extra)
                : rotating_field(c.field.scenario, c.field.N, a.radius, slope, c.field.sense, vec(a.reference), g_extra);
  s.dt = case_time_step(c);
  // In place and still until t = 0: the experiment's clock starts after the settling.
  s.bodies = case_bodies(c, s.wall_material, Motion::never);
  return s;
}

System build_apparatus(const io::Case& c, const run::Hooks& hooks) {
  System s = apparatus_system(c);
  long long total = 0;
  for (const io::RegionSpec& r : c.regions)
    if (r.kind == "fill") total += r.count;
  const double d = c.material.diameter, p = c.material.polydispersity;
  std::mt19937_64 rng(static_cast<std::uint64_t>(c.run.seed));
  Placer placer(s.box, d * (1 + p));
  BodyClearance bodies(s.bodies, 0.5 * d * (1 + p));
  const auto clear = [&](const Vec3& x, double r) { return bodies.clear(s, x, r); };
  PlacementWatch watch(hooks, total);
  long long placed = 0;
  for (std::size_t k = 0; k < c.regions.size(); ++k) {
    const io::RegionSpec& region = c.regions[k];
    if (region.kind != "fill") continue;
    for (long long n = 0; n < region.count; ++n) {
      watch.at(placed);
      const double r = draw_radius(d, p, rng);
      const auto [origin, extent] = centres_in(region, r);
      if (!place_sphere(s.particles, placer, rng, r, origin, extent, c.material.density, 100000, clear))
        throw io::CaseError(fmt::format("{}: region[{}]: could place only {} of its {} particles without overlap; "
                                        "enlarge the region or lower its count",
                                        c.file.string(), k + 1, n, region.count));
      ++placed;
    }
  }
  return s;
}

long long pour(System& s, BodyClearance& bodies, const io::RegionSpec& region, long long count, const io::Material& m,
               std::mt19937_64& rng) {
  const double reach = m.diameter * (1 + m.polydispersity);
  Placer placer(s.box, reach);
  const Vec3 lo = vec(region.lo) - Vec3{reach, reach, reach}, hi = vec(region.hi) + Vec3{reach, reach, reach};
  Particles& p = s.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x = p.position(i);
    if (x.x >= lo.x && x.x <= hi.x && x.y >= lo.y && x.y <= hi.y && x.z >= lo.z && x.z <= hi.z) placer.add(x, p.radius[i]);
  }
  const auto clear = [&](const Vec3& x, double r) { return bodies.clear(s, x, r); };
  long long poured = 0;
  for (; poured < count; ++poured) {
    const double r = draw_radius(m.diameter, m.polydispersity, rng);
    const auto [origin, extent] = centres_in(region, r);
    const std::optional<std::size_t> i = place_sphere(p, placer, rng, r, origin, extent, m.density, 200, clear);
    if (!i) break;
    p.set_velocity(*i, vec(region.velocity));
  }
  return poured;
}

std::vector<std::uint8_t> leaving(const Particles& p, const io::Case& c, double t) {
  const io::Apparatus& a = c.apparatus;
  std::vector<std::uint8_t> drop(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double x[3] = {p.x[i], p.y[i], p.z[i]};
    for (int k = 0; k < 3; ++k)
      if (a.boundary[k] == "open" && (x[k] < a.lo[k] || x[k] > a.hi[k])) drop[i] = 1;
    for (const io::RegionSpec& r : c.regions)
      if (r.kind == "outlet" && acting(r, t) && x[0] >= r.lo[0] && x[0] <= r.hi[0] && x[1] >= r.lo[1] &&
          x[1] <= r.hi[1] && x[2] >= r.lo[2] && x[2] <= r.hi[2])
        drop[i] = 1;
  }
  return drop;
}

ApparatusResult run_apparatus(const io::Case& c, const ExperimentOptions& opt) {
  if (c.run.threads > 0) omp_set_num_threads(static_cast<int>(c.run.threads));
  const auto t_start = std::chrono::steady_clock::now();
  const run::Hooks hooks{opt.progress, opt.stop_requested};
  const double d = c.material.diameter;
  ApparatusResult r;
  ExchangeState x{0.0, 0, std::vector<long long>(c.regions.size(), 0),
                  std::mt19937_64(static_cast<std::uint64_t>(c.run.seed) ^ 0x9E3779B97F4A7C15ull)};
  System s = opt.resume ? apparatus_system(c) : build_apparatus(c, hooks);
  std::optional<io::HeldForces> held;
  std::vector<char> split_state;
  if (opt.resume) {
    // A damaged checkpoint is refused, never half-loaded; the previous one is the fallback.
    io::load_checkpoint_or_previous(
        opt.checkpoint, [&](const std::filesystem::path& f) { load_checkpoint(f, c, r, x, s, split_state); },
        [&] {
          r = ApparatusResult{};
          s = apparatus_system(c);
          split_state.clear();
        });
    held.emplace(s.particles);
    for (std::size_t k = 0; k < s.bodies.size(); ++k) s.bodies[k].motion = body_motion(c.bodies[k], x.release);
  }
  for (const Body& b : s.bodies) r.bodies.push_back(b.name);
  r.walls = apparatus_wall_names(c);
  r.dt = s.dt;
  const std::unique_ptr<Stepper> stepper = make_stepper(opt.make_engine, s, c.run.skin_d * d);
  Stepper& engine = *stepper;
  if (held) {
    held->restore(s.particles);
    engine.restore_split_state(split_state);
  } else {
    r.filled = static_cast<long long>(s.particles.size());
    engine.reorder();
    const double g = c.field.N * standard_gravity;
    if (c.apparatus.settle && s.particles.size() > 0) {
      const double m_g_d = sphere_mass(0.5 * d, c.material.density) * g * d;
      const SettleResult settled = settle_to_rest(
          engine, {std::sqrt(2 * (c.apparatus.hi[1] - c.apparatus.lo[1]) / g), c.run.settle_tolerance * m_g_d, c.run.settle_max_time},
          hooks);
      r.settle_time = settled.time;
      r.settled = settled.converged;
      for (std::size_t i = 0; i < s.particles.size(); ++i) {
        s.particles.set_velocity(i, {});
        s.particles.set_spin(i, {});
      }
    }
    // t = 0: the bodies' motions and the regions' clocks start.
    x.release = s.time;
    x.release_step = s.step;
    for (std::size_t k = 0; k < s.bodies.size(); ++k) s.bodies[k].motion = body_motion(c.bodies[k], x.release);
    engine.refresh();
  }
  auto snapshot = [&] {
    if (opt.snapshot) opt.snapshot(s);
  };

  BodyClearance bodies(s.bodies, 0.5 * c.material.diameter * (1 + c.material.polydispersity));
  auto exchange = [&] {
    const double t = s.time - x.release;
    long long added = 0;
    for (std::size_t k = 0; k < c.regions.size(); ++k) {
      const io::RegionSpec& region = c.regions[k];
      if (region.kind != "pour" || t < region.start) continue;
      long long due = static_cast<long long>(std::floor(region.rate * (std::min(t, region.stop) - region.start)));
      if (region.count > 0) due = std::min(due, region.count);
      if (due <= x.poured_by[k]) continue;
      const long long got = pour(s, bodies, region, due - x.poured_by[k], c.material, x.rng);
      x.poured_by[k] += got;
      added += got;
    }
    const auto gone = static_cast<long long>(s.particles.erase(leaving(s.particles, c, t)));
    r.poured += added;
    r.removed += gone;
    if (added > 0 || gone > 0) engine.refresh();
    return true;
  };
  auto sample = [&] {
    ApparatusRow row{s.time - x.release, static_cast<long long>(s.particles.size()), r.poured, r.removed,
                     kinetic_energy_per_flowing_particle(s.particles), {}, {}, {}};
    for (std::size_t k = 0; k < s.bodies.size(); ++k) {
      row.force.push_back(engine.body_force(k));
      row.torque.push_back(engine.body_torque(k));
    }
    for (std::size_t k = 0; k < s.walls.size(); ++k) row.wall_force.push_back(engine.wall_force(k));
    r.timeseries.push_back(std::move(row));
  };
  Checkpoints checkpoints(opt, [&](const std::filesystem::path& f) { save_checkpoint(f, c, r, x, s, engine.history(), engine.split_state());
  });
  if (!opt.resume) {
    snapshot();
    exchange();
    sample();
    checkpoints.now();  // a stop from here on resumes after the settling
  }
  const long long sample_steps = std::max<long long>(1, std::llround(c.output.timeseries_interval / s.dt));
  run::Events exchanger = run::every(c.apparatus.exchange_steps, [&](long long) { return exchange(); });
  run::Events sampler = run::every(sample_steps, [&](long long) {
    sample();
    checkpoints.if_due();
    return true;
  });
  run::Events vtu = run::every(std::llround(c.output.vtu_interval / s.dt), [&](long long) {
    snapshot();
    return true;
  });
  run::Phase phase;
  phase.name = "experiment";
  phase.expected_duration = c.apparatus.end_time;
  phase.max_steps = std::llround(c.apparatus.end_time / s.dt);
  phase.first_step = s.step - x.release_step;
  phase.observers = {&exchanger, &sampler};
  if (c.output.vtu_interval > 0) phase.observers.push_back(&vtu);
  phase.elapsed = [&] { return s.time - x.release; };
  phase.readings = [&] {
    const ApparatusRow& row = r.timeseries.back();
    return std::vector<run::Reading>{{"particles", static_cast<double>(row.particles), ""}, {"KE", row.kinetic_energy, "J"}};
  };
  phase.report_at = [&](long long k) { return k % sample_steps == 0; };
  phase.on_stop = checkpoints.on_stop([&] { return fmt::format("t = {:.5g} s of the experiment", s.time - x.release); });
  run::Loop loop(engine, hooks);
  const auto phase_start = std::chrono::steady_clock::now();
  const long long first = phase.first_step;
  loop.run(phase);
  const double phase_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - phase_start).count();

  r.final_time = s.time - x.release;
  r.final_particles = static_cast<long long>(s.particles.size());
  if (r.timeseries.back().t < r.final_time) sample();
  snapshot();
  r.steps = s.step;
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  // Over this process's part of the experiment (not the settling), with its pouring and removing.
  double particle_steps = 0;
  const double first_t = static_cast<double>(first) * s.dt;
  for (std::size_t k = 1; k < r.timeseries.size(); ++k)
    if (r.timeseries[k].t > first_t)
      particle_steps += static_cast<double>(r.timeseries[k].particles) * (r.timeseries[k].t - r.timeseries[k - 1].t) / s.dt;
  r.particle_steps_per_second = particle_steps / phase_wall;
  return r;
}

}  // namespace centridem::scenario
