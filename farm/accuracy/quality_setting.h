// The three knobs the accuracy estimate chooses (docs/accuracy.md): the step,
// the classification and the early-termination threshold, as one value, and
// the ladders of them the estimate considers.
#pragma once

#include <string>
#include <vector>

#include "farm/job/job_spec.h"

namespace farm {

struct QualitySetting {
  Classification classification = Classification::Point;
  float step = 0.5f;         // voxels
  float termination = 1.0f;  // accumulated opacity that ends a ray; 1: off (never ends early)
  bool operator==(const QualitySetting& o) const {
    return classification == o.classification && step == o.step && termination == o.termination;
  }
};

// The converged render of a job, what every error is measured against: step
// 1/16, pre-integrated, no early termination (the job's interpolation).
QualitySetting convergedSetting();
constexpr float kConvergedStep = 1.0f / 16;

QualitySetting settingOf(const QualitySpec& q);
// q with the setting's three knobs.
QualitySpec withSetting(QualitySpec q, const QualitySetting& s);
JobSpec withSetting(JobSpec job, const QualitySetting& s);

// Steps from 1/8 to 4 voxels in half octaves (0.125, 0.18, 0.25, 0.35, 0.5,
// 0.71, 1, 1.41, 2, 2.83, 4): the estimate's candidates and bench_accuracy's sweep.
const std::vector<float>& stepLadder();
// 0.95, 0.99, 0.998 and 1 (off).
const std::vector<float>& terminationLadder();
// The candidates a job may take: every classification x step x termination,
// restricted to the job's own value of each knob its file sets (QualitySpec's
// *Given flags); a given value off the ladders is a candidate by itself.
std::vector<QualitySetting> candidateSettings(const QualitySpec& job);

std::string stepText(float step);                  // "0.71"
std::string terminationText(float termination);    // "0.998" or "off"
std::string classificationText(Classification c);  // "point" | "preintegrated"
// "step 0.71, classification point, termination 0.998"
std::string settingText(const QualitySetting& s);

}  // namespace farm
