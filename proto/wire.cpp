#include "proto/wire.h"

namespace wire {

std::optional<Refusal> decodeMessage(const void* data, size_t size, size_t maxBytes, const char* what,
                                     google::protobuf::MessageLite& out) {
  if (size > maxBytes)
    return Refusal{volfarm::wire::Error::TOO_LARGE, std::string(what) + " of " + std::to_string(size) +
                                                        " bytes is over the limit of " + std::to_string(maxBytes) +
                                                        " bytes"};
  if (size > size_t(INT32_MAX) || !out.ParseFromArray(data, int(size)))
    return Refusal{volfarm::wire::Error::BAD_MESSAGE,
                   std::string("malformed ") + what + " (" + std::to_string(size) +
                       " bytes that are not a volfarm protobuf message)"};
  return std::nullopt;
}

std::string encode(const google::protobuf::MessageLite& message) { return message.SerializeAsString(); }

const char* stateName(volfarm::wire::State state) {
  switch (state) {
    case volfarm::wire::QUEUED: return "queued";
    case volfarm::wire::RUNNING: return "running";
    case volfarm::wire::DONE: return "done";
    case volfarm::wire::FAILED: return "failed";
    case volfarm::wire::CANCELLED: return "cancelled";
    default: return "unknown";
  }
}

}  // namespace wire
