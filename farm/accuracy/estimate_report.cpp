#include "farm/accuracy/estimate_report.h"

#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

namespace farm {

namespace {

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string stepsList(const std::vector<float>& steps) {
  std::string s;
  for (float h : steps) s += (s.empty() ? "" : " ") + stepText(h);
  return s;
}

}  // namespace

std::string estimateText(const AccuracyTable& t, double jobSeconds) {
  std::ostringstream o;
  o << "accuracy estimate: " << t.pilotViews << " pilot view" << (t.pilotViews == 1 ? "" : "s") << " at "
    << t.pilotWidth << "x" << t.pilotHeight << ", steps " << stepsList(t.pilotSteps) << ", " << t.pilotRenders
    << " renders in " << fmt("%.2f", t.pilotSeconds) << " s";
  if (jobSeconds > 0)
    o << " (" << fmt("%.1f", 100.0 * t.pilotSeconds / jobSeconds) << " % of the job's estimated render time)";
  o << "\nerror: PSNR of the 8-bit output against the converged render (step 1/16, preintegrated, no early "
       "termination); p99.9: the 99.9th percentile of a pixel's largest channel error, in levels\n";
  for (const std::string& n : t.notes) o << "  " << n << "\n";
  o << "  data bound: point step <= " << fmt("%.3g", t.bound.pointStep())
    << ", preintegrated <= " << fmt("%.3g", t.bound.preintegratedStep()) << " (transfer function width "
    << fmt("%.3g", t.bound.transferWidth) << ", largest gradient " << fmt("%.3g", t.bound.gradient) << " per voxel)\n";
  if (t.target) {
    o << "  target " << fmt("%g", *t.target) << " dB: ";
    if (const CandidateEstimate* c = t.choice())
      o << "chosen " << settingText(c->setting) << " (estimated " << psnrText(c->psnr) << " dB)\n";
    else if (t.best >= 0)
      o << "not reachable; the best estimated is " << psnrText(t.rows[size_t(t.best)].psnr) << " dB ("
        << settingText(t.rows[size_t(t.best)].setting) << ")\n";
    else
      o << "not reachable\n";
  }
  o << "\n  classification  step   termination  est psnr dB  p99.9  samples/output  job render s\n";
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const CandidateEstimate& r = t.rows[i];
    char line[200];
    std::snprintf(line, sizeof line, "%s %-14s  %-5s  %-11s  %11s  %5.0f  %14.3g  %12.3g  %s%s\n",
                  int(i) == t.chosen ? ">" : " ", classificationText(r.setting.classification).c_str(),
                  stepText(r.setting.step).c_str(), terminationText(r.setting.termination).c_str(),
                  psnrText(r.psnr).c_str(), r.p999, r.samplesPerOutput, r.seconds, r.pareto ? "*" : "",
                  r.trusted ? "" : "?");
    o << line;
  }
  o << "\n  > the target's choice   * Pareto front (no other setting both faster and more accurate)\n"
       "  ? below the pilot's steps where they do not resolve the data: not chosen\n";
  return o.str();
}

std::string estimateJson(const AccuracyTable& t, double jobSeconds) {
  nlohmann::json j;
  j["format"] = "volfarm-estimate";
  j["version"] = 1;
  j["error"] = "PSNR of the 8-bit output against the converged render (step 1/16, preintegrated, no early termination)";
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j["target"] = t.target ? nlohmann::json(*t.target) : nlohmann::json(nullptr);
  j["pilot"] = {{"views", t.pilotViews},
                {"width", t.pilotWidth},
                {"height", t.pilotHeight},
                {"steps", t.pilotSteps},
                {"renders", t.pilotRenders},
                {"seconds", t.pilotSeconds},
                {"share_of_job", jobSeconds > 0 ? num(t.pilotSeconds / jobSeconds) : nlohmann::json(nullptr)}};
  for (int k = 0; k < 2; ++k)
    j["order"][k ? "preintegrated" : "point"] = {
        {"measured", num(t.order[k].measured)}, {"used", t.order[k].used}, {"fell_back", t.order[k].fellBack}};
  j["bound"] = {{"point_step", t.bound.pointStep()},
                {"preintegrated_step", t.bound.preintegratedStep()},
                {"transfer_width", num(t.bound.transferWidth)},
                {"gradient", t.bound.gradient}};
  j["termination_ratio"] = t.terminationRatio;
  j["notes"] = t.notes;
  nlohmann::json rows = nlohmann::json::array();
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const CandidateEstimate& r = t.rows[i];
    rows.push_back(
        {{"classification", classificationText(r.setting.classification)},
         {"step", r.setting.step},
         {"termination", r.setting.termination < 1 ? nlohmann::json(r.setting.termination) : nlohmann::json("off")},
         {"psnr", num(r.psnr)},
         {"p999", r.p999},
         {"samples_per_output", r.samplesPerOutput},
         {"seconds", r.seconds},
         {"pareto", r.pareto},
         {"trusted", r.trusted},
         {"chosen", int(i) == t.chosen}});
  }
  j["rows"] = rows;
  if (const CandidateEstimate* c = t.choice())
    j["choice"] = {
        {"classification", classificationText(c->setting.classification)},
        {"step", c->setting.step},
        {"termination", c->setting.termination < 1 ? nlohmann::json(c->setting.termination) : nlohmann::json("off")},
        {"psnr", num(c->psnr)}};
  else
    j["choice"] = nullptr;
  j["best_psnr"] = t.best >= 0 ? num(t.rows[size_t(t.best)].psnr) : nlohmann::json(nullptr);
  return j.dump(2) + "\n";
}

}  // namespace farm
