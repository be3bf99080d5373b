// The checks of a job's <scene> that need the dataset's geometry and value
// range: an isovalue outside the value range, clip planes or cut-aways that
// remove the whole volume. The parser runs them itself for the built-in
// generators (whose VolumeInfo is known without data); for files, farm-render
// runs them once the dataset's description is read, before anything renders.
// Errors are JobErrors with the line of the element at fault.
#pragma once

#include "farm/job/job_parser.h"
#include "farm/job/job_spec.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// True when checkScene needs the volume at all (so a job without a scene reads nothing for it).
bool sceneNeedsVolumeCheck(const JobSpec& job);
void checkScene(const JobSpec& job, const VolumeInfo& info);

}  // namespace farm
