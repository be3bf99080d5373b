// farm-client watch --preview FILE: the job's live preview kept in FILE (a
// PNG; docs/scheduler.md, "Live preview"). Each new preview replaces the file
// atomically (a temporary in the same folder, then a rename), so a viewer
// that reloads FILE never reads half a PNG; at most once a second, and the
// newest one held back by that limit is written when the watch ends.
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "proto/volfarm.pb.h"

namespace client {

class PreviewFile {
 public:
  explicit PreviewFile(std::string path, double minGapSeconds = 1.0) : path_(std::move(path)), minGap_(minGapSeconds) {}
  // Takes the preview of a progress event (if it has one); writes it now or holds it.
  void offer(const volfarm::wire::JobStatus& job);
  // Writes the one held back, if any (at the end of the watch).
  void flush();
  int written() const { return written_; }
  // Of the preview last written: its frame (or view) and size.
  const volfarm::wire::FramePreview& last() const { return last_; }
  const std::string& path() const { return path_; }

 private:
  void write(const volfarm::wire::FramePreview& p);
  std::string path_;
  std::chrono::duration<double> minGap_;
  std::chrono::steady_clock::time_point lastWrite_{};
  std::optional<volfarm::wire::FramePreview> held_;
  int written_ = 0;
  volfarm::wire::FramePreview last_;
};

}  // namespace client
