#pragma once
// Collective calls on vectors that the domain split and the split engine share (MPI builds
// only). The processes run one binary on machines of one kind, so a trivially copyable
// record (a contact's state, a contact sample) travels as its bytes.
#ifdef CENTRIDEM_HAVE_MPI
#include <mpi.h>

#include <type_traits>
#include <vector>

namespace centridem::parallel {

// The MPI type of one T, as its bytes (made at the first call, after MPI_Init).
template <class T>
MPI_Datatype bytes_of() {
  static_assert(std::is_trivially_copyable_v<T>);
  static const MPI_Datatype type = [] {
    MPI_Datatype t;
    MPI_Type_contiguous(static_cast<int>(sizeof(T)), MPI_BYTE, &t);
    MPI_Type_commit(&t);
    return t;
  }();
  return type;
}

// Every process's `mine` on `root`, in process order; empty elsewhere. Collective.
template <class T>
std::vector<T> gathered(MPI_Comm comm, const std::vector<T>& mine, MPI_Datatype type, int root) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int count = static_cast<int>(mine.size());
  std::vector<int> counts(size), offsets(size);
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, root, comm);
  int total = 0;
  for (int r = 0; r < size; ++r) {
    offsets[r] = total;
    total += counts[r];
  }
  std::vector<T> all(rank == root ? static_cast<std::size_t>(total) : 0);
  MPI_Gatherv(mine.data(), count, type, all.data(), counts.data(), offsets.data(), type, root, comm);
  return all;
}

// Part r of `parts` (on root, one per process; ignored elsewhere) on process r. Collective.
inline std::vector<char> scattered(MPI_Comm comm, const std::vector<std::vector<char>>& parts, int root) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  std::vector<int> counts(size), offsets(size);
  std::vector<char> flat;
  if (rank == root)
    for (int r = 0; r < size; ++r) {
      counts[r] = static_cast<int>(parts[r].size());
      offsets[r] = static_cast<int>(flat.size());
      flat.insert(flat.end(), parts[r].begin(), parts[r].end());
    }
  int count = 0;
  MPI_Scatter(counts.data(), 1, MPI_INT, &count, 1, MPI_INT, root, comm);
  std::vector<char> mine(static_cast<std::size_t>(count));
  MPI_Scatterv(flat.data(), counts.data(), offsets.data(), MPI_BYTE, mine.data(), count, MPI_BYTE, root, comm);
  return mine;
}

}  // namespace centridem::parallel
#endif
