// The estimated error of one strip set of a sample set (a ring at a time
// step: its views' opacity maps, before JPEG), as the manifest carries it:
// "accuracy" of a ring's files entry (docs/accuracy.md, "Every output says its
// error"). The worst of the strip's views; written by jobs with the estimate.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace farm {

struct StripAccuracy {
  double psnr = std::nan("");      // dB against the converged render of the same views
  double p999 = 0;                 // levels
  std::optional<float> target;     // the job's target-psnr
  float step = 0, finestStep = 0;  // finestStep > 0: some views went down to it
  std::string classification = "point";
  float termination = 1;  // 1: off
  int views = 0;
};

nlohmann::ordered_json accuracyJson(const StripAccuracy& a);
// Throws std::invalid_argument saying what is wrong.
StripAccuracy parseStripAccuracy(const nlohmann::ordered_json& j);

}  // namespace farm
