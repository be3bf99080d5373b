#include "scheduler/zap_authenticator.h"

#include <spdlog/spdlog.h>

#include <vector>

#include "proto/curve_keys.h"

namespace scheduler {

ZapAuthenticator::ZapAuthenticator(zmq::context_t& context, std::string allowedKeysDir)
    : socket_(context, zmq::socket_type::rep), allowedKeysDir_(std::move(allowedKeysDir)) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { run(); });
}

ZapAuthenticator::~ZapAuthenticator() {
  stop_ = true;
  thread_.join();
}

void ZapAuthenticator::run() {
  while (!stop_) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(100)) <= 0) continue;
    // version, request id, domain, address, routing id, mechanism, credentials...
    std::vector<zmq::message_t> frames;
    do {
      zmq::message_t m;
      if (!socket_.recv(m)) break;
      frames.push_back(std::move(m));
    } while (socket_.get(zmq::sockopt::rcvmore));
    if (frames.size() < 6) continue;
    const std::string requestId = frames[1].to_string(), domain = frames[2].to_string();
    const std::string address = frames[3].to_string(), mechanism = frames[5].to_string();
    std::string status = "400", text = "not allowed", user;
    if (mechanism == "CURVE" && frames.size() >= 7 && frames[6].size() == 32) {
      char z85[41] = {};
      zmq_z85_encode(z85, static_cast<const uint8_t*>(frames[6].data()), 32);
      if (domain == kWorkerDomain) {
        status = "200", text = "OK", user = "worker";
      } else {
        try {
          const auto keys = wire::readAllowedKeys(allowedKeysDir_);
          const auto k = keys.find(z85);
          if (k != keys.end()) status = "200", text = "OK", user = k->second;
        } catch (const std::exception& e) {
          spdlog::error("client keys: {}", e.what());
        }
        if (status != "200") spdlog::warn("refused a client from {} whose key {} is not allowed", address, z85);
      }
    }
    const std::string reply[] = {"1.0", requestId, status, text, user, ""};
    for (size_t i = 0; i < 6; ++i)
      socket_.send(zmq::buffer(reply[i]), i + 1 < 6 ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
}

}  // namespace scheduler
