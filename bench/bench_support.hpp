#pragma once
// Shared set-up of the benchmarks: a chute sample compacted like the study's, but faster.
//
// The study compacts build_chute's random placement (solid fraction 0.3, up to ~70 d
// above the base for its 7956 particles) under 1 g; at dt = 0.02 t_c the free fall alone
// takes ~3e5 steps. Here the same placement falls under the flow's field strength N g
// instead (N = 50: ~4.4e4 steps) and the bed is then quenched to rest. The packing is a
// random one like the study's, and about as dense (bulk solid fraction phi* measured 0.60
// for 2000 particles and 0.62 for 7956, against 0.60 for a packing made by the study).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <string>
#include <vector>

#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/measure/profiles.hpp"
#include "centridem/scenario/chute.hpp"

namespace centridem::bench {

inline void zero_velocities(Particles& p) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.set_velocity(i, {});
    p.set_spin(i, {});
  }
}

struct CompactResult {
  long long steps;
  double kinetic_energy;  // per flowing particle in the last chunk, in units of m N g cos(zeta) d
};

// Compacts build_chute's random placement under N g cos(zeta) normal to the base and
// leaves it at rest, as the study's sample is before the flow field is switched on.
// After the free fall of the placement region (as in scenario::settle), the particles are
// stopped after every chunk of 2000 steps (a quench, so the bed does not bounce for many
// periods); done when a chunk started from rest gains less than tolerance m N g d of
// kinetic energy per flowing particle (m of the mean particle; free fall gains ~0.15 in a
// chunk), or after max_steps. The caller sets the field it wants and calls refresh().
inline CompactResult compact(Engine& engine, const io::Case& c, long long max_steps, double tolerance) {
  constexpr long long chunk = 2000;
  System& s = engine.system();
  const auto layout = scenario::chute_layout(c);
  const double g = c.field.N * standard_gravity * std::cos(scenario::slope_radians(c));
  const double unit = sphere_mass(0.5 * c.material.diameter, c.material.density) * g * c.material.diameter;
  const auto free_fall = std::llround(std::sqrt(2 * (layout.fill_top - layout.base_top) / g) / s.dt);
  s.field = uniform_field(0.0, 0.0);
  s.field.uniform = {0, -g, 0};
  engine.refresh();
  CompactResult r{0, 0.0};
  const long long fall = std::min<long long>(free_fall, max_steps);
  engine.run(fall);
  r.steps = fall;
  while (r.steps < max_steps) {
    zero_velocities(s.particles);
    engine.run(chunk);
    r.steps += chunk;
    r.kinetic_energy = scenario::kinetic_energy_per_flowing_particle(s.particles) / unit;
    if (r.kinetic_energy < tolerance) break;
  }
  zero_velocities(s.particles);
  return r;
}

// Flow height (m) of one snapshot, measured as the study measures H0.
inline double flow_height(const io::Case& c, const System& s) {
  const double base_top = scenario::chute_layout(c).base_top;
  const double w = c.output.slab_width_d * c.material.diameter;
  const Vec3 L = s.box.length();
  const int slabs = static_cast<int>(std::ceil((s.box.hi.y - base_top) / w));
  measure::ProfileAccumulator acc({base_top, w, slabs, L.x * L.z, c.material.density, c.material.diameter});
  const Particles& p = s.particles;
  acc.add_snapshot({p.x, p.y, p.z, p.vx, p.vy, p.vz, p.radius, p.mass, p.fixed}, {});
  return measure::flow_height(acc.result()).h;
}

// What bench_from_state and bench_domain run: the study's default case with field.N=50 and
// the given KEY=VALUE overrides, from `state` (a flowing state.bin) in the field of the
// packing's H0 (PACKING, default the paper sweep's packing).
struct FlowingState {
  io::Case c;
  System start;
  double H0;  // m
};
inline FlowingState flowing_state(const char* state, const std::vector<std::string>& overrides, const char* name) {
  std::vector<std::string> sets = {"field.N=50"};
  sets.insert(sets.end(), overrides.begin(), overrides.end());
  FlowingState f{io::parse_case("", name, sets), {}, 0.0};
  const char* packing = std::getenv("PACKING");
  f.start = scenario::build_chute(f.c);
  scenario::load_packing(f.start, packing ? packing : CENTRIDEM_SOURCE_DIR "/docs/results/paper/packings/packing-b6304f3cf084a659.bin");
  f.H0 = flow_height(f.c, f.start);
  scenario::load_packing(f.start, state);
  scenario::apply_flow_field(f.start, f.c, f.H0);
  return f;
}

}  // namespace centridem::bench
