#include "centridem/engine/engine.hpp"

#include "centridem/engine/integrator.hpp"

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

// Wall w, if it touches particle i: visit(branch, force).
template <class Visit>
void visit_wall(const System& sys, const PlaneWall& w, std::size_t i, Visit&& visit) {
  const Particles& p = sys.particles;
  if (p.fixed[i]) return;
  const double gap = dot(p.position(i) - w.point, w.normal);
  if (gap >= p.radius[i]) return;
  const auto f = contact::wall_force(w.normal, gap, p.radius[i], p.velocity(i), p.spin(i), p.mass[i], sys.wall_material);
  visit(-2.0 * gap * w.normal, f);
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
  const std::size_t n = p.size();
  for_blocks(n, thread_count(n), [&](int, std::size_t begin, std::size_t end) {
    integrator::kick(p, sys_.field, 0.5 * sys_.dt, begin, end);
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
    integrator::rotate(p, cv, sv, cw, sw, begin, end);
  });
}

void Engine::drift() {
  Particles& p = sys_.particles;
  const std::size_t n = p.size();
  for_blocks(n, thread_count(n), [&](int, std::size_t begin, std::size_t end) {
    integrator::drift(p, sys_.box, sys_.dt, begin, end);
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
  const std::vector<std::uint32_t>& offsets = neighbors_.offsets();
  for_blocks(n, threads, [&](int t, std::size_t begin, std::size_t end) {
    ThreadForces& b = buffers_[t];
    b.reset(n);
    constexpr std::size_t batch = kernel::ContactBatch::capacity;
    for (std::size_t k = offsets[begin]; k < offsets[end]; k += batch) {
      kernel::evaluate_batch(p, sys_.box, sys_.material, neighbors_.owners().data(), neighbors_.partners().data(), k,
                             std::min(batch, offsets[end] - k), *b.batch);
      b.add_batch(p);
    }
  });
  // The threads' pair forces summed in thread order, then the walls (each particle's own,
  // wall after wall).
  for_blocks(n, threads, [&](int t, std::size_t begin, std::size_t end) {
    ThreadForces& mine = buffers_[t];
    double* __restrict sums[6] = {p.fx.data(), p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data()};
    const double* __restrict first = buffers_[0].sums.data();
    for (std::size_t i = begin; i < end; ++i)
      for (int c = 0; c < 6; ++c) sums[c][i] = first[6 * i + c];
    for (std::size_t b = 1; b < buffers_.size(); ++b) {
      const double* __restrict part = buffers_[b].sums.data();
      for (std::size_t i = begin; i < end; ++i)
        for (int c = 0; c < 6; ++c) sums[c][i] += part[6 * i + c];
    }
    // Fixed particles never move; their entries would only mislead.
    for (int c = 0; c < 6; ++c)
      for (std::size_t i = begin; i < end; ++i) sums[c][i] = p.fixed[i] ? 0.0 : sums[c][i];
    for (const PlaneWall& w : sys_.walls) {
      for (std::size_t i = begin; i < end; ++i) {
        visit_wall(sys_, w, i, [&](const Vec3&, const contact::Force& wf) {
          p.fx[i] += wf.on_i.x; p.fy[i] += wf.on_i.y; p.fz[i] += wf.on_i.z;
          p.tx[i] += wf.torque_i.x; p.ty[i] += wf.torque_i.y; p.tz[i] += wf.torque_i.z;
          if (w.is_base) mine.base -= wf.on_i;
          ++mine.contacts;
        });
      }
    }
  });
  base_force_ = {};
  contact_count_ = 0;
  for (const ThreadForces& b : buffers_) {
    base_force_ += b.base;
    contact_count_ += b.contacts;
  }
}

// The batch's contact forces, added in list order. The list is sorted by i and every j
// exceeds its i, so all the additions to particle i as a j come before its own run of
// entries: summing that run in registers adds the same numbers in the same order as
// adding to memory entry by entry, without waiting on the store of the previous entry.
void Engine::ThreadForces::add_batch(const Particles& p) {
  const kernel::ContactBatch& c = *batch;
  double* __restrict f = sums.data();
  std::size_t k = 0;
  while (k < c.count) {
    const std::uint32_t i = c.i[c.entry[k]];
    double* __restrict fi = f + 6 * static_cast<std::size_t>(i);
    double on_i[6] = {fi[0], fi[1], fi[2], fi[3], fi[4], fi[5]};
    for (; k < c.count && c.i[c.entry[k]] == i; ++k) {
      double* __restrict fj = f + 6 * static_cast<std::size_t>(c.j[c.entry[k]]);
      const Vec3 force{c.fx[k], c.fy[k], c.fz[k]};
      on_i[0] += force.x; on_i[1] += force.y; on_i[2] += force.z;
      on_i[3] += c.tix[k]; on_i[4] += c.tiy[k]; on_i[5] += c.tiz[k];
      fj[0] -= force.x; fj[1] -= force.y; fj[2] -= force.z;
      fj[3] += c.tjx[k]; fj[4] += c.tjy[k]; fj[5] += c.tjz[k];
      if (p.fixed[c.j[c.entry[k]]]) base -= force;
      if (p.fixed[i]) base += force;
    }
    for (int d = 0; d < 6; ++d) fi[d] = on_i[d];
  }
  contacts += c.count;
}

void Engine::ThreadForces::reset(std::size_t n) {
  sums.assign(6 * n, 0.0);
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
    for (const PlaneWall& w : sys_.walls) {
      visit_wall(sys_, w, i, [&](const Vec3& branch, const contact::Force& f) {
        out.push_back({i, w.is_base ? ContactSample::base_wall : ContactSample::wall, branch, f.on_i});
      });
    }
  }
  return out;
}

}  // namespace centridem
