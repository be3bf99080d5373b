// Decoding and encoding of the wire messages (volfarm.proto) with the checks
// every receiver makes before it looks inside: a size limit, a well-formed
// protobuf, and the protocol version. A refusal says which, in words a user
// can act on.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>

#include "proto/volfarm.pb.h"

namespace wire {

// Bumped on any change a peer of the previous version would misread.
constexpr uint32_t kProtocolVersion = 1;

struct Refusal {
  volfarm::wire::Error::Code code = volfarm::wire::Error::BAD_MESSAGE;
  std::string message;
};

// Checks size, protobuf syntax and version (0 = absent counts as malformed).
// `what` names the message in the refusal ("request", "worker message").
std::optional<Refusal> decodeMessage(const void* data, size_t size, size_t maxBytes, const char* what,
                                     google::protobuf::MessageLite& out);

template <class Message>
std::optional<Refusal> decode(const void* data, size_t size, size_t maxBytes, Message& out) {
  const char* what = std::is_same_v<Message, volfarm::wire::ClientRequest>  ? "request"
                     : std::is_same_v<Message, volfarm::wire::ServerReply>   ? "reply"
                     : std::is_same_v<Message, volfarm::wire::WorkerMessage> ? "worker message"
                     : std::is_same_v<Message, volfarm::wire::SessionMessage> ? "session message"
                     : std::is_same_v<Message, volfarm::wire::SessionControl> ? "session control"
                                                                              : "scheduler message";
  if (auto r = decodeMessage(data, size, maxBytes, what, out)) return r;
  if (out.protocol_version() == 0)
    return Refusal{volfarm::wire::Error::BAD_MESSAGE,
                   std::string(what) + " without a protocol version: not a volfarm message"};
  if (out.protocol_version() != kProtocolVersion)
    return Refusal{volfarm::wire::Error::BAD_VERSION,
                   std::string(what) + " of protocol version " + std::to_string(out.protocol_version()) +
                       "; this program speaks version " + std::to_string(kProtocolVersion) +
                       " (update farm-client, farm-scheduler and farm-render together)"};
  return std::nullopt;
}

std::string encode(const google::protobuf::MessageLite& message);

// "queued", "running", ...
const char* stateName(volfarm::wire::State state);

}  // namespace wire
