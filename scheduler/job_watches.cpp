#include "scheduler/job_watches.h"

#include <spdlog/spdlog.h>

namespace scheduler {

namespace {

constexpr double kWatchKeepAlive = 2;  // a watcher hears at least this often
constexpr double kWatchMinGap = 0.2;   // and at most this often

}  // namespace

void JobWatches::add(const std::string& routing, const WatchStart& watch, double now) {
  watches_[{routing, watch.requestId}] = {watch.job, now, false, watch.preview, watch.previewSent};
}

void JobWatches::sendDue(const std::set<int64_t>& changed, const std::set<int64_t>& ended, double now,
                         ClientService& service, const Send& send) {
  for (auto it = watches_.begin(); it != watches_.end();) {
    Watch& w = it->second;
    w.due = w.due || changed.count(w.job) > 0;
    if ((w.due && now - w.lastSent >= kWatchMinGap) || now - w.lastSent >= kWatchKeepAlive || ended.count(w.job)) {
      bool final = false, delivered = true;
      try {
        delivered = send(it->first.first, service.progressEvent(w.job, it->first.second, now, final, w.preview ? &w.previewSent : nullptr));
      } catch (const std::exception& e) {
        spdlog::error("watch of job {}: {}", w.job, e.what());
      }
      w.lastSent = now;
      w.due = false;
      if (final || !delivered) {
        it = watches_.erase(it);
        continue;
      }
    }
    ++it;
  }
}

}  // namespace scheduler
