// A rank that fails ends the whole job within seconds, never a hang.
//
// Wrap each rank's main in runRankGuarded: an exception (std::bad_alloc
// included) is caught, logged as "rank R failed: what" on stderr and followed
// by MPI_Abort(MPI_COMM_WORLD, code). OpenMPI's mpirun then kills every other
// rank of the job (also those blocked in a collective) and exits with a
// non-zero status. A rank killed by a signal (SIGKILL, the OOM killer) cannot
// log anything itself; mpirun notices the dead process, prints which rank died
// on which signal, kills the rest and exits non-zero. std::terminate (an
// exception escaping a thread, noexcept) goes through the same abort path.
// Outputs must be written to a temporary name and renamed at the end
// (farm::AtomicFile), so a killed job leaves nothing under the output name.
#pragma once

#include <functional>
#include <string>

namespace worker {

constexpr int kRankFailedExitCode = 3;

// Runs `body` (MPI already initialised) and returns its result; on an
// exception logs and aborts the job (does not return).
int runRankGuarded(const std::function<int()>& body, int abortCode = kRankFailedExitCode);

// Logs "rank R failed: what" (R = rank in MPI_COMM_WORLD) and aborts the job.
[[noreturn]] void abortJob(const std::string& what, int abortCode = kRankFailedExitCode);

// Called by abortJob on this rank before it aborts (farm-render's rank 0 tells
// the scheduler why). Keep it short: the job is going down.
void setFailureObserver(std::function<void(const std::string& what)> observer);

// std::terminate -> abortJob("terminate called ..."). Call once after MPI_Init.
void installTerminateHandler();

}  // namespace worker
