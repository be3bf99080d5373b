#include "scheduler/job_previews.h"

#include <algorithm>

namespace scheduler {

namespace pb = volfarm::wire;

namespace {

// Width and height as the PNG's header says them (bytes 16..23 of the IHDR chunk).
bool pngSize(const std::string& png, int& width, int& height) {
  static const char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (png.size() < 24 || png.compare(0, 8, kSignature, 8) != 0 || png.compare(12, 4, "IHDR") != 0) return false;
  auto be32 = [&](size_t at) {
    return (uint32_t(uint8_t(png[at])) << 24) | (uint32_t(uint8_t(png[at + 1])) << 16) |
           (uint32_t(uint8_t(png[at + 2])) << 8) | uint32_t(uint8_t(png[at + 3]));
  };
  width = int(std::min<uint32_t>(be32(16), 1 << 30));
  height = int(std::min<uint32_t>(be32(20), 1 << 30));
  return true;
}

}  // namespace

bool JobPreviews::put(int64_t job, const pb::FramePreview& preview) {
  int w = 0, h = 0;
  // What clients write as a PNG file must be one, of the size it says, and small.
  if (preview.png().size() > kMaxPngBytes || !pngSize(preview.png(), w, h) || w != preview.width() ||
      h != preview.height() || w < 1 || w > 320 || h < 1 || h > 4096)
    return false;
  if (kept_.size() >= kMaxJobs && !kept_.count(job)) {
    auto oldest = std::min_element(kept_.begin(), kept_.end(),
                                   [](const auto& a, const auto& b) { return a.second.seq < b.second.seq; });
    kept_.erase(oldest);
  }
  Kept& k = kept_[job];
  k.seq = nextSeq_++;
  k.preview = preview;
  return true;
}

uint64_t JobPreviews::seq(int64_t job) const {
  const auto it = kept_.find(job);
  return it == kept_.end() ? 0 : it->second.seq;
}

const pb::FramePreview* JobPreviews::newerThan(int64_t job, uint64_t after) const {
  const auto it = kept_.find(job);
  return it == kept_.end() || it->second.seq <= after ? nullptr : &it->second.preview;
}

void JobPreviews::describe(int64_t job, pb::JobStatus& status, bool wanted, uint64_t after) const {
  status.set_preview_seq(seq(job));
  if (!wanted) return;
  if (const pb::FramePreview* p = newerThan(job, after)) *status.mutable_preview() = *p;
}

}  // namespace scheduler
