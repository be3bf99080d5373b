// farm-scheduler's message handling on arbitrary input: the client service
// (decode, version and size checks, submit with the server's own parse and
// data-root confinement, status, list, watch, fetch, cancel) and the worker
// side (decode, task and token checks), over one queue kept across inputs so
// that later requests find the jobs earlier ones made. Every input must get
// an answer that is a well-formed reply; nothing may crash, hang or leak.
//
// The first byte picks how the rest is used:
//   0  the bytes as a client request          2  the bytes as a worker message
//   1  a client request built from the bytes  3  a worker message built from the bytes
// (built: FuzzedDataProvider fills a well-formed message, so the fuzzer
// reaches the handlers behind the decoding).
#include <fuzzer/FuzzedDataProvider.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "proto/wire.h"
#include "scheduler/client_service.h"
#include "scheduler/dispatcher.h"
#include "scheduler/job_store.h"
#include "scheduler/local_launcher.h"

namespace pb = volfarm::wire;
namespace fs = std::filesystem;

namespace {

struct Scheduler {
  scheduler::ServerConfig config;
  std::unique_ptr<scheduler::JobStore> store;
  scheduler::LocalLauncher launcher;
  std::unique_ptr<scheduler::Dispatcher> dispatcher;
  std::unique_ptr<scheduler::ClientService> service;
  int submits = 0;

  Scheduler() {
    const fs::path base = fs::temp_directory_path() / ("volfarm-fuzz-scheduler-" + std::to_string(::getpid()));
    fs::create_directories(base / "data" / "scans");
    fs::create_directories(base / "out");
    std::ofstream(base / "data" / "scans" / "a.vdb") << "x";
    config.dataRoot = (base / "data").string();
    config.outputRoot = (base / "out").string();
    config.maxMessageBytes = 1 << 16;
    config.maxFrames = 2000;
    config.maxViews = 20000;
    config.maxQueuedPerClient = 1 << 30;
    reset();
  }
  // A fresh queue now and then keeps memory flat over a long run.
  void reset() {
    service.reset();
    dispatcher.reset();
    store = std::make_unique<scheduler::JobStore>(":memory:");
    dispatcher = std::make_unique<scheduler::Dispatcher>(config, *store, launcher, launcher);
    service = std::make_unique<scheduler::ClientService>(config, *store, *dispatcher);
    submits = 0;
  }
};

Scheduler& theScheduler() {
  static Scheduler s;
  return s;
}

void expectReply(const std::string& bytes) {
  pb::ServerReply r;
  if (!r.ParseFromString(bytes) || r.protocol_version() != wire::kProtocolVersion) std::abort();
}

pb::ClientRequest buildClientRequest(FuzzedDataProvider& in) {
  pb::ClientRequest r;
  r.set_protocol_version(in.ConsumeBool() ? wire::kProtocolVersion : in.ConsumeIntegral<uint32_t>());
  r.set_request_id(in.ConsumeIntegral<uint64_t>());
  const std::string job = std::to_string(in.ConsumeIntegralInRange<int>(0, 20));
  switch (in.ConsumeIntegralInRange<int>(0, 6)) {
    case 0: {
      pb::SubmitRequest& s = *r.mutable_submit();
      s.set_client_request_id(in.ConsumeRandomLengthString(16));
      s.set_file_name(in.ConsumeRandomLengthString(32));
      s.set_priority(in.ConsumeIntegral<int32_t>());
      s.set_chunk_frames(in.ConsumeIntegralInRange<int32_t>(-2, 50));
      s.set_ranks_per_task(in.ConsumeIntegralInRange<int32_t>(-2, 8));
      s.set_job_xml(in.ConsumeRemainingBytesAsString());
      break;
    }
    case 1: r.mutable_status()->set_job_id(in.ConsumeBool() ? job : in.ConsumeRandomLengthString(24)); break;
    case 2: r.mutable_list()->set_all_clients(in.ConsumeBool()); break;
    case 3: r.mutable_watch()->set_job_id(job); break;
    case 4: {
      pb::FetchRequest& f = *r.mutable_fetch();
      f.set_job_id(job);
      f.set_list(in.ConsumeBool());
      f.set_path(in.ConsumeRandomLengthString(32));
      f.set_offset(in.ConsumeIntegral<int64_t>());
      f.set_max_bytes(in.ConsumeIntegral<int32_t>());
      break;
    }
    case 5: r.mutable_cancel()->set_job_id(job); break;
    default: break;  // no body
  }
  return r;
}

pb::WorkerMessage buildWorkerMessage(FuzzedDataProvider& in) {
  pb::WorkerMessage m;
  m.set_protocol_version(in.ConsumeBool() ? wire::kProtocolVersion : in.ConsumeIntegral<uint32_t>());
  m.set_task_id(std::to_string(in.ConsumeIntegralInRange<int>(0, 20)) + "/" +
                std::to_string(in.ConsumeIntegralInRange<int>(0, 5)));
  m.set_attempt(in.ConsumeIntegralInRange<int>(0, 3));
  m.set_token(in.ConsumeRandomLengthString(40));
  m.set_seq(in.ConsumeIntegral<uint64_t>());
  switch (in.ConsumeIntegralInRange<int>(0, 5)) {
    case 0: m.mutable_hello()->set_pid(in.ConsumeIntegral<int32_t>()); break;
    case 1: m.mutable_heartbeat(); break;
    case 2: {
      pb::TaskProgress& p = *m.mutable_progress();
      p.set_done(in.ConsumeIntegral<int32_t>());
      p.set_total(in.ConsumeIntegral<int32_t>());
      p.set_eta_seconds(in.ConsumeFloatingPoint<double>());
      break;
    }
    case 3: m.mutable_result()->set_output(in.ConsumeRandomLengthString(64)); break;
    case 4: m.mutable_failure()->set_message(in.ConsumeRemainingBytesAsString()); break;
    default: break;
  }
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  Scheduler& s = theScheduler();
  if (++s.submits > 2000) s.reset();
  const double now = 1e9 + s.submits;
  FuzzedDataProvider in(data + 1, size - 1);
  const std::string owner = (data[0] & 4) ? "alice" : "bob";
  switch (data[0] & 3) {
    case 0: {
      for (const std::string& r : s.service->handle(owner, data + 1, size - 1, now).replies) expectReply(r);
      break;
    }
    case 1: {
      const std::string bytes = wire::encode(buildClientRequest(in));
      const scheduler::ClientReplies out = s.service->handle(owner, bytes.data(), bytes.size(), now);
      if (out.replies.empty()) std::abort();  // every request is answered
      for (const std::string& r : out.replies) expectReply(r);
      if (out.watch) {
        bool final = false;
        expectReply(s.service->progressEvent(out.watch->job, out.watch->requestId, now, final));
      }
      break;
    }
    case 2: {
      pb::SchedulerMessage a;
      if (!a.ParseFromString(s.dispatcher->handleWorker(data + 1, size - 1, now))) std::abort();
      break;
    }
    default: {
      const std::string bytes = wire::encode(buildWorkerMessage(in));
      pb::SchedulerMessage a;
      if (!a.ParseFromString(s.dispatcher->handleWorker(bytes.data(), bytes.size(), now))) std::abort();
      // Nothing was launched: no worker may be taken for a running task.
      if (!a.has_stop() && !a.has_error()) std::abort();
      break;
    }
  }
  return 0;
}
