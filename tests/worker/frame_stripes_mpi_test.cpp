// A frame cut into stripes across ranks that each hold the whole volume
// (worker/groups/frame_stripes.h): every rank renders its stripes on a
// renderer of its own (a render group of one rank), world rank 0 gathers
// them, and the frame is world rank 0's whole render bit for bit (every
// float of every pixel), for the volume alone, shading, pre-integration,
// a time blend, and surfaces, clip planes and shadows (whose renders cover
// the whole frame), from views along an axis, a pole and oblique, at a
// frame size whose stripes do not divide it evenly, and at one of a single
// stripe (the other ranks march nothing).
#include <gtest/gtest.h>
#include <mpi.h>

#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "farm/image/image.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "tests/worker/mpi_ranks.h"
#include "worker/groups/frame_renderer.h"
#include "worker/groups/frame_stripes.h"

using namespace farm;

namespace {

constexpr int kWidth = 97, kHeight = 61;  // 4 stripes, the last of 13 rows

JobSpec jobWith(const std::string& body, int timesteps = 1) {
  return parseJobString("<job kind=\"image\"><dataset source=\"gen:taylor-green\" resolution=\"40\" timesteps=\"" +
                            std::to_string(timesteps) + "\"/>" + body + "<image width=\"" + std::to_string(kWidth) +
                            "\" height=\"" + std::to_string(kHeight) +
                            "\"/><keyframe><range index=\"1\" alpha=\"0.4\"/><range index=\"3\" alpha=\"0.7\"/></keyframe></job>",
                        "stripes.xml", "/tmp");
}

// Pixels of the gathered frame that differ from rank 0's whole render in any
// bit (on every rank). A rank without a stripe marches nothing (an empty window).
int stripedAgainstWhole(const JobSpec& job, const OrbitView& view, float time, int width = kWidth,
                        int height = kHeight) {
  auto src = makeVolumeSource(job.dataset);
  worker::FrameRenderer alone(MPI_COMM_SELF, job, src);
  worker::FrameRequest req{view, time, job.keyframes.front().ranges, -1, width, height};
  PartialImage whole;
  if (farmtest::rankOf() == 0) whole = alone.render(req);
  req.only = worker::stripesOf(farmtest::rankOf(), farmtest::sizeOf(), width, height);
  const bool none = req.only.empty();
  if (none) req.only.push_back({});
  const PartialImage striped = worker::gatherStripes(MPI_COMM_WORLD, alone.render(req));
  if (none) {
    EXPECT_EQ(alone.stats().rays, 0u) << "rank " << farmtest::rankOf() << " has no stripe, yet marched";
  }
  int differ = 0;
  if (farmtest::rankOf() == 0) {
    EXPECT_GT(whole.occupiedRect().area(), 0) << "the view must show something";
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const RGBA a = striped.get(x, y), b = whole.get(x, y);
        differ += std::memcmp(&a, &b, sizeof a) != 0;
      }
  }
  MPI_Bcast(&differ, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return differ;
}

const OrbitView kViews[] = {
    {0, 90, 1},     // straight along x
    {0, 0, 1},      // from the north pole, straight along z
    {0.01f, 0.02f, 1},  // a hair beside it
    {45, 60, 1.3f},  // oblique
};

}  // namespace

TEST(FrameStripes, CoverTheFrameOnceInStripesTakenInTurn) {
  for (const int ranks : {1, 2, 3, 5})
    for (const auto& [w, h] : {std::pair{97, 61}, std::pair{512, 512}, std::pair{7, 3}}) {
      std::vector<int> covered(size_t(w) * h, 0);
      for (int r = 0; r < ranks; ++r)
        for (const Rect2i& s : worker::stripesOf(r, ranks, w, h)) {
          EXPECT_EQ(s.y0 / worker::kStripeRows % ranks, r);
          for (int y = s.y0; y < s.y1; ++y)
            for (int x = s.x0; x < s.x1; ++x) ++covered[size_t(y) * w + x];
        }
      for (const int c : covered) ASSERT_EQ(c, 1) << ranks << " ranks, " << w << "x" << h;
    }
}

TEST(FrameStripes, GatheredFrameIsTheWholeRenderBitForBit) {
  const std::pair<std::string, int> jobs[] = {
      {"", 1},
      {"<effects shading=\"phong\"/>", 1},
      {"<quality classification=\"preintegrated\" step=\"1.5\"/>", 1},
      {"<effects time-blend=\"true\"/>", 3},
      {"<effects shading=\"phong\"/><scene><isosurface value=\"1.2\" color=\"#f08c33\"/><outline/>"
       "<light type=\"scene\" direction=\"0.3 -0.5 -1\"/><shadows step=\"1\"/>"
       "<clip-plane origin=\"0.4 0.5 0.5\" normal=\"1 0.2 0\" coordinates=\"unit\"/></scene>",
       1},
  };
  for (const auto& [body, steps] : jobs) {
    const JobSpec job = jobWith(body, steps);
    for (const OrbitView& v : kViews) {
      SCOPED_TRACE(testing::Message() << "'" << body << "' view az " << v.azimuth << " zen " << v.zenith);
      EXPECT_EQ(stripedAgainstWhole(job, v, steps > 1 ? 0.4f : 0.0f), 0);
    }
  }
  // A frame of one stripe: the other ranks have none.
  EXPECT_EQ(stripedAgainstWhole(jobWith(""), kViews[3], 0, 40, 12), 0);
}
