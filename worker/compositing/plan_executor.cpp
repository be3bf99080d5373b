#include "worker/compositing/plan_executor.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "worker/compositing/composite_rows.h"
#include "worker/compositing/mpi_waiting.h"
#include "worker/compositing/pixel_rows.h"
#include "worker/compositing/pixel_view.h"
#include "worker/compositing/scratch.h"
#include "worker/compositing/wire_format.h"

namespace worker {

using farm::PartialImage;
using farm::RGBA;

namespace {

constexpr int kGatherTag = kCompositeTagBase + 63;

// Buffers kept from one call to the next on the thread that does MPI, so a
// frame costs no allocation and no page faults.
struct Workspace {
  Scratch held[2];              // what this rank holds between rounds
  std::vector<Scratch> pixels;  // received (and packed outgoing) pixels
  Scratch row;                  // one decoded float16 row
  Scratch& buffer(size_t i) {
    if (pixels.size() <= i) pixels.resize(i + 1);
    return pixels[i];
  }
};

Workspace& workspace() {
  thread_local Workspace w;
  return w;
}

// An outgoing piece: header and (for a non-empty rect) pixels, straight from
// the image when they are one block of float32, else packed into `scratch`.
struct Outgoing {
  uint8_t header[kPieceHeaderBytes];
  MPI_Request requests[2] = {MPI_REQUEST_NULL, MPI_REQUEST_NULL};
};

// `ours`: the image lives in the workspace (huge pages). Else it is the
// caller's partial, in 4 KiB pages, and copying the piece into huge pages
// here costs less than the peer's pinning of those pages page by page.
void sendPiece(const PixelView& image, const farm::Rect2i& region, PixelEncoding encoding, bool ours, int dest,
               int tag, MPI_Comm comm, Outgoing& out, Scratch& scratch, CompositeStats& stats) {
  const double start = MPI_Wtime();
  const PieceHeader h{occupiedWithin(image, region), encoding};
  writeHeader(h, out.header);
  const void* pixels = nullptr;
  if (!h.rect.empty()) {
    const PixelView piece = image.sub(h.rect);
    if (encoding == PixelEncoding::Float32 && piece.contiguous() && ours) {
      pixels = piece.data;
    } else {
      uint8_t* packed = scratch.get<uint8_t>(h.pixelBytes());
      packPixels(image, h.rect, encoding, packed);
      pixels = packed;
    }
  }
  stats.packSeconds += MPI_Wtime() - start;
  const Timed sending(stats.waitSeconds);
  checkMpi(MPI_Isend(out.header, int(kPieceHeaderBytes), MPI_BYTE, dest, tag, comm, &out.requests[0]), "MPI_Isend");
  if (pixels)
    checkMpi(MPI_Isend(pixels, int(h.pixelBytes()), MPI_BYTE, dest, tag, comm, &out.requests[1]), "MPI_Isend");
  stats.bytesSent += kPieceHeaderBytes + h.pixelBytes();
  ++stats.messagesSent;
}

// An incoming piece: the header first, then its pixels where the caller puts them.
struct Incoming {
  Incoming(int source, farm::Rect2i region) : source(source), region(region) {}
  int source;           // rank
  farm::Rect2i region;  // where its rect must lie
  uint8_t header[kPieceHeaderBytes] = {};
  PieceHeader piece;
};

// Receives of pixels in flight, with what each must turn out to be.
struct PixelReceives {
  std::vector<MPI_Request> requests;
  std::vector<MPI_Datatype> types;  // the receive's datatype
  std::vector<int> counts;          // of that datatype
  std::vector<MPI_Datatype> owned;  // committed here, freed after the wait

