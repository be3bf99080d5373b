#include "worker/run/failure.h"

#include <mpi.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <utility>

#include "farm/core/bounded_text.h"

namespace worker {

namespace {

int worldRank() {
  int initialized = 0, finalized = 0, rank = -1;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (initialized && !finalized) MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank;
}

std::function<void(const std::string&)>& failureObserver() {
  static std::function<void(const std::string&)> observer;
  return observer;
}

}  // namespace

void setFailureObserver(std::function<void(const std::string& what)> observer) {
  failureObserver() = std::move(observer);
}

void abortJob(const std::string& message, int abortCode) {
  const std::string what = farm::boundedText(message);  // printed, and sent to the scheduler
  // One fprintf per line so ranks' messages do not interleave mid-line.
  std::fprintf(stderr, "rank %d failed: %s\n", worldRank(), what.c_str());
  std::fflush(stderr);
  if (auto observer = std::exchange(failureObserver(), nullptr))
    observer("rank " + std::to_string(worldRank()) + " failed: " + what);
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (initialized && !finalized) MPI_Abort(MPI_COMM_WORLD, abortCode);
  std::_Exit(abortCode);  // MPI not running (or MPI_Abort returned): still fail
}

int runRankGuarded(const std::function<int()>& body, int abortCode) {
  try {
    return body();
  } catch (const std::exception& e) {
    abortJob(e.what(), abortCode);
  } catch (...) {
    abortJob("unknown exception", abortCode);
  }
}

void installTerminateHandler() {
  std::set_terminate([] {
    std::string what = "std::terminate called";
    if (std::exception_ptr p = std::current_exception()) {
      try {
        std::rethrow_exception(p);
      } catch (const std::exception& e) {
        what += " after an exception: " + std::string(e.what());
      } catch (...) {
        what += " after an unknown exception";
      }
    }
    abortJob(what);
  });
}

}  // namespace worker
