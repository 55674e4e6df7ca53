#include "centridem/scenario/single_particle.hpp"

#include <cmath>

#include "centridem/contact/contact_law.hpp"
#include "centridem/engine/engine.hpp"

namespace centridem::scenario {

std::vector<TrajectorySample> run_single_particle(const SingleParticleSetup& setup) {
  // Table 2 material.
  const double density = 2000, diameter = 1e-4, stiffness = 100;
  const double alpha_n = contact::damping_ratio_from_restitution(0.88);
  System s;
  const double half = 0.5 * setup.box_side, thick = 10 * diameter;
  s.box.lo = {-half, -half, -thick};
  s.box.hi = {half, half, thick};
  s.walls = box_walls(s.box.lo, s.box.hi);
  s.material = {stiffness, alpha_n, 0.5, 0.5};
  s.wall_material = {stiffness, alpha_n, 0.5, setup.wall_friction};
  s.field.scenario = Scenario::centrifugal_coriolis;
  s.field.omega = setup.omega;
  s.field.sense = setup.sense;
  s.field.axis = {0, 0, 0};
  s.particles.add({setup.r0, 0, 0}, diameter / 2, density, false);
  if (setup.counter_rotating) s.particles.set_velocity(0, {0, -setup.sense * setup.omega * setup.r0, 0});
  const double tc = contact::collision_time(stiffness, s.particles.mass[0], alpha_n);
  // Resolve both the wall contacts and the rotation.
  s.dt = std::min(tc / 50, 1e-4 / setup.omega);
  Engine engine(s, 0.1 * diameter);

  const double scale = setup.omega * setup.omega * setup.r0;
  std::vector<TrajectorySample> out;
  auto sample = [&] {
    const Vec3 x = s.particles.position(0), v = s.particles.velocity(0);
    const double r = std::hypot(x.x, x.y);
    const Vec3 radial = r > 0 ? Vec3{x.x / r, x.y / r, 0} : Vec3{1, 0, 0};
    out.push_back({s.time, x.x, x.y, r, dot(s.field.centrifugal(x), radial) / scale,
                   dot(s.field.coriolis_acceleration(v), radial) / scale});
  };
  const long long per_sample = std::max<long long>(1, std::llround(setup.sample_interval / s.dt));
  const long long samples = std::llround(setup.duration / (per_sample * s.dt));
  sample();
  for (long long k = 0; k < samples; ++k) {
    engine.run(per_sample);
    sample();
  }
  return out;
}

}  // namespace centridem::scenario