  void post(void* buffer, int count, MPI_Datatype type, int source, int tag, MPI_Comm comm) {
    requests.push_back(MPI_REQUEST_NULL);
    types.push_back(type);
    counts.push_back(count);
    checkMpi(MPI_Irecv(buffer, count, type, source, tag, comm, &requests.back()), "MPI_Irecv");
  }
  void wait(bool sleepy, CompositeStats& stats) {
    std::vector<MPI_Status> statuses(requests.size());
    {
      const Timed receiving(stats.transferSeconds);
      waitAllRequests(sleepy, requests, statuses.data());
    }
    for (size_t i = 0; i < statuses.size(); ++i) {
      int n = 0;
      MPI_Get_count(&statuses[i], types[i], &n);
      if (n != counts[i]) throw std::runtime_error("compositing: pixels of a piece do not match its header");
    }
    for (MPI_Datatype& t : owned) MPI_Type_free(&t);
    owned.clear();
  }
};

void waitAll(bool sleepy, std::vector<MPI_Request>& requests, CompositeStats& stats) {
  const Timed waiting(stats.waitSeconds);
  waitAllRequests(sleepy, requests, MPI_STATUSES_IGNORE);
}

std::vector<MPI_Request> postHeaders(std::vector<Incoming>& in, int tag, MPI_Comm comm) {
  std::vector<MPI_Request> headers(in.size(), MPI_REQUEST_NULL);
  for (size_t i = 0; i < in.size(); ++i)
    checkMpi(MPI_Irecv(in[i].header, int(kPieceHeaderBytes), MPI_BYTE, in[i].source, tag, comm, &headers[i]),
          "MPI_Irecv");
  return headers;
}

// Waits for the headers of `in` and, as each arrives, lets `postPixels(i)`
// post the receive of its pixels; returns when every header has arrived.
template <class PostPixels>
void completeHeaders(bool sleepy, std::vector<Incoming>& in, std::vector<MPI_Request>& headers, CompositeStats& stats,
                     PostPixels postPixels) {
  for (size_t done = 0; done < in.size(); ++done) {
    int i = MPI_UNDEFINED;
    MPI_Status status;
    {
      const Timed waiting(stats.waitSeconds);
      waitUntil(sleepy, [&] {
        int flag = 0;
        checkMpi(MPI_Testany(int(headers.size()), headers.data(), &i, &flag, &status), "MPI_Testany");
        return flag != 0;
      });
    }
    int bytes = 0;
    MPI_Get_count(&status, MPI_BYTE, &bytes);
    Incoming& c = in[size_t(i)];
    c.piece = readHeader(c.header, size_t(bytes), c.region);
    stats.bytesReceived += kPieceHeaderBytes + c.piece.pixelBytes();
    // Posting a receive whose send has arrived may copy all of its pixels there and then.
    const Timed posting(stats.transferSeconds);
    if (!c.piece.rect.empty()) postPixels(size_t(i));
  }
}

// One rank's part in the exchange: what every step below needs.
struct Exchange {
  MPI_Comm comm;
  const std::vector<int>& order;  // position -> rank
  int myPos;
  PixelEncoding encoding;
  bool sleepy;  // more ranks than cores: wait by sleeping, not spinning
  Workspace& ws;
  CompositeStats& stats;
};

// What this rank holds between rounds: the caller's partial at first (no
// copy until a round composites), then one of the workspace's two buffers.
struct Held {
  PixelView pixels;
  int buffer = -1;  // -1: the caller's partial, else ws.held[buffer]
  bool ours() const { return buffer >= 0; }
};

void finishSends(const Exchange& x, std::vector<Outgoing>& out) {
  std::vector<MPI_Request> sends;
  for (Outgoing& o : out) sends.insert(sends.end(), std::begin(o.requests), std::end(o.requests));
  waitAll(x.sleepy, sends, x.stats);
}

// The pieces received this round and this rank's own occupied part of the
// region it keeps, composited into a buffer it owns (or, on rank 0's last
// round, into the frame: `finalTarget`).
Held compositeRound(const Exchange& x, const PlanRound& round, const std::vector<Incoming>& in, const Held& held,
                    const MutablePixelView* finalTarget) {
  std::vector<Source> sources;
  for (size_t i = 0; i < in.size(); ++i) {
    const PieceHeader& p = in[i].piece;
    if (p.rect.empty()) continue;
    Source s{round.receives[i].peer, p.rect, nullptr, nullptr, size_t(p.rect.width())};
    if (p.encoding == PixelEncoding::Float32)
      s.f32 = x.ws.buffer(i).get<RGBA>(0);
    else
      s.f16 = x.ws.buffer(i).get<uint16_t>(0);
    sources.push_back(s);
  }
  const PixelView mine = held.pixels.sub(round.keep);
  const farm::Rect2i mineOccupied = in.empty() ? mine.rect : occupiedWithin(held.pixels, round.keep);
  if (!mineOccupied.empty())
    sources.push_back({x.myPos, mineOccupied, held.pixels.sub(mineOccupied).data, nullptr, held.pixels.stride});

  // Nothing arrives (a survivor without a fold-in partner, or a rank that
  // folded): keep holding the same pixels.
  if (in.empty() && !finalTarget) return {mine, held.buffer};
  MutablePixelView target;
  int targetBuffer = -1;
  if (finalTarget) {
    target = finalTarget->sub(round.keep);
  } else {
    farm::Rect2i bounds;
    for (const Source& s : sources) bounds = bounds.unite(s.rect);
    targetBuffer = held.buffer == 0 ? 1 : 0;
    const farm::Rect2i rect = bounds.intersect(round.keep);
    target = {rect, x.ws.held[targetBuffer].get<RGBA>(size_t(rect.area())), size_t(rect.width())};
  }
  if (!target.rect.empty()) compositeRows(sources, target, x.ws.row);
  return {{target.rect, target.data, target.stride}, targetBuffer};
}

// One round of the plan: send the pieces this rank gives away, receive those
// of the region it keeps, composite them over its own.
Held runRound(const Exchange& x, const PlanRound& round, int tag, const Held& held,
              const MutablePixelView* finalTarget) {
  std::vector<Outgoing> out(round.sends.size());
  std::vector<Incoming> in;
  for (const Transfer& t : round.receives) in.emplace_back(x.order[size_t(t.peer)], t.region);
  // Receives are posted before anything is sent, so no header waits in an
  // unexpected-message queue.
  std::vector<MPI_Request> headers = postHeaders(in, tag, x.comm);
  for (size_t i = 0; i < round.sends.size(); ++i)
    sendPiece(held.pixels, round.sends[i].region, x.encoding, held.ours(), x.order[size_t(round.sends[i].peer)], tag,
              x.comm, out[i], x.ws.buffer(in.size() + i), x.stats);
  PixelReceives pixels;
  completeHeaders(x.sleepy, in, headers, x.stats, [&](size_t i) {
    const PieceHeader& piece = in[i].piece;
    pixels.post(x.ws.buffer(i).get<uint8_t>(piece.pixelBytes()), int(piece.pixelBytes()), MPI_BYTE, in[i].source,
                tag, x.comm);
  });
  pixels.wait(x.sleepy, x.stats);

  const double compositeStart = MPI_Wtime();
  const Held next = compositeRound(x, round, in, held, finalTarget);
  x.stats.compositeSeconds += MPI_Wtime() - compositeStart;
  // Outgoing pixels may live in the buffer the next round writes: finish the sends.
  finishSends(x, out);
  return next;
}

// The gather, on a rank other than 0: its final region, if any, to rank 0.
void sendFinalRegion(const Exchange& x, const farm::Rect2i& region, const Held& held) {
  if (region.empty()) return;
  std::vector<Outgoing> out(1);
  sendPiece(held.pixels, region, x.encoding, held.ours(), 0, kGatherTag, x.comm, out[0], x.ws.buffer(0), x.stats);
  finishSends(x, out);
}

// Pixels of each gathered region that its piece does not cover (they were
// transparent at the sender) become transparent in the frame.
void clearUncovered(const std::vector<Incoming>& in, const MutablePixelView& frame) {
  for (const Incoming& c : in) {
    const farm::Rect2i& rc = c.piece.rect;
    for (int y = c.region.y0; y < c.region.y1; ++y) {
      RGBA* row = frame.at(c.region.x0, y);
      if (rc.empty() || y < rc.y0 || y >= rc.y1) {
        clearRow(row, size_t(c.region.width()));
        continue;
      }
      clearRow(row, size_t(rc.x0 - c.region.x0));
      clearRow(frame.at(rc.x1, y), size_t(c.region.x1 - rc.x1));
    }
  }
}

// The gather on rank 0: every other rank's final region, float32 pixels
// received straight into their place in the frame, float16 ones decoded there.
void gatherIntoFrame(const Exchange& x, const CompositePlan& plan, const Held& held, const MutablePixelView& frame) {
  if (plan.rounds() == 0) {
    // One rank: the frame is its own image.
    std::vector<Source> sources;
    if (!held.pixels.rect.empty()) sources.push_back({0, held.pixels.rect, held.pixels.data, nullptr, held.pixels.stride});
    compositeRows(sources, frame, x.ws.row);
  }
  std::vector<Incoming> in;
  for (int pos = 0; pos < plan.ranks(); ++pos) {
    const farm::Rect2i region = plan.finalRegion(pos);
    if (pos != x.myPos && !region.empty()) in.emplace_back(x.order[size_t(pos)], region);
  }
  std::vector<MPI_Request> headers = postHeaders(in, kGatherTag, x.comm);
  PixelReceives pixels;
  completeHeaders(x.sleepy, in, headers, x.stats, [&](size_t i) {
    const PieceHeader& piece = in[i].piece;
    const farm::Rect2i& rc = piece.rect;
    if (piece.encoding == PixelEncoding::Float16) {
      pixels.post(x.ws.buffer(i).get<uint8_t>(piece.pixelBytes()), int(piece.pixelBytes()), MPI_BYTE, in[i].source,
                  kGatherTag, x.comm);
      return;
    }
    const MutablePixelView place = frame.sub(rc);
    if (place.contiguous()) {
      pixels.post(place.data, int(piece.pixelBytes()), MPI_BYTE, in[i].source, kGatherTag, x.comm);
      return;
    }
    MPI_Datatype rows;  // the rect's rows inside the frame
    MPI_Type_vector(rc.height(), rc.width() * 4, int(frame.stride) * 4, MPI_FLOAT, &rows);
    MPI_Type_commit(&rows);
    pixels.owned.push_back(rows);
    pixels.post(place.data, 1, rows, in[i].source, kGatherTag, x.comm);
  });
  // While the pixels arrive: clear what no piece covers.
  const double clearStart = MPI_Wtime();
  clearUncovered(in, frame);
  x.stats.compositeSeconds += MPI_Wtime() - clearStart;
  pixels.wait(x.sleepy, x.stats);
  const double decodeStart = MPI_Wtime();
  for (size_t i = 0; i < in.size(); ++i) {
    const PieceHeader& p = in[i].piece;
    if (p.rect.empty() || p.encoding != PixelEncoding::Float16) continue;
    const uint16_t* src = x.ws.buffer(i).get<uint16_t>(0);
    for (int y = p.rect.y0; y < p.rect.y1; ++y, src += 4 * size_t(p.rect.width()))
      halfRowToFloat(src, frame.at(p.rect.x0, y), size_t(p.rect.width()));
  }
  x.stats.compositeSeconds += MPI_Wtime() - decodeStart;
}

void checkFits(const CompositePlan& plan, int ranks, const PartialImage& local) {
  if (plan.ranks() != ranks) throw std::invalid_argument("compositing: plan is for another rank count");
  if (local.width() != plan.width() || local.height() != plan.height())
    throw std::invalid_argument("compositing: partial image is " + std::to_string(local.width()) + "x" +
                                std::to_string(local.height()) + ", frame is " + std::to_string(plan.width()) + "x" +
                                std::to_string(plan.height()));
}

}  // namespace

void reuseOrMakeFullFrame(PartialImage& frame, int width, int height) {
  if (!(frame.width() == width && frame.height() == height && frame.rect() == farm::Rect2i{0, 0, width, height}))
    frame = PartialImage::full(width, height);
}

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

void executePlan(const CompositePlan& plan, MPI_Comm comm, const PartialImage& local, const std::vector<int>& order,
                 const CompositeOptions& options, PartialImage& frame, CompositeStats& stats) {
  const double start = MPI_Wtime();
  int ranks = 0, me = 0;
  MPI_Comm_size(comm, &ranks);
  MPI_Comm_rank(comm, &me);
  checkFits(plan, ranks, local);
  const std::vector<int> position = positionsOf(order, ranks);
  stats = {};
  stats.strategy = plan.name();
  const Exchange x{comm,
                   order,
                   position[size_t(me)],
                   options.float16 ? PixelEncoding::Float16 : PixelEncoding::Float32,
                   options.waitAsleep || ranksOutnumberCores(comm),
                   workspace(),
                   stats};

  // The root composites its own final region straight into the frame.
  MutablePixelView frameView;
  if (me == 0) {
    reuseOrMakeFullFrame(frame, plan.width(), plan.height());
    frameView = viewOf(frame);
  }
  Held held{viewOf(local), -1};
  const int lastRound = plan.rounds() - 1;
  for (int r = 0; r <= lastRound; ++r)
    held = runRound(x, plan.round(x.myPos, r), kCompositeTagBase + std::min(r, 62), held,
                    me == 0 && r == lastRound ? &frameView : nullptr);

  const double gatherStart = MPI_Wtime();
  if (me == 0)
    gatherIntoFrame(x, plan, held, frameView);
  else
    sendFinalRegion(x, plan.finalRegion(x.myPos), held);
  stats.rounds = plan.rounds() + 1;
  const double end = MPI_Wtime();
  stats.gatherSeconds = end - gatherStart;
  stats.seconds = end - start;
}

}  // namespace worker
