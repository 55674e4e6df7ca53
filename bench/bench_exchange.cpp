// Times the message pattern of the domain split's ghost update between two processes: each
// sends a buffer to the other and receives the other's (Irecv, Isend, Waitall), as
// Domain::exchange does every step, at the sizes the study's chute and the 10^6-particle chute
// exchange (docs/performance.md):
//
//   mpirun -np 2 build/bench_exchange [BYTES...]          # default 21000 200000 1644192
//   OMPI_MCA_btl_vader_single_copy_mechanism=cma mpirun -np 2 build/bench_exchange   # Open MPI's default transport
//
// MPI starts as centridem starts it (parallel::start_mpi). Process 0 prints one line per size:
//   bytes B microseconds_per_exchange T gigabytes_per_second_each_way G
// (T: the median of 5 repeats of as many exchanges as take about 0.1 s).
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "centridem/parallel/mpi_start.hpp"

int main(int argc, char** argv) {
  centridem::parallel::start_mpi(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size != 2) {
    if (rank == 0) std::fprintf(stderr, "bench_exchange: run it on two processes (mpirun -np 2)\n");
    MPI_Finalize();
    return 2;
  }
  std::vector<long> sizes;
  for (int k = 1; k < argc; ++k) sizes.push_back(std::stol(argv[k]));
  if (sizes.empty()) sizes = {21000, 200000, 1644192};
  const int other = 1 - rank;
  for (const long bytes : sizes) {
    const auto words = static_cast<int>(std::max(1L, bytes / static_cast<long>(sizeof(double))));
    std::vector<double> out(static_cast<std::size_t>(words), rank), in(static_cast<std::size_t>(words));
    const int exchanges = static_cast<int>(std::clamp(1e5 / (1.0 + static_cast<double>(bytes) / 1e4), 50.0, 20000.0));
    std::vector<double> times;
    for (int repeat = 0; repeat < 5; ++repeat) {
      MPI_Barrier(MPI_COMM_WORLD);
      const double start = MPI_Wtime();
      for (int k = 0; k < exchanges; ++k) {
        MPI_Request requests[2];
        MPI_Irecv(in.data(), words, MPI_DOUBLE, other, 1, MPI_COMM_WORLD, &requests[0]);
        MPI_Isend(out.data(), words, MPI_DOUBLE, other, 1, MPI_COMM_WORLD, &requests[1]);
        MPI_Waitall(2, requests, MPI_STATUSES_IGNORE);
      }
      times.push_back((MPI_Wtime() - start) / exchanges);
    }
    std::nth_element(times.begin(), times.begin() + 2, times.end());
    const double t = times[2];
    if (rank == 0)
      std::printf("bytes %ld microseconds_per_exchange %.2f gigabytes_per_second_each_way %.2f\n", bytes, 1e6 * t,
                  static_cast<double>(words * sizeof(double)) / t / 1e9);
  }
  MPI_Finalize();
  return 0;
}
