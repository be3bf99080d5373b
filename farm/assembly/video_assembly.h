// One video out of the segments of a chunked video job: the same file a
// single farm-render run writes (frame count, timing, subtitle track).
//
// Two ways (docs/scheduler.md, "Assembly", has the measurements):
//   Encode - the segments hold lossless RGB H.264 frames; they are decoded in order
//            and encoded once, exactly as a single run encodes them (the
//            decoded frames are the single run's, bit for bit).
//   Concat - the segments are H.264 at the job's settings; their packets are
//            joined without re-encoding. Fast, but every segment starts its
//            own rate control and GOP.
#pragma once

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

// Segments in frame order. Throws std::runtime_error when they do not add up
// to the job's frame count, or a segment is not what `mode` expects; the
// output is written atomically (nothing under its name on failure).
VideoAssemblyResult assembleVideo(const JobSpec& job, const std::vector<std::string>& segments,
                                  const std::string& output, VideoAssembly mode,
                                  const ProgressCallback& progress = {});

}  // namespace farm
