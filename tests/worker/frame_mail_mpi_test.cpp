// Video frames from group roots to world rank 0 (worker/groups/frame_mail.h):
// every frame arrives whole, under its own index, from any number of senders
// in any order; a frame of the wrong size or index is refused in one line and
// leaves no message behind.
#include "worker/groups/frame_mail.h"

#include <gtest/gtest.h>
#include <mpi.h>

#include <map>
#include <stdexcept>

#include "tests/worker/mpi_ranks.h"

using namespace worker;
using farmtest::rankOf;
using farmtest::sizeOf;

namespace {

// A frame whose every byte depends on its index and place.
farm::ImageRGB8 patterned(int index, int w, int h) {
  farm::ImageRGB8 f{w, h, std::vector<uint8_t>(size_t(w) * h * 3)};
  for (size_t i = 0; i < f.rgb.size(); ++i) f.rgb[i] = uint8_t(i * 7 + size_t(index) * 31);
  return f;
}

constexpr int kW = 37, kH = 11;  // odd sizes: no row or byte padding hides a shift

}  // namespace

TEST(FrameMail, EveryFrameArrivesWholeUnderItsIndex) {
  const int ranks = sizeOf(), senders = ranks - 1, perSender = 5, frames = senders * perSender;
  if (senders == 0) GTEST_SKIP() << "needs a sender besides rank 0";
  if (rankOf() == 0) {
    FrameInbox inbox(MPI_COMM_WORLD, kW, kH, frames);
    std::map<int, farm::ImageRGB8> got;
    while (inbox.received() < frames) {
      MailedFrame f = inbox.wait();
      EXPECT_TRUE(got.emplace(f.index, std::move(f.rgb)).second) << "frame " << f.index << " twice";
    }
    EXPECT_FALSE(inbox.poll().has_value());
    ASSERT_EQ(int(got.size()), frames);
    for (const auto& [index, f] : got) {
      EXPECT_EQ(f.width, kW);
      EXPECT_EQ(f.height, kH);
      EXPECT_EQ(f.rgb, patterned(index, kW, kH).rgb) << "frame " << index;
    }
  } else {
    // Sender r has frames r-1, r-1 + senders, ...: sent last first.
    FrameOutbox outbox(MPI_COMM_WORLD, 0);
    for (int k = perSender - 1; k >= 0; --k) {
      const int index = rankOf() - 1 + k * senders;
      outbox.send(index, patterned(index, kW, kH));
    }
    outbox.finish();
    EXPECT_EQ(outbox.inFlight(), 0u);
  }
  MPI_Barrier(MPI_COMM_WORLD);
}

TEST(FrameMail, AFrameOfTheWrongSizeOrIndexIsRefused) {
  if (sizeOf() < 2) GTEST_SKIP() << "needs a sender besides rank 0";
  if (rankOf() == 0) {
    FrameInbox inbox(MPI_COMM_WORLD, kW, kH, 4);
    try {
      inbox.wait();
      ADD_FAILURE() << "a 5x3 frame was taken for a 37x11 job";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "a frame from rank 1 is 5x3 in 45 bytes, not the job's 37x11");
    }
    try {
      inbox.wait();
      ADD_FAILURE() << "frame 4 of 4 was taken";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "a frame from rank 1 has index 4, not one of the job's 0-3");
    }
    // Nothing of the refused frames is left: the next one is whole.
    const MailedFrame f = inbox.wait();
    EXPECT_EQ(f.index, 2);
    EXPECT_EQ(f.rgb.rgb, patterned(2, kW, kH).rgb);
    EXPECT_EQ(inbox.received(), 1);
  } else if (rankOf() == 1) {
    FrameOutbox outbox(MPI_COMM_WORLD, 0);
    outbox.send(0, patterned(0, 5, 3));
    outbox.send(4, patterned(4, kW, kH));
    outbox.send(2, patterned(2, kW, kH));
    outbox.finish();
  }
  MPI_Barrier(MPI_COMM_WORLD);
}
