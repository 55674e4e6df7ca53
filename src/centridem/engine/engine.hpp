#pragma once
// The one loop that owns the time step (PHYSICS.md section 3): half kick, half Coriolis
// rotation, drift and periodic wrap, half rotation, forces at the new positions, half kick.
#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "centridem/engine/contact_history.hpp"
#include "centridem/engine/halo.hpp"
#include "centridem/engine/pair_kernel.hpp"
#include "centridem/engine/stepper.hpp"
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

class Engine final : public Stepper {
 public:
  // Steps between spatial reorderings of the particles (cache locality of the force loop).
  static constexpr long long reorder_interval = 500;

  Engine(System& system, double skin);

  // Computes the forces of the current state; called by the constructor and whenever the
  // state was changed from outside (particles added or removed, velocities reset, field
  // switched, a body's surface changed; bodies added are picked up by the next run). The
  // contacts' states are kept by particle id, so a pair's survives the others' removal
  // (Particles::erase) and the reordering that closes the gaps.
  void refresh() override;
  // Makes this engine one process's part of a domain split (nullptr: the whole system, the
  // default): every step then exchanges with the other processes through `halo` after the
  // particles moved. The halo outlives the engine or is unset first.
  void set_halo(Halo* halo) { halo_ = halo; }
  void step();
  void run(long long steps) override;
  // Sorts the particles in space and rebuilds the list; forces stay valid (they move with
  // their particles). Done every reorder_interval steps, and by callers at set-up.
  void reorder() override;

  System& system() override { return sys_; }
  const System& system() const override { return sys_; }
  const NeighborList& neighbors() const { return neighbors_; }
  std::size_t shortlists() const { return shortlists_; }
  std::size_t shortlist_entries() const;  // the entries the force loop reads, all threads
  // The contact kernel's variant the first thread settled on (kernel::tuning_candidates).
  kernel::Isa kernel_isa() const override { return buffers_.empty() ? kernel::best_isa() : buffers_[0].isa; }

  // Total force (N) that the flowing particles exert on the base (fixed particles and the
  // walls marked is_base), from the last force computation.
  Vec3 base_force() const override;
  // The sum (N) of base_force() over the steps since the last call, and a fresh start.
  Vec3 take_base_force_sum() override;
  // That sum as it stands, without a fresh start (a checkpoint's), and its restoration.
  Vec3 base_force_sum() const override { return base_force_sum_; }
  void set_base_force_sum(const Vec3& sum) override { base_force_sum_ = sum; }
  std::size_t contact_count() const override;
  // The force (N) the particles exert on body k of System::bodies and its torque (N m) about
  // the body's reference point (where it is now), from the last force computation.
  Vec3 body_force(std::size_t k) const override;
  // The force (N) the particles exert on plane wall k of System::walls, last force computation.
  Vec3 wall_force(std::size_t k) const override;
  Vec3 body_torque(std::size_t k) const override;
  // The contacts of the current state, each pair once, for stress measurements.
  std::vector<ContactSample> contacts() const override;
  // The contacts' states (tangential and rolling springs) under their keys, sorted: what a
  // checkpoint stores. An engine takes System::contact_history when it is made and at every
  // refresh() that finds it filled (a state loaded with its history).
  std::vector<contact::HistoryEntry> history() const override;
  // The heap (bytes) the contact history holds now: the shortlists' keys and state columns,
  // the wall contacts' lists, the states carried between shortlists.
  std::size_t history_bytes() const;
  // Per particle, its share of a step's cost as a split balances it, in units of a moving
  // particle's integration (one if it moves): half of each shortlist entry it is in and half
  // of each contact, at the costs of work_costs, or all of them with a ghost (whose owner
  // computes the pair too).
  std::vector<double> work_estimate() const;
  // What a shortlist entry (its separation) and a contact (its law and force sums) cost a step
  // beside a moving particle's integration (docs/performance.md, "What the estimate weighs"):
  // for `linear`, from the passes' shares of a one-process profile of the chute; for a law
  // with contact states, which runs the general kernel, fitted to two processes' busy times
  // over a collapse (bench/fit_work.py, docs/results/performance/work-estimate-collapse-*).
  struct WorkCosts {
    double entry, contact;
  };
  static WorkCosts work_costs(const contact::Law&);

