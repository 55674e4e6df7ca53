// Times the engine's step loop split over the processes of mpirun (parallel/domain.hpp), from
// a flowing state of the study as bench_from_state does:
//
//   mpirun -np P build/bench_domain STATE [STEPS [REPEATS [KEY=VALUE...]]]
//   OMP_NUM_THREADS=1 mpirun -np 2 build/bench_domain docs/results/paper/ng_N50/state.bin 2000 3
//
// The case, PACKING and the overrides are bench_from_state's. TILE=AxB repeats the state A
// times along x and B times along z (its flow is periodic there, so the tiled one is the same
// flow over a wider chute: TILE=11x11 makes 993,000 particles of the 8,206), without its
// contact states; the field is then the uniform one whatever the case says (a rotating
// field's geometry depends on the box). HALO_SKIN_D=S makes the halo S d wider than the
// contact reach (DomainOptions::halo_skin; default: the engine's skin, run.skin_d): more
// ghosts, fewer migrations. Process 0 prints one line per
// repeat (wall time of Engine::run between two barriers):
//   processes P bricks AxBxC ns_per_particle_step V ghosts G migrations M rebalances R
//   imbalance I ghost_bytes_per_step B ghost_messages_per_step N migration_bytes_per_step Q
//   bytes_per_particle H builds L shortlists S
// G: ghosts over all processes per flowing particle; B, N, Q: per process and step, the
// largest process's; H: the heap of all processes' Systems and Engines after the run per
// particle (base included), from glibc's counts as bench_from_state's; L, S: the list builds
// and shortlists of the engines (the most of any process). Each process then prints to stderr
// its particles, ghosts, shortlist entries, contacts and estimated work (Engine::work_estimate
// over its own) at the end, and its busy time (its wall time less its time in the split's
// calls) beside those calls' times.
#include <malloc.h>
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "centridem/engine/engine.hpp"
#include "centridem/io/case.hpp"
#include "centridem/parallel/domain.hpp"
#include "centridem/parallel/mpi_start.hpp"
#include "centridem/scenario/chute.hpp"

