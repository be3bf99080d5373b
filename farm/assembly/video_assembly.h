// One video out of the segments of a chunked video job: the same file a
// single farm-render run writes (frame count, timing, subtitle track).
//
// Two ways (docs/scheduler.md, "Assembly", has the measurements):
//   Encode - the segments hold the frames raw (yuv420p, the H.264 encoder's
//            own input) or lossless (RGB H.264); they are read in order and
//            encoded once, exactly as a single run encodes them (the file is
//            the single run's, its decoded frames bit for bit).
//   Concat - the segments are H.264 at the job's settings; their packets are
//            joined without re-encoding. Fast, but every segment starts its
//            own rate control and GOP.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "farm/core/progress.h"
#include "farm/job/job_spec.h"

namespace farm {

enum class VideoAssembly { Encode, Concat };

const char* toString(VideoAssembly a);
// "encode" | "concat"; throws std::invalid_argument otherwise.
VideoAssembly parseVideoAssembly(const std::string& name);

struct VideoAssemblyResult {
  int frames = 0;
  double seconds = 0;
};

// Returns when segment `index` (`path`) may be read: a scheduler's assembly
// starts before the later chunks are rendered (farm-assemble --follow).
// Throws to give up.
using SegmentWait = std::function<void(size_t index, const std::string& path)>;

// Segments in frame order. Throws std::runtime_error when they do not add up
// to the job's frame count, or a segment is not what `mode` expects; the
// output is written atomically (nothing under its name on failure).
//
// Encode reads each segment as soon as `waitFor` lets it (while later ones
// are still rendered, the x264 encode runs beside them) and writes the file
// at the end, with each segment's estimate in its header: the same bytes as
// when every segment is there at the start. Concat waits for all of them.
VideoAssemblyResult assembleVideo(const JobSpec& job, const std::vector<std::string>& segments,
                                  const std::string& output, VideoAssembly mode,
                                  const ProgressCallback& progress = {}, const SegmentWait& waitFor = {});

}  // namespace farm
