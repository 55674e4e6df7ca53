#include "centridem/study/chute_run.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <type_traits>

#include "centridem/engine/pair_kernel.hpp"
#include "centridem/io/binary.hpp"
#include "centridem/io/checkpoint.hpp"
#include "centridem/measure/trend.hpp"
#include "centridem/run/loop.hpp"
#include "centridem/scenario/chute.hpp"

namespace centridem::study {

namespace {

using Clock = std::chrono::steady_clock;

measure::ParticleView view_of(const Particles& p) {
  return {p.x, p.y, p.z, p.vx, p.vy, p.vz, p.radius, p.mass, p.fixed};
}

std::vector<measure::ContactRecord> contact_records(const Stepper& e) {
  std::vector<measure::ContactRecord> out;
  const Particles& p = e.system().particles;
  for (const auto& c : e.contacts()) out.push_back({p.position(c.i), c.branch, c.force_on_i});
  return out;
}

measure::ProfileGrid grid_of(const io::Case& c, const System& s) {
  const auto layout = scenario::chute_layout(c);
  const double w = c.output.slab_width_d * c.material.diameter;
  const Vec3 L = s.box.length();
  const int slabs = static_cast<int>(std::ceil((s.box.hi.y - layout.base_top) / w));
  return {layout.base_top, w, slabs, L.x * L.z, c.material.density, c.material.diameter};
}

// Flow height from one snapshot (no contacts needed).
measure::FlowHeight snapshot_flow_height(const io::Case& c, const System& s) {
  measure::ProfileAccumulator acc(grid_of(c, s));
  acc.add_snapshot(view_of(s.particles), {});
  return measure::flow_height(acc.result());
}

// Mean u_x (m/s) of flowing particles with centres above h - 3 d.
double top_velocity(const System& s, double y_base, double h, double d) {
  double sum = 0;
  std::size_t n = 0;
  const Particles& p = s.particles;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i] && p.y[i] - y_base > h - 3 * d) { sum += p.vx[i]; ++n; }
  return n ? sum / n : 0.0;
}

// Standard error of the mean of block averages; NaN with fewer than two blocks.
double standard_error(const std::vector<double>& v) {
  if (v.size() < 2) return std::nan("");
  double mean = 0, var = 0;
  for (double x : v) mean += x / static_cast<double>(v.size());
  for (double x : v) var += (x - mean) * (x - mean) / static_cast<double>(v.size() - 1);
  return std::sqrt(var / static_cast<double>(v.size()));
}

}  // namespace

namespace {
constexpr const char* blow_up_cause = "the time step is too large, or the stiffness too low for this acceleration "
                                      "(k should be well above m N g / d): lower run.dt_fraction or raise material.stiffness";
}  // namespace

void check_health(const System& s, const std::vector<ContactSample>& contacts, double d, double max_overlap) {
  const Particles& p = s.particles;
  const char* cause = blow_up_cause;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x = p.position(i), v = p.velocity(i);
    if (!std::isfinite(x.x + x.y + x.z + v.x + v.y + v.z + p.wx[i] + p.wy[i] + p.wz[i]))
      throw BlowUp(fmt::format("step {}: particle {} has a non-finite position or velocity; {}", s.step, p.id[i], cause));
    if (x.y < s.box.lo.y - d || x.y > s.box.hi.y + d)
      throw BlowUp(fmt::format("step {}: particle {} left the box (y = {:.4g} m, walls at {:.4g} and {:.4g} m); {}",
                               s.step, p.id[i], x.y, s.box.lo.y, s.box.hi.y, cause));
  }
  for (const auto& c : contacts) {
    const bool wall = c.j >= ContactSample::wall;
    // A wall's branch is twice the centre-to-plane vector, so its length is 2 (r - xi).
    const double overlap = wall ? p.radius[c.i] - 0.5 * norm(c.branch)
                                : p.radius[c.i] + p.radius[c.j] - norm(c.branch);
    if (overlap > max_overlap * d)
      throw BlowUp(fmt::format("step {}: particle {} overlaps {} by {:.3g} d, above the limit run.max_overlap = {:g} d; {}",
                               s.step, p.id[c.i], wall ? std::string("a wall") : fmt::format("particle {}", p.id[c.j]),
                               overlap / d, max_overlap, cause));
  }
}

