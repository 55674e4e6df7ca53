#include "centridem/engine/engine.hpp"

#include "centridem/engine/integrator.hpp"

#include "centridem/core/vector_clones.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

namespace centridem {

namespace {

// Below this many particles a parallel region costs more than it saves.
constexpr std::size_t parallel_threshold = 512;

int thread_count(std::size_t n) { return n > parallel_threshold ? omp_get_max_threads() : 1; }

// Thread t's block of particles [begin, end) when a team of T shares [0, n): a fixed
// partition into contiguous blocks, depending only on n and T, so that sums done in thread
// order give the same bits every run.
struct Block {
  std::size_t begin, end;
};
Block block_of(std::size_t n, int t, int T) {
  const auto tt = static_cast<std::size_t>(t), TT = static_cast<std::size_t>(T);
  return {n * tt / TT, n * (tt + 1) / TT};
}

// Runs body(t, T) on every thread t of a team of T = `threads` (just the caller when one).
// The body synchronises with `omp barrier` and `omp single`, which with one thread are no-ops.
template <class Body>
void in_team(int threads, Body&& body) {
  if (threads <= 1) {
    body(0, 1);
    return;
  }
#pragma omp parallel num_threads(threads)
  body(omp_get_thread_num(), omp_get_num_threads());
}

contact::ContactState reversed(const contact::ContactState& s) { return {-1.0 * s.spring, -1.0 * s.rolling}; }

// A shortlist entry's pair by its ids, owner's first: it stays right when the particles are
// reordered, and gives both the contact's key and how its state is turned.
std::uint64_t entry_ids(std::uint32_t owner_id, std::uint32_t partner_id) {
  return (std::uint64_t{owner_id} << 32) | partner_id;
}
std::uint64_t key_of_entry(std::uint64_t ids) {
  return contact::contact_key(static_cast<std::uint32_t>(ids >> 32), static_cast<std::uint32_t>(ids));
}
// A state kept for the entry's pair (the kernel's orientation, owner to partner) as stored,
// from the lower id to the higher, and back: the same turn both ways.
contact::ContactState stored_orientation(std::uint64_t ids, const contact::ContactState& s) {
  return (ids >> 32) < (ids & 0xFFFFFFFFu) ? s : reversed(s);
}

// The law's force on the pair (i, j) in contact with overlap xi, whose state is `stored`
// oriented from the lower id to the higher: turned to (i, j) for the law and back.
contact::Force general_pair_force(const System& sys, std::size_t i, std::size_t j, const contact::Normal& normal,
                                  double xi, contact::ContactState& stored, bool update) {
  const Particles& p = sys.particles;
  const contact::Pair pair{normal.n,         xi,           p.radius[i],       p.radius[j],
                           p.inv_mass[i],    p.inv_mass[j], p.inv_inertia[i], p.inv_inertia[j],
                           p.velocity(i),    p.velocity(j), p.spin(i),        p.spin(j)};
  const bool flip = p.id[i] > p.id[j];
  contact::ContactState state = flip ? reversed(stored) : stored;
  const contact::Force f = contact::evaluate(sys.material, sys.law, pair, state, sys.dt, update);
  if (update) stored = flip ? reversed(state) : state;
  return f;
}

// The law's force of plane wall w on particle i at gap (m) below its radius, with the state
// of that contact.
contact::Force general_wall_force(const System& sys, const PlaneWall& w, std::size_t i, double gap,
                                  contact::ContactState& state, bool update) {
  const Particles& p = sys.particles;
  const double xi = p.radius[i] - gap;
  const contact::Pair pair{-1.0 * w.normal, xi,  p.radius[i],   0.5 * xi, p.inv_mass[i], 0.0, p.inv_inertia[i],
                           0.0,             p.velocity(i), {}, p.spin(i), {},       true};
  return contact::evaluate(sys.wall_material, sys.law, pair, state, sys.dt, update);
}

// The law's force of a body moving at `velocity` on particle i at the contact c: as a wall's,
// the body's side taking no lever arm and no inverse mass, with the body's material.
contact::Force general_body_force(const System& sys, const Body& body, std::size_t i, const SurfaceContact& c,
                                  const Vec3& velocity, contact::ContactState& state, bool update) {
  const Particles& p = sys.particles;
  const double xi = p.radius[i] - c.distance;
  // From the centre to the surface; a centre on the surface (an overlap of a whole radius,
  // which the blow-up guard reports) takes the triangle's normal.
  const geometry::Triangle& t = body.surface.triangles[c.triangle];
  const Vec3 face = cross(t.b - t.a, t.c - t.a);
  const Vec3 n = c.distance > 0 ? (1.0 / c.distance) * (c.point - p.position(i)) : (-1.0 / norm(face)) * face;
  const contact::Pair pair{n,   xi,       p.radius[i], 0.5 * xi, p.inv_mass[i], 0.0, p.inv_inertia[i],
                           0.0, p.velocity(i), velocity, p.spin(i), {},       true};
  return contact::evaluate(body.material, sys.law, pair, state, sys.dt, update);
}

// The state stored under key in a list sorted by key; none if it has none.
contact::ContactState find_state(const std::vector<contact::HistoryEntry>& sorted, std::uint64_t key) {
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), key,
                                   [](const contact::HistoryEntry& e, std::uint64_t k) { return e.key < k; });
  return it != sorted.end() && it->key == key ? it->state : contact::ContactState{};
}

