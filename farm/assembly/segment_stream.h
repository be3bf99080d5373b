// Whether a segment's video stream is one `mode` joins (video_assembly.h):
//   Encode - raw yuv420p (rawvideo): the final encoder's own input, as
//            farm-render writes it where the scheduler allows the disk
//            (docs/scheduler.md, "Assembly"); or lossless RGB: H.264 of the
//            RGB pixels (libx264rgb, gbrp), as farm-render writes it above
//            that, or FFV1 of BGR0, as builds before the 2026-12-25 change
//            to H.264 wrote it. Each gives the final encoder the input it
//            would have had from the RGB frames, so a job whose chunks ran
//            partly before an upgrade, or with either form, assembles into
//            the single run's video.
//   Concat - yuv420p H.264 at the job's settings (its packets are copied).
#pragma once

#include <string>

#include "farm/assembly/video_assembly.h"
#include "farm/video/video_probe.h"

namespace farm {

// Throws std::runtime_error naming the segment, what it holds and what `mode`
// reads, when `video` (the segment's first video stream; null: none) is not
// one `mode` joins.
void checkSegmentStream(const std::string& segment, const ProbedStream* video, VideoAssembly mode);

// A checked Encode segment holds raw yuv420p frames (else lossless RGB ones).
bool isRawSegment(const ProbedStream& video);

}  // namespace farm
