// farm-client view: serves the explorer page (client/explorer/) and one
// sample set on 127.0.0.1, and carries the page's submit, watch and fetch to
// the scheduler over farm-client's own ZeroMQ connection (docs/explorer.md,
// "The server"). Only files under the page's folder and the set's folder are
// served (cpp-httplib's mount points refuse "..", and every path is checked
// to stay inside its folder after symlinks are resolved).
#pragma once

#include <string>

#include "client/client_config.h"

namespace client {

struct ViewOptions {
  std::string target;    // a sample set's folder, or a job id to fetch first
  std::string pageDir;   // the explorer's static files
  std::string fetchTo;   // where a job id's set goes (default: ./JOB_ID-samples)
  int port = 0;          // 0: one the system picks
  bool open = true;      // start the desktop's browser
  double stopAfter = 0;  // seconds; 0: until SIGINT or SIGTERM
};

// Runs until stopped; the exit code (commands.h).
int viewSampleSet(const ClientConfig& config, const ViewOptions& options);

}  // namespace client