// The pairs (i, j) that particle i owns and that are in contact: visit(j, branch, force),
// the states of a law with history looked up in `history` (sorted by key).
template <class Visit>
void visit_pairs_of(const System& sys, const NeighborList& neighbors, const std::vector<contact::HistoryEntry>& history,
                    std::size_t i, Visit&& visit) {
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
    const contact::Normal normal = contact::unit_normal(d, dist2);
    if (!sys.law.is_plain_linear()) {
      contact::ContactState state = find_state(history, contact::contact_key(p.id[i], p.id[j]));
      visit(j, d, general_pair_force(sys, i, j, normal, reach - normal.dist, state, false));
      continue;
    }
    const auto f = contact::pair_force(normal.n, reach - normal.dist, ri, p.radius[j], vi, p.velocity(j), wi,
                                       p.spin(j), contact::reduced_mass(inv_mi, p.inv_mass[j]), sys.material);
    visit(j, d, f);
  }
}

template <class Visit>
[[gnu::noinline]] void visit_touching_wall(const System& sys, const PlaneWall& w, std::size_t i, double gap,
                                           Visit& visit) {
  const Particles& p = sys.particles;
  const auto f = contact::wall_force(w.normal, gap, p.radius[i], p.velocity(i), p.spin(i), p.mass[i], sys.wall_material);
  visit(-2.0 * gap * w.normal, f);
}

// Wall w, if it touches particle i (gap below the radius): visit(branch, force). The test
// is inlined into the loops over particles, the rare contact is not.
template <class Visit>
inline void visit_wall(const System& sys, const PlaneWall& w, std::size_t i, Visit&& visit) {
  const Particles& p = sys.particles;
  const double gap = dot(p.position(i) - w.point, w.normal);
  if (gap >= p.radius[i] || p.fixed[i]) [[likely]]
    return;
  visit_touching_wall(sys, w, i, gap, visit);
}

// Whether any variant the threads may run reads the sphere records: only then are they
// written, a pass over the particles every step.
bool kernel_reads_spheres() {
  static const bool reads = [] {
    const auto candidates = kernel::tuning_candidates();
    return std::any_of(candidates.begin(), candidates.end(), kernel::reads_spheres);
  }();
  return reads;
}

// When the particles near each wall at the shortlists' making no longer bound those that can
// touch it, the wall tests work in chunks of this many particles, so that a particle touching
// a wall (in the study, one that sits in a gap of the rough base, on the plane beneath) keeps
// only its own chunk under the scalar test.
constexpr std::size_t wall_chunk = 256;

// m: the furthest any displacement d in the drift's range of components can reach along -n,
// towards a plane wall of normal n (into the domain): the particles' largest approach to it.
// In the study's chute the flow moves along the walls, not towards them, so this stays far
// below the largest displacement.
double approach(const NeighborList::Drift& d, const Vec3& n) {
  double reach = 0.0;
  const double lo[3] = {d.lo.x, d.lo.y, d.lo.z}, hi[3] = {d.hi.x, d.hi.y, d.hi.z}, normal[3] = {n.x, n.y, n.z};
  for (int c = 0; c < 3; ++c)
    if (normal[c] != 0.0) reach -= (normal[c] > 0.0 ? lo[c] : hi[c]) * normal[c];
  return reach;
}

// The least clearance (gap - radius, m, at most 1 m) between plane wall w and the free
// particles of [begin, end); negative if one touches. One vector loop (a minimum, whose value
// does not depend on the order), so that the scalar test, which finds the rare contacts, runs
// only on the few chunks of particles next to a wall.
CENTRIDEM_VECTOR_CLONES
double wall_clearance(const Particles& p, const PlaneWall& w, std::size_t begin, std::size_t end) {
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  const double* __restrict z = p.z.data();
  const double* __restrict radius = p.radius.data();
  const std::uint8_t* __restrict fixed = p.fixed.data();
  const Vec3 o = w.point, n = w.normal;
  double closest = 1.0;  // the least gap - radius (m); positive when nothing touches
#pragma omp simd reduction(min : closest)
  for (std::size_t i = begin; i < end; ++i) {
    const double gap = (x[i] - o.x) * n.x + (y[i] - o.y) * n.y + (z[i] - o.z) * n.z;
    closest = std::min(closest, fixed[i] ? 1.0 : gap - radius[i]);
  }
  return closest;
}

}  // namespace

std::vector<PlaneWall> box_walls(const Vec3& lo, const Vec3& hi) {
  return {{lo, {1, 0, 0}}, {hi, {-1, 0, 0}}, {lo, {0, 1, 0}, true}, {hi, {0, -1, 0}}, {lo, {0, 0, 1}}, {hi, {0, 0, -1}}};
}

Engine::Engine(System& system, double skin) : sys_(system), neighbors_(skin), shortlist_margin_(0.25 * skin) {
  refresh();
}

// The states a checkpoint or a state file restored, in place of any the engine held: the
// pairs' are carried to the next shortlists, the walls' to the next force computation.
void Engine::take_restored_history() {
  std::sort(sys_.contact_history.begin(), sys_.contact_history.end(),
            [](const contact::HistoryEntry& a, const contact::HistoryEntry& b) { return a.key < b.key; });
  std::unordered_map<std::uint32_t, std::size_t> index_of;
  for (std::size_t i = 0; i < sys_.particles.size(); ++i) index_of[sys_.particles.id[i]] = i;
  if (!sys_.law.has_history()) sys_.contact_history.clear();
  std::vector<contact::HistoryEntry> pairs;
  for (const contact::HistoryEntry& e : sys_.contact_history) {
    // A wall's key has the particle's id first and the wall's id (above every particle's) second.
    const auto second = static_cast<std::uint32_t>(e.key & 0xFFFFFFFFu), first = static_cast<std::uint32_t>(e.key >> 32);
    const std::size_t wall = 0xFFFFFFFFu - second;
    if (wall < boundary_count()) {
      if (index_of.count(first)) wall_restored_.push_back(e);
    } else {
      pairs.push_back(e);
    }
  }
  carried_.assign(pairs, sys_.law.rolling == contact::Rolling::epsd);
  for (ThreadForces& b : buffers_) b.wall_contacts.clear();
  sys_.contact_history.clear();
}

