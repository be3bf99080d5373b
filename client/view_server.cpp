#include "client/view_server.h"

#include <httplib.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "client/commands.h"
#include "client/connection.h"
#include "farm/core/fnv1a.h"
#include "proto/wire.h"

namespace client {

namespace fs = std::filesystem;
namespace pb = volfarm::wire;
using Json = nlohmann::json;

namespace {

std::atomic<bool> stopRequested{false};
// POST /api/render watches its job (the scheduler says its end at once) and
// gives up after kRenderWaitLimit seconds (504).
constexpr double kRenderWaitLimit = 600;
void onSignal(int) { stopRequested = true; }

const char* contentType(const fs::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".json") return "application/json; charset=utf-8";
  if (e == ".jpg" || e == ".jpeg") return "image/jpeg";
  if (e == ".png") return "image/png";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".xml") return "application/xml; charset=utf-8";
  if (e == ".mp4") return "video/mp4";
  if (e == ".mkv") return "video/x-matroska";
  if (e == ".webm") return "video/webm";
  return "application/octet-stream";
}

// `relative` under `root`, or "" when it would leave it ("..", an absolute
// path, a symlink pointing out) or names no regular file.
fs::path confined(const fs::path& root, const std::string& relative) {
  const fs::path rel(relative);
  if (rel.is_absolute()) return {};
  for (const fs::path& part : rel)
    if (part == "..") return {};
  std::error_code ec;
  const fs::path real = fs::canonical(root / rel, ec);
  if (ec || !fs::is_regular_file(real, ec)) return {};
  const std::string r = root.string() + "/";
  if (real.string().compare(0, r.size(), r) != 0) return {};
  return real;
}

void serveFile(const fs::path& root, const std::string& relative, httplib::Response& res) {
  const fs::path file = confined(root, relative);
  if (file.empty()) {
    res.status = 404;
    res.set_content("not found: " + relative + "\n", "text/plain");
    return;
  }
  std::ifstream in(file, std::ios::binary);
  std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    res.status = 500;
    res.set_content("cannot read " + relative + "\n", "text/plain");
    return;
  }
  res.set_header("Cache-Control", "no-cache");
  res.set_content(std::move(body), contentType(file));  // httplib answers Range requests from it (video seeking)
}

void replyJson(httplib::Response& res, const Json& j, int status = 200) {
  res.status = status;
  res.set_content(j.dump(), "application/json; charset=utf-8");
}

Json progressJson(const pb::JobStatus& j) {
  const bool final = j.state() == pb::DONE || j.state() == pb::FAILED || j.state() == pb::CANCELLED;
  return {{"state", wire::stateName(j.state())}, {"done", j.done()}, {"total", j.total()}, {"unit", j.unit()},
          {"eta", j.eta_seconds()}, {"stage", j.stage()}, {"error", j.error()}, {"final", final},
          {"preview", j.preview_seq()}};
}

// The latest live preview of each job the page watches, as the scheduler
// sent it (GET /api/jobs/ID/preview.png serves it).
class PagePreviews {
 public:
  uint64_t seq(const std::string& job) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = kept_.find(job);
    return it == kept_.end() ? 0 : it->second.first;
  }
  void keep(const std::string& job, const pb::JobStatus& j) {
    if (!j.has_preview()) return;
    std::lock_guard<std::mutex> lock(mutex_);
    kept_[job] = {j.preview_seq(), j.preview().png()};
  }
  bool png(const std::string& job, std::string& out) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = kept_.find(job);
    if (it == kept_.end()) return false;
    out = it->second.second;
    return true;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::pair<uint64_t, std::string>> kept_;
};

// The one line to the scheduler, shared by the server's threads.
class Farm {
 public:
  explicit Farm(const ClientConfig& config) : config_(config) {
    try {
      connection_ = std::make_unique<Connection>(config_);
    } catch (const std::exception& e) {
      problem_ = e.what();
    }
  }
  bool configured() const { return connection_ != nullptr; }
  const std::string& problem() const { return problem_; }
  const ClientConfig& config() const { return config_; }

  // Runs f(connection) under the lock; ConnectionError and friends become `error`.
  template <class F>
  bool with(F f, std::string& error) {
    if (!connection_) {
      error = "farm-client has no connection: " + problem_;
      return false;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      f(*connection_);
      return true;
    } catch (const std::exception& e) {
      error = e.what();
      return false;
    }
  }

 private:
  ClientConfig config_;
  std::unique_ptr<Connection> connection_;
  std::string problem_;
  std::mutex mutex_;
};

