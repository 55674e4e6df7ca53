#pragma once
// The one loop that owns the time step (PHYSICS.md section 3): half kick, half Coriolis
// rotation, drift and periodic wrap, half rotation, forces at the new positions, half kick.
#include <cstddef>
#include <limits>
#include <vector>

#include "centridem/engine/system.hpp"
#include "centridem/neighbor/neighbor_list.hpp"

namespace centridem {

struct ContactSample {
  static constexpr std::size_t wall = std::numeric_limits<std::size_t>::max() - 1;
  static constexpr std::size_t base_wall = std::numeric_limits<std::size_t>::max();
  std::size_t i, j;  // j: the partner particle, or `wall` / `base_wall` for a plane wall
  Vec3 branch;       // x_j - x_i (minimum image), or twice the centre-to-plane vector for a wall
  Vec3 force_on_i;
};

class Engine {
 public:
  // Steps between spatial reorderings of the particles (cache locality of the force loop).
  static constexpr long long reorder_interval = 500;

  Engine(System& system, double skin);

  // Computes the forces of the current state; called by the constructor and whenever the
  // state was changed from outside (particles added, velocities reset, field switched).
  void refresh();
  void step();
  void run(long long steps);
  // Sorts the particles in space and rebuilds the list; forces stay valid (they move with
  // their particles). Done every reorder_interval steps, and by callers at set-up.
  void reorder();

  System& system() { return sys_; }
  const System& system() const { return sys_; }
  const NeighborList& neighbors() const { return neighbors_; }

  // Total force (N) that the flowing particles exert on the base (fixed particles and the
  // walls marked is_base), from the last force computation.
  Vec3 base_force() const { return base_force_; }
  std::size_t contact_count() const { return contact_count_; }
  // The contacts of the current state, each pair once, for stress measurements.
  std::vector<ContactSample> contacts() const;

 private:
  void compute_forces();
  void half_kick();
  void rotate_half();
  void drift();

  // One thread's share of the pair forces and torques (fx, fy, fz, tx, ty, tz). Thread 0
  // sums straight into the particles' arrays, so one thread needs no buffer and no pass.
  struct ThreadForces {
    double* f[6] = {};
    std::vector<double> storage[6];
    Vec3 base{};
    std::size_t contacts = 0;
    void reset(std::size_t n, Particles* direct);
    void add(std::size_t i, const Vec3& force, const Vec3& torque) {
      f[0][i] += force.x; f[1][i] += force.y; f[2][i] += force.z;
      f[3][i] += torque.x; f[4][i] += torque.y; f[5][i] += torque.z;
    }
  };

  System& sys_;
  NeighborList neighbors_;
  std::vector<ThreadForces> buffers_;
  Vec3 base_force_{};
  std::size_t contact_count_ = 0;
};

}  // namespace centridem
