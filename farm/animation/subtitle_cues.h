// Keyframe annotations as subtitle cues: a keyframe's text is shown while its
// segment plays, from the time the keyframe is reached (its hold included) to
// the time the next one is; the last keyframe's until the end of the video.
// Times are presentation seconds of the video (keyframe_timeline.h).
#pragma once

#include <string>
#include <vector>

#include "farm/job/job_spec.h"

namespace farm {

struct SubtitleCue {
  double start = 0, end = 0;  // seconds
  std::string text;           // UTF-8
};

// In time order. Keyframes without an annotation, and those whose segment has
// no time (zero-length), give no cue.
std::vector<SubtitleCue> subtitleCues(const JobSpec& job);

}  // namespace farm
