#pragma once
// Starting MPI (MPI builds only), the same way in the program, its benchmarks and its tests.
#ifdef CENTRIDEM_HAVE_MPI
#include <mpi.h>

#include <cstdlib>

namespace centridem::parallel {

// MPI_Init, unless it was called already. Before it, unless the environment sets it: Open
// MPI's shared-memory transport (vader) copies messages through its shared buffers rather than
// reading them out of the other process with a system call (CMA). On the 2-vCPU KVM hosts the
// system calls cost more than the copies: a 21 kB exchange between two processes takes 2.4 us
// against 5.8 us (bench_exchange), and the study's chute on two processes steps about 3% faster
// (docs/performance.md, "Two cores and more"). Export
// OMPI_MCA_btl_vader_single_copy_mechanism=cma to go back to Open MPI's default; other MPIs
// ignore the variable.
inline void start_mpi(int* argc, char*** argv) {
  int started = 0;
  MPI_Initialized(&started);
  if (started) return;
  setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 0);
  MPI_Init(argc, argv);
}

}  // namespace centridem::parallel
#endif
