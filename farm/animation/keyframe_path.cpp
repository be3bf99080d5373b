#include "farm/animation/keyframe_path.h"

#include <algorithm>
#include <map>

#include "farm/animation/keyframe_timeline.h"
#include "farm/animation/orbit_angles.h"
#include "farm/animation/spline_camera_path.h"
#include "farm/render/frame_setup.h"

namespace farm {

namespace {

float smoothstep(float t) { return t * t * (3.0f - 2.0f * t); }

// Exactly the keyframe's own view (the image job's camera); the azimuth only
// written in [0, 360), which gives the same camera.
FrameParams onKeyframe(const Keyframe& k, int index) {
  OrbitView view = viewOf(k);
  view.azimuth = wrapAzimuth(view.azimuth);
  return {view, k.time, lerpRanges(k.ranges, k.ranges, 0), index};
}

}  // namespace

std::vector<RangeSpec> lerpRanges(const std::vector<RangeSpec>& a, const std::vector<RangeSpec>& b, float t) {
  std::map<int, RangeSpec> byIndex;
  for (const RangeSpec& r : b) byIndex[r.index] = r;
  for (const RangeSpec& r : a) {
    auto it = byIndex.find(r.index);
    if (it == byIndex.end()) {
      byIndex[r.index] = r;
    } else {
      it->second.color = lerp(r.color, it->second.color, t);
      it->second.alpha = lerp(r.alpha, it->second.alpha, t);
    }
  }
  std::vector<RangeSpec> out;
  for (const auto& [index, r] : byIndex) out.push_back(r);
  return out;
}

std::vector<FrameParams> interpolateFrames(const JobSpec& job) {
  const std::vector<Keyframe>& keys = job.keyframes;
  const KeyframeTimeline timeline(keys, job.video);
  const SplineCameraPath spline(keys);

  std::vector<FrameParams> frames;
  frames.reserve(timeline.frameCount());
  for (int i = 0; i < timeline.frameCount(); ++i) {
    const SegmentPosition pos = timeline.locate(timeline.frameTime(i));
    const Keyframe& a = keys[pos.segment];
    if (pos.fraction <= 0) {
      frames.push_back(onKeyframe(a, pos.segment));
      continue;
    }
    const Keyframe& b = keys[pos.segment + 1];
    const float u = float(pos.fraction);
    FrameParams f;
    f.segment = pos.segment;
    switch (a.easing) {
      case KeyframeEasing::Spline: {
        // The previous frame's azimuth is the one to keep on the Z axis.
        const OrbitView previous = frames.empty() ? viewOf(a) : frames.back().view;
        f.view = spline.at(pos.segment, pos.fraction, previous);
        break;
      }
      case KeyframeEasing::Smooth:
      case KeyframeEasing::Linear: {
        const float e = a.easing == KeyframeEasing::Smooth ? smoothstep(u) : u;
        // Upright angles never cross a pole (zenith moves monotonically), so
        // the picture stays continuous; the roll follows its shorter arc.
        f.view = {lerpAzimuth(a.azimuth, b.azimuth, e), lerp(a.zenith, b.zenith, e), lerp(a.zoom, b.zoom, e),
                  lerpRoll(a.roll, b.roll, e)};
        break;
      }
    }
    const float e = a.easing == KeyframeEasing::Smooth ? smoothstep(u) : u;
    f.time = lerp(a.time, b.time, e);
    f.ranges = lerpRanges(a.ranges, b.ranges, e);
    frames.push_back(std::move(f));
  }
  return frames;
}

}  // namespace farm
