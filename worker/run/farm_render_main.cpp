// farm-render JOB.xml -o OUT: the batch entry point of the farm. The same
// program runs alone (one rank), under mpirun, or under srun/sbatch; with
// --serve it is a warm session that runs task after task for farm-scheduler.
#include <mpi.h>

#include <string>
#include <vector>

#include "worker/run/render_command.h"
#include "worker/serve/session_loop.h"

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  const std::vector<std::string> args(argv, argv + argc);
  bool serve = false;
  for (const std::string& a : args) serve = serve || a == "--serve";
  const int rc = serve ? worker::serveSession(args) : worker::runRenderCommand(args);
  MPI_Finalize();
  return rc;
}
