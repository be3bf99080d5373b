#include "farm/accuracy/accuracy_guard.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace farm {

namespace {
// The next finer step of the ladder below `h` (h itself when none).
float finerStep(float h) {
  float finer = h;
  for (float s : stepLadder())
    if (s < h * 0.999f) finer = s;
  return finer;
}
}  // namespace

std::vector<double> PilotSummary::pack() const {
  std::vector<double> v = {double(setting.classification == Classification::PreIntegrated),
                           double(setting.step),
                           double(setting.termination),
                           order[0],
                           order[1],
                           terminationRatio,
                           double(fellBack[0]),
                           double(fellBack[1]),
                           p999,
                           calibration,
                           double(orderSkipped[0]),
                           double(orderSkipped[1]),
                           double(viewPsnr.size())};
  for (const auto& [view, psnr] : viewPsnr) v.push_back(double(view)), v.push_back(psnr);
  return v;
}

PilotSummary PilotSummary::unpack(const std::vector<double>& v) {
  PilotSummary s;
  s.setting = {v.at(0) != 0 ? Classification::PreIntegrated : Classification::Point, float(v.at(1)), float(v.at(2))};
  s.order[0] = v.at(3);
  s.order[1] = v.at(4);
  s.terminationRatio = v.at(5);
  s.fellBack[0] = v.at(6) != 0;
  s.fellBack[1] = v.at(7) != 0;
  s.p999 = v.at(8);
  s.calibration = v.at(9);
  s.orderSkipped[0] = v.at(10) != 0;
  s.orderSkipped[1] = v.at(11) != 0;
  const size_t n = size_t(v.at(12));
  for (size_t i = 0; i < n; ++i) s.viewPsnr.push_back({int(v.at(13 + 2 * i)), v.at(14 + 2 * i)});
  return s;
}

PilotSummary summaryOf(const AccuracyTable& t, const QualitySetting& setting) {
  PilotSummary s;
  s.setting = setting;
  for (int k = 0; k < 2; ++k) {
    s.order[k] = t.order[k].used;
    s.fellBack[k] = t.order[k].fellBack;
    s.orderSkipped[k] = t.order[k].skipped;
  }
  s.terminationRatio = t.terminationRatio;
  if (const CandidateEstimate* r = t.find(setting)) {
    s.viewPsnr = r->viewPsnr;
    s.p999 = r->p999;
  }
  return s;
}

AccuracyGuard::AccuracyGuard(const QualitySpec& job, const PilotSummary& pilot, int reduction, int minSide)
    : job_(job), pilot_(pilot), setting_(pilot.setting) {
  check_.reduction = reduction;
  check_.minSide = minSide;
  check_.order[0] = pilot.order[0];
  check_.order[1] = pilot.order[1];
  check_.terminationRatio = pilot.terminationRatio;
  total_.target = job.targetPsnr;
  total_.setting = setting_;
  if (std::isfinite(pilot.calibration)) offset_ = pilot.calibration;
}

double calibrateChecks(PilotRenderer& checker, const PilotSummary& pilot, int view, int reduction, int minSide) {
  CheckOptions o;
  o.reduction = reduction;
  o.minSide = minSide;
  o.order[0] = pilot.order[0];
  o.order[1] = pilot.order[1];
  o.terminationRatio = pilot.terminationRatio;
  const FrameCheck c = checkFrame(checker, view, pilot.setting, checker.stepBound(view), o);
  if (!checker.root() || pilot.viewPsnr.empty()) return 0;
  const double psnr = pilot.viewPsnr.front().second;
  return std::isfinite(c.psnr) && std::isfinite(psnr) ? psnr - c.psnr : 0.0;
}

OutputAccuracy AccuracyGuard::check(PilotRenderer& checker, int view) {
  const auto start = std::chrono::steady_clock::now();
  OutputAccuracy out;
  out.target = job_.targetPsnr;
  out.outputs = 1;
  out.setting = setting_;
  // The pilot's first view at its setting: the pilot's estimate, no render
  // needed (the calibration's view, whose check plus the calibration is that
  // estimate; or a still's one output, whose pilot needs no calibration).
  if (!pilot_.viewPsnr.empty() && view == pilot_.viewPsnr.front().first && setting_ == pilot_.setting) {
    out.psnr = pilot_.viewPsnr.front().second;
    out.p999 = pilot_.p999;
  } else {
    for (;;) {
      const FrameCheck c = checkFrame(checker, view, setting_, checker.stepBound(view), check_);
      checkCpu_ += c.cpuSeconds;
      out.psnr = c.psnr + offset_.value_or(0.0);
      out.p999 = c.p999;
      out.setting = setting_;
      const bool misses = job_.targetPsnr && out.psnr < double(*job_.targetPsnr) - 1.0;
      const float finer = finerStep(setting_.step);
      if (!misses || job_.stepGiven || finer >= setting_.step) break;
      setting_.step = finer;  // later outputs keep it
      ++finer_;
    }
  }
  total_.merge(out);
  checkSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

std::pair<int, int> checkedAround(int v, int n, int stride) {
  const int lo = v - v % std::max(1, stride);
  if (lo == v) return {v, v};
  return {lo, lo + stride < n ? lo + stride : 0};
}

OutputAccuracy AccuracyGuard::between(const OutputAccuracy& a, const OutputAccuracy& b) {
  OutputAccuracy out;
  out.target = job_.targetPsnr;
  out.outputs = 1;
  out.setting = setting_;
  out.psnr = std::min(a.psnr, b.psnr);
  out.p999 = std::max(a.p999, b.p999);
  total_.merge(out);
  return out;
}

}  // namespace farm
