#include "farm/animation/subtitle_cues.h"

#include "farm/animation/keyframe_timeline.h"

namespace farm {

std::vector<SubtitleCue> subtitleCues(const JobSpec& job) {
  const KeyframeTimeline timeline(job.keyframes, job.video);
  std::vector<SubtitleCue> cues;
  const int n = timeline.keyframeCount();
  for (int k = 0; k < n; ++k) {
    if (job.keyframes[k].annotation.empty()) continue;
    const double start = timeline.arriveTime(k);
    const double end = k + 1 < n ? timeline.arriveTime(k + 1) : timeline.videoEnd();
    if (end > start) cues.push_back({start, end, job.keyframes[k].annotation});
  }
  return cues;
}

}  // namespace farm
