#include "centridem/engine/engine.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

namespace centridem {

namespace {

// Below this many particles a parallel region costs more than it saves.
constexpr std::size_t parallel_threshold = 512;

int thread_count(std::size_t n) { return n > parallel_threshold ? omp_get_max_threads() : 1; }

// Runs body(thread, begin, end) over a fixed partition of [0, n) into contiguous blocks,
// one per thread: the partition depends only on n and the thread count, so reductions
// done in thread order give the same bits every run. One thread: no parallel region.
template <class Body>
void for_blocks(std::size_t n, int threads, Body&& body) {
  if (threads <= 1) {
    body(0, std::size_t{0}, n);
    return;
  }
#pragma omp parallel num_threads(threads)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto T = static_cast<std::size_t>(omp_get_num_threads());
    body(static_cast<int>(t), n * t / T, n * (t + 1) / T);
  }
}

// Pairs (i, j > i) of particle i that are in contact: visit(j, branch, force).
template <class Visit>
void visit_pairs_of(const System& sys, const NeighborList& neighbors, std::size_t i, Visit&& visit) {
  const Particles& p = sys.particles;
  const auto& off = neighbors.offsets();
  const auto& nb = neighbors.partners();
  const Vec3 xi = p.position(i), vi = p.velocity(i), wi = p.spin(i);
  const double ri = p.radius[i], inv_mi = p.inv_mass[i];
  for (std::uint32_t k = off[i]; k < off[i + 1]; ++k) {
    const std::size_t j = nb[k];
    const Vec3 d = sys.box.minimum_image(p.position(j) - xi);
    const double dist2 = norm2(d);
    const double reach = ri + p.radius[j];
    if (dist2 >= reach * reach) continue;
    const double dist = std::sqrt(dist2);
    const auto f = contact::pair_force(d / dist, reach - dist, ri, p.radius[j], vi, p.velocity(j), wi, p.spin(j),
                                       contact::reduced_mass(inv_mi, p.inv_mass[j]), sys.material);
    visit(j, d, f);
  }
}

// Plane walls touching particle i: visit(wall, branch, force).
template <class Visit>
void visit_walls_of(const System& sys, std::size_t i, Visit&& visit) {
  const Particles& p = sys.particles;
  if (p.fixed[i]) return;
  for (const PlaneWall& w : sys.walls) {
    const double gap = dot(p.position(i) - w.point, w.normal);
    if (gap >= p.radius[i]) continue;
    const auto f = contact::wall_force(w.normal, gap, p.radius[i], p.velocity(i), p.spin(i), p.mass[i], sys.wall_material);
    visit(w, -2.0 * gap * w.normal, f);
  }
}

}  // namespace

std::vector<PlaneWall> box_walls(const Vec3& lo, const Vec3& hi) {
  return {{lo, {1, 0, 0}}, {hi, {-1, 0, 0}}, {lo, {0, 1, 0}, true}, {hi, {0, -1, 0}}, {lo, {0, 0, 1}}, {hi, {0, 0, -1}}};
}

Engine::Engine(System& system, double skin) : sys_(system), neighbors_(skin) { refresh(); }

void Engine::refresh() {
  neighbors_.build(sys_.particles, sys_.box);
  compute_forces();
}

void Engine::reorder() {
  sys_.particles.permute(neighbors_.spatial_order(sys_.particles, sys_.box));
  neighbors_.build(sys_.particles, sys_.box);
}

void Engine::run(long long steps) {
  for (long long s = 0; s < steps; ++s) step();
}

void Engine::step() {
  half_kick();
  rotate_half();
  drift();
  rotate_half();
  // Reordering on a fixed schedule of steps (not at list rebuilds, whose timing depends on
  // when the list was last built) keeps a resumed run on the same bits.
  if (sys_.particles.size() > 64 && (sys_.step + 1) % reorder_interval == 0)
    reorder();
  else if (neighbors_.needs_rebuild(sys_.particles, sys_.box))
    neighbors_.build(sys_.particles, sys_.box);
  compute_forces();
  half_kick();
  sys_.time += sys_.dt;
  ++sys_.step;
}

void Engine::half_kick() {
  Particles& p = sys_.particles;
  const double h = 0.5 * sys_.dt;
  const Field& f = sys_.field;
  const std::size_t n = p.size();
  for_blocks(n, thread_count(n), [&](int, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    if (p.fixed[i]) continue;
    const Vec3 a = f.acceleration(p.position(i));
    p.vx[i] += h * (p.fx[i] * p.inv_mass[i] + a.x);
    p.vy[i] += h * (p.fy[i] * p.inv_mass[i] + a.y);
    p.vz[i] += h * (p.fz[i] * p.inv_mass[i] + a.z);
    p.wx[i] += h * p.tx[i] * p.inv_inertia[i];
    p.wy[i] += h * p.ty[i] * p.inv_inertia[i];
    p.wz[i] += h * p.tz[i] * p.inv_inertia[i];
  }
  });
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
  const std::size_t n = p.size();
  for_blocks(n, thread_count(n), [&](int, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    if (p.fixed[i]) continue;
    const double vx = p.vx[i], vy = p.vy[i];
    p.vx[i] = cv * vx - sv * vy;
    p.vy[i] = sv * vx + cv * vy;
    const double wx = p.wx[i], wy = p.wy[i];
    p.wx[i] = cw * wx - sw * wy;
    p.wy[i] = sw * wx + cw * wy;
  }
  });
}