 private:
  // A step, a thread's share; the parts of a force computation; the team's size (threads).
  void advance(int t, int T, bool within_run, bool closes_run);
  // Thread t's shortlist of its block's list entries, anew from the current positions.
  void shortlist(int t, int T);
  // With `update` a step's: the contacts' states advance. Without it (a refresh) they are read.
  void pair_forces(int t, bool update);
  // The pair forces of a law other than plain `linear`: one scalar loop over the shortlist.
  void general_pair_forces(int t, bool update);
  // The force of plane wall k on particle i at gap (m) below its radius, and its state.
  contact::Force wall_contact(int t, std::size_t k, std::size_t i, double gap, bool update);
  // The force of body k (moving at `velocity`) on particle i at the contact c, and its state.
  contact::Force body_contact(int t, std::size_t k, std::size_t i, const SurfaceContact& c, const Vec3& velocity,
                              bool update);
  // The bodies' contacts with thread t's particles [begin, end), added to their forces.
  void body_forces(int t, std::size_t begin, std::size_t end, bool update);
  // The walls and the bodies' triangles are the boundary elements k, with ids contact::wall_id(k)
  // in the contact history: the walls first, then each body's triangles.
  std::size_t boundary_count() const { return sys_.walls.size() + (body_first_.empty() ? 0 : body_first_.back()); }
  contact::ContactState state_from_a_coplanar_triangle(std::size_t i, std::size_t k, std::size_t triangle) const;
  // The history key of particle `id`'s contact with triangle `triangle` of body k.
  std::uint64_t body_key(std::uint32_t id, std::size_t k, std::size_t triangle) const {
    return contact::contact_key(id, contact::wall_id(sys_.walls.size() + body_first_[k] + triangle));
  }
  void index_bodies();
  // The states of the current shortlists gathered into carried_, for the next shortlists
  // (which find theirs by key): collective only in that one thread must run it.
  void carry_history();
  void take_restored_history();
  void permute_particles(const std::vector<std::uint32_t>& order);
  // A split's exchange of the step (set_halo): the ghosts anew, or a migration, after which
  // the list, the shortlists and the states carried between them are made anew.
  void exchange_with_halo();
  void sum_forces(int t, std::size_t begin, std::size_t end, bool update);
  int prepare_team();
  NeighborList::Layers merged_layers(int T) const;
  void clear_layers(int t);
  // Builds the neighbour list and the damping scales of its pairs; called by every
  // thread t of the team of T.
  void rebuild_neighbors(int t, int T);
  // spheres_ and fixed_ anew, after the particles were permuted, added or changed.
  void index_particles();

  // One thread's share of the pair forces and torques, six numbers per particle side by
  // side (fx, fy, fz, tx, ty, tz): adding to a partner j touches one cache line, not six.
  // Cache-line aligned, so that no two threads' counters share a line.
  struct alignas(64) ThreadForces {
    std::vector<double> sums;
    // The particles this thread's pairs add to, [first, first + span) on the ring of n
    // particles: its block and the partners beyond its end. Set at each list build.
    std::size_t first = 0, span = 0;
    // The shortlist: the list entries of this thread's block closer than r_i + r_j +
    // shortlist_margin at its making, with their damping scales, in the list's order.
    // These are the pairs that can touch before some separation shrinks by the margin, and the
    // only ones the force loop reads: the first `entries` of each array.
    std::vector<std::uint32_t> owners, partners;
    std::vector<double> damping_scale;
    std::size_t entries = 0;
    // With a law that has history: per shortlist entry, its pair's ids (owner's in the high
    // half) and its state as columns for the pair (spring x, y, z, then with rolling springs
    // rolling x, y, z).
    std::vector<std::uint64_t> keys;
    std::vector<double> state_columns[6];
    kernel::StateColumns states();
    // The wall contacts this thread evaluated in the last force computation, and their states.
    std::vector<contact::HistoryEntry> wall_contacts;
    // The kernel's variant, and its tuning: the first candidates x tuning_rounds force
    // computations go round the candidates, and the one with the shortest best time is kept.
    static constexpr int tuning_rounds = 8;
    kernel::Isa isa = kernel::best_isa();
    std::size_t tuned = 0;
    std::array<double, kernel::max_tuning_candidates> fastest = [] {
      std::array<double, kernel::max_tuning_candidates> none;
      none.fill(std::numeric_limits<double>::infinity());
      return none;
    }();
    // Per wall: the free particles of this block closer to it than the shortlists' margin (m)
    // at their making, in increasing order.
    std::vector<std::vector<std::uint32_t>> near_wall;
    Vec3 base{};
    // Per body: the force on it and its torque about its reference point, from this block.
    std::vector<Vec3> body_force, body_torque;
    std::vector<Vec3> wall_force;  // per plane wall, this block's particles
    std::vector<SurfaceContact> touching;  // scratch: one particle's contacts with one body
    std::size_t contacts = 0;
    std::unique_ptr<kernel::ContactBatch> batch = std::make_unique<kernel::ContactBatch>();
    void reset(std::size_t n);  // sized for n particles; sum_forces leaves the sums zero
    void add_batch(kernel::Isa);
    // Calls part(lo, hi) for each of the (at most two) ranges where the span meets [begin, end).
    template <class Part>
    void for_each_part(std::size_t n, std::size_t begin, std::size_t end, Part&& part) const {
      const std::size_t last = first + span;  // may pass n: the span then wraps to 0
      if (std::max(first, begin) < std::min({last, n, end})) part(std::max(first, begin), std::min({last, n, end}));
      if (last > n && begin < std::min(last - n, end)) part(begin, std::min(last - n, end));
    }
  };

