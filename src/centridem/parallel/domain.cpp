#include "centridem/parallel/domain.hpp"

#ifdef CENTRIDEM_HAVE_MPI
#include "centridem/parallel/collectives.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

namespace centridem::parallel {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr int ghost_tag = 29;
// A particle on the wire: position, velocity, spin, radius, mass, inverse mass and inertia,
// id and flags (both exact in a double).
constexpr int record_words = 15;

void pack(const Particles& p, std::size_t i, std::vector<double>& out) {
  out.insert(out.end(), {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i], p.radius[i], p.mass[i],
                         p.inv_mass[i], p.inv_inertia[i], static_cast<double>(p.id[i]), static_cast<double>(p.fixed[i])});
}

void append(Particles& p, const double* r, std::uint8_t extra_flags) {
  for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz}) v->push_back(*r++);
  for (auto* v : {&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz}) v->push_back(0.0);
  for (auto* v : {&p.radius, &p.mass, &p.inv_mass, &p.inv_inertia}) v->push_back(*r++);
  p.id.push_back(static_cast<std::uint32_t>(r[0]));
  p.fixed.push_back(static_cast<std::uint8_t>(static_cast<std::uint8_t>(r[1]) | extra_flags));
}

bool owned(const Particles& p, std::size_t i) { return !particle_flags::is_ghost(p.fixed[i]); }

// Alltoallv of a vector per destination, flattened: what each process sent here, by source.
template <class T>
std::vector<std::vector<T>> all_to_all(MPI_Comm comm, const std::vector<std::vector<T>>& out, MPI_Datatype type,
                                       ExchangeCounts* counts = nullptr) {
  const int P = static_cast<int>(out.size());
  std::vector<int> send_counts(P), receive_counts(P), send_offsets(P), receive_offsets(P);
  for (int r = 0; r < P; ++r) send_counts[r] = static_cast<int>(out[r].size());
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, comm);
  std::vector<T> flat;
  for (int r = 0; r < P; ++r) {
    send_offsets[r] = static_cast<int>(flat.size());
    flat.insert(flat.end(), out[r].begin(), out[r].end());
    if (counts && send_counts[r] > 0) {
      counts->migration_bytes += static_cast<double>(send_counts[r] * sizeof(T));
      counts->migration_messages += 1;
    }
  }
  int total = 0;
  for (int r = 0; r < P; ++r) {
    receive_offsets[r] = total;
    total += receive_counts[r];
  }
  std::vector<T> in(static_cast<std::size_t>(total));
  MPI_Alltoallv(flat.data(), send_counts.data(), send_offsets.data(), type, in.data(), receive_counts.data(),
                receive_offsets.data(), type, comm);
  std::vector<std::vector<T>> by_source(P);
  for (int r = 0; r < P; ++r)
    by_source[r].assign(in.begin() + receive_offsets[r], in.begin() + receive_offsets[r] + receive_counts[r]);
  return by_source;
}

// Planes at the quantiles of the owned particles' work, reduced over comm.
void place_all_planes(MPI_Comm comm, const Particles& p, const std::vector<double>& work, Bricks& b, double halo) {
  const auto reduce = [comm](MPI_Op op) {
    return [comm, op](std::vector<double>& v) {
      MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, op, comm);
    };
  };
  place_planes_by_work(b, p, work, halo, reduce(MPI_SUM), reduce(MPI_MAX));
}

}  // namespace

Domain::Domain(MPI_Comm comm, const System& whole, double skin, DomainOptions options)
    : comm_(comm), options_(options), skin_(options.halo_skin > 0 ? options.halo_skin : skin) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  const Particles& p = whole.particles;
  reach_ = halo_reach(p, skin_);
  // Every process holds the whole (which has no ghosts): the planes need no messages, and
  // come out the same everywhere.
  bricks_ = first_bricks(size_, p, whole.box, reach_, options_.counts, options_.balance);
  axes_ = bricks_.cut_axes();
}

