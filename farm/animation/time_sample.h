// A fractional time step becomes the step(s) a frame samples.
#pragma once

namespace farm {

struct TimeSample {
  int step0 = 0, step1 = 0;  // equal unless blending
  float weight = 0;          // of step1: sample = (1 - weight) * s0 + weight * s1
};

// Without blend: the nearest step (round half up), clamped to
// [0, timesteps - 1]. With blend: floor and floor + 1 of the clamped time and
// the fraction between them (weight 0 and step1 == step0 on a whole step).
// timesteps < 1 is treated as 1.
TimeSample sampleTime(float time, int timesteps, bool blend);

}  // namespace farm
