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
  Workspace& ws = workspace();
  const bool sleepy = ranksOutnumberCores(comm);

  // The root composites its own final region straight into the frame.
  MutablePixelView frameView;
  if (me == 0) {
    reuseOrMakeFullFrame(frame, width, height);
    frameView = viewOf(frame);
  }

  PixelView current = viewOf(local);  // what this rank holds; no copy until a round composites
  int currentBuffer = -1;             // -1: `local`, else ws.held[i]
  const int lastRound = plan.rounds() - 1;
  for (int r = 0; r <= lastRound; ++r) {
    const PlanRound round = plan.round(myPos, r);
    const int tag = kCompositeTagBase + std::min(r, 62);
    std::vector<Outgoing> out(round.sends.size());
    std::vector<Incoming> in;
    for (const Transfer& t : round.receives) in.emplace_back(order[size_t(t.peer)], t.region);
    // Receives are posted before anything is sent, so no header waits in an
    // unexpected-message queue.
    std::vector<MPI_Request> headers = postHeaders(in, tag, comm);
    for (size_t i = 0; i < round.sends.size(); ++i)
      sendPiece(current, round.sends[i].region, encoding, currentBuffer >= 0, order[size_t(round.sends[i].peer)], tag, comm, out[i],
                ws.buffer(in.size() + i), stats);
    PixelReceives pixels;
    completeHeaders(sleepy, in, headers, stats, [&](size_t i) {
      const PieceHeader& piece = in[i].piece;
      pixels.post(ws.buffer(i).get<uint8_t>(piece.pixelBytes()), int(piece.pixelBytes()), MPI_BYTE, in[i].source,
                  tag, comm);
    });
    pixels.wait(sleepy, stats);

    const double compositeStart = MPI_Wtime();
    std::vector<Source> sources;
    for (size_t i = 0; i < in.size(); ++i) {
      const PieceHeader& p = in[i].piece;
      if (p.rect.empty()) continue;
      Source s{round.receives[i].peer, p.rect, nullptr, nullptr, size_t(p.rect.width())};
      if (p.encoding == PixelEncoding::Float32)
        s.f32 = ws.buffer(i).get<RGBA>(0);
      else
        s.f16 = ws.buffer(i).get<uint16_t>(0);
      sources.push_back(s);
    }
    const PixelView mine = current.sub(round.keep);
    const farm::Rect2i mineOccupied = in.empty() ? mine.rect : occupiedWithin(current, round.keep);
    if (!mineOccupied.empty())
      sources.push_back({myPos, mineOccupied, current.sub(mineOccupied).data, nullptr, current.stride});

    const bool intoFrame = me == 0 && r == lastRound;
    if (in.empty() && !intoFrame) {
      // Nothing arrives (a survivor without a fold-in partner, or a rank that
      // folded): keep holding the same pixels.
      current = mine;
    } else {
      farm::Rect2i bounds;
      for (const Source& s : sources) bounds = bounds.unite(s.rect);
      MutablePixelView target;
      int targetBuffer = -1;
      if (intoFrame) {
        target = frameView.sub(round.keep);
      } else {
        targetBuffer = currentBuffer == 0 ? 1 : 0;
        const farm::Rect2i rect = bounds.intersect(round.keep);
        target = {rect, ws.held[targetBuffer].get<RGBA>(size_t(rect.area())), size_t(rect.width())};
      }
      if (!target.rect.empty()) compositeRows(sources, target, ws.row);
      current = {target.rect, target.data, target.stride};
      currentBuffer = targetBuffer;
    }
    stats.compositeSeconds += MPI_Wtime() - compositeStart;
    // Outgoing pixels may live in the buffer the next round writes: finish the sends.
    std::vector<MPI_Request> sends;
    for (Outgoing& o : out) sends.insert(sends.end(), std::begin(o.requests), std::end(o.requests));
    waitAll(sleepy, sends, stats);
  }

  // Gather: every rank that holds a final region sends it to rank 0, which
  // receives the pixels into their place in the frame.
  const double gatherStart = MPI_Wtime();
  const farm::Rect2i mineFinal = plan.finalRegion(myPos);
  if (me != 0) {
    if (!mineFinal.empty()) {
      Outgoing o;
      sendPiece(current, mineFinal, encoding, currentBuffer >= 0, 0, kGatherTag, comm, o, ws.buffer(0), stats);
      std::vector<MPI_Request> sends(std::begin(o.requests), std::end(o.requests));
      waitAll(sleepy, sends, stats);
    }
  } else {
    if (lastRound < 0) {
      // One rank: the frame is its own image.
      std::vector<Source> sources;
      if (!current.rect.empty()) sources.push_back({0, current.rect, current.data, nullptr, current.stride});
      compositeRows(sources, frameView, ws.row);
    }
    std::vector<Incoming> in;
    for (int pos = 0; pos < ranks; ++pos) {
      const farm::Rect2i region = plan.finalRegion(pos);
      if (pos != myPos && !region.empty()) in.emplace_back(order[size_t(pos)], region);
    }
    std::vector<MPI_Request> headers = postHeaders(in, kGatherTag, comm);
    PixelReceives pixels;
    completeHeaders(sleepy, in, headers, stats, [&](size_t i) {
      const PieceHeader& piece = in[i].piece;
      const farm::Rect2i& rc = piece.rect;
      if (piece.encoding == PixelEncoding::Float16) {
        pixels.post(ws.buffer(i).get<uint8_t>(piece.pixelBytes()), int(piece.pixelBytes()), MPI_BYTE, in[i].source,
                    kGatherTag, comm);
        return;
      }
      const MutablePixelView place = frameView.sub(rc);
      if (place.contiguous()) {
        pixels.post(place.data, int(piece.pixelBytes()), MPI_BYTE, in[i].source, kGatherTag, comm);
        return;
      }
      MPI_Datatype rows;  // the rect's rows inside the frame
      MPI_Type_vector(rc.height(), rc.width() * 4, width * 4, MPI_FLOAT, &rows);
      MPI_Type_commit(&rows);
      pixels.owned.push_back(rows);
      pixels.post(place.data, 1, rows, in[i].source, kGatherTag, comm);
    });
    // While the pixels arrive: clear what no piece covers.
    const double clearStart = MPI_Wtime();
    for (const Incoming& c : in) {
      const farm::Rect2i& rc = c.piece.rect;
      for (int y = c.region.y0; y < c.region.y1; ++y) {
        RGBA* row = frameView.at(c.region.x0, y);
        if (rc.empty() || y < rc.y0 || y >= rc.y1) {
          clearRow(row, size_t(c.region.width()));
          continue;
        }
        clearRow(row, size_t(rc.x0 - c.region.x0));
        clearRow(frameView.at(rc.x1, y), size_t(c.region.x1 - rc.x1));
      }
    }
    stats.compositeSeconds += MPI_Wtime() - clearStart;
    pixels.wait(sleepy, stats);
    const double decodeStart = MPI_Wtime();
    for (size_t i = 0; i < in.size(); ++i) {
      const PieceHeader& p = in[i].piece;
      if (p.rect.empty() || p.encoding != PixelEncoding::Float16) continue;
      const uint16_t* src = ws.buffer(i).get<uint16_t>(0);
      for (int y = p.rect.y0; y < p.rect.y1; ++y, src += 4 * size_t(p.rect.width()))
        halfRowToFloat(src, frameView.at(p.rect.x0, y), size_t(p.rect.width()));
    }
    stats.compositeSeconds += MPI_Wtime() - decodeStart;
  }
  stats.rounds = plan.rounds() + 1;
  const double end = MPI_Wtime();
  stats.gatherSeconds = end - gatherStart;
  stats.seconds = end - start;
}

}  // namespace worker
