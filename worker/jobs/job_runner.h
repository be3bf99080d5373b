// Runs one job on all ranks of MPI_COMM_WORLD: the image, video or sample
// job of the job file, on render groups, with the output written by world
// rank 0 atomically.
#pragma once

#include <string>

#include "farm/job/job_spec.h"

namespace worker {

// Returns the process exit code: 0 on success, 2 (kUserErrorExitCode) when a
// check before rendering refused the job (job_preflight.h: one error line, the
// same verdict on every rank, no abort). A failure on any rank while the job
// runs is logged with the rank and ends the whole job through MPI_Abort
// (never a hang).
int runJobOrAbort(const farm::JobSpec& job, const std::string& output);

}  // namespace worker