void Engine::permute_particles(const std::vector<std::uint32_t>& order) {
  sys_.particles.permute(order);
  if (halo_) halo_->permuted(order);
}

Engine::WorkCosts Engine::work_costs(const contact::Law& law) {
  return law.is_plain_linear() ? WorkCosts{0.3, 1.5} : WorkCosts{0.3, 4.0};
}

std::vector<double> Engine::work_estimate() const {
  const Particles& p = sys_.particles;
  std::vector<double> work(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) work[i] = p.fixed[i] ? 0.0 : 1.0;
  if (shortlist_x_.size() != p.size()) return work;
  const WorkCosts costs = work_costs(sys_.law);
  for (int t = 0; t < shortlist_team_; ++t) {
    const ThreadForces& b = buffers_[t];
    for (std::size_t k = 0; k < b.entries; ++k) {
      const std::uint32_t i = b.owners[k], j = b.partners[k];
      const double reach = p.radius[i] + p.radius[j];
      const bool touching = norm2(sys_.box.minimum_image(p.position(j) - p.position(i))) < reach * reach;
      const double cost = costs.entry + (touching ? costs.contact : 0.0);
      // A pair across a cut is computed on both sides: its own particle takes all of its cost
      // here, the ghost none.
      const bool ghost_i = particle_flags::is_ghost(p.fixed[i]), ghost_j = particle_flags::is_ghost(p.fixed[j]);
      work[i] += (ghost_i ? 0.0 : ghost_j ? 1.0 : 0.5) * cost;
      work[j] += (ghost_j ? 0.0 : ghost_i ? 1.0 : 0.5) * cost;
    }
  }
  return work;
}

void Engine::exchange_with_halo() {
  migrated_ = halo_->exchange(sys_.particles);
  if (!migrated_) return;
  std::vector<contact::HistoryEntry> states = history();
  halo_->migrate(sys_.particles, states, work_estimate());
  sys_.contact_history = std::move(states);
  wall_restored_.clear();  // history() had them
  take_restored_history();
  permute_particles(neighbors_.spatial_order(sys_.particles, sys_.box));
  index_particles();
}

void Engine::carry_wall_history() {
  if (!sys_.law.has_history()) return;
  wall_carried_.swap(wall_restored_);
  wall_restored_.clear();
  for (int t = 0; t < static_cast<int>(buffers_.size()); ++t) {
    auto& mine = buffers_[t].wall_contacts;
    wall_carried_.insert(wall_carried_.end(), mine.begin(), mine.end());
    mine.clear();
  }
  std::sort(wall_carried_.begin(), wall_carried_.end(),
            [](const contact::HistoryEntry& a, const contact::HistoryEntry& b) { return a.key < b.key; });
}

void Engine::carry_history() {
  if (!sys_.law.has_history()) return;
  std::vector<contact::HistoryEntry> gathered_;
  for (int t = 0; t < shortlist_team_; ++t) {
    ThreadForces& b = buffers_[t];
    const kernel::StateColumns states = b.states();
    for (std::size_t k = 0; k < b.entries; ++k)
      if (const contact::ContactState s = states.get(k); !s.empty())
        gathered_.push_back({key_of_entry(b.keys[k]), stored_orientation(b.keys[k], s)});
  }
  carried_.assign(gathered_, sys_.law.rolling == contact::Rolling::epsd);
}

std::size_t Engine::history_bytes() const {
  std::size_t bytes = carried_.bytes() + (wall_carried_.capacity() + wall_restored_.capacity()) * sizeof(contact::HistoryEntry);
  for (const ThreadForces& b : buffers_) {
    bytes += b.keys.capacity() * sizeof(std::uint64_t) + b.wall_contacts.capacity() * sizeof(contact::HistoryEntry);
    for (const auto& column : b.state_columns) bytes += column.capacity() * sizeof(double);
  }
  return bytes;
}

std::vector<contact::HistoryEntry> Engine::history() const {
  std::vector<contact::HistoryEntry> all;
  if (!sys_.law.has_history()) return all;
  for (int t = 0; t < shortlist_team_; ++t) {
    ThreadForces& b = const_cast<ThreadForces&>(buffers_[t]);  // the columns are only read
    const kernel::StateColumns states = b.states();
    for (std::size_t k = 0; k < b.entries; ++k)
      if (const contact::ContactState s = states.get(k); !s.empty())
        all.push_back({key_of_entry(b.keys[k]), stored_orientation(b.keys[k], s)});
  }
  for (const ThreadForces& b : buffers_)
    for (const contact::HistoryEntry& e : b.wall_contacts)
      if (!e.state.empty()) all.push_back(e);
  for (const contact::HistoryEntry& e : wall_restored_) all.push_back(e);
  std::sort(all.begin(), all.end(), [](const contact::HistoryEntry& a, const contact::HistoryEntry& b) { return a.key < b.key; });
  return all;
}

int Engine::prepare_team() {
  const int threads = thread_count(sys_.particles.size());
  if (buffers_.size() < static_cast<std::size_t>(threads)) buffers_.resize(threads);
  drift_.assign(threads, {});
  layers_.resize(threads);
  team_ = threads;
  return threads;
}

// Layers one list reach thick: thinner ones would resolve no finer a profile, whose pairs
// are within a reach of each other.
void Engine::clear_layers(int t) {
  layers_[t].reset(sys_.box, 2.0 * neighbors_.largest_radius() + neighbors_.skin());
}

NeighborList::Layers Engine::merged_layers(int T) const {
  NeighborList::Layers all = layers_[0];
  for (int u = 1; u < T; ++u) all.merge(layers_[u]);
  return all;
}

