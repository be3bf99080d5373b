#include "farm/animation/keyframe_timeline.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace farm {

namespace {
// Frame times (i / fps) and summed durations differ by rounding only.
constexpr double kTimeEpsilon = 1e-9;
}  // namespace

int videoFrameCount(const VideoSpec& video) {
  const double frames = std::floor(video.duration * video.fps + 0.5);
  return frames >= 1 ? int(frames) : 1;
}

KeyframeTimeline::KeyframeTimeline(const std::vector<Keyframe>& keyframes, const VideoSpec& video)
    : frameCount_(videoFrameCount(video)), fps_(video.fps) {
  if (keyframes.empty()) throw std::invalid_argument("a video job needs at least one keyframe");
  if (!(video.fps > 0)) throw std::invalid_argument("video fps must be positive");

  const size_t n = keyframes.size();
  const double span = animationEnd();
  std::vector<double> hold(n), transition(n - 1, 0.0);
  double explicitSum = 0;
  int implicitCount = 0;
  for (size_t k = 0; k < n; ++k) {
    hold[k] = std::max(0.0, keyframes[k].hold);
    explicitSum += hold[k];
    if (k + 1 == n) break;
    if (keyframes[k].transition) {
      transition[k] = std::max(0.0, *keyframes[k].transition);
      explicitSum += transition[k];
    } else {
      ++implicitCount;
    }
  }

  double implicitTransition = 0;
  if (explicitSum > span) {
    const double scale = explicitSum > 0 ? span / explicitSum : 0;
    for (double& h : hold) h *= scale;
    for (size_t k = 0; k + 1 < n; ++k)
      if (keyframes[k].transition) transition[k] *= scale;
  } else if (implicitCount > 0) {
    implicitTransition = (span - explicitSum) / implicitCount;
  } else {
    hold[n - 1] += span - explicitSum;  // every segment explicit: hold the last keyframe
  }

  arrive_.resize(n);
  leave_.resize(n);
  double t = 0;
  for (size_t k = 0; k < n; ++k) {
    arrive_[k] = t;
    t += hold[k];
    leave_[k] = t;
    if (k + 1 < n) t += keyframes[k].transition ? transition[k] : implicitTransition;
  }
}

SegmentPosition KeyframeTimeline::locate(double t) const {
  t = std::clamp(t, 0.0, animationEnd());
  // The last keyframe reached by t; ties go to the later keyframe.
  const auto it = std::upper_bound(arrive_.begin(), arrive_.end(), t + kTimeEpsilon);
  const int k = std::max(0, int(it - arrive_.begin()) - 1);
  if (k + 1 == keyframeCount() || t <= leave_[k] + kTimeEpsilon) return {k, 0.0};
  const double length = transitionTime(k);
  return {k, length > 0 ? std::clamp((t - leave_[k]) / length, 0.0, 1.0) : 1.0};
}

}  // namespace farm
