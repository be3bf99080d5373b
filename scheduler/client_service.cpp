#include "scheduler/client_service.h"

#include "scheduler/task_accuracy.h"

#include <fstream>

#include "proto/wire.h"
#include "scheduler/job_intake.h"
#include "scheduler/job_status.h"

namespace scheduler {

namespace pb = volfarm::wire;
namespace fs = std::filesystem;

ClientService::ClientService(const ServerConfig& config, JobStore& store, Dispatcher& dispatcher)
    : config_(config), store_(store), dispatcher_(dispatcher) {}

pb::ServerReply ClientService::reply(uint64_t requestId) const {
  pb::ServerReply r;
  r.set_protocol_version(wire::kProtocolVersion);
  r.set_request_id(requestId);
  return r;
}

std::string ClientService::error(uint64_t requestId, pb::Error::Code code, const std::string& message) const {
  pb::ServerReply r = reply(requestId);
  r.mutable_error()->set_code(code);
  r.mutable_error()->set_message(message);
  return wire::encode(r);
}

std::optional<int64_t> ClientService::jobId(const std::string& text) const {
  if (text.empty() || text.size() > 18 || text.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  return std::stoll(text);
}

pb::JobStatus ClientService::status(const JobRow& job, bool withTasks, double now) {
  return describeJob(job, store_.tasks(job.id), withTasks, [this](const TaskRow& t) { return dispatcher_.liveDone(t); },
                     now, TaskAccuracy(store_.database()).ofJob(job.id), [this](const TaskRow& t) { return dispatcher_.liveNodes(t); });
}

ClientReplies ClientService::handle(const std::string& owner, const void* data, size_t size, double now) {
  ClientReplies out;
  pb::ClientRequest request;
  if (const auto refusal = wire::decode(data, size, size_t(config_.maxMessageBytes), request)) {
    out.replies.push_back(error(request.request_id(), refusal->code, refusal->message));
    return out;
  }
  const uint64_t id = request.request_id();
  try {
    auto findJob = [&](const std::string& text) -> std::optional<JobRow> {
      const std::optional<int64_t> n = jobId(text);
      return n ? store_.job(*n) : std::nullopt;
    };
    auto notFound = [&](const std::string& text) {
      return error(id, pb::Error::NOT_FOUND, "no job '" + text + "' on this server");
    };
    switch (request.body_case()) {
      case pb::ClientRequest::kSubmit: out.replies.push_back(submit(owner, id, request.submit(), now)); break;
      case pb::ClientRequest::kStatus: {
        const std::optional<JobRow> job = findJob(request.status().job_id());
        if (!job) {
          out.replies.push_back(notFound(request.status().job_id()));
          break;
        }
        pb::ServerReply r = reply(id);
        *r.mutable_status() = status(*job, true, now);
        out.replies.push_back(wire::encode(r));
        break;
      }
      case pb::ClientRequest::kList: {
        pb::ServerReply r = reply(id);
        for (const JobRow& job : store_.jobs(request.list().all_clients() ? "" : owner, 200))
          *r.mutable_list()->add_jobs() = status(job, false, now);
        out.replies.push_back(wire::encode(r));
        break;
      }
      case pb::ClientRequest::kWatch: {
        const std::optional<JobRow> job = findJob(request.watch().job_id());
        if (!job) {
          out.replies.push_back(notFound(request.watch().job_id()));
          break;
        }
        bool final = false;
        out.replies.push_back(progressEvent(job->id, id, now, final));
        if (!final) out.watch = WatchStart{job->id, id};
        break;
      }
      case pb::ClientRequest::kFetch: out.replies.push_back(fetch(owner, id, request.fetch())); break;
      case pb::ClientRequest::kCancel: {
        const std::optional<JobRow> job = findJob(request.cancel().job_id());
        if (!job) {
          out.replies.push_back(notFound(request.cancel().job_id()));
          break;
        }
        if (job->owner != owner) {
          out.replies.push_back(error(id, pb::Error::NOT_FOUND, "job " + request.cancel().job_id() + " is " +
                                                                    job->owner + "'s: only its owner may cancel it"));
          break;
        }
        if (!dispatcher_.cancelJob(job->id, now)) {
          out.replies.push_back(error(id, pb::Error::NOT_READY, "job " + request.cancel().job_id() + " has already " +
                                                                    (job->state == State::Done ? "finished" : toString(job->state))));
          break;
        }
        pb::ServerReply r = reply(id);
        *r.mutable_cancelled()->mutable_job() = status(*store_.job(job->id), false, now);
        out.replies.push_back(wire::encode(r));
        break;
      }
      default: out.replies.push_back(error(id, pb::Error::BAD_MESSAGE, "a request without a body (submit, status, ...)"));
    }
  } catch (const IntakeError& e) {
    out.replies.push_back(error(id, e.code(), e.what()));
  } catch (const std::exception& e) {
    out.replies.push_back(error(id, pb::Error::INTERNAL, std::string("the scheduler failed on this request: ") + e.what()));
  }
  return out;
}

std::string ClientService::submit(const std::string& owner, uint64_t id, const pb::SubmitRequest& r, double now) {
  // A retried submit: the job it made, not a second one.
  if (const std::optional<int64_t> earlier = store_.jobOfRequest(owner, r.client_request_id())) {
    pb::ServerReply rep = reply(id);
    rep.mutable_submitted()->set_job_id(std::to_string(*earlier));
    rep.mutable_submitted()->set_duplicate(true);
    rep.mutable_submitted()->set_tasks(int(store_.tasks(*earlier).size()));
    return wire::encode(rep);
  }
  const Intake in = acceptJob(r, config_, store_.activeJobsOf(owner));
  NewJob job;
  job.owner = owner;
  job.requestId = r.client_request_id();
  job.name = in.spec.name;
  job.kind = in.plan.kind;
  job.fileName = r.file_name();
  job.xml = r.job_xml();
  job.unit = in.plan.unit;
  job.result = in.plan.result;
  job.priority = r.priority();
  job.total = in.plan.total;
  job.tasks = in.plan.tasks;
  const Submitted s = store_.submit(job, now);
  pb::ServerReply rep = reply(id);
  rep.mutable_submitted()->set_job_id(std::to_string(s.job));
  rep.mutable_submitted()->set_duplicate(s.duplicate);
  rep.mutable_submitted()->set_tasks(int(in.plan.tasks.size()));
  return wire::encode(rep);
}

std::string ClientService::fetch(const std::string& owner, uint64_t id, const pb::FetchRequest& r) {
  const std::optional<int64_t> n = jobId(r.job_id());
  const std::optional<JobRow> job = n ? store_.job(*n) : std::nullopt;
  if (!job) return error(id, pb::Error::NOT_FOUND, "no job '" + r.job_id() + "' on this server");
  if (job->owner != owner)
    return error(id, pb::Error::NOT_FOUND, "job " + r.job_id() + " is " + job->owner + "'s: only its owner may fetch it");
  if (job->state != State::Done)
    return error(id, pb::Error::NOT_READY, "job " + r.job_id() + " is " + toString(job->state) + ", not done: nothing to fetch");
  const std::vector<JobStore::ResultFile> files = store_.resultFiles(job->id);
  const fs::path result = fs::path(dispatcher_.jobFolder(job->id)) / job->result;
  pb::ServerReply rep = reply(id);
  if (r.list()) {
    pb::ResultListing& l = *rep.mutable_fetch()->mutable_listing();
    l.set_name(job->result);
    l.set_folder(!(files.size() == 1 && files.front().path.empty()));
    for (const JobStore::ResultFile& f : files) {
      pb::ResultFile& rf = *l.add_files();
      rf.set_path(f.path);
      rf.set_size(f.size);
      rf.set_sha256(f.sha256);
    }
    return wire::encode(rep);
  }
  // Only a listed path is ever opened: no traversal through `path`.
  const JobStore::ResultFile* file = nullptr;
  for (const JobStore::ResultFile& f : files)
    if (f.path == r.path()) file = &f;
  if (!file) return error(id, pb::Error::NOT_FOUND, "job " + r.job_id() + " has no result file '" + r.path() + "'");
  if (r.offset() < 0 || r.offset() > file->size)
    return error(id, pb::Error::BAD_MESSAGE, "offset " + std::to_string(r.offset()) + " is outside '" + r.path() +
                                                 "' (" + std::to_string(file->size) + " bytes)");
  const int64_t want = r.max_bytes() > 0 ? std::min<int64_t>(r.max_bytes(), config_.fetchChunkBytes) : config_.fetchChunkBytes;
  const int64_t count = std::min(want, file->size - r.offset());
  std::string bytes(size_t(count), '\0');
  std::ifstream in(file->path.empty() ? result : result / file->path, std::ios::binary);
  in.seekg(r.offset());
  if (!in.read(bytes.data(), count)) return error(id, pb::Error::INTERNAL, "cannot read the result file '" + r.path() + "'");
  pb::FileChunk& c = *rep.mutable_fetch()->mutable_chunk();
  c.set_path(file->path);
  c.set_offset(r.offset());
  c.set_data(std::move(bytes));
  c.set_size(file->size);
  c.set_sha256(file->sha256);
  return wire::encode(rep);
}

std::string ClientService::progressEvent(int64_t job, uint64_t requestId, double now, bool& final) {
  const std::optional<JobRow> row = store_.job(job);
  pb::ServerReply r = reply(requestId);
  pb::ProgressEvent& e = *r.mutable_progress();
  if (!row) {
    final = true;
    e.set_final(true);
    return wire::encode(r);
  }
  *e.mutable_job() = status(*row, false, now);
  final = isFinal(row->state);
  e.set_final(final);
  return wire::encode(r);
}

}  // namespace scheduler
