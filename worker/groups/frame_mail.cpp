#include "worker/groups/frame_mail.h"

#include "worker/compositing/mpi_waiting.h"

#include <stdexcept>
#include <string>

namespace worker {
namespace {

constexpr int kHeaderTag = 0x7710;
constexpr int kPixelsTag = 0x7711;

}  // namespace

void FrameOutbox::send(int index, farm::ImageRGB8 rgb) {
  InFlight& s = sends_.emplace_back();
  s.header[0] = index;
  s.header[1] = rgb.width;
  s.header[2] = rgb.height;
  s.rgb = std::move(rgb);
  MPI_Isend(s.header, 3, MPI_INT32_T, receiver_, kHeaderTag, comm_, &s.requests[0]);
  MPI_Isend(s.rgb.rgb.data(), int(s.rgb.rgb.size()), MPI_BYTE, receiver_, kPixelsTag, comm_, &s.requests[1]);
  dropTaken();
}

void FrameOutbox::dropTaken() {
  while (!sends_.empty()) {
    int done = 0;
    MPI_Testall(2, sends_.front().requests, &done, MPI_STATUSES_IGNORE);
    if (!done) return;
    sends_.pop_front();
  }
}

void FrameOutbox::finish() {
  // Asleep: the receiver takes them after its own last frame (mpi_waiting.h).
  for (InFlight& s : sends_) waitAllRequests(true, 2, s.requests, MPI_STATUSES_IGNORE);
  sends_.clear();
}

std::optional<MailedFrame> FrameInbox::poll() {
  int arrived = 0;
  MPI_Status st;
  MPI_Iprobe(MPI_ANY_SOURCE, kHeaderTag, comm_, &arrived, &st);
  if (!arrived) return std::nullopt;
  return receive(st.MPI_SOURCE);
}

MailedFrame FrameInbox::wait() {
  MPI_Status st;
  probe(true, MPI_ANY_SOURCE, kHeaderTag, comm_, st);  // the others' last frames: asleep (mpi_waiting.h)
  return receive(st.MPI_SOURCE);
}

MailedFrame FrameInbox::receive(int source) {
  int32_t header[3];
  MPI_Recv(header, 3, MPI_INT32_T, source, kHeaderTag, comm_, MPI_STATUS_IGNORE);
  MPI_Status st;
  MPI_Probe(source, kPixelsTag, comm_, &st);
  int bytes = 0;
  MPI_Get_count(&st, MPI_BYTE, &bytes);
  const size_t expected = size_t(width_) * size_t(height_) * 3;
  // Taken before any check, so that a refused frame leaves no message behind.
  MailedFrame f{header[0], {header[1], header[2], std::vector<uint8_t>(size_t(bytes))}};
  MPI_Recv(f.rgb.rgb.data(), bytes, MPI_BYTE, source, kPixelsTag, comm_, MPI_STATUS_IGNORE);
  const std::string from = "a frame from rank " + std::to_string(source);
  if (header[1] != width_ || header[2] != height_ || size_t(bytes) != expected)
    throw std::runtime_error(from + " is " + std::to_string(header[1]) + "x" + std::to_string(header[2]) + " in " +
                             std::to_string(bytes) + " bytes, not the job's " + std::to_string(width_) + "x" +
                             std::to_string(height_));
  if (header[0] < 0 || header[0] >= frames_)
    throw std::runtime_error(from + " has index " + std::to_string(header[0]) + ", not one of the job's 0-" +
                             std::to_string(frames_ - 1));
  ++received_;
  return f;
}

}  // namespace worker