  System& sys_;
  Halo* halo_ = nullptr;
  bool migrated_ = false;  // this step's exchange moved particles between processes
  NeighborList neighbors_;
  std::vector<double> pair_damping_scale_;  // per list entry: contact::damping_scale (kg/s)
  // Every particle's centre and radius at the current positions, as the kernel reads them:
  // each thread places its block after moving it, and a reordering places them all. Only
  // when the kernel's variant reads them (kernel::reads_spheres).
  std::vector<kernel::Sphere> spheres_;
  std::vector<std::uint32_t> fixed_;  // the base's particles (ghosts or not), in increasing order
  std::vector<ThreadForces> buffers_;
  std::vector<NeighborList::Drift> drift_;  // per thread: its block's, since the shortlists or the list
  // Per thread: its block's displacements by layer of height, gathered with its drift every
  // layer_interval steps. Merged, they make the profile later steps' drifts are measured
  // against, stretched in proportion to the time since the shortlists (a mean flow's
  // displacements grow so; and any profile bounds the closing, an older one only less
  // tightly). This spares a second pass per step, and most of the gathering. The first
  // gathering, one step after the shortlists, already predicts a steady flow's later profiles:
  // gathering every 4, 8 or 16 steps made the same shortlists on the study's chute
  // (docs/results/performance/log-2026-12-14-to-24.md, 2026-12-17, commit 1aa7159), and every 16 is the cheapest.
  static constexpr long layer_interval = 16;
  std::vector<NeighborList::Layers> layers_;
  NeighborList::Profile gathered_profile_, list_profile_;
  // The gathered profile at the particles' heights at the shortlists' making (each thread
  // evaluates its block's after a gathering), scaled per step; and the list's profile at the
  // heights of the list's build.
  NeighborList::Field shortlist_field_, list_field_;
  bool evaluate_field_ = false;  // whether this step gathered a new profile
  long shortlist_age_ = 0, gathered_age_ = 0;  // steps since the shortlists: now, at the gathering
  // m: per wall, how far any particle can have moved towards it since then (infinite before
  // the first shortlists): the largest -d . n over the box of the displacements' components.
  std::vector<double> wall_approach_;
  bool gather_layers_ = true;
  // m: the shortlists' margin, a quarter of the skin (docs/results/performance/log-2026-12-14-to-24.md, 2026-12-16,
  // commit 0c7bdb4), and the positions at their making.
  double shortlist_margin_;
  std::vector<double> shortlist_x_, shortlist_y_, shortlist_z_;
  std::size_t shortlists_ = 0;  // how many times the team made them
  int team_ = 1;             // threads of the last force computation
  int list_team_ = 0;        // threads that built the list (and set the buffers' spans)
  // This step's decisions, shared by the team: the list, the shortlists.
  bool rebuild_now_ = false, shortlist_now_ = false;
  bool profile_test_ = false;  // whether the list's profile is tried before a rebuild
  Vec3 base_force_sum_{};    // N, over the steps since the last take_base_force_sum()
  // Contact history: the states between two shortlists, sorted by key; the team that made
  // the current shortlists; per wall and particle the wall contact's state and the force
  // computation it was last in contact at (a state not carried from the one before is stale).
  CarriedHistory carried_;
  int shortlist_team_ = 0;
  // The wall contacts' states of the last force computation, sorted by key (few: gathered
  // from the threads' lists at the start of each force computation), and a checkpoint's,
  // until the first one.
  std::vector<contact::HistoryEntry> wall_carried_, wall_restored_;
  // Per body: the boundary index of its first triangle after the walls (one more entry: the
  // total), and its surface's bounding box as placed (m).
  std::vector<std::size_t> body_first_;
  std::vector<Vec3> body_lo_, body_hi_;
  // Each body's triangle grid (for surfaces of many triangles), with what it was built from.
  struct BodyGrid {
    struct Surface {
      const void* data = nullptr;
      std::size_t size = 0;
      Vec3 first{}, last{};
      bool operator==(const Surface&) const = default;
    } surface;
    std::optional<geometry::MeshGrid> grid;  // none for a surface of few triangles
  };
  std::vector<BodyGrid> body_grids_;
  // The threads' parts of a per-body or per-wall sum, element k, added in thread order.
  Vec3 threads_sum(std::vector<Vec3> ThreadForces::*per_thread, std::size_t k) const;
  const geometry::MeshGrid* body_grid(std::size_t k) const {
    return body_grids_[k].grid ? &*body_grids_[k].grid : nullptr;
  }
  void carry_wall_history();
};

// What `make` makes of the system, or the engine alone if it is empty.
inline std::unique_ptr<Stepper> make_stepper(const EngineMaker& make, System& system, double skin) {
  return make ? make(system, skin) : std::make_unique<Engine>(system, skin);
}

}  // namespace centridem
