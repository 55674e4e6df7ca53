// The split's load balance on a non-uniform sample: a column collapse over the processes of
// mpirun (parallel/domain.hpp), once with the planes moving to even out the work
// (DomainOptions::balance) and once with them evenly spaced over the sample and held.
//
//   mpirun -np P build/bench_balance [STEPS [CHUNKS [KEY=VALUE...]]]
//   OMP_NUM_THREADS=1 mpirun -np 2 build/bench_balance 400000 40 collapse.width_d=20
//
// The collapse is examples/collapse/study.toml with the overrides. Every process builds and
// settles it alike behind its gate, as `centridem run` would (untimed); from the release (the
// gate removed at once, the contacts' states starting afresh) STEPS steps are run in CHUNKS
// chunks, balanced and then held. Process 0 prints a line per chunk:
//   balance on|off t T planes A:X1,X2.. particles N0,N1,.. work W0,W1,.. busy B0,B1,..
//   work_imbalance W busy_imbalance B ns_per_particle_step V migrations M rebalances R
//   fixed F0,F1,.. ghosts G0,G1,.. entries E0,E1,.. contacts C0,C1,.. steps S
// T: s after the release; A: the cut axis (x, y or z) and its planes (d, from the box's low
// corner); N, W, B: each process's own particles, work (as a share of the whole's) and busy
// time (s); W, B after them: the most loaded process's work
// (Engine::work_estimate over its own particles) over the mean; B: the same for the time each
// process computed (the chunk's wall time less its time in the split's calls, which holds
// its waits for the others); V: the chunk's wall time per particle-step (flowing particles);
// F, G, E, C: each process's fixed particles among its own, its ghosts, its shortlist entries
// and its contacts at the chunk's end; S: the chunk's steps. bench/fit_work.py fits a cost
// per particle, entry and contact to B from them.
// Then one line per mode: balance on|off seconds S ns_per_particle_step V.
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/parallel/domain.hpp"
#include "centridem/parallel/mpi_start.hpp"
#include "centridem/scenario/column_collapse.hpp"

namespace {

using namespace centridem;

std::vector<double> all_of(double v) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::vector<double> all(static_cast<std::size_t>(size));
  MPI_Allgather(&v, 1, MPI_DOUBLE, all.data(), 1, MPI_DOUBLE, MPI_COMM_WORLD);
  return all;
}

double largest_over_mean(const std::vector<double>& v) {
  double most = 0, sum = 0;
  for (double x : v) {
    most = std::max(most, x);
    sum += x;
  }
  return sum > 0 ? most * static_cast<double>(v.size()) / sum : 1.0;
}

std::string joined(const std::vector<double>& v, const char* format) {
  std::string s;
  char buffer[64];
  for (double x : v) {
    std::snprintf(buffer, sizeof buffer, format, x);
    s += (s.empty() ? "" : ",") + std::string(buffer);
  }
  return s;
}

// The collapse at its release, as run_collapse has it after the settling.
System released_collapse(const io::Case& c) {
  io::Case one_step = c;
  one_step.output.vtu_interval = 0;
  std::optional<System> at_release;
  scenario::ExperimentOptions opt;
  opt.snapshot = [&](const System& s) {
    if (!at_release) at_release = s;
  };
  scenario::run_collapse(one_step, opt);
  return *at_release;
}

