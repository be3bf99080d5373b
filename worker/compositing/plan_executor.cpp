#include "worker/compositing/plan_executor.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "worker/compositing/wire_format.h"

namespace worker {

using farm::PartialImage;
using farm::RGBA;

namespace {

constexpr int kGatherTag = kCompositeTagBase + 63;

// One image piece that contributes to the kept region, at its depth position.
struct Contribution {
  int position;
  const PartialImage* image;
  Rect2i rect;  // the part of image inside the kept region
};

// The pieces of `keep`, composited front to back ("over" in position order).
PartialImage compositeInOrder(std::vector<Contribution>& pieces, const Rect2i& keep, int width, int height) {
  std::sort(pieces.begin(), pieces.end(),
            [](const Contribution& a, const Contribution& b) { return a.position < b.position; });
  Rect2i bounds;
  for (const Contribution& c : pieces) bounds = bounds.unite(c.rect);
  PartialImage result(width, height, bounds.intersect(keep));
  for (const Contribution& c : pieces) {
    for (int y = c.rect.y0; y < c.rect.y1; ++y) {
      RGBA* dst = &result.at(c.rect.x0, y);
      const RGBA* src = &c.image->at(c.rect.x0, y);
      for (int x = 0, n = c.rect.width(); x < n; ++x) dst[x] = farm::over(dst[x], src[x]);
    }
  }
  return result;
}

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("compositing: ") + what + " failed");
}

}  // namespace

std::vector<int> positionsOf(const std::vector<int>& order, int ranks) {
  if (int(order.size()) != ranks)
    throw std::invalid_argument("compositing: visibility order has " + std::to_string(order.size()) +
                                " entries for " + std::to_string(ranks) + " ranks");
  std::vector<int> position(size_t(ranks), -1);
  for (int i = 0; i < ranks; ++i) {
    const int r = order[size_t(i)];
    if (r < 0 || r >= ranks || position[size_t(r)] >= 0)
      throw std::invalid_argument("compositing: visibility order is not a permutation of the ranks");
    position[size_t(r)] = i;
  }
  return position;
}

