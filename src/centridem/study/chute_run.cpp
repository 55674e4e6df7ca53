#include "centridem/study/chute_run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>

#include "centridem/scenario/chute.hpp"

namespace centridem::study {

namespace {

using Clock = std::chrono::steady_clock;

measure::ParticleView view_of(const Particles& p) {
  return {p.x, p.y, p.z, p.vx, p.vy, p.vz, p.radius, p.mass, p.fixed};
}

std::vector<measure::ContactRecord> contact_records(const Engine& e) {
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

}  // namespace

theory::FlowParams flow_params(const ChuteResult& r, const io::Case& c) {
  theory::FlowParams fp;
  fp.h = r.flow.h;
  fp.d = c.material.diameter;
  fp.phi = r.flow.phi_star;
  fp.slope = scenario::slope_radians(c);
  fp.g_eff = c.field.N * standard_gravity;
  fp.omega = c.field.scenario == Scenario::centrifugal_coriolis ? r.omega : 0.0;
  fp.sense = c.field.sense;
  return fp;
}

double fitted_velocity(const ChuteResult& r, const io::Case& c, const std::string& model, double y) {
  const auto fp = flow_params(r, c);
  if (model == "bagnold") return theory::bagnold_velocity(y, r.bagnold_fit.I, fp);
  for (const auto& f : r.coriolis_fits)
    if (f.model == model) return theory::coriolis_velocity(theory::parse_coriolis_model(model), y, f.I, fp);
  return std::nan("");
}

ChuteResult run_chute(const io::Case& c, const RunOptions& opt) {
  if (c.run.threads > 0) omp_set_num_threads(static_cast<int>(c.run.threads));
  const auto t_start = Clock::now();
  ChuteResult r;
  const double d = c.material.diameter;
  const auto layout = scenario::chute_layout(c);

  const bool have_packing = !c.run.packing.empty();
  System s = have_packing ? scenario::chute_system(c) : scenario::build_chute(c);
  r.dt = s.dt;
  if (have_packing) {
    scenario::load_packing(s, c.run.packing);
    r.packing_loaded = true;
    r.settled = true;
  }
  Engine engine(s, c.run.skin_d * d);
  auto report = [&](const std::string& phase, double t, double duration, double u, double ke) {
    if (!opt.progress) return;
    const double wall = std::chrono::duration<double>(Clock::now() - t_start).count();
    opt.progress({phase, t, duration, wall > 0 ? static_cast<double>(s.step) / wall : 0.0, u, ke});
  };
  if (!have_packing) {
    const auto settled = scenario::settle(engine, c, [&](double t, double ke) { report("compaction", t, c.run.settle_max_time, 0, ke); });
    r.settle_time = settled.time;
    r.settled = settled.converged;
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
      s.particles.set_velocity(i, {});
      s.particles.set_spin(i, {});
    }
    if (!opt.packing_cache.empty()) scenario::save_packing(s, opt.packing_cache);
  }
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
  r.omega = s.field.omega;
  r.R = s.field.rotating() ? r.H0 * std::exp(c.field.log_R_over_H0) : 0.0;
  s.time = 0;
  engine.refresh();

