#include "farm/core/progress.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>

namespace farm {

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

ProgressMeter::ProgressMeter(std::string stage, int total, ProgressCallback callback)
    : callback_(std::move(callback)), start_(now()) {
  p_.stage = std::move(stage);
  p_.total = total;
}

void ProgressMeter::advance(int n) {
  p_.done += n;
  p_.elapsedSeconds = now() - start_;
  p_.etaSeconds = p_.done > 0 ? p_.elapsedSeconds / p_.done * (p_.total - p_.done) : -1;
  if (callback_) callback_(p_);
}

ProgressCallback logProgress(double seconds) {
  auto last = std::make_shared<double>(-1e9);
  return [seconds, last](const Progress& p) {
    const double t = now();
    if (p.done < p.total && t - *last < seconds) return;
    *last = t;
    spdlog::info("{}: {}/{} ({:.0f}%), {:.1f} s elapsed, ETA {:.1f} s", p.stage, p.done, p.total,
                 p.total ? 100.0 * p.done / p.total : 100.0, p.elapsedSeconds, p.etaSeconds < 0 ? 0.0 : p.etaSeconds);
  };
}

}  // namespace farm