Domain::Domain(MPI_Comm comm, io::BinaryReader& in) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  if (in.get<int>() != size_) throw std::invalid_argument("the saved split is of another process count");
  bricks_.count = in.get<std::array<int, 3>>();
  for (auto& b : bricks_.bounds) b = in.get_vector<double>();
  bricks_.box = in.get<Box>();
  options_ = in.get<DomainOptions>();
  skin_ = in.get<double>();
  reach_ = in.get<double>();
  axes_ = bricks_.cut_axes();
  for (int a : axes_) {
    anchor_[a] = in.get_vector<double>();
    allowance_[a] = in.get_vector<double>();
  }
  peers_ = in.get_vector<int>();
  for (auto* lists : {&send_index_, &receive_index_}) {
    lists->resize(peers_.size());
    for (auto& list : *lists) list = in.get_vector<std::uint32_t>();
  }
  send_buffer_.resize(peers_.size());
  receive_buffer_.resize(peers_.size());
  ghosts_ = in.get<std::size_t>();
  imbalance_ = in.get<double>();
  balance_due_ = in.get<bool>();
}

void Domain::save(io::BinaryWriter& out) const {
  out.put(size_);
  out.put(bricks_.count);
  for (const auto& b : bricks_.bounds) out.put_vector(b);
  out.put(bricks_.box);
  out.put(options_);
  out.put(skin_);
  out.put(reach_);
  for (int a : axes_) {
    out.put_vector(anchor_[a]);
    out.put_vector(allowance_[a]);
  }
  out.put_vector(peers_);
  for (const auto* lists : {&send_index_, &receive_index_})
    for (const auto& list : *lists) out.put_vector(list);
  out.put(ghosts_);
  out.put(imbalance_);
  out.put(balance_due_);
}

System Domain::local_system(const System& whole) {
  System local = whole;
  Particles& p = local.particles;
  std::vector<std::uint8_t> drop(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) drop[i] = bricks_.owner(p.position(i)) != rank_;
  p.erase(drop);
  std::unordered_set<std::uint32_t> mine(p.id.begin(), p.id.end());
  local.contact_history.clear();
  for (const contact::HistoryEntry& e : whole.contact_history)
    if (mine.count(static_cast<std::uint32_t>(e.key >> 32)) || mine.count(static_cast<std::uint32_t>(e.key)))
      local.contact_history.push_back(e);
  make_ghosts(p);
  anchor(p);
  measure_imbalance(p, {});
  // The engine's estimate of the work comes with the first step's migration.
  balance_due_ = options_.balance && size_ > 1;
  return local;
}

void Domain::post_ghost_update(const Particles& p) {
  const std::size_t peers = peers_.size();
  requests_.clear();
  for (std::size_t k = 0; k < peers; ++k) {
    receive_buffer_[k].resize(receive_index_[k].size() * ghost_update_words);
    if (!receive_index_[k].empty())
      MPI_Irecv(receive_buffer_[k].data(), static_cast<int>(receive_buffer_[k].size()), MPI_DOUBLE, peers_[k], ghost_tag, comm_,
                &requests_.emplace_back());
  }
  for (std::size_t k = 0; k < peers; ++k) {
    std::vector<double>& out = send_buffer_[k];
    out.resize(send_index_[k].size() * ghost_update_words);
    double* o = out.data();
    for (const std::uint32_t i : send_index_[k]) {
      *o++ = p.x[i]; *o++ = p.y[i]; *o++ = p.z[i];
      *o++ = p.vx[i]; *o++ = p.vy[i]; *o++ = p.vz[i];
      *o++ = p.wx[i]; *o++ = p.wy[i]; *o++ = p.wz[i];
    }
    if (!out.empty()) {
      MPI_Isend(out.data(), static_cast<int>(out.size()), MPI_DOUBLE, peers_[k], ghost_tag, comm_, &requests_.emplace_back());
      counts_.ghost_bytes += static_cast<double>(out.size() * sizeof(double));
      counts_.ghost_messages += 1;
    }
  }
}

