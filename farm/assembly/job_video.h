// The video file of a video job, opened the same way by everything that
// writes one: a whole farm-render run, a segment of frames (a scheduler
// task), and the assembly of segments (video_assembly.h). One place decides
// the encoder settings and the subtitle track, so a chunked job's file
// cannot drift from a single run's.
#pragma once

#include <string>

#include "farm/job/job_spec.h"
#include "farm/video/video_encoder.h"

namespace farm {

enum class VideoFileKind {
  Whole,             // H.264 with the job's subtitle track (when it has annotations)
  Segment,           // H.264 frames only: the track is added when segments are joined
  LosslessSegment,   // FFV1 RGB frames only: for a final encode
};

// Opens `encoder` on `output` for `job`. A Whole file gets every cue at once
// (before any frame), as the encoder interleaves best.
void openJobVideo(VideoEncoder& encoder, const JobSpec& job, const std::string& output, VideoFileKind kind,
                  VideoEncoderOptions options = {});

}  // namespace farm
