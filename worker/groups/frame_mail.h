// Finished video frames from the group roots to the rank that encodes them
// (world rank 0, video_job.cpp). A frame travels as two messages of one
// sender, which MPI delivers in order between a pair of ranks:
//   header  3 x int32 (MPI_INT32_T): the frame's index in the job's frame
//           list, its width and its height
//   pixels  width x height x 3 bytes (MPI_BYTE): RGB, row-major, top row
//           first, received straight into the frame's image
// The receiver refuses (std::runtime_error) a frame whose size is not the
// job's or whose index is out of range.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <deque>
#include <optional>

#include "farm/image/image.h"

namespace worker {

struct MailedFrame {
  int index = 0;
  farm::ImageRGB8 rgb;
};

// Sends without waiting and keeps each frame until MPI is done with it.
class FrameOutbox {
 public:
  FrameOutbox(MPI_Comm comm, int receiver) : comm_(comm), receiver_(receiver) {}
  void send(int index, farm::ImageRGB8 rgb);
  void finish();  // waits until every frame has been taken; call before destruction
  size_t inFlight() const { return sends_.size(); }

 private:
  struct InFlight {
    int32_t header[3] = {0, 0, 0};
    farm::ImageRGB8 rgb;
    MPI_Request requests[2] = {MPI_REQUEST_NULL, MPI_REQUEST_NULL};
  };
  void dropTaken();  // frees the frames the receiver has taken, oldest first
  MPI_Comm comm_;
  int receiver_;
  std::deque<InFlight> sends_;  // a deque: elements never move while MPI reads them
};

// Takes frames from any rank of `comm`.
class FrameInbox {
 public:
  FrameInbox(MPI_Comm comm, int width, int height, int frames)
      : comm_(comm), width_(width), height_(height), frames_(frames) {}
  std::optional<MailedFrame> poll();  // a frame that has arrived, if any
  MailedFrame wait();                 // the next frame to arrive
  int received() const { return received_; }

 private:
  MailedFrame receive(int source);
  MPI_Comm comm_;
  int width_, height_, frames_;
  int received_ = 0;
};

}  // namespace worker
