// Video jobs on render groups: frames are interpolated from the keyframes,
// handed out by the frame queue, rendered by groups, sent to world rank 0 and
// encoded there in order (H.264 in Matroska, annotations as subtitles).
#pragma once

#include <memory>
#include <string>

#include "farm/assembly/job_video.h"
#include "farm/core/progress.h"
#include "farm/job/job_spec.h"
#include "farm/render/render_stats.h"
#include "farm/volume/volume_source.h"
#include "worker/jobs/job_accuracy.h"
#include "worker/report/frame_preview.h"

namespace worker {

// A contiguous part of the job's timeline: frames first..last (0-based,
// inclusive) of the whole video, each interpolated exactly as in the whole
// run. A part short of the whole video is a segment: its file holds those
// frames only, without subtitles (farm/assembly/video_assembly.h joins them).
struct FrameSpan {
  int first = 0;
  int last = -1;  // -1: the last frame
  // A segment's file (a span short of the whole video): H.264 for a
  // concatenation, lossless RGB or raw yuv420p for a final encode (job_video.h).
  farm::VideoFileKind segment = farm::VideoFileKind::Segment;
};

struct VideoJobResult {
  int frames = 0;
  farm::RenderStats stats;  // this rank's
  AccuracyReport accuracy;  // on world rank 0: every group's frames
};

// Collective over MPI_COMM_WORLD; the file is written by world rank 0 only.
// Before the file is opened, render group 0 runs the accuracy pilot over the
// whole video's frames (job_accuracy.h; TargetUnreachable on every rank when
// no setting meets the target); each group checks each frame before it renders.
// `frameDone` hears each frame on world rank 0 as it is encoded, in order.
VideoJobResult runVideoJob(const farm::JobSpec& job, const std::string& output,
                           std::shared_ptr<const farm::VolumeSource> source, int groupSize,
                           const farm::ProgressCallback& progress, const FrameSpan& span = {},
                           const FrameDoneCallback& frameDone = {}, const PilotKeeping& keeping = {});

}  // namespace worker