double run_split(const io::Case& c, const System& start, long long steps, int chunks, bool balance, int rank) {
  const double d = c.material.diameter, skin = c.run.skin_d * d;
  parallel::DomainOptions options;
  options.balance = balance;
  parallel::Domain domain(MPI_COMM_WORLD, start, skin, options);
  System s = domain.local_system(start);
  Engine engine(s, skin);
  engine.set_halo(&domain);
  engine.reorder();
  const double flowing = static_cast<double>(start.particles.flowing_count());
  const long long chunk = std::max<long long>(1, steps / chunks);
  double total = 0;
  for (long long done = 0; done < steps; done += chunk) {
    const parallel::ExchangeCounts before = domain.counts();
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    engine.run(chunk);
    const double seconds = MPI_Wtime() - t0;
    MPI_Barrier(MPI_COMM_WORLD);
    total += seconds;
    const parallel::ExchangeCounts& after = domain.counts();
    const double in_split = after.test_seconds - before.test_seconds + after.update_seconds - before.update_seconds +
                            after.migration_seconds - before.migration_seconds;
    double work = 0, own = 0, fixed = 0, ghosts = 0;
    const std::vector<double> w = engine.work_estimate();
    for (std::size_t i = 0; i < s.particles.size(); ++i)
      if (particle_flags::is_ghost(s.particles.fixed[i])) {
        ghosts += 1;
      } else {
        work += w[i];
        own += 1;
        fixed += s.particles.fixed[i] != 0;
      }
    const std::vector<double> works = all_of(work), owns = all_of(own), busy = all_of(seconds - in_split),
                              walls = all_of(seconds), fixed_counts = all_of(fixed), ghost_counts = all_of(ghosts),
                              entries = all_of(static_cast<double>(engine.shortlist_entries())),
                              contacts = all_of(static_cast<double>(engine.contact_count()));
    const double wall = *std::max_element(walls.begin(), walls.end());
    if (rank != 0) continue;
    const parallel::Bricks& b = domain.bricks();
    std::string planes;
    for (int a : b.cut_axes()) {
      std::vector<double> inner(b.bounds[a].begin() + 1, b.bounds[a].end() - 1);
      for (double& x : inner) x = (x - component(b.box.lo, a)) / d;
      planes += std::string(planes.empty() ? "" : ";") + "xyz"[a] + ":" + joined(inner, "%.2f");
    }
    double all_work = 0;
    for (double x : works) all_work += x;
    std::vector<double> shares = works;
    for (double& x : shares) x /= all_work > 0 ? all_work : 1.0;
    std::printf("balance %s t %.5f planes %s particles %s work %s busy %s work_imbalance %.3f busy_imbalance %.3f "
                "ns_per_particle_step %.1f migrations %lld rebalances %lld fixed %s ghosts %s entries %s contacts %s steps %lld\n",
                balance ? "on" : "off", s.time - start.time, planes.empty() ? "none" : planes.c_str(),
                joined(owns, "%.0f").c_str(), joined(shares, "%.3f").c_str(), joined(busy, "%.3f").c_str(),
                largest_over_mean(works), largest_over_mean(busy),
                1e9 * wall / (static_cast<double>(chunk) * flowing), after.migrations, after.rebalances,
                joined(fixed_counts, "%.0f").c_str(), joined(ghost_counts, "%.0f").c_str(), joined(entries, "%.0f").c_str(),
                joined(contacts, "%.0f").c_str(), chunk);
    std::fflush(stdout);
  }
  engine.set_halo(nullptr);
  return total;
}

}  // namespace

int main(int argc, char** argv) {
  parallel::start_mpi(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int status = 0;
  try {
    const long long steps = argc > 1 ? std::stoll(argv[1]) : 400000;
    const int chunks = argc > 2 ? std::stoi(argv[2]) : 40;
    if (steps <= 0 || chunks <= 0) throw std::invalid_argument("STEPS and CHUNKS must be positive");
    const io::Case c = io::load_case(CENTRIDEM_SOURCE_DIR "/examples/collapse/study.toml",
                                     {argv + std::min(argc, 3), argv + argc});
    const System start = released_collapse(c);
    const double flowing = static_cast<double>(start.particles.flowing_count());
    if (rank == 0) std::printf("collapse of %.0f particles, %lld steps from the release\n", flowing, steps);
    for (const bool balance : {true, false}) {
      const double seconds = run_split(c, start, steps, chunks, balance, rank);
      if (rank == 0)
        std::printf("balance %s seconds %.2f ns_per_particle_step %.1f\n", balance ? "on" : "off", seconds,
                    1e9 * seconds / (static_cast<double>(steps) * flowing));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_balance (process %d): %s\n", rank, e.what());
    status = 1;
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return status;
}
