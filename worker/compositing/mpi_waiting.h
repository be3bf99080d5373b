// How a compositing rank waits for its peers, and times what it does. MPI
// waits spin; where the ranks of a node outnumber its cores a spinning rank
// keeps a core from the very peer it waits for, so there a wait spins a while
// (a wait on a running peer ends within it), then tests with short sleeps.
// Where every rank has a core it spins: a sleeping rank on a loaded machine
// wakes a time slice late. Waits that may last a peer's whole frame (the frame
// queue's at a task's end, render_groups.cpp) sleep anywhere: a time slice is
// nothing beside a frame, and the core goes to whatever else runs there (the
// final encode beside the chunks).
#pragma once

#include <mpi.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace worker {

inline void checkMpi(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("compositing: ") + what + " failed");
}

// How many ranks of `comm` share this rank's node (MPI_COMM_TYPE_SHARED). Collective.
int ranksOnThisNode(MPI_Comm comm);

// Whether the ranks of `comm` on this node outnumber its cores. Collective on
// the first call for a communicator, cached on it (an MPI attribute) after.
bool ranksOutnumberCores(MPI_Comm comm);

constexpr double kSpinSeconds = 200e-6;

template <class Done>
void waitUntil(bool sleepy, Done done) {
  const double start = MPI_Wtime();
  while (!done())
    if (sleepy && MPI_Wtime() - start > kSpinSeconds) std::this_thread::sleep_for(std::chrono::microseconds(20));
}

// MPI_Waitall, waiting as above.
inline void waitAllRequests(bool sleepy, int count, MPI_Request* requests, MPI_Status* statuses) {
  waitUntil(sleepy, [&] {
    int flag = 0;
    checkMpi(MPI_Testall(count, requests, &flag, statuses), "MPI_Testall");
    return flag != 0;
  });
}
inline void waitAllRequests(bool sleepy, std::vector<MPI_Request>& requests, MPI_Status* statuses) {
  waitAllRequests(sleepy, int(requests.size()), requests.data(), statuses);
}

// One request, waiting as above.
inline void waitRequest(bool sleepy, MPI_Request& request) { waitAllRequests(sleepy, 1, &request, MPI_STATUSES_IGNORE); }

// MPI_Probe, waiting as above.
inline void probe(bool sleepy, int source, int tag, MPI_Comm comm, MPI_Status& status) {
  waitUntil(sleepy, [&] {
    int flag = 0;
    checkMpi(MPI_Iprobe(source, tag, comm, &flag, &status), "MPI_Iprobe");
    return flag != 0;
  });
}

// MPI_Barrier, waiting as above.
inline void barrier(bool sleepy, MPI_Comm comm) {
  MPI_Request request = MPI_REQUEST_NULL;
  checkMpi(MPI_Ibarrier(comm, &request), "MPI_Ibarrier");
  waitRequest(sleepy, request);
}

// Adds the wall time of its scope to `sum`.
class Timed {
 public:
  explicit Timed(double& sum) : sum_(sum), start_(MPI_Wtime()) {}
  ~Timed() { sum_ += MPI_Wtime() - start_; }
  Timed(const Timed&) = delete;
  Timed& operator=(const Timed&) = delete;

 private:
  double& sum_;
  double start_;
};

}  // namespace worker
