// The "spline" easing: a uniform Catmull-Rom curve through the keyframes'
// camera directions (points on the unit sphere, interpolated in 3D and
// projected back onto it) with zoom as a separate Catmull-Rom of scalars.
// Each segment is reparametrised by arc length on the sphere, so the camera
// moves at constant angular speed within a segment. End segments repeat their
// end keyframe as the missing neighbour.
//
// Poles: the curve is in 3D, so a path over a pole is smooth; exactly on the
// axis the azimuth is undefined and the previous one is kept (anglesOf).
// Keyframes (nearly) opposite each other have no shortest path, and the 3D
// chord between them passes (close to) the centre: such a segment (wider than
// about 168 degrees) follows azimuth and zenith linearly instead. Add a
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
  // True for a segment between (nearly) opposite directions (see above).
  bool followsAngles(int segment) const;

 private:
  struct Controls {
    Vec3f p0, p1, p2, p3;
    float z0, z1, z2, z3;
  };
  Controls controls(int segment) const;
  double curveParameter(int segment, double fraction) const;

  std::vector<Vec3f> directions_;
  std::vector<float> zooms_;
  std::vector<OrbitView> angles_;
  std::vector<std::vector<double>> cumulative_;  // per segment: arc length at j / kSamples
};

}  // namespace farm
