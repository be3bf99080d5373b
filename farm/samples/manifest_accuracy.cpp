#include "farm/samples/manifest_accuracy.h"

#include <stdexcept>

namespace farm {

namespace {
double numberAt(const nlohmann::ordered_json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) throw std::invalid_argument(std::string(key) + " must be a number");
  return it->get<double>();
}
}  // namespace

nlohmann::ordered_json accuracyJson(const StripAccuracy& a) {
  nlohmann::ordered_json j;
  j["psnr"] =
      std::isfinite(a.psnr) ? nlohmann::ordered_json(std::round(a.psnr * 10) / 10) : nlohmann::ordered_json(nullptr);
  j["p999"] = a.p999;
  j["target"] = a.target ? nlohmann::ordered_json(*a.target) : nlohmann::ordered_json(nullptr);
  j["step"] = a.step;
  j["finestStep"] = a.finestStep > 0 ? nlohmann::ordered_json(a.finestStep) : nlohmann::ordered_json(nullptr);
  j["classification"] = a.classification;
  j["termination"] = a.termination < 1 ? nlohmann::ordered_json(a.termination) : nlohmann::ordered_json("off");
  j["views"] = a.views;
  return j;
}

StripAccuracy parseStripAccuracy(const nlohmann::ordered_json& j) {
  if (!j.is_object()) throw std::invalid_argument("must be an object");
  StripAccuracy a;
  const auto psnr = j.find("psnr");
  if (psnr == j.end() || !(psnr->is_number() || psnr->is_null()))
    throw std::invalid_argument("psnr must be a number or null");
  a.psnr = psnr->is_null() ? INFINITY : psnr->get<double>();
  a.p999 = numberAt(j, "p999");
  if (j.contains("target") && !j["target"].is_null()) a.target = float(numberAt(j, "target"));
  a.step = float(numberAt(j, "step"));
  if (j.contains("finestStep") && !j["finestStep"].is_null()) a.finestStep = float(numberAt(j, "finestStep"));
  const auto c = j.find("classification");
  if (c == j.end() || !c->is_string() || (*c != "point" && *c != "preintegrated"))
    throw std::invalid_argument("classification must be \"point\" or \"preintegrated\"");
  a.classification = c->get<std::string>();
  const auto t = j.find("termination");
  if (t != j.end() && t->is_string() && *t == "off")
    a.termination = 1;
  else
    a.termination = float(numberAt(j, "termination"));
  a.views = int(numberAt(j, "views"));
  return a;
}

}  // namespace farm
