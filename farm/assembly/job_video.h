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
  LosslessSegment,   // lossless RGB H.264 frames only: for a final encode
  RawSegment,        // the H.264 encoder's input, raw yuv420p: for a final encode that neither decodes nor converts
};

// x264's output depends on its thread count, and its automatic count on the
// cores a process may use (mpirun's binding): a fixed count makes a job's
// file the same wherever it is encoded, by farm-render or by an assembly.
constexpr int kJobVideoEncoderThreads = 4;

// The tag of a job's video (and of each segment) that holds its estimated
// error: farm/accuracy/output_accuracy.h's accuracyTag of the file's frames.
// A whole video joined from segments also has kAccuracyChunksTag: each
// segment's, "first-last: tag" joined by " | ".
constexpr const char* kAccuracyTag = "VOLFARM_ACCURACY";
constexpr const char* kAccuracyChunksTag = "VOLFARM_ACCURACY_CHUNKS";

// Opens `encoder` on `output` for `job`. A job with the estimate reserves
// kAccuracyTag (VideoEncoder::setReservedTag before finish()). A Whole file gets every cue at once
// (before any frame), as the encoder interleaves best. H.264 runs with
// kJobVideoEncoderThreads unless `options` says otherwise.
void openJobVideo(VideoEncoder& encoder, const JobSpec& job, const std::string& output, VideoFileKind kind,
                  VideoEncoderOptions options = {});

}  // namespace farm
