// The "spline" easing: a uniform Catmull-Rom curve through the keyframes'
// camera directions (points on the unit sphere, interpolated in 3D and
// projected back onto it) with zoom as a separate Catmull-Rom of scalars.
// Each segment is reparametrised by arc length on the sphere, so the camera
// moves at constant angular speed within a segment. End segments repeat their
// end keyframe as the missing neighbour.
//
// Orientation: the camera's up is carried along the curve by minimal rotation
// (parallel transport on the sphere: it turns only as much as the direction
// does), starting from the first keyframe's view, and rolled from there:
//   - away from the poles (more than 20 degrees) by as much as the upright
//     frame turns, so the picture stays upright there, as the keyframes are;
//   - within 5 degrees of a pole not at all (a smoothstep between): there the
//     upright frame turns fast (by cot(zenith) degrees per degree of sideways
//     travel) and by 180 degrees at once where the path crosses a pole;
//   - plus the segment's spread roll: whatever is still missing to arrive at
//     the next keyframe's own view (upright, or with its own roll), the
//     shorter way round, spread over the segment by arc length.
// So each keyframe is shown exactly as defined, and the upright frame's turn
// over a pole is spread over the whole segment instead of one frame. Between
// consecutive spline segments the spread is a monotone cubic
// (Fritsch-Carlson) whose slope is shared at the keyframe, so the roll rate
// changes smoothly there; a lone segment spreads evenly.
//
// A frame's view is (azimuth, zenith, roll); exactly on the axis the azimuth
// is undefined and the previous one is kept, the roll making up for it.
//
// Keyframes (nearly) opposite each other have no shortest path, and the 3D
// chord between them passes (close to) the centre: such a segment (wider than
// about 168 degrees) follows azimuth, zenith and roll linearly instead. Add a
// keyframe in between to choose the way round.
#pragma once

#include <vector>

#include "farm/job/job_spec.h"
#include "farm/render/camera.h"

namespace farm {

class SplineCameraPath {
 public:
  explicit SplineCameraPath(const std::vector<Keyframe>& keyframes);

  // The view at `fraction` (of arc length) along segment k -> k+1. Azimuth is
  // kept from `previous` where the path is on the Z axis.
  OrbitView at(int segment, double fraction, const OrbitView& previous) const;
  // Arc length (radians) of a segment on the unit sphere.
  double segmentLength(int segment) const { return cumulative_[segment].back(); }
  // The roll (degrees, (-180, 180]) spread over a segment (see above): 0 on
  // a path away from the poles between upright keyframes, +-180 for a path
  // straight over a pole.
  float spreadRoll(int segment) const;
  // True for a segment between (nearly) opposite directions (see above).
  bool followsAngles(int segment) const;

 private:
  struct Controls {
    Vec3f p0, p1, p2, p3;
    float z0, z1, z2, z3;
  };
  // A direction on the curve with the camera up carried there.
  struct Carried {
    Vec3f direction, up;
  };
  Controls controls(int segment) const;
  double curveParameter(int segment, double fraction) const;
  Vec3f curvePoint(int segment, int sample) const;
  Carried carry(int segment, double parameter) const;
  // The roll (radians) of the camera against the carried frame at a curve
  // parameter and the matching fraction of arc length.
  double rollAt(int segment, double parameter, double fraction) const;

  std::vector<Vec3f> directions_;
  std::vector<float> zooms_;
  std::vector<OrbitView> views_;   // each keyframe's own view (frame_setup.h viewOf)
  std::vector<bool> spline_;      // per segment: eased by "spline" along the curve
  std::vector<std::vector<double>> cumulative_;   // per segment: arc length at j / kSamples
  std::vector<std::vector<double>> uprightTurn_;  // per segment: the upright frame's turn followed, radians
  // Per segment: the spread roll (radians) and the slopes of its spread
  // (d roll / d fraction) at the start and at the end.
  std::vector<double> spread_, startSlope_, endSlope_;
};

}  // namespace farm
