#include "client/commands.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "farm/core/bounded_text.h"
#include "client/preview_file.h"
#include "farm/job/job_parser.h"
#include "proto/file_digest.h"
#include "proto/wire.h"

namespace client {

namespace pb = volfarm::wire;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

int refused(const std::string& message) {  // the server's words too: bounded
  std::fprintf(stderr, "farm-client: error: %s\n", farm::boundedText(message).c_str());
  return kExitRefused;
}

std::string timeText(double unixSeconds) {
  if (unixSeconds <= 0) return "-";
  const std::time_t t = std::time_t(unixSeconds);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
  return buf;
}

int exitCodeOf(pb::State s) {
  switch (s) {
    case pb::DONE: return kExitOk;
    case pb::CANCELLED: return kExitCancelled;
    default: return kExitJobFailed;
  }
}

}  // namespace

std::string clockText(double s) {
  if (s < 0) return "?";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

std::string progressLine(const pb::JobStatus& j, int width) {
  const double f = j.total() > 0 ? double(j.done()) / j.total() : 0;
  const int filled = int(std::floor(f * width));
  std::string bar = "[" + std::string(size_t(filled), '#') + std::string(size_t(width - filled), '-') + "]";
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s %d/%d %s %3.0f%%  ETA %s  %s", bar.c_str(), j.done(), j.total(), j.unit().c_str(),
                100 * f, clockText(j.eta_seconds()).c_str(), j.stage().c_str());
  return buf;
}

SubmitOutcome submitJobXml(Connection& c, const std::string& xml, const std::string& fileName,
                           const std::string& baseDir, const SubmitOptions& o) {
  SubmitOutcome out;
  try {
    // The same parser as the server's: its errors show here, before anything
    // is sent. Datasets live on the server's data root, so only their names
    // are checked (relative, no '..'), not the files.
    farm::ParseOptions local;
    local.checkFiles = false;
    local.dataRoot = ".";
    farm::parseJobString(xml, fileName, baseDir, local);
  } catch (const std::exception& e) {
    out.error = e.what();
    return out;
  }
  pb::ClientRequest r;
  pb::SubmitRequest& s = *r.mutable_submit();
  s.set_client_request_id(wire::randomHex());  // the same on every retry: one job however often it is sent
  s.set_job_xml(xml);
  s.set_file_name(fileName);
  s.set_priority(o.priority);
  s.set_chunk_frames(o.chunk);
  s.set_ranks_per_task(o.ranks);
  s.set_estimate(o.estimate);
  s.set_estimate_json(o.estimateJson);
  const pb::ServerReply reply = c.call(r, 3);
  if (reply.has_error()) out.error = reply.error().message();
  else if (!reply.has_submitted()) out.error = "the server answered the submit with something else";
  else {
    out.jobId = reply.submitted().job_id();
    out.tasks = reply.submitted().tasks();
    out.duplicate = reply.submitted().duplicate();
  }
  return out;
}

int submitJob(Connection& c, const SubmitOptions& o, std::string& jobId) {
  std::ifstream in(o.jobFile, std::ios::binary);
  if (!in) return refused(o.jobFile + ": cannot read the job file");
  std::stringstream text;
  text << in.rdbuf();
  const std::string name = fs::path(o.jobFile).filename().string();
  const SubmitOutcome s = submitJobXml(c, text.str(), o.jobFile, fs::path(o.jobFile).parent_path().string(), o);
  if (!s.error.empty()) return refused(s.error);
  jobId = s.jobId;
  std::printf("submitted %s (%d task%s)%s as job %s\n", name.c_str(), s.tasks, s.tasks == 1 ? "" : "s",
              s.duplicate ? " earlier" : "", jobId.c_str());
  std::fflush(stdout);
  return kExitOk;
}

