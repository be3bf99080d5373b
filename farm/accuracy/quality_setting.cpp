#include "farm/accuracy/quality_setting.h"

#include <cstdio>

namespace farm {

QualitySetting convergedSetting() { return {Classification::PreIntegrated, kConvergedStep, 1.0f}; }

QualitySetting settingOf(const QualitySpec& q) { return {q.classification, q.step, q.earlyTermination}; }

QualitySpec withSetting(QualitySpec q, const QualitySetting& s) {
  q.classification = s.classification;
  q.step = s.step;
  q.earlyTermination = s.termination;
  return q;
}

JobSpec withSetting(JobSpec job, const QualitySetting& s) {
  job.quality = withSetting(job.quality, s);
  return job;
}

const std::vector<float>& stepLadder() {
  static const std::vector<float> steps = {0.125f, 0.18f, 0.25f, 0.35f, 0.5f, 0.71f, 1.0f, 1.41f, 2.0f, 2.83f, 4.0f};
  return steps;
}

const std::vector<float>& terminationLadder() {
  static const std::vector<float> t = {0.95f, 0.99f, 0.998f, 1.0f};
  return t;
}

std::vector<QualitySetting> candidateSettings(const QualitySpec& q) {
  std::vector<Classification> classes = {Classification::Point, Classification::PreIntegrated};
  std::vector<float> steps = stepLadder(), terms = terminationLadder();
  if (q.classificationGiven) classes = {q.classification};
  if (q.stepGiven) steps = {q.step};
  if (q.terminationGiven) terms = {q.earlyTermination};
  std::vector<QualitySetting> out;
  for (Classification c : classes)
    for (float h : steps)
      for (float t : terms) out.push_back({c, h, t});
  return out;
}

std::string stepText(float step) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", double(step));
  return b;
}

std::string terminationText(float t) {
  if (t >= 1.0f) return "off";
  char b[32];
  std::snprintf(b, sizeof b, "%g", double(t));
  return b;
}

std::string classificationText(Classification c) { return toString(c); }

std::string settingText(const QualitySetting& s) {
  return "step " + stepText(s.step) + ", classification " + classificationText(s.classification) + ", termination " +
         terminationText(s.termination);
}

}  // namespace farm
