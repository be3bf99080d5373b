// Small value types of the renderer (after pbrt-v4): 3-vectors, integer
// coordinates and colours. Header-only; everything is constexpr-friendly.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace farm {

struct Vec3f {
  float x = 0, y = 0, z = 0;
  constexpr Vec3f() = default;
  constexpr Vec3f(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
  constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  std::string toString() const;
};

constexpr Vec3f operator+(Vec3f a, Vec3f b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3f operator-(Vec3f a, Vec3f b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3f operator-(Vec3f a) { return {-a.x, -a.y, -a.z}; }
constexpr Vec3f operator*(Vec3f a, float s) { return {a.x * s, a.y * s, a.z * s}; }
constexpr Vec3f operator*(float s, Vec3f a) { return a * s; }
constexpr Vec3f operator*(Vec3f a, Vec3f b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
constexpr Vec3f operator/(Vec3f a, Vec3f b) { return {a.x / b.x, a.y / b.y, a.z / b.z}; }
constexpr Vec3f operator/(Vec3f a, float s) { return {a.x / s, a.y / s, a.z / s}; }
constexpr float dot(Vec3f a, Vec3f b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3f cross(Vec3f a, Vec3f b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(Vec3f a) { return std::sqrt(dot(a, a)); }
inline Vec3f normalize(Vec3f a) {
  const float l = length(a);
  return l > 0 ? a / l : Vec3f{};
}
constexpr float minComponent(Vec3f a) { return std::min(a.x, std::min(a.y, a.z)); }
constexpr float maxComponent(Vec3f a) { return std::max(a.x, std::max(a.y, a.z)); }

struct Vec3i {
  int x = 0, y = 0, z = 0;
  constexpr Vec3i() = default;
  constexpr Vec3i(int x_, int y_, int z_) : x(x_), y(y_), z(z_) {}
  constexpr int operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  int& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr bool operator==(const Vec3i& o) const { return x == o.x && y == o.y && z == o.z; }
  constexpr bool operator!=(const Vec3i& o) const { return !(*this == o); }
  constexpr int64_t volume() const { return int64_t(x) * y * z; }
  std::string toString() const;
};

constexpr Vec3i operator+(Vec3i a, Vec3i b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3i operator-(Vec3i a, Vec3i b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3i min(Vec3i a, Vec3i b) { return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)}; }
constexpr Vec3i max(Vec3i a, Vec3i b) { return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}; }
constexpr Vec3f toFloat(Vec3i a) { return {float(a.x), float(a.y), float(a.z)}; }

// Linear RGB colour, components in [0, 1].
struct Color {
  float r = 0, g = 0, b = 0;
  constexpr Color() = default;
  constexpr Color(float r_, float g_, float b_) : r(r_), g(g_), b(b_) {}
  std::string toHex() const;                    // "#rrggbb"
  static bool fromHex(const std::string& hex, Color& out);  // accepts "#rrggbb"
};
constexpr Color operator+(Color a, Color b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
constexpr Color operator*(Color a, float s) { return {a.r * s, a.g * s, a.b * s}; }
constexpr Color lerp(Color a, Color b, float t) { return a * (1 - t) + b * t; }

constexpr float lerp(float a, float b, float t) { return a + (b - a) * t; }
constexpr float clamp01(float v) { return v < 0 ? 0 : (v > 1 ? 1 : v); }
constexpr float kPi = 3.14159265358979323846f;
constexpr float radians(float deg) { return deg * (kPi / 180.0f); }

}  // namespace farm