void check_kinetic_energy(const System& s, double previous, double current, double scale) {
  if (!(previous > 0) || current <= kinetic_growth_limit * previous || current <= scale) return;
  const Particles& p = s.particles;
  std::size_t fastest = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (norm2(p.velocity(i)) > norm2(p.velocity(fastest))) fastest = i;
  throw BlowUp(fmt::format("step {}: the kinetic energy per flowing particle grew from {:.3g} J to {:.3g} J within one "
                           "sample (particle {} now moves at {:.3g} m/s); {}",
                           s.step, previous, current, p.size() ? p.id[fastest] : 0u,
                           p.size() ? norm(p.velocity(fastest)) : 0.0, blow_up_cause));
}

std::pair<Vec3, Vec3> flowing_centre(const Particles& p) {
  double mass = 0;
  Vec3 x{}, v{};
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    mass += p.mass[i];
    x += p.mass[i] * Vec3{p.x[i], p.y[i], p.z[i]};
    v += p.mass[i] * Vec3{p.vx[i], p.vy[i], p.vz[i]};
  }
  return mass > 0 ? std::pair{x / mass, v / mass} : std::pair{Vec3{}, Vec3{}};
}

BodyForceBalance body_force_balance(const io::Case& c, double H0, const Vec3& centre, const Vec3& velocity) {
  const Field field = scenario::flow_field(c, H0);
  const Vec3 a = field.acceleration(centre) + field.coriolis_acceleration(velocity);
  return {norm(a) / (c.field.N * standard_gravity), a.x / std::abs(a.y)};
}