// With `previews`: also the job's live preview when it is newer than the one kept there.
bool jobStatus(Farm& farm, const std::string& id, pb::JobStatus& out, std::string& error,
               PagePreviews* previews = nullptr) {
  pb::ServerReply reply;
  if (!farm.with([&](Connection& c) {
        pb::ClientRequest r;
        r.mutable_status()->set_job_id(id);
        if (previews) {
          r.mutable_status()->set_preview(true);
          r.mutable_status()->set_preview_after(previews->seq(id));
        }
        reply = c.call(r, 2);
      }, error))
    return false;
  if (reply.has_error()) {
    error = reply.error().message();
    return false;
  }
  out = reply.status();
  if (previews) previews->keep(id, out);
  return true;
}

// The job XML of a POST from the page (X-File-Name names it), parsed and
// submitted; false with the error replied (400 refused, 502 unreachable).
bool submitFromPage(Farm& farm, const httplib::Request& req, httplib::Response& res, const fs::path& setDir, SubmitOutcome& s) {
  std::string name = req.get_header_value("X-File-Name");
  if (name.empty() || name.find('/') != std::string::npos) name = "explorer.xml";
  std::string error;
  if (!farm.with([&](Connection& c) { s = submitJobXml(c, req.body, name, setDir.string(), SubmitOptions{}); }, error)) {
    replyJson(res, {{"error", error}}, 502);
    return false;
  }
  if (!s.error.empty()) {
    replyJson(res, {{"error", s.error}}, 400);
    return false;
  }
  std::printf("explorer: submitted %s as job %s\n", name.c_str(), s.jobId.c_str());
  std::fflush(stdout);
  return true;
}

// A done job's result fetched (once; resumable, SHA-256 checked) to the
// set's results/ID-NAME; false with the error replied (409: no result, 502).
bool fetchIntoSet(Farm& farm, const fs::path& setDir, const std::string& id, httplib::Response& res, fs::path& out) {
  pb::ServerReply listing;
  std::string error;
  int rc = kExitOk;
  const bool ok = farm.with([&](Connection& c) {
    pb::ClientRequest r;
    r.mutable_fetch()->set_job_id(id);
    r.mutable_fetch()->set_list(true);
    listing = c.call(r, 2);
    if (listing.has_error()) return;
    const pb::ResultListing& l = listing.fetch().listing();
    const std::string name = fs::path(l.name()).filename().string();
    out = setDir / "results" / (id + "-" + (name.empty() ? std::string("result") : name));
    fs::create_directories(out.parent_path());
    if (!fs::exists(out)) rc = fetchResult(c, id, out.string());
  }, error);
  if (!ok) replyJson(res, {{"error", error}}, 502);
  else if (listing.has_error()) replyJson(res, {{"error", listing.error().message()}}, 409);
  else if (rc != kExitOk || !fs::is_regular_file(out))
    replyJson(res, {{"error", "the fetch of job " + id + " failed (farm-client's log says why)"}}, 502);
  else return true;
  return false;
}