// Collective over the team, like NeighborList::build: each thread works out the damping
// scales of its own block's entries, the only ones its shortlist reads.
void Engine::rebuild_neighbors(int t, int T) {
  const Particles& p = sys_.particles;
  neighbors_.build(p, sys_.box, t, T);
#pragma omp single
  {
    pair_damping_scale_.resize(neighbors_.owners().size());
    list_team_ = T;
  }
  const auto& owners = neighbors_.owners();
  const auto& partners = neighbors_.partners();
  const auto& offsets = neighbors_.offsets();
  const Block b = block_of(p.size(), t, T);
  ThreadForces& mine = buffers_[t];
  mine.first = b.begin;
  mine.span = b.end - b.begin;
  for (std::size_t k = offsets[b.begin]; k < offsets[b.end]; ++k) {
    pair_damping_scale_[k] =
        contact::damping_scale(contact::reduced_mass(p.inv_mass[owners[k]], p.inv_mass[partners[k]]), sys_.material);
    const std::size_t j = partners[k];
    mine.span = std::max(mine.span, (j >= b.begin ? j - b.begin : j + p.size() - b.begin) + 1);
  }
}

// Each thread keeps the entries of its own block that are within the margin, as the list
// has them, and their damping scales: a subsequence of the list, so the force loop adds the same
// contacts in the same order whenever the shortlists were made.
void Engine::shortlist(int t, int T) {
  const Particles& p = sys_.particles;
  const Block b = block_of(p.size(), t, T);
#pragma omp single
  {
    shortlist_x_.resize(p.size());
    shortlist_y_.resize(p.size());
    shortlist_z_.resize(p.size());
    // Their displacements start again from zero.
    wall_approach_.assign(sys_.walls.size(), 0.0);
    gathered_profile_ = {};
    shortlist_age_ = 0;
    gather_layers_ = true;
    ++shortlists_;
    shortlist_team_ = T;
  }
  const std::vector<std::uint32_t>& offsets = neighbors_.offsets();
  const std::size_t first = offsets[b.begin], last = offsets[b.end];
  ThreadForces& mine = buffers_[t];
  // The arrays only grow: shrinking them to the entries kept would have the next shortlist
  // zero what it then overwrites.
  const std::size_t room = last - first + 3;
  if (mine.owners.size() < room) {
    mine.owners.resize(room);
    mine.partners.resize(room);
    mine.damping_scale.resize(room);
  }
  const kernel::PairList list{neighbors_.owners().data(), neighbors_.partners().data(), pair_damping_scale_.data(),
                              spheres_.data()};
  mine.entries = kernel::shortlist(p, sys_.box, list, first, last, shortlist_margin_, kernel_reads_spheres(),
                                   mine.owners.data(), mine.partners.data(), mine.damping_scale.data());
  if (sys_.law.has_history()) {
    const int columns = sys_.law.rolling == contact::Rolling::epsd ? 6 : 3;
    // Sized for the entries kept (about two in three of the list's), growing only, by an
    // eighth at a time: a vector's own growth would double it.
    if (mine.keys.size() < mine.entries) {
      const std::size_t room_kept = mine.entries + mine.entries / 8;
      mine.keys.reserve(room_kept);
      mine.keys.resize(room_kept);
      for (int c = 0; c < columns; ++c) {
        mine.state_columns[c].reserve(room_kept);
        mine.state_columns[c].resize(room_kept);
      }
    }
    const kernel::StateColumns states = mine.states();
    for (std::size_t k = 0; k < mine.entries; ++k) {
      mine.keys[k] = entry_ids(p.id[mine.owners[k]], p.id[mine.partners[k]]);
      states.set(k, stored_orientation(mine.keys[k], carried_.find(key_of_entry(mine.keys[k]))));
    }
  }
  mine.near_wall.resize(sys_.walls.size());
  for (std::size_t k = 0; k < sys_.walls.size(); ++k) {
    const PlaneWall& w = sys_.walls[k];
    mine.near_wall[k].clear();
    for (std::size_t i = b.begin; i < b.end; ++i)
      if (!p.fixed[i] && dot(p.position(i) - w.point, w.normal) - p.radius[i] < shortlist_margin_)
        mine.near_wall[k].push_back(static_cast<std::uint32_t>(i));
  }
  std::copy(p.x.begin() + b.begin, p.x.begin() + b.end, shortlist_x_.begin() + b.begin);
  std::copy(p.y.begin() + b.begin, p.y.begin() + b.end, shortlist_y_.begin() + b.begin);
  std::copy(p.z.begin() + b.begin, p.z.begin() + b.end, shortlist_z_.begin() + b.begin);
}

void Engine::refresh() {
  index_particles();
  index_bodies();
  if (!sys_.contact_history.empty()) take_restored_history();
  else if (shortlist_team_ > 0) carry_history();
  prepare_team();
  carry_wall_history();
  in_team(prepare_team(), [&](int t, int T) {
    if (t == 0) team_ = T;
    rebuild_neighbors(t, T);
    shortlist(t, T);
    const Block b = block_of(sys_.particles.size(), t, T);
    pair_forces(t, false);
#pragma omp barrier
    sum_forces(t, b.begin, b.end, false);
  });
}

void Engine::index_bodies() {
  body_first_.assign(1, 0);
  body_lo_.clear();
  body_hi_.clear();
  body_grids_.resize(sys_.bodies.size());
  for (std::size_t k = 0; k < sys_.bodies.size(); ++k) {
    const Body& b = sys_.bodies[k];
    body_first_.push_back(body_first_.back() + b.surface.triangles.size());
    body_lo_.push_back(b.surface.lo());
    body_hi_.push_back(b.surface.hi());
    // The surface's grid, built again only when the surface is another (refresh() is called
    // at every pour; a CAD mesh's grid takes a sort of its triangles).
    BodyGrid& g = body_grids_[k];
    const auto& t = b.surface.triangles;
    const BodyGrid::Surface seen{t.data(), t.size(), t.empty() ? Vec3{} : t.front().a, t.empty() ? Vec3{} : t.back().c};
    if (g.surface == seen) continue;
    double largest_radius = 0;
    for (double r : sys_.particles.radius) largest_radius = std::max(largest_radius, r);
    g = {seen, surface_grid(b.surface, largest_radius)};
  }
}