  // Flow until steady: surface velocity averaged over consecutive windows.
  const long long sample_steps = std::max<long long>(1, std::llround(c.output.timeseries_interval / s.dt));
  const int samples_per_window = std::max(1, static_cast<int>(std::lround(c.run.steady_window / c.output.timeseries_interval)));
  double h = r.H0, window_sum = 0, previous_window = std::nan("");
  int in_window = 0;
  auto sample_row = [&] {
    const double u = top_velocity(s, layout.base_top, h, d);
    r.timeseries.push_back({s.time, scenario::kinetic_energy_per_flowing_particle(s.particles), u, engine.base_force()});
    return u;
  };
  sample_row();
  const bool snapshots = opt.snapshot && c.output.vtu_interval > 0;
  const long long snapshot_steps = snapshots ? std::max<long long>(1, std::llround(c.output.vtu_interval / s.dt)) : 0;
  const long long flow_start = s.step;
  auto maybe_snapshot = [&] {
    if (snapshots && (s.step - flow_start) % snapshot_steps == 0) opt.snapshot(s);
  };
  maybe_snapshot();
  const double wait_limit = c.run.steady == "fixed" ? c.run.steady_time : c.run.max_flow_time;
  while (s.time < wait_limit - 0.5 * s.dt) {
    for (long long k = 0; k < sample_steps; ++k) {
      engine.step();
      maybe_snapshot();
    }
    h = snapshot_flow_height(c, s).h;
    const double u = sample_row();
    report("flow", s.time, wait_limit, u, r.timeseries.back().kinetic_energy);
    if (c.run.steady == "fixed") continue;
    window_sum += u;
    if (++in_window < samples_per_window) continue;
    const double mean = window_sum / in_window;
    window_sum = 0;
    in_window = 0;
    if (std::isfinite(previous_window) && std::abs(mean - previous_window) < c.run.steady_tolerance * std::abs(mean)) {
      r.steady = true;
      break;
    }
    previous_window = mean;
  }
  if (c.run.steady == "fixed") r.steady = true;
  r.steady_time = s.time;

  // Measurement: profiles from snapshots, basal force averaged over every step.
  measure::ProfileAccumulator acc(grid_of(c, s));
  const long long measure_steps = std::max<long long>(1, std::llround(c.run.measure_time / s.dt));
  const long long snapshot_every = std::max<long long>(1, measure_steps / c.run.measure_snapshots);
  Vec3 force_sum{};
  double contacts_sum = 0;
  const double t_measure0 = s.time;
  for (long long k = 1; k <= measure_steps; ++k) {
    engine.step();
    maybe_snapshot();
    force_sum += engine.base_force();
    if (k % snapshot_every == 0) {
      acc.add_snapshot(view_of(s.particles), contact_records(engine));
      contacts_sum += static_cast<double>(engine.contact_count());
    }
    if (k % sample_steps == 0) {
      h = snapshot_flow_height(c, s).h;
      const double u = sample_row();
      report("measurement", s.time - t_measure0, c.run.measure_time, u, r.timeseries.back().kinetic_energy);
    }
  }
  r.flow_time = s.time;
  r.steps = s.step;
  if (!opt.final_state.empty()) scenario::save_packing(s, opt.final_state);
  r.basal_force = force_sum / static_cast<double>(measure_steps);
  r.profiles = acc.result();
  r.flow = measure::flow_height(r.profiles);
  r.contacts_per_particle = 2.0 * contacts_sum / acc.snapshots() / static_cast<double>(s.particles.size());
  const double weight = r.flowing_mass * c.field.N * standard_gravity;
  r.basal_force_ratio = norm(r.basal_force) / weight;
  r.mu_eff = r.basal_force.x / std::abs(r.basal_force.y);
  r.surface_velocity = measure::surface_velocity(r.profiles, r.flow.h, d);
  r.mean_velocity = measure::depth_averaged_velocity(r.profiles, r.flow.h);

  const auto fp = flow_params(r, c);
  r.u_star = theory::u_star(fp);
  r.froude = theory::froude_number(r.mean_velocity, r.u_star);
  std::vector<double> ys, us;
  for (std::size_t k = 0; k < r.profiles.y.size(); ++k)
    if (r.profiles.y[k] <= r.flow.h && std::isfinite(r.profiles.ux[k])) {
      ys.push_back(r.profiles.y[k]);
      us.push_back(r.profiles.ux[k]);
    }
  r.bagnold_fit = theory::fit_bagnold(ys, us, fp);
  r.headline_fit = r.bagnold_fit;
  if (c.field.scenario == Scenario::centrifugal_coriolis) {
    for (auto m : theory::all_coriolis_models) r.coriolis_fits.push_back(theory::fit_coriolis(m, ys, us, fp));
    r.headline_fit = r.coriolis_fits.front();
  }
  r.wall_time = std::chrono::duration<double>(Clock::now() - t_start).count();
  r.particle_steps_per_second = static_cast<double>(s.step) * static_cast<double>(r.flowing_particles) / r.wall_time;
  return r;
}

}  // namespace centridem::study
