// farm-scheduler's event loop: the client socket (ROUTER, CURVE with the ZAP
// handler's allowed keys), the worker socket (ROUTER, CURVE, any key, tokens
// inside), the dispatcher's ticks and the watchers' progress events. One
// thread does it all (plus ZeroMQ's and the ZAP handler's own), so the queue
// needs no locks.
#pragma once

#include <atomic>

#include "scheduler/server_config.h"

namespace scheduler {

// Runs until stopRequested() (SIGTERM, SIGINT) or --stop-after. Running tasks
// are left running: a new farm-scheduler on the same database re-attaches
// them, as after a kill -9. Returns the exit code.
int runScheduler(const ServerConfig& config);

std::atomic<bool>& stopRequested();

}  // namespace scheduler
