#include "farm/accuracy/output_accuracy.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>

#include "farm/accuracy/image_error.h"

namespace farm {

namespace {

// "%g": a target, a percentile.
std::string shortNumber(double v) {
  char b[32];
  return std::string(b, size_t(std::snprintf(b, sizeof b, "%g", v)));
}

// "0.71", or "0.5-0.71" when frames went down to a finer step.
std::string stepRangeText(const OutputAccuracy& a) {
  const std::string step = stepText(a.setting.step);
  if (a.finestStep > 0 && a.finestStep < a.setting.step) return stepText(a.finestStep) + "-" + step;
  return step;
}

}  // namespace

void OutputAccuracy::merge(const OutputAccuracy& o) {
  if (!o.estimated() && o.outputs == 0) return;
  if (outputs == 0) {
    *this = o;
    return;
  }
  if (o.estimated() && (!estimated() || o.psnr < psnr)) psnr = o.psnr;
  p999 = std::max(p999, o.p999);
  const float fine =
      std::min(finestStep > 0 ? finestStep : setting.step, o.finestStep > 0 ? o.finestStep : o.setting.step);
  if (o.setting.step > setting.step) setting = o.setting;
  finestStep = fine < setting.step ? fine : 0;
  outputs += o.outputs;
}

std::string accuracyLine(const OutputAccuracy& a) {
  const std::string target = a.target ? shortNumber(*a.target) : "none";
  const std::string step = stepRangeText(a);
  const std::string settings = "step " + step + ", classification " + classificationText(a.setting.classification) +
                               ", termination " + terminationText(a.setting.termination);
  if (!a.estimated()) return "estimated psnr not computed (target " + target + "; " + settings + ")";
  return "estimated psnr " + psnrText(a.psnr) + " dB (target " + target + "; " + settings + ")";
}

std::string accuracyTag(const OutputAccuracy& a) {
  const std::string step = stepRangeText(a);
  return "psnr=" + (a.estimated() ? psnrText(a.psnr) : std::string("none")) +
         ";target=" + (a.target ? shortNumber(*a.target) : std::string("none")) + ";step=" + step +
         ";classification=" + classificationText(a.setting.classification) +
         ";termination=" + terminationText(a.setting.termination) + ";p999=" + shortNumber(a.p999) +
         ";outputs=" + std::to_string(a.outputs);
}

std::optional<OutputAccuracy> parseAccuracyTag(const std::string& text) {
  std::map<std::string, std::string> kv;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ';')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) return std::nullopt;
    kv[item.substr(0, eq)] = item.substr(eq + 1);
  }
  for (const char* k : {"psnr", "target", "step", "classification", "termination"})
    if (!kv.count(k)) return std::nullopt;
  try {
    OutputAccuracy a;
    a.psnr = kv["psnr"] == "none" ? std::nan("") : kv["psnr"] == "inf" ? INFINITY : std::stod(kv["psnr"]);
    if (kv["target"] != "none") a.target = std::stof(kv["target"]);
    const std::string& step = kv["step"];
    const size_t dash = step.find('-');
    a.setting.step = std::stof(dash == std::string::npos ? step : step.substr(dash + 1));
    if (dash != std::string::npos) a.finestStep = std::stof(step.substr(0, dash));
    a.setting.classification =
        kv["classification"] == "preintegrated" ? Classification::PreIntegrated : Classification::Point;
    a.setting.termination = kv["termination"] == "off" ? 1.0f : std::stof(kv["termination"]);
    if (kv.count("p999")) a.p999 = std::stod(kv["p999"]);
    if (kv.count("outputs")) a.outputs = std::stoi(kv["outputs"]);
    return a;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace farm