namespace {
// The state repeated nx times along x and nz times along z, in a box as many times as wide.
centridem::System tiled(const centridem::System& s, int nx, int nz) {
  using namespace centridem;
  System t = s;
  t.contact_history.clear();
  const Vec3 L = s.box.length();
  t.box.hi = {s.box.lo.x + nx * L.x, s.box.hi.y, s.box.lo.z + nz * L.z};
  Particles& p = t.particles;
  p = Particles{};
  const Particles& q = s.particles;
  for (int a = 0; a < nx; ++a)
    for (int b = 0; b < nz; ++b)
      for (std::size_t i = 0; i < q.size(); ++i) {
        const std::size_t k = p.add(q.position(i) + Vec3{a * L.x, 0.0, b * L.z}, q.radius[i], 1.0, q.fixed[i] != 0);
        p.mass[k] = q.mass[i];
        p.inv_mass[k] = q.inv_mass[i];
        p.inv_inertia[k] = q.inv_inertia[i];
        p.set_velocity(k, q.velocity(i));
        p.set_spin(k, q.spin(i));
      }
  return t;
}

std::size_t heap_bytes() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}
double largest(double v) {
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return v;
}
double total(double v) {
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  return v;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace centridem;
  parallel::start_mpi(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int status = 0;
  try {
    if (argc < 2) throw std::invalid_argument("usage: bench_domain STATE [STEPS [REPEATS [KEY=VALUE...]]]");
    const long long steps = argc > 2 ? std::stoll(argv[2]) : 1500;
    const int repeats = argc > 3 ? std::stoi(argv[3]) : 3;
    if (steps <= 0 || repeats <= 0) throw std::invalid_argument("STEPS and REPEATS must be positive");
    bench::FlowingState f = bench::flowing_state(argv[1], {argv + 4, argv + std::max(argc, 4)}, "bench_domain");
    const io::Case& c = f.c;
    System& start = f.start;
    const double H0 = f.H0;
    if (const char* tile = std::getenv("TILE")) {
      int nx = 0, nz = 0;
      if (std::sscanf(tile, "%dx%d", &nx, &nz) != 2 || nx < 1 || nz < 1) throw std::invalid_argument("TILE=AxB expected");
      start = tiled(start, nx, nz);
      io::Case uniform = c;
      uniform.field.scenario = Scenario::ng;
      scenario::apply_flow_field(start, uniform, H0);
    }
    const double flowing = static_cast<double>(start.particles.flowing_count());
    const double skin = c.run.skin_d * c.material.diameter;
    for (int r = 0; r < repeats; ++r) {
      const std::size_t heap_before = heap_bytes();
      parallel::DomainOptions o;
      if (const char* h = std::getenv("HALO_SKIN_D")) o.halo_skin = std::atof(h) * c.material.diameter;
      parallel::Domain domain(MPI_COMM_WORLD, start, skin, o);
      System s = domain.local_system(start);
      Engine engine(s, skin);
      engine.set_halo(&domain);
      engine.reorder();
      const parallel::ExchangeCounts before = domain.counts();
      MPI_Barrier(MPI_COMM_WORLD);
      const double t0 = MPI_Wtime();
      engine.run(steps);
      MPI_Barrier(MPI_COMM_WORLD);
      const double seconds = MPI_Wtime() - t0;
      const parallel::ExchangeCounts& after = domain.counts();
      const double heap = total(static_cast<double>(heap_bytes() - heap_before));
      const double ghosts = total(static_cast<double>(domain.ghost_count()));
      const double per_step = 1.0 / static_cast<double>(steps);
      const double ghost_bytes = largest((after.ghost_bytes - before.ghost_bytes) * per_step);
      const double ghost_messages = largest((after.ghost_messages - before.ghost_messages) * per_step);
      const double migration_bytes = largest((after.migration_bytes - before.migration_bytes) * per_step);
      const auto& n = domain.bricks().count;
      const double builds = largest(static_cast<double>(engine.neighbors().builds()));
      const double shortlists = largest(static_cast<double>(engine.shortlists()));
      if (rank == 0)
        std::printf("processes %d bricks %dx%dx%d ns_per_particle_step %.2f ghosts %.3f migrations %lld rebalances %lld "
                    "imbalance %.3f ghost_bytes_per_step %.0f ghost_messages_per_step %.2f migration_bytes_per_step %.0f "
                    "bytes_per_particle %.0f builds %.0f shortlists %.0f\n",
                    size, n[0], n[1], n[2], 1e9 * seconds / (static_cast<double>(steps) * flowing), ghosts / flowing,
                    after.migrations - before.migrations, after.rebalances - before.rebalances, domain.imbalance(),
                    ghost_bytes, ghost_messages, migration_bytes, heap / static_cast<double>(start.particles.size()), builds,
                    shortlists);
      std::fflush(stdout);
      MPI_Barrier(MPI_COMM_WORLD);
      const double test = after.test_seconds - before.test_seconds, update = after.update_seconds - before.update_seconds,
                   migration = after.migration_seconds - before.migration_seconds;
      double work = 0;
      const std::vector<double> w = engine.work_estimate();
      for (std::size_t i = 0; i < s.particles.size(); ++i)
        if (!particle_flags::is_ghost(s.particles.fixed[i])) work += w[i];
      std::fprintf(stderr,
                   "  process %d: %zu particles (%zu ghosts) entries %zu contacts %zu work %.0f busy %.3f s test %.3f s "
                   "update %.3f s migrations %.3f s of %.3f s\n",
                   rank, s.particles.size(), domain.ghost_count(), engine.shortlist_entries(), engine.contact_count(), work,
                   seconds - test - update - migration, test, update, migration, seconds);
      engine.set_halo(nullptr);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_domain (process %d): %s\n", rank, e.what());
    status = 1;
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return status;
}