namespace {

// What the flow loop carries from one sample to the next (the steady-state detector).
struct FlowDetector {
  double h = 0;                // m, flow height of the last snapshot
  double window_sum = 0;       // m/s, sum of surface velocities in the current window
  int in_window = 0;
  double previous_window = std::nan("");
  bool done = false;           // steady decided (or time limit reached): measure next
};

// A measurement under way: its step count, sums and the profile accumulators' running sums,
// so that a checkpoint taken in the middle of it resumes it rather than starting it again.
struct MeasurementState {
  bool active = false;
  long long k = 0;            // steps measured so far
  Vec3 force_sum{};           // N, sum of the basal force over those steps
  double contacts_sum = 0;    // contacts summed over the snapshots
  double t0 = 0;              // s, when the measurement began
  std::vector<Vec3> block_force;
  std::vector<long long> block_steps;
  int all_snapshots = 0;
  std::vector<std::vector<double>> all_sums;            // of the whole measurement's profiles
  std::vector<int> block_snapshots;
  std::vector<std::vector<std::vector<double>>> block_sums;  // of each error block's profiles
  // The flowing mass's centre (m, box coordinates) and mean velocity (m/s), summed over the
  // snapshots: what the mean body force needs (body_force_balance).
  Vec3 centre_position_sum{}, centre_velocity_sum{};
  int centre_snapshots = 0;
};

// Where in its phase the run was at a checkpoint: a stop request is obeyed between any two
// steps (run::Loop), so a checkpoint can fall between two events of the phase.
struct PhasePosition {
  long long flow_start_step = 0;     // s.step at the flow loop's first step: its samples' origin
  long long measure_start_step = 0;  // s.step at the measurement's first step
  Vec3 pending_force{};              // N, the measurement's basal force taken since its last event
  Vec3 engine_force_sum{};           // N, the engine's sum not yet taken
};

void put_sums(io::BinaryWriter& w, const std::vector<std::vector<double>>& sums) {
  w.put<std::uint64_t>(sums.size());
  for (const auto& v : sums) w.put_vector(v);
}
std::vector<std::vector<double>> get_sums(io::BinaryReader& in) {
  std::vector<std::vector<double>> sums(in.get<std::uint64_t>());
  for (auto& v : sums) v = in.get_vector<double>();
  return sums;
}

// 03: the measurement state was added (02 checkpoints restarted an interrupted measurement).
// 04: the flowing mass's centre summed over the measurement's snapshots. A 03 checkpoint taken
// during the measurement resumes with those sums empty: they then cover the snapshots after
// the resume, which in a steady flow changes the body-force balance by far less than its
// error bar.
// 05: the contacts' states (contact history); a 04 checkpoint has none (its case's law has none).
// 06: the phase position; older checkpoints were all written at a sample, where it follows
// from the rest.
// 07: a split run's per-process state (Stepper::split_state), empty for one process; a 06
// checkpoint of a split run resumes split anew.
constexpr char checkpoint_magic[9] = "CDEMCK07";
constexpr char checkpoint_magic_06[9] = "CDEMCK06";
constexpr char checkpoint_magic_05[9] = "CDEMCK05";
constexpr char checkpoint_magic_04[9] = "CDEMCK04";
constexpr char checkpoint_magic_03[9] = "CDEMCK03";

void save_checkpoint(const std::filesystem::path& file, const io::Case& c, const ChuteResult& r,
                     const FlowDetector& f, const MeasurementState& m, const PhasePosition& position, const System& s,
                     const std::vector<contact::HistoryEntry>& history, const std::vector<char>& split_state) {
  io::BinaryWriter w;
  io::put_case(w, c);
  w.put(r.H0); w.put(r.settle_time); w.put(r.settled); w.put(r.packing_loaded); w.put(r.started_from_state);
  w.put(r.steady); w.put(r.steady_time); w.put(r.flowing_mass); w.put(r.flowing_particles);
  w.put_vector(r.timeseries);
  w.put(f);
  w.put(s.time); w.put(s.step);
  s.particles.for_each_array([&](const auto& v) { w.put_vector(v); });
  w.put(m.active); w.put(m.k); w.put(m.force_sum); w.put(m.contacts_sum); w.put(m.t0);
  w.put_vector(m.block_force);
  w.put_vector(m.block_steps);
  w.put(m.all_snapshots);
  put_sums(w, m.all_sums);
  w.put_vector(m.block_snapshots);
  w.put<std::uint64_t>(m.block_sums.size());
  for (const auto& b : m.block_sums) put_sums(w, b);
  w.put(m.centre_position_sum); w.put(m.centre_velocity_sum); w.put(m.centre_snapshots);
  w.put_vector(history);
  w.put(position);
  w.put_vector(split_state);
  w.write(file, checkpoint_magic);
}

// Restores what save_checkpoint wrote; the forces too, so the next step is bit for bit the
// one an uninterrupted run would take (on one process, or on as many as split_state's).
void load_checkpoint(const std::filesystem::path& file, const io::Case& c, ChuteResult& r, FlowDetector& f,
                     MeasurementState& m, PhasePosition& position, System& s, std::vector<char>& split_state) {
  io::BinaryReader in(file,
                      {checkpoint_magic, checkpoint_magic_06, checkpoint_magic_05, checkpoint_magic_04, checkpoint_magic_03});
  io::check_case(in, c, file);
  r.H0 = in.get<double>(); r.settle_time = in.get<double>(); r.settled = in.get<bool>();
  r.packing_loaded = in.get<bool>(); r.started_from_state = in.get<bool>();
  r.steady = in.get<bool>(); r.steady_time = in.get<double>(); r.flowing_mass = in.get<double>();
  r.flowing_particles = in.get<long long>();
  r.timeseries = in.get_vector<TimeseriesRow>();
  f = in.get<FlowDetector>();
  s.time = in.get<double>(); s.step = in.get<long long>();
  Particles& p = s.particles;
  p.for_each_array([&](auto& v) { v = in.get_vector<typename std::decay_t<decltype(v)>::value_type>(); });
  m.active = in.get<bool>(); m.k = in.get<long long>(); m.force_sum = in.get<Vec3>();
  m.contacts_sum = in.get<double>(); m.t0 = in.get<double>();
  m.block_force = in.get_vector<Vec3>();
  m.block_steps = in.get_vector<long long>();
  m.all_snapshots = in.get<int>();
  m.all_sums = get_sums(in);
  m.block_snapshots = in.get_vector<int>();
  m.block_sums.resize(in.get<std::uint64_t>());
  for (auto& b : m.block_sums) b = get_sums(in);
  if (in.version() <= 3) {
    m.centre_position_sum = in.get<Vec3>(); m.centre_velocity_sum = in.get<Vec3>(); m.centre_snapshots = in.get<int>();
  }
  s.contact_history = in.version() <= 2 ? in.get_vector<contact::HistoryEntry>() : std::vector<contact::HistoryEntry>{};
  position = in.version() <= 1 ? in.get<PhasePosition>()
                               : PhasePosition{f.done ? 0 : s.step, s.step - m.k, Vec3{}, Vec3{}};
  split_state = in.version() == 0 ? in.get_vector<char>() : std::vector<char>{};
  const std::size_t n = p.x.size();
  bool consistent = true;
  p.for_each_array([&](const auto& v) { consistent = consistent && v.size() == n; });
  if (!consistent || !in.at_end()) throw std::runtime_error(file.string() + " is inconsistent (array sizes differ)");
}

}  // namespace

