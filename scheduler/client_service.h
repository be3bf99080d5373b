// The scheduler's answers to clients: one request in (bytes from the client
// socket, with the client's name from its CURVE key), replies out. No sockets
// here, so the fuzz target drives exactly this. Every malformed, oversized or
// refused request gets an Error reply and changes nothing.
//
// Who may do what: every client sees every job (list with all_clients,
// status, watch: the farm is shared, the owner is shown); only a job's owner
// fetches or cancels it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "proto/volfarm.pb.h"
#include "scheduler/dispatcher.h"
#include "scheduler/job_store.h"
#include "scheduler/server_config.h"

namespace scheduler {

struct WatchStart {
  int64_t job = 0;
  uint64_t requestId = 0;
  bool preview = false;  // the watcher wants live previews
  uint64_t previewSent = 0;  // the preview_seq it has
};

struct ClientReplies {
  std::vector<std::string> replies;  // encoded ServerReply messages, in order
  std::optional<WatchStart> watch;   // the requester now watches this job
};

class ClientService {
 public:
  ClientService(const ServerConfig& config, JobStore& store, Dispatcher& dispatcher);

  ClientReplies handle(const std::string& owner, const void* data, size_t size, double now);
  // The current ProgressEvent of a watched job; `final` when it has ended
  // (or is gone). With `previewSent` (a watch that wants previews), the job's
  // latest preview when it is newer than *previewSent, which then says it.
  std::string progressEvent(int64_t job, uint64_t requestId, double now, bool& final, uint64_t* previewSent = nullptr);

 private:
  volfarm::wire::ServerReply reply(uint64_t requestId) const;
  std::string error(uint64_t requestId, volfarm::wire::Error::Code code, const std::string& message) const;
  std::optional<int64_t> jobId(const std::string& text) const;
  volfarm::wire::JobStatus status(const JobRow& job, bool withTasks, double now);
  std::string submit(const std::string& owner, uint64_t id, const volfarm::wire::SubmitRequest& r, double now);
  std::string fetch(const std::string& owner, uint64_t id, const volfarm::wire::FetchRequest& r);

  const ServerConfig& config_;
  JobStore& store_;
  Dispatcher& dispatcher_;
};

}  // namespace scheduler