void Engine::drift() {
  Particles& p = sys_.particles;
  const double dt = sys_.dt;
  const std::size_t n = p.size();
  for_blocks(n, thread_count(n), [&](int, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      if (p.fixed[i]) continue;
      p.set_position(i, sys_.box.wrap(p.position(i) + dt * p.velocity(i)));
    }
  });
}

// Each thread sums the pair forces of its static block of particles into its own buffer
// and the buffers are added in thread order: no atomics, and for a given thread count the
// same bits every run.
void Engine::compute_forces() {
  Particles& p = sys_.particles;
  const std::size_t n = p.size();
  const int threads = thread_count(n);
  buffers_.resize(threads);
  for_blocks(n, threads, [&](int t, std::size_t begin, std::size_t end) {
    ThreadForces& b = buffers_[t];
    b.reset(n, t == 0 ? &p : nullptr);
    for (std::size_t i = begin; i < end; ++i) {
      visit_pairs_of(sys_, neighbors_, i, [&](std::size_t j, const Vec3&, const contact::Force& f) {
        b.add(i, f.on_i, f.torque_i);
        b.add(j, -f.on_i, f.torque_j);
        if (p.fixed[j]) b.base -= f.on_i;
        if (p.fixed[i]) b.base += f.on_i;
        ++b.contacts;
      });
    }
  });
  // The threads' pair forces summed in thread order, plus the walls (each particle's own).
  for_blocks(n, threads, [&](int t, std::size_t begin, std::size_t end) {
    ThreadForces& mine = buffers_[t];
    for (std::size_t i = begin; i < end; ++i) {
      double f[6] = {p.fx[i], p.fy[i], p.fz[i], p.tx[i], p.ty[i], p.tz[i]};
      for (std::size_t b = 1; b < buffers_.size(); ++b)
        for (int c = 0; c < 6; ++c) f[c] += buffers_[b].f[c][i];
      if (p.fixed[i]) {
        // Fixed particles never move; their entries would only mislead.
        for (double& v : f) v = 0.0;
      } else {
        visit_walls_of(sys_, i, [&](const PlaneWall& w, const Vec3&, const contact::Force& wf) {
          f[0] += wf.on_i.x; f[1] += wf.on_i.y; f[2] += wf.on_i.z;
          f[3] += wf.torque_i.x; f[4] += wf.torque_i.y; f[5] += wf.torque_i.z;
          if (w.is_base) mine.base -= wf.on_i;
          ++mine.contacts;
        });
      }
      p.fx[i] = f[0]; p.fy[i] = f[1]; p.fz[i] = f[2];
      p.tx[i] = f[3]; p.ty[i] = f[4]; p.tz[i] = f[5];
    }
  });
  base_force_ = {};
  contact_count_ = 0;
  for (const ThreadForces& b : buffers_) {
    base_force_ += b.base;
    contact_count_ += b.contacts;
  }
}

void Engine::ThreadForces::reset(std::size_t n, Particles* direct) {
  if (direct) {
    std::vector<double>* arrays[6] = {&direct->fx, &direct->fy, &direct->fz, &direct->tx, &direct->ty, &direct->tz};
    for (int c = 0; c < 6; ++c) {
      std::fill(arrays[c]->begin(), arrays[c]->end(), 0.0);
      f[c] = arrays[c]->data();
    }
  } else {
    for (int c = 0; c < 6; ++c) {
      storage[c].assign(n, 0.0);
      f[c] = storage[c].data();
    }
  }
  base = {};
  contacts = 0;
}

std::vector<ContactSample> Engine::contacts() const {
  std::vector<ContactSample> out;
  for (std::size_t i = 0; i < sys_.particles.size(); ++i) {
    visit_pairs_of(sys_, neighbors_, i, [&](std::size_t j, const Vec3& branch, const contact::Force& f) {
      out.push_back({i, j, branch, f.on_i});
    });
  }
  for (std::size_t i = 0; i < sys_.particles.size(); ++i) {
    visit_walls_of(sys_, i, [&](const PlaneWall& w, const Vec3& branch, const contact::Force& f) {
      out.push_back({i, w.is_base ? ContactSample::base_wall : ContactSample::wall, branch, f.on_i});
    });
  }
  return out;
}

}  // namespace centridem
