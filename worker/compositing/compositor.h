// Sort-last compositing over MPI, IceT style: every strategy is one row of a
// table, its function (one signature for all) and its plan of messages,
// chosen by the job's farm::Compositing; "auto" is one more row that picks
// by the ranks' nodes, rank count and image size (docs/compositing.md).
//
// Input: each rank's premultiplied partial image (any rect of the frame, maybe
// empty or off screen) and the visibility order of the ranks, front to back.
// Output: the full premultiplied frame at rank 0 of `comm`, equal to the serial
// "over" of the partials in `order` within float rounding (1e-5; 1/255 with
// float16 on the wire); every other rank returns an empty PartialImage. The
// background is not applied here. Collective over `comm`: call it from the one
// thread of each rank that does MPI. Messages use tags [kCompositeTagBase,
// kCompositeTagBase + 64) on `comm`.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "farm/image/image.h"
#include "farm/job/job_spec.h"
#include "worker/compositing/composite_plan.h"

namespace worker {

class SharedImages;  // shared_images.h
class NodeLayout;    // node_layout.h

constexpr int kCompositeTagBase = 0x7600;

struct CompositeOptions {
  farm::Compositing strategy = farm::Compositing::Auto;
  int radixK = 4;                 // largest group size of radix-k
  bool float16 = false;           // float16 pixels on the wire (not used by shared-memory: no wire)
  // Memory the ranks of the communicator share (one node), made by the caller
  // for that communicator: "shared-memory" needs it, and "auto" then takes it.
  SharedImages* shared = nullptr;
  // The nodes of the communicator's ranks, made by the caller for it: where
  // they are several, "auto" composites in two levels, each node's ranks
  // through their shared memory first, then the nodes by messages.
  const NodeLayout* nodes = nullptr;
  // Wait for the other ranks asleep (mpi_waiting.h) even where every rank has
  // a core: for a caller whose CPU time counts, not its wall time (the
  // accuracy estimate's small renders).
  bool waitAsleep = false;
};

struct CompositeStats {
  std::string strategy;          // the strategy that ran ("auto" resolved; "two-level" across nodes)
  std::string withinNode;        // two-level: the strategy within this rank's node ("" for a node of one rank)
  std::string betweenNodes;      //            and between the nodes' leaders
  uint64_t bytesSent = 0;        // by this rank, headers included, gather included
  uint64_t messagesSent = 0;
  uint64_t bytesReceived = 0;
  int rounds = 0;                // exchange rounds + 1 for the gather
  double seconds = 0;            // wall time of the call on this rank
  double packSeconds = 0;        // of which: outgoing pieces (occupied rects, copies, float16)
  double waitSeconds = 0;        //           in MPI waiting for peers: their headers, the end of our sends
  double transferSeconds = 0;    //           in MPI receiving pixels (on one node the receiver copies them,
                                 //           in MPI_Irecv when the send has arrived, else in the wait)
  double compositeSeconds = 0;   //           "over", float16 decoding, clearing uncovered pixels
  double gatherSeconds = 0;      // the final gather to rank 0 (its pack, wait and composite are in the above too)
};

// Leaves the composited frame in `frame` on rank 0 of `comm` (see compositeInto).
using CompositeFunction = void (*)(MPI_Comm comm, const farm::PartialImage& local, const std::vector<int>& order,
                                   const CompositeOptions& options, farm::PartialImage& frame, CompositeStats& stats);

// The messages a strategy sends for `ranks` ranks and a width x height frame
// (what it executes, and what the cost model reads).
using CompositePlanFunction = CompositePlan (*)(int ranks, int width, int height, const CompositeOptions& options);

struct CompositeStrategy {
  farm::Compositing id;
  bool ordered;  // supports ordered (non-commutative "over") compositing
  CompositeFunction function;
  CompositePlanFunction plan;  // nullptr: sends no messages (shared-memory)
  std::string_view summary;
  std::string_view name() const { return farm::toString(id); }  // as in job files
};

const std::vector<CompositeStrategy>& compositeStrategies();
const CompositeStrategy& compositeStrategy(farm::Compositing id);

// The message strategy with the least estimated time in the cost model for
// `ranks` ranks and a width x height frame (the same on every rank).
const CompositeStrategy& cheapestMessageStrategy(int ranks, int width, int height, const CompositeOptions& options);

// What "auto" runs for `ranks` ranks and a width x height frame, by name (as
// CompositeStats has it): "shared-memory" where options.shared is usable (its
// ranks are on one node), "two-level" where options.nodes are several and one
// has more than one rank (each level then chosen the same way), else
// cheapestMessageStrategy's.
std::string_view chooseCompositeStrategy(int ranks, int width, int height, const CompositeOptions& options);

// Runs options.strategy. Throws std::invalid_argument for an order that is
// not a permutation of the ranks of `comm`.
farm::PartialImage composite(MPI_Comm comm, const farm::PartialImage& local, const std::vector<int>& order,
                             const CompositeOptions& options, CompositeStats* stats = nullptr);

// The same, into `frame`: on rank 0 it becomes the full frame, reusing its
// pixels when it already has the frame's size (so a caller that keeps it
// pays no allocation and no clearing per frame); elsewhere it is untouched.
void compositeInto(MPI_Comm comm, const farm::PartialImage& local, const std::vector<int>& order,
                   const CompositeOptions& options, farm::PartialImage& frame, CompositeStats* stats = nullptr);

// The serial reference: front-to-back "over" of `partials` in `order` over a
// full frame. No MPI; used by tests and benchmarks.
farm::PartialImage compositeSerial(const std::vector<farm::PartialImage>& partials, const std::vector<int>& order,
                                   int width, int height);

}  // namespace worker