void Domain::take_ghost_update(Particles& p) const {
  for (std::size_t k = 0; k < peers_.size(); ++k) {
    const double* in = receive_buffer_[k].data();
    for (const std::uint32_t i : receive_index_[k]) {
      p.x[i] = in[0]; p.y[i] = in[1]; p.z[i] = in[2];
      p.vx[i] = in[3]; p.vy[i] = in[4]; p.vz[i] = in[5];
      p.wx[i] = in[6]; p.wy[i] = in[7]; p.wz[i] = in[8];
      in += ghost_update_words;
    }
  }
}

bool Domain::moved_too_far(const Particles& p) const {
  bool due = false;
  const Vec3 L = bricks_.box.length();
  for (int a : axes_) {
    const double* v = a == 0 ? p.x.data() : a == 1 ? p.y.data() : p.z.data();
    const double* anchor = anchor_[a].data();
    const double* allowance = allowance_[a].data();
    const bool periodic = bricks_.box.periodic[a];
    const double length = component(L, a);
    bool out = false;
    for (std::size_t i = 0; i < p.size(); ++i) {
      double d = v[i] - anchor[i];
      if (periodic) d = Box::nearest_image(d, length);
      out |= std::abs(d) >= allowance[i];
    }
    due |= out;
  }
  return due;
}

// The ghosts' update is sent before the migration test's pass, which runs while it travels,
// and the test's reduction goes with it: one wait per step for both. A migration remakes the
// ghosts, so the update is dropped when one is due.
bool Domain::exchange(Particles& p) {
  const double start = MPI_Wtime();
  ++counts_.steps;
  post_ghost_update(p);
  const double test_start = MPI_Wtime();
  int due = moved_too_far(p) || balance_due_;
  balance_due_ = false;
  const double test_end = MPI_Wtime();
  MPI_Iallreduce(MPI_IN_PLACE, &due, 1, MPI_INT, MPI_LOR, comm_, &requests_.emplace_back());
  MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  if (!due) take_ghost_update(p);
  counts_.test_seconds += test_end - test_start;
  counts_.update_seconds += MPI_Wtime() - start - (test_end - test_start);
  return due != 0;
}

void Domain::update_ghosts(Particles& p) {
  const double start = MPI_Wtime();
  post_ghost_update(p);
  MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  take_ghost_update(p);
  counts_.update_seconds += MPI_Wtime() - start;
}

void Domain::migrate(Particles& p, std::vector<contact::HistoryEntry>& history, const std::vector<double>& work) {
  const double start = MPI_Wtime();
  ++counts_.migrations;
  std::vector<std::uint8_t> ghost(p.size());
  std::vector<double> own_work;
  for (std::size_t i = 0; i < p.size(); ++i) {
    ghost[i] = !owned(p, i);
    if (!ghost[i]) own_work.push_back(particle_work(p, work, i));
  }
  p.erase(ghost);
  if (options_.balance && balance(p, own_work)) ++counts_.rebalances;
  send_away(p, history);
  make_ghosts(p);
  anchor(p);
  counts_.migration_seconds += MPI_Wtime() - start;
}

void Domain::measure_imbalance(const Particles& p, const std::vector<double>& work) {
  double mine = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (owned(p, i)) mine += particle_work(p, work, i);
  double most = mine, total = mine;
  MPI_Allreduce(MPI_IN_PLACE, &most, 1, MPI_DOUBLE, MPI_MAX, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &total, 1, MPI_DOUBLE, MPI_SUM, comm_);
  imbalance_ = total > 0 ? most * size_ / total : 1.0;
}

bool Domain::balance(const Particles& p, const std::vector<double>& work) {
  measure_imbalance(p, work);
  if (imbalance_ <= 1.0 + options_.balance_tolerance) return false;
  place_all_planes(comm_, p, work, bricks_, reach_);
  return true;
}

