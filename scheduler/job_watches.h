// The clients watching jobs: each watch hears its job's progress when the
// job changes (at most every kWatchMinGap seconds) and at least every
// kWatchKeepAlive seconds, until the job ends or the client is gone. A job's
// end is heard at once (a tiny job's watcher waits for nothing).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>

#include "scheduler/client_service.h"

namespace scheduler {

class JobWatches {
 public:
  // Sends a body to a client's routing id; false when the client is gone.
  using Send = std::function<bool(const std::string& routing, const std::string& body)>;

  void add(const std::string& routing, const WatchStart& watch, double now);
  // Marks the watches of `changed` jobs due, sends what is due (the watches
  // of `ended` jobs at once), drops the watches of jobs that ended and of
  // clients that are gone.
  void sendDue(const std::set<int64_t>& changed, const std::set<int64_t>& ended, double now, ClientService& service,
               const Send& send);

 private:
  struct Watch {
    int64_t job = 0;
    double lastSent = 0;
    bool due = false;
    bool preview = false;      // the watcher wants live previews
    uint64_t previewSent = 0;  // the preview_seq it has
  };
  std::map<std::pair<std::string, uint64_t>, Watch> watches_;  // (client routing id, request id)
};

}  // namespace scheduler