int listJobs(Connection& c, bool all) {
  pb::ClientRequest r;
  r.mutable_list()->set_all_clients(all);
  const pb::ServerReply reply = c.call(r);
  if (reply.has_error()) return refused(reply.error().message());
  std::printf("%-6s %-10s %-8s %-24s %-10s %12s  %s\n", "ID", "STATE", "KIND", "NAME", "OWNER", "PROGRESS", "SUBMITTED");
  for (const pb::JobStatus& j : reply.list().jobs()) {
    const std::string progress = std::to_string(j.done()) + "/" + std::to_string(j.total());
    std::printf("%-6s %-10s %-8s %-24s %-10s %12s  %s\n", j.job_id().c_str(), wire::stateName(j.state()), j.kind().c_str(),
                j.name().substr(0, 24).c_str(), j.owner().substr(0, 10).c_str(), progress.c_str(),
                timeText(j.submitted_at()).c_str());
  }
  return kExitOk;
}

int showStatus(Connection& c, const std::string& jobId) {
  pb::ClientRequest r;
  r.mutable_status()->set_job_id(jobId);
  const pb::ServerReply reply = c.call(r);
  if (reply.has_error()) return refused(reply.error().message());
  const pb::JobStatus& j = reply.status();
  std::printf("job %s: %s (%s, owner %s, priority %d)\n", j.job_id().c_str(), j.name().c_str(), j.kind().c_str(),
              j.owner().c_str(), j.priority());
  std::printf("state: %s%s%s\n", wire::stateName(j.state()), j.error().empty() ? "" : ": ", j.error().c_str());
  std::printf("progress: %s\n", progressLine(j).c_str());
  std::printf("submitted %s, started %s, finished %s\n", timeText(j.submitted_at()).c_str(),
              timeText(j.started_at()).c_str(), timeText(j.finished_at()).c_str());
  if (!j.volfarm_version().empty()) std::printf("accepted by volfarm %s\n", j.volfarm_version().c_str());
  if (!j.result().empty()) std::printf("result: %s (farm-client fetch %s -o OUT)\n", j.result().c_str(), j.job_id().c_str());
  if (!j.accuracy().empty()) std::printf("accuracy: %s\n", j.accuracy().c_str());
  // NODES: where a running attempt runs, when the scheduler knows (several nodes, Slurm).
  bool nodes = false;
  for (const pb::TaskStatus& t : j.tasks()) nodes = nodes || !t.nodes().empty();
  std::printf("%-5s %-9s %-10s %-10s %8s %9s  %s%s\n", "TASK", "KIND", "RANGE", "STATE", "ATTEMPTS", "DONE",
              nodes ? "NODES            " : "", "LAST ERROR");
  for (const pb::TaskStatus& t : j.tasks()) {
    const std::string done = std::to_string(t.done()) + "/" + std::to_string(t.total());
    std::string where;
    if (nodes) where = t.nodes().empty() ? std::string(17, ' ') : t.nodes() + std::string(t.nodes().size() < 16 ? 16 - t.nodes().size() : 0, ' ') + " ";
    std::printf("%-5d %-9s %-10s %-10s %8d %9s  %s%s\n", t.index(), t.kind().c_str(), t.range().empty() ? "all" : t.range().c_str(),
                wire::stateName(t.state()), t.attempts(), done.c_str(), where.c_str(), t.error().c_str());
  }
  for (const pb::TaskStatus& t : j.tasks())
    if (!t.accuracy().empty()) std::printf("task %d: %s\n", t.index(), t.accuracy().c_str());
  return j.state() == pb::FAILED ? kExitJobFailed : kExitOk;
}

