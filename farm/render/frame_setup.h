// From a job's values to what the ray caster takes for one frame: the baked
// transfer function, the camera. Shared by the image, video and sample jobs.
#pragma once

#include <functional>
#include <vector>

#include "farm/job/job_spec.h"
#include "farm/render/camera.h"
#include "farm/render/raycaster.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// The job's transfer function with a keyframe's (or an interpolated frame's)
// subrange colours and opacities: normalised value -> colour and opacity per voxel.
std::function<ColorAlpha(float)> makeTransferFunction(const JobSpec& job, const std::vector<RangeSpec>& ranges);
// The same, baked for the job's step.
TransferTable makeTransferTable(const JobSpec& job, const std::vector<RangeSpec>& ranges);
// The opacity map of one Gaussian curve alone (sample images), white, at its peak opacity.
TransferTable makeCurveTable(const JobSpec& job, int curve, float peakOpacity = 1);

Camera makeCamera(const OrbitView& view, const VolumeInfo& info, int width, int height);
// A keyframe's own view: its angles, zoom and roll. Image jobs, video frames
// on keyframes and the camera paths between them all start from this.
OrbitView viewOf(const Keyframe& k);

}  // namespace farm
