#include "worker/compositing/mpi_waiting.h"

#include <algorithm>

namespace worker {

int ranksOnThisNode(MPI_Comm comm) {
  MPI_Comm node;
  checkMpi(MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node), "MPI_Comm_split_type");
  int ranks = 1;
  MPI_Comm_size(node, &ranks);
  MPI_Comm_free(&node);
  return ranks;
}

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
  const bool outnumber = unsigned(ranksOnThisNode(comm)) > std::max(1u, std::thread::hardware_concurrency());
  static char flag;  // the attribute's value only says yes (non-null) or no
  MPI_Comm_set_attr(comm, keyval, outnumber ? &flag : nullptr);
  return outnumber;
}

}  // namespace worker