void Domain::send_away(Particles& p, std::vector<contact::HistoryEntry>& history) {
  std::vector<std::vector<double>> out(size_);
  std::vector<std::uint8_t> leaving(p.size());
  std::unordered_map<std::uint32_t, int> destination;
  std::unordered_set<std::uint32_t> staying;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int to = bricks_.owner(p.position(i));
    if (to == rank_) {
      staying.insert(p.id[i]);
      continue;
    }
    leaving[i] = 1;
    destination[p.id[i]] = to;
    pack(p, i, out[to]);
  }
  // Each state goes with the particles of its pair that leave, and stays if one stays.
  std::vector<std::vector<contact::HistoryEntry>> states_out(size_);
  std::vector<contact::HistoryEntry> kept;
  for (const contact::HistoryEntry& e : history) {
    const auto a = static_cast<std::uint32_t>(e.key >> 32), b = static_cast<std::uint32_t>(e.key);
    int sent_to = -1;
    for (const std::uint32_t id : {a, b}) {
      const auto it = destination.find(id);
      if (it == destination.end() || it->second == sent_to) continue;
      sent_to = it->second;
      states_out[sent_to].push_back(e);
    }
    if (staying.count(a) || staying.count(b)) kept.push_back(e);
  }
  p.erase(leaving);
  const auto arrived = all_to_all(comm_, out, MPI_DOUBLE, &counts_);
  const auto states_in = all_to_all(comm_, states_out, bytes_of<contact::HistoryEntry>(), &counts_);
  for (const auto& records : arrived)
    for (std::size_t k = 0; k + record_words <= records.size(); k += record_words) append(p, records.data() + k, 0);
  // A contact across a cut is known on both sides: the copy kept here wins, then the first
  // process's among those that sent one.
  std::unordered_set<std::uint64_t> known;
  for (const contact::HistoryEntry& e : kept) known.insert(e.key);
  for (const auto& from : states_in)
    for (const contact::HistoryEntry& e : from)
      if (known.insert(e.key).second) kept.push_back(e);
  history = std::move(kept);
}

void Domain::make_ghosts(Particles& p) {
  std::vector<std::vector<double>> out(size_);
  std::vector<std::vector<std::uint32_t>> sent(size_);  // per destination: the free particles sent
  std::vector<int> reaching;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!owned(p, i)) continue;
    reaching.clear();
    bricks_.ranks_reaching(p.position(i), reach_, rank_, reaching);
    for (const int r : reaching) {
      pack(p, i, out[r]);
      if (!p.fixed[i]) sent[r].push_back(static_cast<std::uint32_t>(i));
    }
  }
  const auto in = all_to_all(comm_, out, MPI_DOUBLE, &counts_);
  peers_.clear();
  send_index_.clear();
  receive_index_.clear();
  ghosts_ = 0;
  for (int r = 0; r < size_; ++r) {
    std::vector<std::uint32_t> received;
    for (std::size_t k = 0; k + record_words <= in[r].size(); k += record_words) {
      const bool free = static_cast<std::uint8_t>(in[r][k + record_words - 1]) == 0;
      if (free) received.push_back(static_cast<std::uint32_t>(p.size()));
      append(p, in[r].data() + k, particle_flags::ghost);
      ++ghosts_;
    }
    if (sent[r].empty() && received.empty()) continue;
    peers_.push_back(r);
    send_index_.push_back(std::move(sent[r]));
    receive_index_.push_back(std::move(received));
  }
  send_buffer_.resize(peers_.size());
  receive_buffer_.resize(peers_.size());
}

// Why the allowance a = skin / 2 + max(0, c - halo), with c the distance to the nearest cut
// plane at the migration, is enough, along one cut axis: a pair (i here, r elsewhere) that is
// not in this process's brick and halo had, at the migration, r at least a halo beyond the
// plane P of this brick that faces it, and i inside, at u = |x_i - P| >= c_i. Contact needs
// their distance along the axis below 2 r_max = halo - skin, so they must have closed by
// more than u + (|x_r - P| - halo) + skin; each closes by at most its own displacement, and
// a_i <= skin / 2 + u, a_r <= skin / 2 + (|x_r - P| - halo) (P is a cut, so c_r <= |x_r - P|).
void Domain::anchor(const Particles& p) {
  for (int a : axes_) {
    anchor_[a].resize(p.size());
    allowance_[a].resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double v = component(p.position(i), a);
      anchor_[a][i] = v;
      allowance_[a][i] = p.fixed[i] ? inf : 0.5 * skin_ + std::max(0.0, bricks_.distance_to_cut(a, v) - reach_);
    }
  }
}

