#include "farm/render/camera.h"

#include <algorithm>
#include <cmath>

namespace farm {

float wrapAzimuth(float degrees) {
  float a = std::fmod(degrees, 360.0f);
  if (a < 0) a += 360.0f;
  return a >= 360.0f ? 0.0f : a;  // -1e-8 + 360 rounds to 360
}

OrbitFrame orbitFrame(const OrbitView& view) {
  const float th = radians(view.zenith), ph = radians(wrapAzimuth(view.azimuth));
  const float st = std::sin(th), ct = std::cos(th), sp = std::sin(ph), cp = std::cos(ph);
  const Vec3f er{st * cp, st * sp, ct};       // outward radial
  const Vec3f etheta{ct * cp, ct * sp, -st};  // towards growing zenith
  const Vec3f ephi{-sp, cp, 0};               // towards growing azimuth
  // Roll 0 gives cos 1 and sin 0 exactly: the upright frame unchanged.
  const float r = radians(view.roll), cr = std::cos(r), sr = std::sin(r);
  return {er, -er, ephi * cr + etheta * sr, etheta * -cr + ephi * sr};
}

Camera::Camera(const OrbitView& view, const Bounds3f& world, int width, int height)
    : width_(width), height_(height) {
  const OrbitFrame f = orbitFrame(view);
  const float radius = std::max(length(world.extent()) * 0.5f, 1e-6f);
  const float halfFov = radians(kFovDegrees) * 0.5f;
  const float distance = radius / std::sin(halfFov);
  eye_ = world.center() + f.position * distance;
  forward_ = f.forward;
  right_ = f.right;
  up_ = f.up;
  tanHalf_ = std::tan(halfFov) / std::max(view.zoom, 1e-6f);
}

Ray Camera::ray(int x, int y) const {
  const float s = float(std::min(width_, height_));
  const float u = (2.0f * (x + 0.5f) - width_) / s * tanHalf_;
  const float v = (height_ - 2.0f * (y + 0.5f)) / s * tanHalf_;
  return {eye_, normalize(forward_ + right_ * u + up_ * v)};
}

bool Camera::project(const Vec3f& p, float& px, float& py) const {
  const Vec3f d = p - eye_;
  const float z = dot(d, forward_);
  if (z <= 1e-6f) return false;
  const float u = dot(d, right_) / (z * tanHalf_), v = dot(d, up_) / (z * tanHalf_);
  const float s = float(std::min(width_, height_));
  px = (u * s + width_) * 0.5f;
  py = (height_ - v * s) * 0.5f;
  return true;
}

Rect2i Camera::screenRect(const Bounds3f& b) const {
  float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
  for (int c = 0; c < 8; ++c) {
    const Vec3f p{c & 1 ? b.hi.x : b.lo.x, c & 2 ? b.hi.y : b.lo.y, c & 4 ? b.hi.z : b.lo.z};
    float px, py;
    if (!project(p, px, py)) return {0, 0, width_, height_};  // box reaches behind the eye
    x0 = std::min(x0, px);
    y0 = std::min(y0, py);
    x1 = std::max(x1, px);
    y1 = std::max(y1, py);
  }
  // One pixel of margin: pixel centres on the edge must not be lost to rounding.
  const Rect2i r{int(std::floor(x0)) - 1, int(std::floor(y0)) - 1, int(std::ceil(x1)) + 1, int(std::ceil(y1)) + 1};
  return r.intersect({0, 0, width_, height_});
}

}  // namespace farm