FollowEnd followJob(Connection& c, const std::string& jobId, bool preview,
                    const std::function<bool(const pb::ProgressEvent&)>& onEvent, std::string& error) {
  pb::ClientRequest r;
  r.mutable_watch()->set_job_id(jobId);
  r.mutable_watch()->set_preview(preview);
  const uint64_t id = c.send(r);
  auto lastEvent = Clock::now(), lastAsk = Clock::now();
  for (;;) {
    pb::ServerReply reply;
    if (c.receive(id, reply, 0.5)) {
      lastEvent = Clock::now();
      if (reply.has_error()) {
        error = reply.error().message();
        return FollowEnd::Refused;
      }
      if (!reply.has_progress()) continue;
      if (!reply.progress().has_job()) {
        error = "job " + jobId + " is gone from the server";
        return FollowEnd::Refused;
      }
      if (!onEvent(reply.progress())) return FollowEnd::Stopped;
      if (reply.progress().final()) return FollowEnd::Final;
      continue;
    }
    if (!onEvent(pb::ProgressEvent())) return FollowEnd::Stopped;  // a quiet half second: may the caller stop?
    // Quiet for a while: the server may have restarted; ask again (the same request).
    if (seconds(lastEvent) > 6 && seconds(lastAsk) > 6) {
      c.send(r);
      lastAsk = Clock::now();
    }
    if (seconds(lastEvent) > std::max(10.0, c.config().timeout)) {
      error = "no word from " + c.config().server + " for " + std::to_string(int(seconds(lastEvent))) +
              " s while watching job " + jobId;
      return FollowEnd::Silent;
    }
  }
}

int watchJob(Connection& c, const std::string& jobId, const std::string& previewFile) {
  std::optional<PreviewFile> preview;
  if (!previewFile.empty()) preview.emplace(previewFile);
  const bool tty = ::isatty(2);
  auto lastPrint = Clock::now() - std::chrono::hours(1);
  std::string lastStage;
  pb::State ended = pb::FAILED;
  std::string error;
  const FollowEnd end = followJob(c, jobId, preview.has_value(), [&](const pb::ProgressEvent& e) {
    if (!e.has_job()) return true;  // quiet
    if (preview) {
      preview->offer(e.job());
      if (e.final()) {
        preview->flush();
        if (preview->written() > 0)
          std::fprintf(stderr, "preview %s: %s %d, %dx%d (%d updates)\n", preview->path().c_str(),
                       e.job().unit() == "views" ? "view" : "frame", preview->last().index(), preview->last().width(),
                       preview->last().height(), preview->written());
        else
          std::fprintf(stderr, "preview %s: none came (an image job, or no frame finished)\n", preview->path().c_str());
      }
    }
    const std::string line = progressLine(e.job());
    if (tty) {
      std::fprintf(stderr, "\r%s\033[K", line.c_str());
    } else if (e.final() || e.job().stage() != lastStage || seconds(lastPrint) >= 2) {
      std::fprintf(stderr, "%s\n", line.c_str());
      lastPrint = Clock::now();
    }
    lastStage = e.job().stage();
    if (e.final()) {
      if (tty) std::fprintf(stderr, "\n");
      std::fprintf(stderr, "job %s %s%s%s\n", jobId.c_str(), wire::stateName(e.job().state()),
                   e.job().error().empty() ? "" : ": ", e.job().error().c_str());
      ended = e.job().state();
    }
    return true;
  }, error);
  switch (end) {
    case FollowEnd::Final: return exitCodeOf(ended);
    case FollowEnd::Refused: return refused(error);
    default:
      if (tty) std::fprintf(stderr, "\n");
      std::fprintf(stderr, "farm-client: error: %s\n", error.c_str());
      return kExitNoServer;
  }
}