bool Domain::anywhere(bool holds) {
  int any = holds;
  MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_LOR, comm_);
  return any != 0;
}

void Domain::permuted(const std::vector<std::uint32_t>& order) {
  for (int a : axes_)
    for (auto* v : {&anchor_[a], &allowance_[a]}) {
      std::vector<double> moved(order.size());
      for (std::size_t i = 0; i < order.size(); ++i) moved[i] = (*v)[order[i]];
      v->swap(moved);
    }
  std::vector<std::uint32_t> now(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) now[order[i]] = static_cast<std::uint32_t>(i);
  for (auto* lists : {&send_index_, &receive_index_})
    for (auto& list : *lists)
      for (auto& i : list) i = now[i];
}

Particles Domain::gather(const Particles& local, int root) const {
  constexpr int words = record_words + 6;  // and the force and torque
  std::vector<double> mine;
  for (std::size_t i = 0; i < local.size(); ++i)
    if (owned(local, i)) {
      pack(local, i, mine);
      mine.insert(mine.end(), {local.fx[i], local.fy[i], local.fz[i], local.tx[i], local.ty[i], local.tz[i]});
    }
  const std::vector<double> all = gathered(comm_, mine, MPI_DOUBLE, root);
  unsigned top = local.id_top;
  MPI_Reduce(rank_ == root ? MPI_IN_PLACE : &top, &top, 1, MPI_UNSIGNED, MPI_MAX, root, comm_);
  Particles whole;
  if (rank_ != root) return whole;
  for (std::size_t k = 0; k + words <= all.size(); k += words) {
    append(whole, all.data() + k, 0);
    const double* f = all.data() + k + record_words;
    const std::size_t i = whole.size() - 1;
    whole.fx[i] = f[0]; whole.fy[i] = f[1]; whole.fz[i] = f[2];
    whole.tx[i] = f[3]; whole.ty[i] = f[4]; whole.tz[i] = f[5];
  }
  std::vector<std::uint32_t> order(whole.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return whole.id[a] < whole.id[b]; });
  whole.permute(order);
  whole.id_top = top;
  return whole;
}

std::vector<contact::HistoryEntry> Domain::gather_history(const Particles& local, const std::vector<contact::HistoryEntry>& mine,
                                                          int root) const {
  std::unordered_set<std::uint32_t> own;
  for (std::size_t i = 0; i < local.size(); ++i)
    if (owned(local, i)) own.insert(local.id[i]);
  // A pair across a cut is known on both sides: the copy of the lower id's owner is the one
  // kept (a wall's: the particle's owner's), the other only where the lower id's owner has
  // none (a free particle's pair with a fixed one there, which that process does not compute).
  std::vector<contact::HistoryEntry> first, second;
  for (const contact::HistoryEntry& e : mine)
    (own.count(static_cast<std::uint32_t>(e.key >> 32)) ? first : second).push_back(e);
  std::vector<contact::HistoryEntry> all = gathered(comm_, first, bytes_of<contact::HistoryEntry>(), root);
  const std::vector<contact::HistoryEntry> others = gathered(comm_, second, bytes_of<contact::HistoryEntry>(), root);
  std::unordered_set<std::uint64_t> known;
  for (const contact::HistoryEntry& e : all) known.insert(e.key);
  for (const contact::HistoryEntry& e : others)
    if (known.insert(e.key).second) all.push_back(e);
  std::sort(all.begin(), all.end(), [](const contact::HistoryEntry& a, const contact::HistoryEntry& b) { return a.key < b.key; });
  return all;
}

}  // namespace centridem::parallel
#endif