void Engine::index_particles() {
  const Particles& p = sys_.particles;
  spheres_.resize(p.size());
  if (kernel_reads_spheres()) kernel::place_spheres(p, 0, p.size(), spheres_.data());
  fixed_.clear();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (particle_flags::is_base(p.fixed[i])) fixed_.push_back(static_cast<std::uint32_t>(i));
}

void Engine::reorder() {
  carry_history();
  permute_particles(neighbors_.spatial_order(sys_.particles, sys_.box));
  index_particles();
  rebuild_neighbors(0, 1);
  shortlist(0, 1);
}

void Engine::step() { run(1); }

std::size_t Engine::shortlist_entries() const {
  std::size_t entries = 0;
  for (int t = 0; t < team_; ++t) entries += buffers_[t].entries;
  return entries;
}

// One parallel region for the whole run: the threads part only at the barriers a step needs
// (before the neighbour update, which reads every position, and between the pair forces and
// their sums); everything else a thread does touches only its own block of particles.
void Engine::run(long long steps) {
  // Each step places its particles' spheres as it moves them; particles added since the last
  // step need theirs, and their places in fixed_.
  if (spheres_.size() != sys_.particles.size()) index_particles();
  if (body_first_.size() != sys_.bodies.size() + 1) index_bodies();
  in_team(prepare_team(), [&](int t, int T) {
    if (t == 0) team_ = T;
    // Each step's closing kick is done by the next step's opening, but for the last one's.
    for (long long s = 0; s < steps; ++s) advance(t, T, s > 0, s + 1 == steps);
  });
  if (steps > 0) base_force_sum_ += base_force();
}

Vec3 Engine::take_base_force_sum() {
  const Vec3 sum = base_force_sum_;
  base_force_sum_ = {};
  return sum;
}

// Thread t's part of a step: half kick, half Coriolis rotation, drift, half rotation, forces
// at the new positions, half kick (PHYSICS.md section 3). After a step within the run, the
// previous step's closing half kick (within_run) is done by this one's opening, and this
// one's only when it closes the run. Nothing reads the velocities in between.
void Engine::advance(int t, int T, bool within_run, bool closes_run) {
  Particles& p = sys_.particles;
  Block b = block_of(p.size(), t, T);
  const double half_dt = 0.5 * sys_.dt;
  integrator::opening(p, sys_.field, sys_.box, sys_.dt, b.begin, b.end, within_run);
  if (halo_) {
    // Everything after reads the ghosts where their owners moved them; a migration changes
    // the particles, and so the blocks.
#pragma omp barrier
#pragma omp single
    exchange_with_halo();
    b = block_of(p.size(), t, T);
  }
  if (kernel_reads_spheres()) kernel::place_spheres(p, b.begin, b.end, spheres_.data());
  const bool shortlisted = shortlist_x_.size() == p.size() && !migrated_;
  if (shortlisted) {
    if (gather_layers_) clear_layers(t);
    drift_[t] = NeighborList::drift_since(p, sys_.box, shortlist_x_.data(), shortlist_y_.data(), shortlist_z_.data(),
                                          b.begin, b.end, gathered_profile_.empty() ? nullptr : &shortlist_field_,
                                          gather_layers_ ? &layers_[t] : nullptr);
  }
  auto merged_drift = [&] {
    NeighborList::Drift drift = drift_[0];
    for (int u = 1; u < T; ++u) drift.merge(drift_[u]);
    return drift;
  };
#pragma omp barrier
#pragma omp single
  {
    // The previous step's basal force is complete here, and its buffers not yet reset.
    if (within_run) base_force_sum_ += base_force();
    // Reordering on a fixed schedule of steps (not at list rebuilds, whose timing depends on
    // when the list was last built) keeps a resumed run on the same bits.
    const bool reorder_now = p.size() > 64 && (sys_.step + 1) % reorder_interval == 0;
    if (reorder_now) {
      permute_particles(neighbors_.spatial_order(p, sys_.box));
      index_particles();
    }
    rebuild_now_ = reorder_now || list_team_ != T || !shortlisted;
    const NeighborList::Drift drift = merged_drift();
    shortlist_now_ = rebuild_now_ || NeighborList::may_have_closed(drift, shortlist_margin_, 0, neighbors_.largest_radius());
    // The processes of a split make their shortlists and lists at the same steps: the steps
    // that make them cost several others, and one process's would hold up all the others.
    if (halo_) shortlist_now_ = halo_->anywhere(shortlist_now_);
    wall_approach_.resize(sys_.walls.size());
    for (std::size_t k = 0; k < sys_.walls.size(); ++k)
      wall_approach_[k] = shortlisted ? approach(drift, sys_.walls[k].normal) : NeighborList::Drift::inf;
    ++shortlist_age_;  // the steps of motion the drift just found
    evaluate_field_ = false;
    if (shortlisted && !shortlist_now_) {
      if (gather_layers_) {
        gathered_profile_ = NeighborList::profile_of(merged_layers(T));
        gathered_age_ = shortlist_age_;
        evaluate_field_ = !gathered_profile_.empty();
        shortlist_field_.resize(p.size());
        shortlist_field_.lipschitz = gathered_profile_.lipschitz;
      }
      if (!gathered_profile_.empty())
        shortlist_field_.scale = static_cast<double>(shortlist_age_ + 1) / gathered_age_;
      gather_layers_ = (shortlist_age_ + 1) % layer_interval == 0;
    }
    // Nothing later in the step reads the clock.
    sys_.time += sys_.dt;
    ++sys_.step;
    carry_wall_history();
    if (shortlist_now_) {
      if (!migrated_) carry_history();  // a migration's are already carried
    } else {
      carried_.release();  // needed only while shortlists are made
    }
  }
  if (shortlist_now_ && !rebuild_now_) {
    // New shortlists need a list that holds every pair within the margin now. The list's
    // profile takes a second pass, made only if the first tests fail.
    clear_layers(t);
    drift_[t] = neighbors_.drift(p, sys_.box, b.begin, b.end, nullptr, &layers_[t]);
#pragma omp barrier
#pragma omp single
    {
      rebuild_now_ = neighbors_.stale(merged_drift(), shortlist_margin_);
      if (halo_) rebuild_now_ = halo_->anywhere(rebuild_now_);
      list_profile_ = rebuild_now_ ? NeighborList::profile_of(merged_layers(T)) : NeighborList::Profile{};
      list_field_.resize(p.size());
      list_field_.lipschitz = list_profile_.lipschitz;
      profile_test_ = rebuild_now_ && !list_profile_.empty();
      if (halo_ && rebuild_now_) profile_test_ = halo_->anywhere(profile_test_);
    }
    if (profile_test_) {
      neighbors_.evaluate_at_build(list_profile_, b.begin, b.end, list_field_);
      drift_[t] = neighbors_.drift(p, sys_.box, b.begin, b.end, &list_field_);
#pragma omp barrier
#pragma omp single
      {
        rebuild_now_ = neighbors_.stale(merged_drift(), shortlist_margin_);
        if (halo_) rebuild_now_ = halo_->anywhere(rebuild_now_);
      }
    }
  }
  if (rebuild_now_) rebuild_neighbors(t, T);
  if (shortlist_now_) shortlist(t, T);
  if (evaluate_field_) NeighborList::evaluate(gathered_profile_, shortlist_y_.data(), b.begin, b.end, shortlist_field_);
  pair_forces(t, true);
#pragma omp barrier
  sum_forces(t, b.begin, b.end, true);
  if (closes_run) integrator::kick(p, sys_.field, half_dt, b.begin, b.end);
}

