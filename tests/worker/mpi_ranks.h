// Rank and size of a communicator, for the multi-rank tests.
#pragma once

#include <mpi.h>

namespace farmtest {

inline int rankOf(MPI_Comm c = MPI_COMM_WORLD) {
  int r = 0;
  MPI_Comm_rank(c, &r);
  return r;
}

inline int sizeOf(MPI_Comm c = MPI_COMM_WORLD) {
  int s = 1;
  MPI_Comm_size(c, &s);
  return s;
}

}  // namespace farmtest