void addApi(httplib::Server& server, Farm& farm, const fs::path& setDir, PagePreviews& previews) {
  // The set's folder and the key's: the page's notice on how to connect names them.
  server.Get("/api/farm", [&](const httplib::Request&, httplib::Response& res) {
    Json j = {{"configured", farm.configured()}, {"reachable", false}, {"server", farm.config().server},
              {"setDir", setDir.string()}, {"key", farm.config().key}};
    std::string error;
    pb::ServerReply reply;
    const bool ok = farm.with([&](Connection& c) {
      pb::ClientRequest r;
      r.mutable_list()->set_all_clients(false);
      reply = c.call(r, 1);
    }, error);
    if (ok && reply.has_error()) error = reply.error().message();
    j["reachable"] = ok && !reply.has_error();
    j["message"] = error;
    replyJson(res, j);
  });
  server.Post("/api/submit", [&](const httplib::Request& req, httplib::Response& res) {
    SubmitOutcome s;
    if (submitFromPage(farm, req, res, setDir, s)) replyJson(res, {{"jobId", s.jobId}, {"tasks", s.tasks}});
  });
  // Render this view (docs/explorer.md): the image job's XML in, its PNG out
  // once it is done, in one request: submitted, watched to its end on a
  // connection of its own (so the page's other requests do not wait behind
  // it; the scheduler sends the end the moment the job's last task is
  // judged), fetched into results/ as the fetch below does. Headers: X-Job-Id, X-Result-Url,
  // and Server-Timing (submit, render, fetch). Errors as /api/submit's, and
  // 409 {error, jobId} for a job that did not end done.
  server.Post("/api/render", [&](const httplib::Request& req, httplib::Response& res) {
    using Clock = std::chrono::steady_clock;
    const auto ms = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
    const auto start = Clock::now();
    SubmitOutcome s;
    if (!submitFromPage(farm, req, res, setDir, s)) return;
    const auto submitted = Clock::now();
    pb::JobStatus j;
    std::string error;
    FollowEnd end = FollowEnd::Refused;
    try {
      Connection line(farm.config());
      end = followJob(line, s.jobId, false, [&](const pb::ProgressEvent& e) {
        if (e.has_job()) j = e.job();
        return !stopRequested && ms(start, Clock::now()) <= kRenderWaitLimit * 1000.0;
      }, error);
    } catch (const std::exception& e) {
      error = e.what();
    }
    if (end == FollowEnd::Stopped)
      return replyJson(res, {{"error", "job " + s.jobId + " is still " + wire::stateName(j.state()) + " (farm-client watch " +
                                           s.jobId + ")"}, {"jobId", s.jobId}}, 504);
    if (end != FollowEnd::Final) return replyJson(res, {{"error", error}, {"jobId", s.jobId}}, 502);
    if (j.state() != pb::DONE)
      return replyJson(res, {{"error", "job " + s.jobId + " " + wire::stateName(j.state()) + (j.error().empty() ? "" : ": " + j.error())},
                             {"jobId", s.jobId}}, 409);
    const auto done = Clock::now();
    fs::path out;
    if (!fetchIntoSet(farm, setDir, s.jobId, res, out)) return;
    std::ifstream in(out, std::ios::binary);
    std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    char timing[160];
    std::snprintf(timing, sizeof timing, "submit;dur=%.1f, render;dur=%.1f, fetch;dur=%.1f", ms(start, submitted), ms(submitted, done),
                  ms(done, Clock::now()));
    res.set_header("X-Job-Id", s.jobId);
    res.set_header("X-Result-Url", "set/" + fs::relative(out, setDir).generic_string());
    res.set_header("Server-Timing", timing);
    res.set_header("Cache-Control", "no-store");
    res.set_content(std::move(png), "image/png");
  });
  // Server-Sent Events: the job's progress every half second until it ends.
  server.Get(R"(/api/jobs/([A-Za-z0-9_-]+)/events)", [&](const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider("text/event-stream", [&farm, &previews, id](size_t, httplib::DataSink& sink) {
      std::string last;
      while (!stopRequested) {
        pb::JobStatus j;
        std::string error;
        std::string event;
        bool final = false;
        if (jobStatus(farm, id, j, error, &previews)) {
          const Json p = progressJson(j);
          final = p["final"];
          event = "event: progress\ndata: " + p.dump() + "\n\n";
        } else {
          event = "event: failure\ndata: " + Json{{"error", error}}.dump() + "\n\n";
          final = true;
        }
        if (event != last && !sink.write(event.data(), event.size())) return false;
        last = event;
        if (final) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        if (!sink.is_writable()) return false;
      }
      sink.done();
      return true;
    });
  });
  // The live preview of a job the page watches (its progress events say its number).
  server.Get(R"(/api/jobs/([A-Za-z0-9_-]+)/preview.png)", [&](const httplib::Request& req, httplib::Response& res) {
    std::string png;
    if (!previews.png(req.matches[1], png)) return replyJson(res, {{"error", "no preview of this job yet"}}, 404);
    res.set_header("Cache-Control", "no-store");
    res.set_content(png, "image/png");
  });
  // Fetches a done job's result into the set's results/ folder and says where it is served.
  server.Post(R"(/api/jobs/([A-Za-z0-9_-]+)/fetch)", [&](const httplib::Request& req, httplib::Response& res) {
    fs::path out;
    if (!fetchIntoSet(farm, setDir, req.matches[1], res, out)) return;
    const std::string rel = fs::relative(out, setDir).generic_string();
    replyJson(res, {{"url", "set/" + rel}, {"file", out.filename().string()}, {"bytes", fs::file_size(out)}});
  });
}

// The port of a set: the same each time the same folder is viewed, so that
// the page's origin (and with it what the page keeps in the browser's local
// storage: the keyframes) is the same; any free port when that one is taken.
int bindSetPort(httplib::Server& server, const fs::path& setDir) {
  const uint32_t h = farm::fnv1a32(setDir.string());
  const int preferred = 20000 + int(h % 10000);
  if (server.bind_to_port("127.0.0.1", preferred)) return preferred;
  return server.bind_to_any_port("127.0.0.1");
}