int fetchResult(Connection& c, const std::string& jobId, const std::string& out, bool quiet) {
  pb::ClientRequest r;
  r.mutable_fetch()->set_job_id(jobId);
  r.mutable_fetch()->set_list(true);
  const pb::ServerReply reply = c.call(r, 3);
  if (reply.has_error()) return refused(reply.error().message());
  const pb::ResultListing& listing = reply.fetch().listing();
  std::error_code ec;
  if (fs::exists(out, ec)) return refused(out + " exists: fetch never overwrites; choose another name");
  const fs::path partial = out + ".partial";
  if (listing.folder()) fs::create_directories(partial);
  int64_t total = 0;
  for (const pb::ResultFile& f : listing.files()) total += f.size();
  const auto start = Clock::now();
  for (const pb::ResultFile& f : listing.files()) {
    const fs::path path = listing.folder() ? partial / f.path() : partial;
    if (listing.folder()) {
      // The server's paths are relative and plain; refuse anything else.
      const fs::path rel(f.path());
      bool plain = !rel.is_absolute() && !f.path().empty();
      for (const fs::path& part : rel) plain = plain && part != ".." && part != ".";
      if (!plain) return refused("the server listed an unsafe path '" + f.path() + "'");
      fs::create_directories(path.parent_path());
    }
    int64_t have = fs::exists(path, ec) ? int64_t(fs::file_size(path)) : 0;
    if (have > f.size()) fs::remove(path), have = 0;
    if (have == f.size() && wire::sha256File(path.string()) == f.sha256()) continue;  // complete from an earlier run
    if (have == f.size()) fs::remove(path), have = 0;
    std::ofstream file(path, std::ios::binary | std::ios::app);
    while (have < f.size()) {
      pb::ClientRequest chunk;
      chunk.mutable_fetch()->set_job_id(jobId);
      chunk.mutable_fetch()->set_path(f.path());
      chunk.mutable_fetch()->set_offset(have);
      const pb::ServerReply part = c.call(chunk, 3);
      if (part.has_error()) return refused(part.error().message());
      const std::string& data = part.fetch().chunk().data();
      if (part.fetch().chunk().offset() != have || data.empty())
        return refused("the server sent a chunk at the wrong place of " + f.path());
      file.write(data.data(), std::streamsize(data.size()));
      if (!file) return refused("cannot write " + path.string());
      have += int64_t(data.size());
    }
    file.close();
    if (wire::sha256File(path.string()) != f.sha256()) {
      fs::remove(path);
      return refused(path.string() + ": SHA-256 differs from the server's; removed it, fetch again");
    }
  }
  fs::rename(partial, out);
  if (!quiet)
    std::printf("fetched %s: %lld bytes in %zu file%s (SHA-256 checked), %.1f s\n", out.c_str(), (long long)total,
              size_t(listing.files_size()), listing.files_size() == 1 ? "" : "s", seconds(start));
  return kExitOk;
}

int estimateJob(Connection& c, const SubmitOptions& o) {
  std::ifstream in(o.jobFile, std::ios::binary);
  if (!in) return refused(o.jobFile + ": cannot read the job file");
  std::stringstream text;
  text << in.rdbuf();
  SubmitOptions e = o;
  e.estimate = true;
  const SubmitOutcome s = submitJobXml(c, text.str(), o.jobFile, fs::path(o.jobFile).parent_path().string(), e);
  if (!s.error.empty()) return refused(s.error);
  std::fprintf(stderr, "estimating %s as job %s\n", fs::path(o.jobFile).filename().c_str(), s.jobId.c_str());
  const int ended = watchJob(c, s.jobId);
  if (ended != kExitOk) return ended;
  const fs::path tmp = fs::temp_directory_path() / ("volfarm-estimate-" + std::to_string(::getpid()) + "-" + s.jobId);
  fs::remove(tmp);
  const int fetched = fetchResult(c, s.jobId, tmp.string(), true);
  if (fetched != kExitOk) return fetched;
  std::ifstream table(tmp, std::ios::binary);
  std::stringstream t;
  t << table.rdbuf();
  fs::remove(tmp);
  std::fputs(t.str().c_str(), stdout);
  std::fflush(stdout);
  return kExitOk;
}

int cancelJob(Connection& c, const std::string& jobId) {
  pb::ClientRequest r;
  r.mutable_cancel()->set_job_id(jobId);
  const pb::ServerReply reply = c.call(r);
  if (reply.has_error()) return refused(reply.error().message());
  std::printf("job %s cancelled\n", jobId.c_str());
  return kExitOk;
}

}  // namespace client
