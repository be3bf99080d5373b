#include "farm/animation/time_sample.h"

#include <algorithm>
#include <cmath>

namespace farm {

TimeSample sampleTime(float time, int timesteps, bool blend) {
  const int last = std::max(1, timesteps) - 1;
  if (!std::isfinite(time)) time = 0;
  const float t = std::clamp(time, 0.0f, float(last));
  if (!blend) {
    const int nearest = std::clamp(int(std::floor(t + 0.5f)), 0, last);
    return {nearest, nearest, 0.0f};
  }
  const int lower = std::min(int(std::floor(t)), last);
  const float weight = t - float(lower);
  if (lower == last || weight <= 0) return {lower, lower, 0.0f};
  return {lower, lower + 1, weight};
}

}  // namespace farm
