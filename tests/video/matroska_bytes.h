// A Matroska file's bytes less what differs between any two writes of the
// same frames: the UIDs FFmpeg's muxer draws at random for every file
// (SegmentUID 0x73A4, 16 bytes; TrackUID 0x73C5 and TagTrackUID 0x63C5, 8
// bytes each), zeroed wherever their element header appears. Two files masked
// alike compare equal when everything else is.
#pragma once

#include <string>

namespace farmtest {

inline std::string withoutMatroskaUids(std::string bytes) {
  const struct {
    const char* header;
    size_t size;
  } uids[] = {{"\x73\xA4\x90", 16}, {"\x73\xC5\x88", 8}, {"\x63\xC5\x88", 8}};
  for (const auto& u : uids)
    for (size_t at = bytes.find(u.header, 0, 3); at != std::string::npos && at + 3 + u.size <= bytes.size();
         at = bytes.find(u.header, at + 3 + u.size, 3))
      bytes.replace(at + 3, u.size, u.size, '\0');
  return bytes;
}

}  // namespace farmtest
