// farm-render JOB.xml --estimate [--json] [-o FILE]: the job's accuracy
// estimate before any real work (docs/accuracy.md, "The estimate of a job"):
// the pilot of the job itself (its outputs, render groups and ranks), and the
// table of classification x step x termination with each setting's estimated
// PSNR, whole-job render seconds on these ranks and samples per output, the
// Pareto front and the target's choice marked; text, or JSON with --json. To
// stdout, or written atomically to FILE (the scheduler's estimate task).
#pragma once

#include <string>

#include "farm/job/job_spec.h"

namespace worker {

// Collective over MPI_COMM_WORLD; the table comes from world rank 0. Returns
// 0, or 2 when the job is refused before the pilot (job_preflight.h).
int runEstimateOrAbort(const farm::JobSpec& job, const std::string& output, bool json);

}  // namespace worker
