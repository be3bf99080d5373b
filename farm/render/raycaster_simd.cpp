// Which widths of the inner loop this build has and this CPU runs
// (raycaster_simd.h); the instances themselves are in raycaster_simd_*.cpp.
#include "farm/render/raycaster_simd.h"

#include <cmath>
#include <stdexcept>

#include "hwy/highway.h"
#include "hwy/targets.h"

namespace farm::simd {
namespace {

struct Target {
  int64_t bit;
  int marcher;
};

// Vector targets, best first, that the loop's files were compiled for (their
// table has the marcher; a build may leave targets out: VOLFARM_SIMD_DISABLED).
std::vector<Target> compiled() {
  std::vector<Target> t;
  const MarcherTable& table = marchersOf<OneStep<TrilinearSampler>>();
  for (const Target c : {Target{HWY_AVX3, kAVX3}, Target{HWY_AVX2, kAVX2}, Target{HWY_SSE4, kSSE4}})
    if (table[size_t(c.marcher)][0] != nullptr) t.push_back(c);
  return t;
}

}  // namespace

const char* nameOf(int marcher) {
  switch (marcher) {
    case kScalar:
      return "scalar";
    case kSSE4:
      return "SSE4";
    case kAVX2:
      return "AVX2";
    case kAVX3:
      return "AVX3";
    default:
      return "?";
  }
}

std::vector<std::string> targets() {
  std::vector<std::string> names;
  const int64_t cpu = hwy::SupportedTargets();
  for (const Target& t : compiled())
    if (cpu & t.bit) names.push_back(nameOf(t.marcher));
  return names;
}

int marcherOf(const std::string& name) {
  const std::vector<std::string> have = targets();
  if (name.empty()) return have.empty() ? kScalar : marcherOf(have.front());
  if (name == "scalar") return kScalar;
  for (const std::string& t : have)
    if (t == name)
      for (int m = kSSE4; m < kMarchers; ++m)
        if (name == nameOf(m)) return m;
  std::string known = "scalar";
  for (const std::string& t : have) known += ", " + t;
  throw std::invalid_argument("marcher '" + name + "' is not available on this CPU (available: " + known + ")");
}

bool fits(size_t storedBricks) { return double(storedBricks) * kPaddedVoxels < double(1u << 31); }

bool countable(const VolumeInfo& info, float worldStep) {
  const Bounds3f w = info.worldBounds();
  const Vec3f e = w.hi - w.lo;
  const double diagonal = std::sqrt(double(e.x) * e.x + double(e.y) * e.y + double(e.z) * e.z);
  return worldStep > 0 && diagonal / worldStep < double(1 << 30);
}

}  // namespace farm::simd
