#pragma once
// One system over several processes (MPI): the box cut into bricks (parallel/bricks.hpp),
// each process owning the particles whose centres are in its brick and holding ghost copies
// of the particles other processes own within a halo of it: the contact reach 2 r_max plus a
// skin. The ghosts' positions, velocities and spins come from their owners every step, from
// the neighbouring processes only. The particles migrate, with the states of the contacts
// they are in, when some pair not in one process's brick and halo could otherwise have come
// into contact: each particle may move along a cut axis by half the skin, plus how much
// further than a halo it was from the nearest cut (so that the bulk of a deep layer never
// forces a migration). At a migration the planes move to even out the work if it is uneven.
// Every decision is taken from numbers all processes reduce alike: for a given process
// count a run gives the same bits every time.
#ifdef CENTRIDEM_HAVE_MPI
#include <mpi.h>

#include <array>
#include <cstdint>
#include <vector>

#include "centridem/engine/halo.hpp"
#include "centridem/engine/system.hpp"
#include "centridem/io/binary.hpp"
#include "centridem/parallel/bricks.hpp"

namespace centridem::parallel {

struct DomainOptions {
  double halo_skin = 0;  // m, beyond the contact reach; 0: the engine's skin
  // Bricks per axis; all zero: the grid of least cut area for the process count.
  std::array<int, 3> counts{0, 0, 0};
  bool balance = true;
  // At a migration, the planes move when the most loaded process's work exceeds the mean by
  // this fraction (work: the engine's estimate, Halo::migrate).
  double balance_tolerance = 0.05;
};

// What this process exchanged since the split was made.
struct ExchangeCounts {
  long long steps = 0, migrations = 0, rebalances = 0;
  double ghost_bytes = 0, ghost_messages = 0;          // sent by the per-step ghost updates
  double migration_bytes = 0, migration_messages = 0;  // sent by migrations (particles, states, ghosts)
  // s of wall time in the split's calls: the migration test's pass over the particles; the
  // ghosts' updates with the test's reduction (the waits for the others); the migrations.
  double test_seconds = 0, update_seconds = 0, migration_seconds = 0;
};

class Domain final : public Halo {
 public:
  // Collective over comm: `whole` is the same system on every process, `skin` (m) the
  // engine's Verlet skin. Throws std::invalid_argument if the box cannot be cut so.
  Domain(MPI_Comm comm, const System& whole, double skin, DomainOptions = {});
  // The split as save() wrote it on this process (a checkpoint's), to go on from where it
  // was: the same planes, ghosts and anchors, so the same migrations (its counts start
  // afresh). Collective over comm, which must have as many processes as the saved one had.
  Domain(MPI_Comm comm, io::BinaryReader& saved);
  void save(io::BinaryWriter&) const;

  // This process's part of the whole system given to the constructor: its particles, then
  // their ghosts, the states of the contacts they are in, and all the rest (box, walls,
  // bodies, materials, field, clock) as the whole's.
  System local_system(const System& whole);

  // The particles the processes own, with their forces, on `root` in order of id (nothing
  // elsewhere); the id counter is the largest of any process's. Collective.
  Particles gather(const Particles& local, int root) const;
  // The processes' contact states, on `root` sorted by key, each contact once (a pair across
  // a cut is kept on both sides: the copy of the process owning the lower id, where it has
  // one). Collective.
  std::vector<contact::HistoryEntry> gather_history(const Particles& local, const std::vector<contact::HistoryEntry>& mine,
                                                    int root) const;

  int rank() const { return rank_; }
  int size() const { return size_; }
  MPI_Comm comm() const { return comm_; }
  const Bricks& bricks() const { return bricks_; }
  double halo() const { return reach_; }  // m: ghosts are the particles this close to a brick
  std::size_t ghost_count() const { return ghosts_; }
  const ExchangeCounts& counts() const { return counts_; }
  // The most loaded process's work over the mean, at the last migration (or the start).
  double imbalance() const { return imbalance_; }

  bool exchange(Particles&) override;
  // The ghosts' positions, velocities and spins from their owners, in place. Collective.
  void update_ghosts(Particles&);
  void migrate(Particles&, std::vector<contact::HistoryEntry>& history, const std::vector<double>& work) override;
  void permuted(const std::vector<std::uint32_t>& order) override;
  bool anywhere(bool holds) override;

 private:
  // Sends every particle not on the process whose brick holds it there, with the states.
  void send_away(Particles&, std::vector<contact::HistoryEntry>& history);
  // Appends the ghosts (after dropping the old ones) and lists the per-step updates.
  void make_ghosts(Particles&);
  // The anchors and allowances of the particles owned now.
  void anchor(const Particles&);
  // Moves the planes to even the work (per own particle, in order) out if it is uneven; true
  // if they moved.
  bool balance(const Particles&, const std::vector<double>& work);
  void measure_imbalance(const Particles&, const std::vector<double>& work);
  // The ghosts' update: sent and its receipt posted (into requests_), then taken in.
  void post_ghost_update(const Particles&);
  void take_ghost_update(Particles&) const;
  // Whether a particle here moved along a cut axis by its allowance since its anchoring.
  bool moved_too_far(const Particles&) const;

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  Bricks bricks_;
  DomainOptions options_;
  double skin_ = 0, reach_ = 0;
  std::vector<int> axes_;  // the cut ones
  // Per particle here and per cut axis: its coordinate at the last migration and how far it
  // may move from it before one (infinite for ghosts and fixed particles).
  std::array<std::vector<double>, 3> anchor_, allowance_;
  // Per-step updates: the processes this one exchanges ghosts with, and per such process the
  // particles sent (theirs) and the ghosts received (ours), as indices here.
  std::vector<int> peers_;
  std::vector<std::vector<std::uint32_t>> send_index_, receive_index_;
  std::vector<std::vector<double>> send_buffer_, receive_buffer_;
  std::vector<MPI_Request> requests_;
  std::size_t ghosts_ = 0;
  ExchangeCounts counts_;
  double imbalance_ = 1.0;
  bool balance_due_ = false;  // at the first step, with the engine's estimate of the work
};

}  // namespace centridem::parallel
#endif
