#include "worker/groups/frame_stripes.h"

#include "worker/compositing/mpi_waiting.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace worker {

std::vector<farm::Rect2i> stripesOf(int rank, int ranks, int width, int height, int rows) {
  if (ranks < 1 || rank < 0 || rank >= ranks || rows < 1)
    throw std::invalid_argument("stripesOf: rank " + std::to_string(rank) + " of " + std::to_string(ranks));
  std::vector<farm::Rect2i> out;
  for (int y = rank * rows; y < height; y += ranks * rows) out.push_back({0, y, width, std::min(height, y + rows)});
  return out;
}

namespace {
constexpr int kFloats = 4;  // RGBA
static_assert(sizeof(farm::RGBA) == kFloats * sizeof(float), "RGBA is four floats");

int floatsOf(const std::vector<farm::Rect2i>& stripes) {
  int64_t n = 0;
  for (const farm::Rect2i& r : stripes) n += r.area() * kFloats;
  return int(n);
}
}  // namespace

farm::PartialImage gatherStripes(MPI_Comm comm, const farm::PartialImage& mine, int rows) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  const int w = mine.width(), h = mine.height();
  // The stripes cover the frame once, so the whole frame bounds every count
  // and their sum; the same on every rank, so all refuse it together.
  if (int64_t(w) * h * kFloats > int64_t(1) << 30)
    throw std::invalid_argument("gatherStripes: a frame too large for one message");
  const std::vector<farm::Rect2i> own = stripesOf(rank, ranks, w, h, rows);
  std::vector<float> packed;
  packed.reserve(size_t(floatsOf(own)));
  for (const farm::Rect2i& r : own)
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) {
        const farm::RGBA p = mine.get(x, y);
        packed.insert(packed.end(), {p.r, p.g, p.b, p.a});
      }
  std::vector<std::vector<farm::Rect2i>> stripes;  // on rank 0: every rank's
  std::vector<int> counts, displs;
  std::vector<float> all;
  if (rank == 0) {
    int at = 0;
    for (int r = 0; r < ranks; ++r) {
      stripes.push_back(stripesOf(r, ranks, w, h, rows));
      counts.push_back(floatsOf(stripes.back()));
      displs.push_back(at);
      at += counts.back();
    }
    all.resize(size_t(at));
  }
  // Asleep (mpi_waiting.h): rank 0 opens the file before its stripes, the others wait for them.
  MPI_Request gathered = MPI_REQUEST_NULL;
  MPI_Igatherv(packed.data(), int(packed.size()), MPI_FLOAT, all.data(), counts.data(), displs.data(), MPI_FLOAT, 0,
               comm, &gathered);
  waitRequest(true, gathered);
  if (rank != 0) return {};
  farm::PartialImage frame = farm::PartialImage::full(w, h);
  for (int r = 0; r < ranks; ++r) {
    const float* p = all.data() + displs[size_t(r)];
    for (const farm::Rect2i& s : stripes[size_t(r)])
      for (int y = s.y0; y < s.y1; ++y)
        for (int x = s.x0; x < s.x1; ++x, p += kFloats) frame.at(x, y) = {p[0], p[1], p[2], p[3]};
  }
  return frame;
}

}  // namespace worker
