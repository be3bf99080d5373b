// What an output says of its error: the statistics line every output reports,
// and the figures the manifest, the video's metadata and the scheduler carry.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include "farm/accuracy/quality_setting.h"

namespace farm {

// What an output (a frame, a view, a chunk, a job) says of its error.
struct OutputAccuracy {
  double psnr = std::nan("");  // estimated against the converged render; NaN: not estimated
  double p999 = 0;             // levels
  std::optional<float> target;
  QualitySetting setting;  // what it was rendered with (the coarsest of its frames)
  float finestStep = 0;    // 0: every frame at setting.step; else frames went down to this step
  int outputs = 0;         // frames or views it covers
  bool estimated() const { return !std::isnan(psnr); }
  // The worst of two (an output made of both).
  void merge(const OutputAccuracy& o);
};

// "estimated psnr 46.2 dB (target 45; step 0.71, classification point, termination 0.998)";
// "target none" without a target; a step range "0.5-0.71" when frames went finer.
std::string accuracyLine(const OutputAccuracy& a);
// The same figures as "key=value; ..." pairs for metadata:
// "psnr=46.2;target=45;step=0.71;classification=point;termination=0.998;p999=2;outputs=25".
std::string accuracyTag(const OutputAccuracy& a);
// Reads accuracyTag's text (nullopt when it is not one).
std::optional<OutputAccuracy> parseAccuracyTag(const std::string& text);

}  // namespace farm