PartialImage executePlan(const CompositePlan& plan, MPI_Comm comm, const PartialImage& local,
                         const std::vector<int>& order, const CompositeOptions& options, CompositeStats& stats) {
  const double start = MPI_Wtime();
  int ranks = 0, me = 0;
  MPI_Comm_size(comm, &ranks);
  MPI_Comm_rank(comm, &me);
  if (plan.ranks() != ranks) throw std::invalid_argument("compositing: plan is for another rank count");
  const int width = plan.width(), height = plan.height();
  if (local.width() != width || local.height() != height)
    throw std::invalid_argument("compositing: partial image is " + std::to_string(local.width()) + "x" +
                                std::to_string(local.height()) + ", frame is " + std::to_string(width) + "x" +
                                std::to_string(height));
  const std::vector<int> position = positionsOf(order, ranks);
  const int myPos = position[size_t(me)];
  const PixelEncoding encoding = options.float16 ? PixelEncoding::Float16 : PixelEncoding::Float32;

  stats = {};
  stats.strategy = plan.name();
  const PartialImage* current = &local;  // what this rank holds; no copy until the first round
  PartialImage held;
  std::vector<std::vector<uint8_t>> sendBuffers, recvBuffers;
  std::vector<MPI_Request> requests;
  std::vector<MPI_Status> statuses;

  for (int r = 0; r < plan.rounds(); ++r) {
    const PlanRound round = plan.round(myPos, r);
    const int tag = kCompositeTagBase + std::min(r, 62);
    const size_t nRecv = round.receives.size(), nSend = round.sends.size();
    recvBuffers.resize(nRecv);
    sendBuffers.resize(nSend);
    requests.assign(nRecv + nSend, MPI_REQUEST_NULL);
    for (size_t i = 0; i < nRecv; ++i) {
      const Transfer& t = round.receives[i];
      recvBuffers[i].resize(maxPieceBytes(t.region, encoding));
      check(MPI_Irecv(recvBuffers[i].data(), int(recvBuffers[i].size()), MPI_BYTE, order[size_t(t.peer)], tag, comm,
                      &requests[i]),
            "MPI_Irecv");
    }
    for (size_t i = 0; i < nSend; ++i) {
      const Transfer& t = round.sends[i];
      const double packStart = MPI_Wtime();
      packPiece(*current, t.region, encoding, sendBuffers[i]);
      stats.packSeconds += MPI_Wtime() - packStart;
      check(MPI_Isend(sendBuffers[i].data(), int(sendBuffers[i].size()), MPI_BYTE, order[size_t(t.peer)], tag, comm,
                      &requests[nRecv + i]),
            "MPI_Isend");
      stats.bytesSent += sendBuffers[i].size();
      ++stats.messagesSent;
    }
    statuses.resize(requests.size());
    const double waitStart = MPI_Wtime();
    check(MPI_Waitall(int(requests.size()), requests.data(), statuses.data()), "MPI_Waitall");
    const double compositeStart = MPI_Wtime();
    stats.waitSeconds += compositeStart - waitStart;

    std::vector<PartialImage> received;
    received.reserve(nRecv);
    std::vector<Contribution> pieces;
    for (size_t i = 0; i < nRecv; ++i) {
      int bytes = 0;
      MPI_Get_count(&statuses[i], MPI_BYTE, &bytes);
      stats.bytesReceived += uint64_t(bytes);
      received.push_back(unpackPiece(recvBuffers[i].data(), size_t(bytes), width, height, round.keep));
      pieces.push_back({round.receives[i].peer, &received.back(), received.back().rect()});
    }
    pieces.push_back({myPos, current, current->rect().intersect(round.keep)});
    PartialImage next = compositeInOrder(pieces, round.keep, width, height);
    held = std::move(next);
    current = &held;
    stats.compositeSeconds += MPI_Wtime() - compositeStart;
  }

  // Gather: every rank that holds a final region sends it to rank 0.
  PartialImage result;
  const Rect2i mine = plan.finalRegion(myPos);
  if (me != 0) {
    if (!mine.empty()) {
      std::vector<uint8_t> buffer;
      packPiece(*current, mine, encoding, buffer);
      check(MPI_Send(buffer.data(), int(buffer.size()), MPI_BYTE, 0, kGatherTag, comm), "MPI_Send");
      stats.bytesSent += buffer.size();
      ++stats.messagesSent;
    }
  } else {
    result = PartialImage::full(width, height);
    std::vector<int> sources;
    std::vector<Rect2i> regions;
    for (int pos = 0; pos < ranks; ++pos) {
      const Rect2i region = plan.finalRegion(pos);
      if (pos == myPos || region.empty()) continue;
      sources.push_back(order[size_t(pos)]);
      regions.push_back(region);
    }
    recvBuffers.resize(sources.size());
    requests.assign(sources.size(), MPI_REQUEST_NULL);
    for (size_t i = 0; i < sources.size(); ++i) {
      recvBuffers[i].resize(maxPieceBytes(regions[i], encoding));
      check(MPI_Irecv(recvBuffers[i].data(), int(recvBuffers[i].size()), MPI_BYTE, sources[i], kGatherTag, comm,
                      &requests[i]),
            "MPI_Irecv");
    }
    auto place = [&result](const PartialImage& piece, const Rect2i& rect) {
      for (int y = rect.y0; y < rect.y1; ++y)
        std::copy_n(&piece.at(rect.x0, y), rect.width(), &result.at(rect.x0, y));
    };
    place(*current, current->rect().intersect(mine));
    statuses.resize(requests.size());
    check(MPI_Waitall(int(requests.size()), requests.data(), statuses.data()), "MPI_Waitall");
    for (size_t i = 0; i < sources.size(); ++i) {
      int bytes = 0;
      MPI_Get_count(&statuses[i], MPI_BYTE, &bytes);
      stats.bytesReceived += uint64_t(bytes);
      const PartialImage piece = unpackPiece(recvBuffers[i].data(), size_t(bytes), width, height, regions[i]);
      place(piece, piece.rect());
    }
  }
  stats.rounds = plan.rounds() + 1;
  stats.seconds = MPI_Wtime() - start;
  return result;
}

}  // namespace worker
