// The render-group size of a job: forced by the job or the command line
// (<compositing group-size="g"/>, --group-size), else the smallest group whose
// ranks can hold one frame's volume data (frame-parallel is the most efficient).
#pragma once

#include <mpi.h>

#include "farm/job/job_spec.h"
#include "farm/volume/volume_source.h"

namespace worker {

// Collective over `world` (it measures the memory per rank on each node).
int resolveGroupSize(const farm::JobSpec& job, const farm::VolumeSource& source, MPI_Comm world);

}  // namespace worker