// Each thread sums the pair forces of its block of particles (as i) into its own buffer;
// sum_forces then adds the buffers in thread order: no atomics, and for a given thread
// count the same bits every run.
//
// Each thread also picks its kernel variant by timing: the variants give the same bits, so
// which one runs shows only in the speed, which depends on the host as much as on the CPU
// (docs/results/performance/log-2026-12-14-to-24.md, 2026-12-16, commit 0315405).
void Engine::pair_forces(int t, bool update) {
  if (!sys_.law.is_plain_linear()) return general_pair_forces(t, update);
  const Particles& p = sys_.particles;
  ThreadForces& b = buffers_[t];
  const kernel::PairList list{b.owners.data(), b.partners.data(), b.damping_scale.data(), spheres_.data()};
  b.reset(p.size());
  static const std::vector<kernel::Isa> candidates = kernel::tuning_candidates();
  const std::size_t rounds = candidates.size() * ThreadForces::tuning_rounds;
  const bool tuning = candidates.size() > 1 && b.tuned < rounds;
  const std::size_t trial = b.tuned % candidates.size();
  const kernel::Isa isa = tuning ? candidates[trial] : candidates.size() == 1 ? candidates[0] : b.isa;
  const auto start = std::chrono::steady_clock::now();
  constexpr std::size_t batch = kernel::ContactBatch::capacity;
  const std::size_t entries = b.entries;
  for (std::size_t k = 0; k < entries; k += batch) {
    kernel::evaluate_batch(p, sys_.box, sys_.material, list, k, std::min(batch, entries - k), *b.batch, isa);
    b.add_batch(isa);
  }
  b.isa = isa;
  if (tuning) {
    // The best of each: a busy host only ever adds time.
    b.fastest[trial] = std::min(b.fastest[trial], std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (++b.tuned == rounds)
      b.isa = candidates[std::min_element(b.fastest.begin(), b.fastest.begin() + candidates.size()) - b.fastest.begin()];
  }
}

// A law other than plain `linear`: its own kernel over the shortlist, in batches, each
// contact's state kept with its shortlist entry; the forces added as for `linear`.
void Engine::general_pair_forces(int t, bool update) {
  const Particles& p = sys_.particles;
  ThreadForces& b = buffers_[t];
  b.reset(p.size());
  const bool history = sys_.law.has_history();
  const kernel::PairList list{b.owners.data(), b.partners.data(), b.damping_scale.data(), spheres_.data()};
  constexpr std::size_t batch = kernel::ContactBatch::capacity;
  for (std::size_t k = 0; k < b.entries; k += batch) {
    kernel::evaluate_general_batch(p, sys_.box, sys_.material, sys_.law, sys_.dt, update && history, list,
                                   history ? b.states().from(k) : kernel::StateColumns{}, kernel_reads_spheres(), k,
                                   std::min(batch, b.entries - k),
                                   *b.batch);
    b.add_batch(b.isa);
  }
}

// A wall contact's state is the one it had at the last force computation (none if it was
// not in contact then), and goes into this thread's list for the next.
contact::Force Engine::wall_contact(int t, std::size_t k, std::size_t i, double gap, bool update) {
  const bool history = sys_.law.has_history();
  const std::uint64_t key = contact::contact_key(sys_.particles.id[i], contact::wall_id(k));
  contact::ContactState state = history ? find_state(wall_carried_, key) : contact::ContactState{};
  const contact::Force f = general_wall_force(sys_, sys_.walls[k], i, gap, state, update && history);
  if (history) buffers_[t].wall_contacts.push_back({key, state});
  return f;
}

// The threads' pair forces on [begin, end) summed, this thread's first and then the others'
// in thread order, the fixed particles' taken out as the force on the base, then the walls,
// wall after wall. Each particle gets its terms in that order, as in one loop over the
// particles, in passes that vectorise.
void Engine::sum_forces(int t, std::size_t begin, std::size_t end, bool update) {
  Particles& p = sys_.particles;
  const std::size_t n = p.size();
  ThreadForces& mine = buffers_[t];
  double* const sums[6] = {p.fx.data(), p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data()};
  // 0.0 + f, not f: a buffer that adds exact zeros then changes no bit, not even a zero's
  // sign, so which buffers are read (their spans follow the list, whose builds depend on the
  // run's history) does not show in the result. The threads' blocks cover every particle, so
  // every part of every buffer's span is taken, and zeroed, by one thread.
  kernel::take_sums(mine.sums.data(), begin, end, sums, false);
  for (int b = 0; b < team_; ++b) {
    if (b == t) continue;
    buffers_[b].for_each_part(n, begin, end, [&](std::size_t lo, std::size_t hi) { kernel::take_sums(buffers_[b].sums.data(), lo, hi, sums, true); });
  }
  // The force on the base is the pair forces on its fixed particles; theirs are then zeroed,
  // since fixed particles never move and their entries would only mislead.
  Vec3 on_base{};
  for (auto k = std::lower_bound(fixed_.begin(), fixed_.end(), begin); k != fixed_.end() && *k < end; ++k) {
    on_base += Vec3{sums[0][*k], sums[1][*k], sums[2][*k]};
    for (double* f : sums) f[*k] = 0.0;
  }
  const std::size_t chunks = (end - begin + wall_chunk - 1) / wall_chunk;
  const bool listed = mine.near_wall.size() == sys_.walls.size() && wall_approach_.size() == sys_.walls.size();
  const bool general = !sys_.law.is_plain_linear();
  mine.wall_force.assign(sys_.walls.size(), Vec3{});
  for (std::size_t k = 0; k < sys_.walls.size(); ++k) {
    const PlaneWall& w = sys_.walls[k];
    Vec3 on_wall{};
    auto add = [&](std::size_t i, const contact::Force& wf) {
      p.fx[i] += wf.on_i.x; p.fy[i] += wf.on_i.y; p.fz[i] += wf.on_i.z;
      p.tx[i] += wf.torque_i.x; p.ty[i] += wf.torque_i.y; p.tz[i] += wf.torque_i.z;
      on_wall -= wf.on_i;
      ++mine.contacts;
    };
    auto touch = [&](std::size_t i) {
      if (general) {
        const double gap = dot(p.position(i) - w.point, w.normal);
        if (gap < p.radius[i] && !p.fixed[i]) add(i, wall_contact(t, k, i, gap, update));
        return;
      }
      visit_wall(sys_, w, i, [&](const Vec3&, const contact::Force& wf) { add(i, wf); });
    };
    // A particle further than the margin from the wall at the shortlists' making cannot reach
    // it before some particle has moved towards it by the margin: until then only the listed
    // ones are tested, in the same increasing order as the chunks' particles.
    if (listed && wall_approach_[k] < shortlist_margin_) {
      for (const std::uint32_t i : mine.near_wall[k]) touch(i);
    } else {
      for (std::size_t c = 0; c < chunks; ++c) {
        const std::size_t first = begin + c * wall_chunk, last = std::min(end, first + wall_chunk);
        if (wall_clearance(p, w, first, last) >= 0.0) continue;
        for (std::size_t i = first; i < last; ++i) touch(i);
      }
    }
    if (w.is_base) on_base += on_wall;
    mine.wall_force[k] = on_wall;
  }
  mine.base += on_base;
  body_forces(t, begin, end, update);
}

void Engine::body_forces(int t, std::size_t begin, std::size_t end, bool update) {
  ThreadForces& mine = buffers_[t];
  mine.body_force.assign(sys_.bodies.size(), Vec3{});
  mine.body_torque.assign(sys_.bodies.size(), Vec3{});
  if (sys_.bodies.empty()) return;
  Particles& p = sys_.particles;
  const double now = sys_.time, reach = neighbors_.largest_radius();
  for (std::size_t k = 0; k < sys_.bodies.size(); ++k) {
    const Body& body = sys_.bodies[k];
    if (!body.motion.present(now)) continue;
    const Vec3 offset = body.motion.displacement(now), velocity = body.motion.velocity_at(now);
    const Vec3 lo = body_lo_[k] + offset, hi = body_hi_[k] + offset, reference = body.reference + offset;
    for (std::size_t i = begin; i < end; ++i) {
      if (p.fixed[i]) continue;
      const Vec3 x = p.position(i);
      if (x.x < lo.x - reach || x.x > hi.x + reach || x.y < lo.y - reach || x.y > hi.y + reach || x.z < lo.z - reach ||
          x.z > hi.z + reach)
        continue;
      mine.touching.clear();
      surface_contacts(body.surface, offset, x, p.radius[i], mine.touching, body_grid(k));
      for (const SurfaceContact& c : mine.touching) {
        const contact::Force f = body_contact(t, k, i, c, velocity, update);
        p.fx[i] += f.on_i.x; p.fy[i] += f.on_i.y; p.fz[i] += f.on_i.z;
        p.tx[i] += f.torque_i.x; p.ty[i] += f.torque_i.y; p.tz[i] += f.torque_i.z;
        mine.body_force[k] -= f.on_i;
        mine.body_torque[k] += cross(c.point - reference, -1.0 * f.on_i) + f.torque_j;
        ++mine.contacts;
      }
    }
  }
}

contact::Force Engine::body_contact(int t, std::size_t k, std::size_t i, const SurfaceContact& c, const Vec3& velocity,
                                    bool update) {
  const bool history = sys_.law.has_history();
  const std::uint64_t key = body_key(sys_.particles.id[i], k, c.triangle);
  contact::ContactState state = history ? find_state(wall_carried_, key) : contact::ContactState{};
  if (history && state.empty()) state = state_from_a_coplanar_triangle(i, k, c.triangle);
  const contact::Force f = general_body_force(sys_, sys_.bodies[k], i, c, velocity, state, update && history);
  if (history) buffers_[t].wall_contacts.push_back({key, state});
  return f;
}

// A sphere that slides or rolls from one triangle of a flat (or gently faceted) surface onto
// the next touches one of them at a time (surface_contacts): the spring it had on the one it
// left goes with it, as on a single plane. Its state from the last step under another
// triangle of the same body within coplanar_angle of this one, if any.
contact::ContactState Engine::state_from_a_coplanar_triangle(std::size_t i, std::size_t k, std::size_t triangle) const {
  const auto& triangles = sys_.bodies[k].surface.triangles;
  // The body's keys for this particle are contiguous: wall ids count down with the triangle.
  const std::uint64_t first = body_key(sys_.particles.id[i], k, triangles.size() - 1),
                      last = body_key(sys_.particles.id[i], k, 0);
  auto it = std::lower_bound(wall_carried_.begin(), wall_carried_.end(), first,
                             [](const contact::HistoryEntry& e, std::uint64_t key) { return e.key < key; });
  const auto normal = [&](std::size_t t) {
    const geometry::Triangle& tri = triangles[t];
    return cross(tri.b - tri.a, tri.c - tri.a);
  };
  const Vec3 n = normal(triangle);
  const double same_direction = std::cos(coplanar_angle), reach = sys_.particles.radius[i];
  for (; it != wall_carried_.end() && it->key <= last; ++it) {
    const std::size_t other = triangles.size() - 1 - static_cast<std::size_t>(it->key - first);
    const Vec3 m = normal(other);
    // Nearly the same direction, and the same plane (not the opposite wall of a slot).
    const bool coplanar = std::abs(dot(n, m)) >= same_direction * norm(n) * norm(m) &&
                          std::abs(dot(triangles[other].a - triangles[triangle].a, n)) < reach * norm(n);
    if (other != triangle && coplanar && !it->state.empty()) return it->state;
  }
  return {};
}

Vec3 Engine::threads_sum(std::vector<Vec3> ThreadForces::*per_thread, std::size_t k) const {
  Vec3 total{};
  for (int t = 0; t < team_; ++t)
    if (const auto& v = buffers_[t].*per_thread; k < v.size()) total += v[k];
  return total;
}

Vec3 Engine::body_force(std::size_t k) const { return threads_sum(&ThreadForces::body_force, k); }
Vec3 Engine::wall_force(std::size_t k) const { return threads_sum(&ThreadForces::wall_force, k); }
Vec3 Engine::body_torque(std::size_t k) const { return threads_sum(&ThreadForces::body_torque, k); }

Vec3 Engine::base_force() const {
  Vec3 total{};
  for (int t = 0; t < team_; ++t) total += buffers_[t].base;
  return total;
}

std::size_t Engine::contact_count() const {
  std::size_t total = 0;
  for (int t = 0; t < team_; ++t) total += buffers_[t].contacts;
  return total;
}

void Engine::ThreadForces::add_batch(kernel::Isa variant) {
  kernel::add_forces(*batch, sums.data(), variant);
  contacts += batch->count;
}

kernel::StateColumns Engine::ThreadForces::states() {
  kernel::StateColumns c;
  for (int a = 0; a < 3; ++a) {
    c.spring[a] = state_columns[a].empty() ? nullptr : state_columns[a].data();
    c.rolling[a] = state_columns[3 + a].empty() ? nullptr : state_columns[3 + a].data();
  }
  return c;
}

void Engine::ThreadForces::reset(std::size_t n) {
  sums.resize(6 * n);  // zeros for new particles; the others were zeroed as they were taken
  base = {};
  contacts = 0;
}

std::vector<ContactSample> Engine::contacts() const {
  std::vector<ContactSample> out;
  const std::vector<contact::HistoryEntry> states = history();  // sorted, walls' included
  for (std::size_t i = 0; i < sys_.particles.size(); ++i) {
    visit_pairs_of(sys_, neighbors_, states, i, [&](std::size_t j, const Vec3& branch, const contact::Force& f) {
      out.push_back({i, j, branch, f.on_i});
    });
  }
  const Particles& p = sys_.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t k = 0; k < sys_.walls.size(); ++k) {
      const PlaneWall& w = sys_.walls[k];
      const std::size_t kind = w.is_base ? ContactSample::base_wall : ContactSample::wall;
      if (sys_.law.is_plain_linear()) {
        visit_wall(sys_, w, i, [&](const Vec3& branch, const contact::Force& f) { out.push_back({i, kind, branch, f.on_i}); });
        continue;
      }
      const double gap = dot(p.position(i) - w.point, w.normal);
      if (gap >= p.radius[i] || p.fixed[i]) continue;
      contact::ContactState state = find_state(states, contact::contact_key(p.id[i], contact::wall_id(k)));
      out.push_back({i, kind, -2.0 * gap * w.normal, general_wall_force(sys_, w, i, gap, state, false).on_i});
    }
  }
  std::vector<SurfaceContact> touching;
  for (std::size_t k = 0; k < sys_.bodies.size(); ++k) {
    const Body& body = sys_.bodies[k];
    if (!body.motion.present(sys_.time)) continue;
    const Vec3 offset = body.motion.displacement(sys_.time), velocity = body.motion.velocity_at(sys_.time);
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.fixed[i]) continue;
      touching.clear();
      surface_contacts(body.surface, offset, p.position(i), p.radius[i], touching, body_grid(k));
      for (const SurfaceContact& c : touching) {
        contact::ContactState state = find_state(states, body_key(p.id[i], k, c.triangle));
        out.push_back({i, ContactSample::wall, 2.0 * (c.point - p.position(i)),
                       general_body_force(sys_, body, i, c, velocity, state, false).on_i});
      }
    }
  }
  return out;
}

}  // namespace centridem