void openBrowser(const std::string& url) {
  const pid_t pid = fork();
  if (pid == 0) {
    execlp("xdg-open", "xdg-open", url.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
}

}  // namespace

int viewSampleSet(const ClientConfig& config, const ViewOptions& o) {
  ClientConfig quick = config;
  quick.timeout = std::min(config.timeout, 5.0);  // the page waits on these answers
  Farm farm(quick);
  std::error_code ec;
  fs::path setDir = o.target;
  if (!fs::is_directory(setDir, ec)) {
    // A job id: fetch its sample set first (resumable; an earlier fetch is reused).
    setDir = o.fetchTo.empty() ? fs::path(o.target + "-samples") : fs::path(o.fetchTo);
    if (!fs::exists(setDir / "manifest.json")) {
      std::string error;
      int rc = kExitOk;
      if (!farm.with([&](Connection& c) { rc = fetchResult(c, o.target, setDir.string()); }, error)) {
        std::fprintf(stderr, "farm-client: error: %s is no folder, and fetching it as a job failed: %s\n",
                     o.target.c_str(), error.c_str());
        return kExitNoServer;
      }
      if (rc != kExitOk) return rc;
    }
  }
  setDir = fs::canonical(setDir, ec);
  if (ec || !fs::is_regular_file(setDir / "manifest.json")) {
    std::fprintf(stderr, "farm-client: error: %s has no manifest.json: not a sample set\n", o.target.c_str());
    return kExitRefused;
  }
  const fs::path pageDir = fs::canonical(o.pageDir, ec);
  if (ec || !fs::is_regular_file(pageDir / "index.html")) {
    std::fprintf(stderr, "farm-client: error: the explorer page is not at %s (--page)\n", o.pageDir.c_str());
    return kExitRefused;
  }

  httplib::Server server;
  // SO_REUSEADDR only: cpp-httplib's default SO_REUSEPORT lets a second
  // server bind a port that one already listens on, and share its requests.
  server.set_socket_options([](socket_t sock) {
    const int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  PagePreviews previews;
  addApi(server, farm, setDir, previews);
  server.Get("/set/(.*)", [&](const httplib::Request& req, httplib::Response& res) { serveFile(setDir, req.matches[1], res); });
  server.Get("/(.*)", [&](const httplib::Request& req, httplib::Response& res) {
    const std::string path = req.matches[1];
    // A browser that asks for /favicon.ico before it reads the page's <link rel="icon">.
    serveFile(pageDir, path.empty() ? "index.html" : path == "favicon.ico" ? "favicon.svg" : path, res);
  });
  const int port = o.port > 0 ? (server.bind_to_port("127.0.0.1", o.port) ? o.port : -1) : bindSetPort(server, setDir);
  if (port <= 0) {
    std::fprintf(stderr, "farm-client: error: cannot listen on 127.0.0.1:%d\n", o.port);
    return kExitRefused;
  }
  const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/";
  // Only this page may ask: another site open in the same browser must not
  // reach the farm through us (a cross-site POST carries its Origin), nor read
  // the set by a DNS name rebound to 127.0.0.1 (its Host is not ours).
  const std::string origin = url.substr(0, url.size() - 1);
  const std::string hosts[] = {"127.0.0.1:" + std::to_string(port), "localhost:" + std::to_string(port)};
  server.set_pre_routing_handler([=](const httplib::Request& req, httplib::Response& res) {
    const std::string host = req.get_header_value("Host"), from = req.get_header_value("Origin");
    const bool ourHost = host == hosts[0] || host == hosts[1];
    const bool ourOrigin = from.empty() || from == origin || from == "http://" + hosts[1];
    if (ourHost && (req.method == "GET" || ourOrigin)) return httplib::Server::HandlerResponse::Unhandled;
    res.status = 403;
    res.set_content(ourHost ? "requests from another origin are refused\n" : "unknown Host " + host + "\n", "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
  std::printf("explorer: %s (sample set %s; farm %s%s)\n", url.c_str(), setDir.c_str(), config.server.c_str(),
              farm.configured() ? "" : ", not configured: exploring only");
  std::fflush(stdout);
  signal(SIGINT, onSignal);
  signal(SIGTERM, onSignal);
  signal(SIGCHLD, SIG_IGN);  // xdg-open reaps itself
  std::thread listener([&] { server.listen_after_bind(); });
  if (o.open) openBrowser(url);
  const auto start = std::chrono::steady_clock::now();
  while (!stopRequested) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (o.stopAfter > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > o.stopAfter)
      break;
  }
  stopRequested = true;
  server.stop();
  listener.join();
  return kExitOk;
}

}  // namespace client
