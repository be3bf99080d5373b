#include "worker/compositing/mpi_waiting.h"

#include <algorithm>

namespace worker {

bool ranksOutnumberCores(MPI_Comm comm) {
  static int keyval = [] {
    int k = MPI_KEYVAL_INVALID;
    MPI_Comm_create_keyval(MPI_COMM_NULL_COPY_FN, MPI_COMM_NULL_DELETE_FN, &k, nullptr);
    return k;
  }();
  void* cached = nullptr;
  int found = 0;
  MPI_Comm_get_attr(comm, keyval, &cached, &found);
  if (found) return cached != nullptr;
  MPI_Comm node;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int nodeRanks = 1;
  MPI_Comm_size(node, &nodeRanks);
  MPI_Comm_free(&node);
  const bool outnumber = unsigned(nodeRanks) > std::max(1u, std::thread::hardware_concurrency());
  static char flag;  // the attribute's value only says yes (non-null) or no
  MPI_Comm_set_attr(comm, keyval, outnumber ? &flag : nullptr);
  return outnumber;
}

}  // namespace worker
