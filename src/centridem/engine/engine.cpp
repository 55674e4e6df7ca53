#include "centridem/engine/engine.hpp"

#include <cmath>

namespace centridem {

std::vector<PlaneWall> box_walls(const Vec3& lo, const Vec3& hi) {
  return {{lo, {1, 0, 0}}, {hi, {-1, 0, 0}}, {lo, {0, 1, 0}, true}, {hi, {0, -1, 0}}, {lo, {0, 0, 1}}, {hi, {0, 0, -1}}};
}

Engine::Engine(System& system, double skin) : sys_(system), neighbors_(skin) { refresh(); }

void Engine::refresh() {
  neighbors_.build(sys_.particles, sys_.box);
  compute_forces();
}

void Engine::run(long long steps) {
  for (long long s = 0; s < steps; ++s) step();
}

void Engine::step() {
  half_kick();
  rotate_half();
  drift();
  rotate_half();
  if (neighbors_.needs_rebuild(sys_.particles, sys_.box)) neighbors_.build(sys_.particles, sys_.box);
  compute_forces();
  half_kick();
  sys_.time += sys_.dt;
  ++sys_.step;
}

void Engine::half_kick() {
  Particles& p = sys_.particles;
  const double h = 0.5 * sys_.dt;
  const Field& f = sys_.field;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    const Vec3 a = f.acceleration(p.position(i));
    p.vx[i] += h * (p.fx[i] * p.inv_mass[i] + a.x);
    p.vy[i] += h * (p.fy[i] * p.inv_mass[i] + a.y);
    p.vz[i] += h * (p.fz[i] * p.inv_mass[i] + a.z);
    p.wx[i] += h * p.tx[i] * p.inv_inertia[i];
    p.wy[i] += h * p.ty[i] * p.inv_inertia[i];
    p.wz[i] += h * p.tz[i] * p.inv_inertia[i];
  }
}

// Half of the step's Coriolis rotation, done exactly: velocities turn about e_z by
// rate*dt/2 and spins (dw/dt = -W x w) by half that angle. No work is done.
void Engine::rotate_half() {
  const double rate = sys_.field.velocity_rotation_rate();
  if (rate == 0.0) return;
  const double angle_v = 0.5 * rate * sys_.dt, angle_w = 0.25 * rate * sys_.dt;
  const double cv = std::cos(angle_v), sv = std::sin(angle_v);
  const double cw = std::cos(angle_w), sw = std::sin(angle_w);
  Particles& p = sys_.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    const double vx = p.vx[i], vy = p.vy[i];
    p.vx[i] = cv * vx - sv * vy;
    p.vy[i] = sv * vx + cv * vy;
    const double wx = p.wx[i], wy = p.wy[i];
    p.wx[i] = cw * wx - sw * wy;
    p.wy[i] = sw * wx + cw * wy;
  }
}

void Engine::drift() {
  Particles& p = sys_.particles;
  const double dt = sys_.dt;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    p.set_position(i, sys_.box.wrap(p.position(i) + dt * p.velocity(i)));
  }
}

// Visits every contact of the current state once: visit(i, j, branch, force) with
// j == npos for a wall. The single place where contacts are found and their law evaluated.
template <class Visit>
void for_each_contact(const System& sys, const NeighborList& neighbors, Visit&& visit) {
  const Particles& p = sys.particles;
  const auto& off = neighbors.offsets();
  const auto& nb = neighbors.partners();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 xi = p.position(i);
    for (std::uint32_t k = off[i]; k < off[i + 1]; ++k) {
      const std::size_t j = nb[k];
      const Vec3 d = sys.box.minimum_image(p.position(j) - xi);
      const double dist2 = norm2(d);
      const double reach = p.radius[i] + p.radius[j];
      if (dist2 >= reach * reach) continue;
      const double dist = std::sqrt(dist2);
      const auto f = contact::pair_force(d / dist, reach - dist, p.radius[i], p.radius[j], p.velocity(i),
                                         p.velocity(j), p.spin(i), p.spin(j),
                                         contact::reduced_mass(p.inv_mass[i], p.inv_mass[j]), sys.material);
      visit(i, j, d, f);
    }
  }
  for (const PlaneWall& w : sys.walls) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.fixed[i]) continue;
      const double gap = dot(p.position(i) - w.point, w.normal);
      if (gap >= p.radius[i]) continue;
      const auto f = contact::wall_force(w.normal, gap, p.radius[i], p.velocity(i), p.spin(i), p.mass[i],
                                         sys.wall_material);
      visit(i, w.is_base ? ContactSample::base_wall : ContactSample::wall, -2.0 * gap * w.normal, f);
    }
  }
}

void Engine::compute_forces() {
  Particles& p = sys_.particles;
  p.clear_forces();
  base_force_ = {};
  contact_count_ = 0;
  for_each_contact(sys_, neighbors_, [&](std::size_t i, std::size_t j, const Vec3&, const contact::Force& f) {
    p.fx[i] += f.on_i.x; p.fy[i] += f.on_i.y; p.fz[i] += f.on_i.z;
    p.tx[i] += f.torque_i.x; p.ty[i] += f.torque_i.y; p.tz[i] += f.torque_i.z;
    ++contact_count_;
    if (j >= ContactSample::wall) {
      if (j == ContactSample::base_wall) base_force_ -= f.on_i;
      return;
    }
    p.fx[j] -= f.on_i.x; p.fy[j] -= f.on_i.y; p.fz[j] -= f.on_i.z;
    p.tx[j] += f.torque_j.x; p.ty[j] += f.torque_j.y; p.tz[j] += f.torque_j.z;
    if (p.fixed[j]) base_force_ -= f.on_i;
    if (p.fixed[i]) base_force_ += f.on_i;
  });
  // Fixed particles carry no force: they never move, and their entries would only mislead.
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!p.fixed[i]) continue;
    p.fx[i] = p.fy[i] = p.fz[i] = p.tx[i] = p.ty[i] = p.tz[i] = 0.0;
  }
}

std::vector<ContactSample> Engine::contacts() const {
  std::vector<ContactSample> out;
  for_each_contact(sys_, neighbors_, [&](std::size_t i, std::size_t j, const Vec3& branch, const contact::Force& f) {
    out.push_back({i, j, branch, f.on_i});
  });
  return out;
}

}  // namespace centridem
