// The ZAP handler (ZeroMQ RFC 27) of the scheduler's context: it decides who
// may finish a CURVE handshake. Domain "clients": only keys in the folder of
// allowed client keys (read again on every handshake, so a key added or
// removed counts at once), the user id being the key's name. Domain
// "workers": any key (farm-render makes one per run); a worker proves itself
// with its attempt's secret token in every message instead.
#pragma once

#include <atomic>
#include <string>
#include <thread>
#include <zmq.hpp>

namespace scheduler {

constexpr char kClientDomain[] = "clients";
constexpr char kWorkerDomain[] = "workers";

class ZapAuthenticator {
 public:
  ZapAuthenticator(zmq::context_t& context, std::string allowedKeysDir);  // binds and starts the thread
  ~ZapAuthenticator();
  ZapAuthenticator(const ZapAuthenticator&) = delete;
  ZapAuthenticator& operator=(const ZapAuthenticator&) = delete;

 private:
  void run();
  zmq::socket_t socket_;
  std::string allowedKeysDir_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace scheduler
