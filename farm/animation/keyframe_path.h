// A video job's keyframes become one set of render parameters per frame.
//
// Timing: keyframe_timeline.h (frame i at i / fps; the last frame shows the
// last keyframe). Between keyframes k and k+1 the easing of keyframe k applies:
//   linear  - straight in azimuth (along the shorter arc), zenith, zoom;
//   smooth  - the same with smoothstep ease in / ease out;
//   spline  - camera on a constant-speed Catmull-Rom path (spline_camera_path.h).
// Time step, and each subrange's colour and alpha, follow the eased fraction
// (plain fraction of the segment's time for spline).
#pragma once

#include <vector>

#include "farm/job/job_spec.h"
#include "farm/render/camera.h"

namespace farm {

struct FrameParams {
  OrbitView view;
  float time = 0;                 // fractional time step (time_sample.h maps it to steps)
  std::vector<RangeSpec> ranges;  // by RangeSpec::index, ascending
  int segment = 0;                // the keyframe whose segment (or hold) plays
};

// Exactly videoFrameCount(job.video) frames, in presentation order. Throws
// std::invalid_argument without keyframes or with fps <= 0.
std::vector<FrameParams> interpolateFrames(const JobSpec& job);

// Subranges of two keyframes blended by index; a range only one of them has is
// taken as it is.
std::vector<RangeSpec> lerpRanges(const std::vector<RangeSpec>& a, const std::vector<RangeSpec>& b, float t);

}  // namespace farm
