// When each keyframe of a video job is reached and left, and which keyframe
// segment plays at a given time.
//
// Frame i is shown at t = i / fps (its presentation time in the file). The
// animation spans the first frame to the last, [0, (frameCount - 1) / fps],
// so the first frame shows the first keyframe and the last frame the last one.
//
// Timing, per keyframe k: a pause `hold_k`, then the segment to keyframe k+1
// lasting `transition_k`. Segments without an explicit transition share what
// the holds and explicit transitions leave of the span equally (the thesis:
// keyframes spread evenly). If holds + explicit transitions exceed the span,
// all of them are scaled down by the same factor and implicit segments get
// zero time. If every segment is explicit and time is left, the last keyframe
// is held for the rest. The last keyframe's transition is ignored.
#pragma once

#include <vector>

#include "farm/job/job_spec.h"

namespace farm {

// round(duration * fps), half up, and at least 1 (62.5 frames -> 63).
int videoFrameCount(const VideoSpec& video);

struct SegmentPosition {
  int segment = 0;     // the keyframe that starts the playing segment (or is held)
  double fraction = 0; // 0: on keyframe `segment`, 1: on keyframe `segment + 1`
};

class KeyframeTimeline {
 public:
  // Throws std::invalid_argument without keyframes or with fps <= 0.
  KeyframeTimeline(const std::vector<Keyframe>& keyframes, const VideoSpec& video);

  int frameCount() const { return frameCount_; }
  double fps() const { return fps_; }
  double frameTime(int frame) const { return frame / fps_; }
  double animationEnd() const { return (frameCount_ - 1) / fps_; }  // time of the last frame
  double videoEnd() const { return frameCount_ / fps_; }            // the last frame's end

  int keyframeCount() const { return int(arrive_.size()); }
  double arriveTime(int k) const { return arrive_[k]; }   // keyframe k is first shown
  double leaveTime(int k) const { return leave_[k]; }     // its hold ends, its segment starts
  double transitionTime(int k) const { return arriveTime(k + 1) - leaveTime(k); }

  // Where the animation is at time t (clamped to the span). When two keyframes
  // share a time (a zero-length segment) the later one wins.
  SegmentPosition locate(double t) const;

 private:
  int frameCount_ = 1;
  double fps_ = 25;
  std::vector<double> arrive_, leave_;
};

}  // namespace farm
