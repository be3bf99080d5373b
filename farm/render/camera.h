// Orbit camera: a perspective eye on a sphere around the volume's centre.
//
// Zenith is the polar angle from +Z (0 = looking down from the north pole),
// azimuth the angle about +Z from +X. The upright camera frame is the
// spherical basis (e_phi, -e_theta, -e_r), which is orthonormal and smooth at
// every angle, poles included: no fixed world-up that degenerates there. Roll
// turns that frame about the viewing direction, so (azimuth, zenith, roll) is
// any orientation: a camera path over a pole stays continuous by rolling
// (farm/animation/spline_camera_path.h). Zoom narrows the field of view (the
// eye keeps its distance, so it never enters the volume); zoom 1 fits the
// volume's bounding sphere into the shorter image side.
#pragma once

#include "farm/core/bounds.h"
#include "farm/core/vec.h"

namespace farm {

// How every job describes a camera (image and sample jobs, each video frame).
struct OrbitView {
  float azimuth = 0;  // degrees
  float zenith = 90;  // degrees
  float zoom = 1;
  // Degrees about the viewing direction. Positive banks the camera to the
  // right (its up turns towards its right), so the picture turns counter-clockwise.
  float roll = 0;
};

// The axes of a view. forward = -position; right x up = -forward.
struct OrbitFrame {
  Vec3f position;  // unit direction from the centre to the eye (e_r)
  Vec3f forward, right, up;
};
// Roll 0 is the spherical basis (right = e_phi, up = -e_theta); roll turns it.
// Azimuths a whole turn apart give one frame, bit for bit.
OrbitFrame orbitFrame(const OrbitView& view);

// Into [0, 360).
float wrapAzimuth(float degrees);

struct Ray {
  Vec3f origin, direction;  // direction is unit length
};

class Camera {
 public:
  static constexpr float kFovDegrees = 30.0f;  // vertical field of view at zoom 1 (square image)

  Camera(const OrbitView& view, const Bounds3f& world, int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }
  const Vec3f& eye() const { return eye_; }
  const Vec3f& forward() const { return forward_; }
  const Vec3f& right() const { return right_; }
  const Vec3f& up() const { return up_; }
  float tanHalf() const { return tanHalf_; }

  // Ray through the centre of pixel (x, y); y = 0 is the top row.
  Ray ray(int x, int y) const;
  // Pixel coordinates of a world point (in front of the eye); false behind it.
  bool project(const Vec3f& p, float& px, float& py) const;
  // Pixels that the projection of a box covers (conservative, clamped to the frame).
  Rect2i screenRect(const Bounds3f& box) const;

 private:
  int width_, height_;
  Vec3f eye_, forward_, right_, up_;
  float tanHalf_;  // tangent of half the field of view across the shorter side
};

}  // namespace farm