ChuteResult run_chute(const io::Case& c, const RunOptions& opt) {
  if (c.run.threads > 0) omp_set_num_threads(static_cast<int>(c.run.threads));
  const auto t_start = Clock::now();
  ChuteResult r;
  const double d = c.material.diameter;
  const auto layout = scenario::chute_layout(c);
  FlowDetector flow;
  MeasurementState measurement;
  PhasePosition position;
  const bool checkpoints = !opt.checkpoint.empty();
  const run::Hooks hooks{opt.progress, opt.stop_requested};

  const bool have_packing = !c.run.packing.empty() || opt.resume;
  System s = have_packing ? scenario::chute_system(c) : scenario::build_chute(c, hooks);
  r.dt = s.dt;
  long long first_step = 0;  // of this process: a resumed run starts counting at its checkpoint
  std::optional<io::HeldForces> held;
  std::vector<char> split_state;
  if (opt.resume) {
    // A damaged checkpoint is refused, never half-loaded; the previous one is the fallback.
    io::load_checkpoint_or_previous(
        opt.checkpoint,
        [&](const std::filesystem::path& f) { load_checkpoint(f, c, r, flow, measurement, position, s, split_state); },
        [&] {
          r = ChuteResult{};
          r.dt = s.dt;
          flow = FlowDetector{};
          measurement = MeasurementState{};
          split_state.clear();
        });
    held.emplace(s.particles);
    scenario::apply_flow_field(s, c, r.H0);
  } else if (!c.run.packing.empty()) {
    scenario::load_packing(s, c.run.packing);
    r.packing_loaded = true;
    r.settled = true;
  }
  const std::unique_ptr<Stepper> stepper = make_stepper(opt.make_engine, s, c.run.skin_d * d);
  Stepper& engine = *stepper;
  first_step = s.step;
  if (held) {
    held->restore(s.particles);
    engine.set_base_force_sum(position.engine_force_sum);
    engine.restore_split_state(split_state);
  } else {
    engine.reorder();
    if (!have_packing) {
      const auto settled =
          scenario::settle(engine, c, hooks, [&] { check_health(s, engine.contacts(), d, c.run.max_overlap); });
      r.settle_time = settled.time;
      r.settled = settled.converged;
      r.settle_kinetic_energy = settled.kinetic_energy;
      for (std::size_t i = 0; i < s.particles.size(); ++i) {
        s.particles.set_velocity(i, {});
        s.particles.set_spin(i, {});
      }
      if (!opt.packing_cache.empty()) scenario::save_packing(s, opt.packing_cache, engine.history());
    }
    if (opt.packing_only) return r;
    r.H0 = snapshot_flow_height(c, s).h;
    r.flowing_mass = s.particles.flowing_mass();
    r.flowing_particles = static_cast<long long>(s.particles.flowing_count());
    if (!c.run.start_state.empty()) {
      scenario::load_packing(s, c.run.start_state);
      for (std::size_t i = 0; i < s.particles.size(); ++i) {
        s.particles.set_velocity(i, c.run.start_velocity_scale * s.particles.velocity(i));
        s.particles.set_spin(i, c.run.start_velocity_scale * s.particles.spin(i));
      }
      r.started_from_state = true;
    }
    scenario::apply_flow_field(s, c, r.H0);
    s.time = c.run.start_time;  // 0 unless a start state's flow goes on
    engine.refresh();
    // A flowing start is dilated above the settled packing: its first sample (already inside
    // the measurement when that starts at once) takes the top layer at its own height.
    flow.h = r.started_from_state ? snapshot_flow_height(c, s).h : r.H0;
    position.flow_start_step = s.step;
  }
  r.omega = s.field.omega;
  r.R = s.field.rotating() ? r.H0 * std::exp(c.field.log_R_over_H0) : 0.0;

  // Flow until steady: surface velocity averaged over consecutive windows.
  const long long sample_steps = std::max<long long>(1, std::llround(c.output.timeseries_interval / s.dt));
  const int samples_per_window = std::max(1, static_cast<int>(std::lround(c.run.steady_window / c.output.timeseries_interval)));
  const double kinetic_scale = r.flowing_particles > 0
                                    ? r.flowing_mass / static_cast<double>(r.flowing_particles) * c.field.N * standard_gravity * d
                                    : 0.0;
  auto sample_row = [&] {
    check_health(s, engine.contacts(), d, c.run.max_overlap);
    const double u = top_velocity(s, layout.base_top, flow.h, d);
    const double ke = scenario::kinetic_energy_per_flowing_particle(s.particles);
    if (!r.timeseries.empty()) check_kinetic_energy(s, r.timeseries.back().kinetic_energy, ke, kinetic_scale);
    r.timeseries.push_back({s.time, ke, u, engine.base_force()});
    return u;
  };
  auto readings = [&] {
    if (r.timeseries.empty()) return std::vector<run::Reading>{};
    return std::vector<run::Reading>{{"u_surface", r.timeseries.back().surface_velocity, "m/s"},
                                     {"KE", r.timeseries.back().kinetic_energy, "J"}};
  };
  auto last_checkpoint = Clock::now();
  double last_checkpoint_time = s.time;
  auto checkpoint_now = [&] {
    if (!checkpoints) return;
    position.engine_force_sum = engine.base_force_sum();
    save_checkpoint(opt.checkpoint, c, r, flow, measurement, position, s, engine.history(), engine.split_state());
    last_checkpoint = Clock::now();
    last_checkpoint_time = s.time;
  };
  auto checkpoint_due = [&] {
    return checkpoints &&
           (std::chrono::duration<double>(Clock::now() - last_checkpoint).count() > opt.checkpoint_wall_interval ||
            (opt.checkpoint_time_interval > 0 && s.time - last_checkpoint_time >= opt.checkpoint_time_interval - 0.5 * s.dt));
  };

  // VTU snapshots every output.vtu_interval of the flow clock, in both phases. The basal force
  // is taken from the engine at each (and, measuring, kept for the measurement's next event),
  // so that its sums are grouped by the run's events alone.
  const bool snapshots = opt.snapshot && c.output.vtu_interval > 0;
  const long long snapshot_steps = snapshots ? std::max<long long>(1, std::llround(c.output.vtu_interval / s.dt)) : 0;
  const long long flow_start = s.step - std::llround(s.time / s.dt);
  bool measuring = false;
  auto take_force = [&] {
    const Vec3 f = engine.take_base_force_sum();
    if (measuring) position.pending_force += f;
  };
  auto vtu_observer = [&](const long long& phase_start) {
    return run::Events(
        [&, snapshot_steps](long long k) {
          return k + snapshot_steps - (phase_start + k - flow_start) % snapshot_steps;
        },
        [&](long long) {
          take_force();
          opt.snapshot(s);
          return true;
        });
  };
  if (!opt.resume) {
    sample_row();
    if (snapshots && (s.step - flow_start) % snapshot_steps == 0) opt.snapshot(s);
    checkpoint_now();
  }
  run::Loop loop(engine, hooks);
  const double wait_limit = c.run.steady == "fixed" ? c.run.steady_time : c.run.max_flow_time;
  auto waiting = [&] { return !flow.done && s.time < wait_limit - 0.5 * s.dt; };
  if (waiting()) {
    run::Events sampler = run::every(sample_steps, [&](long long) {
      flow.h = snapshot_flow_height(c, s).h;
      const double u = sample_row();
      if (c.run.steady == "detect") {
        flow.window_sum += u;
        if (++flow.in_window == samples_per_window) {
          const double mean = flow.window_sum / flow.in_window;
          flow.window_sum = 0;
          flow.in_window = 0;
          if (std::isfinite(flow.previous_window) &&
              std::abs(mean - flow.previous_window) < c.run.steady_tolerance * std::abs(mean)) {
            r.steady = true;
            flow.done = true;
          }
          flow.previous_window = mean;
        }
      }
      if (checkpoint_due()) checkpoint_now();
      return waiting();
    });
    run::Events vtu = vtu_observer(position.flow_start_step);
    run::Phase phase;
    phase.name = "flow";
    phase.expected_duration = wait_limit;
    phase.max_steps = std::numeric_limits<long long>::max();
    phase.first_step = s.step - position.flow_start_step;
    phase.observers = {&sampler};
    if (snapshots) phase.observers.insert(phase.observers.begin(), &vtu);
    phase.elapsed = [&] { return s.time; };
    phase.readings = readings;
    phase.report_at = [&](long long k) { return k % sample_steps == 0; };
    phase.on_stop = [&](long long) {
      checkpoint_now();
      return fmt::format("interrupted at t = {:.5g} s of flow; checkpoint written", s.time);
    };
    loop.run(phase);
  }
  MeasurementState& m = measurement;
  if (!m.active) {
    flow.done = true;
    r.steady_time = s.time;
    checkpoint_now();
  }

  // Measurement: profiles from snapshots, basal force averaged over every step. Error bars
  // from block averages: the measurement cut into consecutive blocks, each with its own
  // profiles and basal force. A checkpoint taken in the middle carries all of it.
  measure::ProfileAccumulator acc(grid_of(c, s));
  std::vector<measure::ProfileAccumulator> block_profiles(error_blocks, measure::ProfileAccumulator(grid_of(c, s)));
  if (m.active) {
    if (m.block_sums.size() != block_profiles.size() || m.block_force.size() != block_profiles.size())
      throw std::runtime_error(opt.checkpoint.string() + " is inconsistent (measurement blocks)");
    try {
      acc.restore(m.all_snapshots, m.all_sums);
      for (std::size_t b = 0; b < block_profiles.size(); ++b) block_profiles[b].restore(m.block_snapshots[b], m.block_sums[b]);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(opt.checkpoint.string() + " is inconsistent (" + e.what() + ")");
    }
  } else {
    m = MeasurementState{};
    m.active = true;
    m.t0 = s.time;
    m.block_force.assign(error_blocks, Vec3{});
    m.block_steps.assign(error_blocks, 0);
    position.measure_start_step = s.step;
    position.pending_force = {};
    engine.take_base_force_sum();  // the flow's, since its last snapshot
  }
  measuring = true;
  auto checkpoint_measurement = [&] {
    m.all_snapshots = acc.snapshots();
    m.all_sums = acc.sums();
    m.block_snapshots.clear();
    m.block_sums.clear();
    for (const auto& b : block_profiles) {
      m.block_snapshots.push_back(b.snapshots());
      m.block_sums.push_back(b.sums());
    }
    checkpoint_now();
  };
  const long long measure_steps = std::max<long long>(1, std::llround(c.run.measure_time / s.dt));
  const long long snapshot_every = std::max<long long>(1, measure_steps / c.run.measure_snapshots);
  // Events: a sample row every sample_steps, a profile snapshot every snapshot_every, the
  // last step of each error block (block b holds the steps k with (k - 1) * error_blocks /
  // measure_steps = b). Each event adds the basal force since the last one to its block.
  auto next_multiple = [](long long k, long long every) { return (k / every + 1) * every; };
  auto block_of = [&](long long k) { return static_cast<std::size_t>(k * error_blocks / measure_steps); };
  run::Events measurer(
      [&](long long k) {
        const long long block_end = (static_cast<long long>(block_of(k) + 1) * measure_steps - 1) / error_blocks + 1;
        return std::min({measure_steps, block_end, next_multiple(k, sample_steps), next_multiple(k, snapshot_every)});
      },
      [&](long long next) {
        take_force();
        const Vec3 force = position.pending_force;
        position.pending_force = {};
        const std::size_t block = block_of(m.k);
        m.force_sum += force;
        m.block_force[block] += force;
        m.block_steps[block] += next - m.k;
        m.k = next;
        if (next % snapshot_every == 0) {
          const auto contacts = contact_records(engine);
          acc.add_snapshot(view_of(s.particles), contacts);
          block_profiles[block].add_snapshot(view_of(s.particles), contacts);
          m.contacts_sum += static_cast<double>(engine.contact_count());
          const auto [centre, velocity] = flowing_centre(s.particles);
          m.centre_position_sum += centre;
          m.centre_velocity_sum += velocity;
          ++m.centre_snapshots;
        }
        if (next % sample_steps == 0) {
          flow.h = snapshot_flow_height(c, s).h;
          sample_row();
          if (m.k < measure_steps && checkpoint_due()) checkpoint_measurement();
        }
        return true;
      });
  {
    run::Events vtu = vtu_observer(position.measure_start_step);
    run::Phase phase;
    phase.name = "measurement";
    phase.expected_duration = c.run.measure_time;
    phase.max_steps = measure_steps;
    phase.first_step = s.step - position.measure_start_step;
    phase.observers = {&measurer};
    if (snapshots) phase.observers.insert(phase.observers.begin(), &vtu);
    phase.elapsed = [&] { return s.time - m.t0; };
    phase.readings = readings;
    phase.report_at = [&](long long k) { return k % sample_steps == 0; };
    phase.on_stop = [&](long long k) {
      checkpoint_measurement();
      return fmt::format("interrupted at t = {:.5g} s, {:.0f}% through the measurement; checkpoint written", s.time,
                         100.0 * static_cast<double>(k) / static_cast<double>(measure_steps));
    };
    loop.run(phase);
  }
  r.loop_time = loop.step_time();
  const Vec3 force_sum = m.force_sum;
  const double contacts_sum = m.contacts_sum;
  const std::vector<Vec3>& block_force = m.block_force;
  const std::vector<long long>& block_steps = m.block_steps;
  r.flow_time = s.time;
  r.steps = s.step;
  if (!opt.final_state.empty()) scenario::save_packing(s, opt.final_state, engine.history());
  r.basal_force = force_sum / static_cast<double>(measure_steps);
  r.profiles = acc.result();
  r.flow = measure::flow_height(r.profiles);
  r.contacts_per_particle = 2.0 * contacts_sum / acc.snapshots() / static_cast<double>(s.particles.size());
  const double weight = r.flowing_mass * c.field.N * standard_gravity;
  r.basal_force_ratio = norm(r.basal_force) / weight;
  r.mu_eff = r.basal_force.x / std::abs(r.basal_force.y);
  r.surface_velocity = measure::surface_velocity(r.profiles, r.flow.h, d);
  r.mean_velocity = measure::depth_averaged_velocity(r.profiles, r.flow.h);
  {
    std::vector<double> mu, fb, phi, us, hs;
    for (int b = 0; b < error_blocks; ++b) {
      if (block_steps[b] == 0 || block_profiles[b].snapshots() == 0) continue;
      const Vec3 f = block_force[b] / static_cast<double>(block_steps[b]);
      mu.push_back(f.x / std::abs(f.y));
      fb.push_back(norm(f) / weight);
      const auto prof = block_profiles[b].result();
      const auto fh = measure::flow_height(prof);
      phi.push_back(fh.phi_star);
      hs.push_back(fh.h);
      us.push_back(measure::surface_velocity(prof, fh.h, d));
    }
    r.error_blocks = static_cast<int>(mu.size());
    r.mu_eff_error = standard_error(mu);
    r.basal_force_ratio_error = standard_error(fb);
    r.phi_star_error = standard_error(phi);
    r.flow_height_error = standard_error(hs);
    r.surface_velocity_error = standard_error(us);
  }
  if (m.centre_snapshots > 0)
    r.balance = body_force_balance(c, r.H0, m.centre_position_sum / m.centre_snapshots,
                                   m.centre_velocity_sum / m.centre_snapshots);
  {
    std::vector<double> t, u;
    for (const TimeseriesRow& row : r.timeseries)
      if (row.t >= m.t0 - 0.5 * s.dt) {
        t.push_back(row.t);
        u.push_back(row.surface_velocity);
      }
    if (const auto trend = measure::block_trend(t, u, error_blocks)) {
      r.surface_drift = trend->relative_change();
      r.surface_drift_error = trend->relative_change_error();
    }
  }

  const auto fp = flow_params(r, c);
  r.u_star = theory::u_star(fp);
  r.froude = theory::froude_number(r.mean_velocity, r.u_star);
  std::vector<double> ys, us;
  for (std::size_t k = 0; k < r.profiles.y.size(); ++k)
    if (r.profiles.y[k] <= r.flow.h && std::isfinite(r.profiles.ux[k])) {
      ys.push_back(r.profiles.y[k]);
      us.push_back(r.profiles.ux[k]);
    }
  r.bagnold_fit = fit_profile("bagnold", ys, us, fp);
  r.headline_fit = r.bagnold_fit;
  if (c.field.scenario == Scenario::centrifugal_coriolis) {
    for (auto m : theory::all_coriolis_models)
      r.coriolis_fits.push_back(fit_profile(std::string(theory::to_string(m)), ys, us, fp));
    r.headline_fit = r.coriolis_fits.front();
  }
  r.wall_time = std::chrono::duration<double>(Clock::now() - t_start).count();
  const double particle_steps = static_cast<double>(s.step - first_step) * static_cast<double>(r.flowing_particles);
  r.particle_steps_per_second = particle_steps / r.wall_time;
  r.loop_particle_steps_per_second = r.loop_time > 0 ? particle_steps / r.loop_time : 0.0;
  r.kernel_isa = kernel::isa_name(engine.kernel_isa());
  return r;
}

}  // namespace centridem::study
