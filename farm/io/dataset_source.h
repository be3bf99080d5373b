// The VolumeSource a job's <dataset> names: a built-in generator or a series
// of OpenVDB files (one per time step).
#pragma once

#include <memory>

#include "farm/job/job_spec.h"
#include "farm/volume/volume_source.h"

namespace farm {

std::shared_ptr<const VolumeSource> makeVolumeSource(const DatasetSpec& dataset);

}  // namespace farm
