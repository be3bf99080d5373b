// A tiny farm-like job for the failure test: every rank takes part in a
// "frame" (a barrier); one rank fails in the middle of it. Rank 0 writes the
// output through a temporary and renames it only after the frame.
//   failing_rank MODE OUTPUT      MODE: ok | throw | sigkill
#include <mpi.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "farm/core/atomic_file.h"
#include "worker/run/failure.h"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  worker::installTerminateHandler();
  const std::string mode = argc > 1 ? argv[1] : "ok";
  const std::string output = argc > 2 ? argv[2] : "failing_rank.out";
  const int code = worker::runRankGuarded([&] {
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    const int victim = ranks - 1;
    std::unique_ptr<farm::AtomicFile> out;
    if (rank == 0) {
      out = std::make_unique<farm::AtomicFile>(output);
      std::ofstream(out->tempPath()) << "partial frame\n";
    }
    MPI_Barrier(MPI_COMM_WORLD);  // the frame starts
    if (rank == victim) {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      if (mode == "throw") throw std::runtime_error("simulated failure in frame 0");
      if (mode == "oom") {
        // Out of memory as a rank meets it: operator new throws std::bad_alloc.
        std::vector<std::unique_ptr<char[]>> hog;
        const size_t huge = size_t(1) << 46;  // 64 TiB: no machine grants it
        hog.emplace_back(new char[huge]);
      }
      if (mode == "sigkill") std::raise(SIGKILL);
    }
    // Everybody else waits in a collective for the victim.
    double value = rank, sum = 0;
    MPI_Allreduce(&value, &sum, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    if (rank == 0) out->commit();
    return 0;
  });
  MPI_Finalize();
  return code;
}
