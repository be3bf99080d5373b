// The ghost layer the accuracy estimate's renders need, apart from the
// quality settings (quality_setting.h) so that what only reads and writes
// settings (the scheduler, its fuzz target) does not need the renderer.
#pragma once

#include "farm/job/job_spec.h"

namespace farm {

// The ghost layer the estimate's renders need beyond the job's own (0 without
// the estimate): pre-integrated pieces of up to 8 voxels (a check's 2h of step 4).
int estimateGhostVoxels(const JobSpec& job);

}  // namespace farm
