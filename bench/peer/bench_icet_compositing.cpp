// volfarm's compositing against IceT's (ParaView 5.11's IceT 2.2, Debian's
// paraview-dev), on the same ranks in one run: every rank makes the partial
// image of bench_compositing's scene (bench/compositing_scene.h), and the
// frames of every volfarm strategy and every IceT single-image strategy are
// composited in turn, frame after frame (round-robin, so that the machine's
// load falls on all of them alike), with the same visibility order:
// IceT's ordered blend (ICET_COMPOSITE_MODE_BLEND, premultiplied "over",
// icetCompositeOrder). Before timing, rank 0 checks each frame against the
// serial "over" of all the partials (compositeSerial) and against volfarm's
// `auto` frame: the largest difference of a channel, in units of 1/255.
//
// Times are the slowest rank's wall time of one call (volfarm's
// compositeInto, IceT's icetCompositeImage), both ending with the frame on
// rank 0; IceT's input is its own full-frame colour buffer with the partial's
// rect as the valid viewport (as a renderer hands IceT its buffer), filled
// before timing.
//
//   mpirun -np 2 build/release/bench/bench_icet_compositing [--repeat 20] [--full-frame]
//   bench/peer/compare_icet.sh (installs paraview-dev if missing; one node and simulated nodes)
#include <CLI/CLI.hpp>
#include <IceT.h>
#include <IceTMPI.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "bench/bench_report.h"
#include "bench/compositing_scene.h"
#include "farm/job/job_spec.h"
#include "worker/compositing/compositor.h"
#include "worker/compositing/node_layout.h"
#include "worker/compositing/shared_images.h"

namespace {

struct Variant {
  std::string label;
  bool icet = false;
  // volfarm
  std::string strategy;
  int k = 4;
  bool float16 = false;
  // IceT
  IceTEnum singleImage = ICET_SINGLE_IMAGE_STRATEGY_AUTOMATIC;
  bool ubyte = false;
  // measured
  std::vector<double> times;
  double bytesOut = 0;        // the busiest rank's, in the last frame
  double errorSerial = 0;     // largest channel difference to the serial composite, x 255
  double errorVolfarm = 0;    // ... to volfarm's auto frame, x 255
  std::string ran;            // what auto or IceT's automatic chose
  std::vector<std::vector<double>> splits;  // rank 0's split of each frame, ms
};

// Where rank 0's time of a frame went, as each library counts it.
const char* const kVolfarmSplit = "pack / wait / transfer / composite, gather";
const char* const kIceTSplit = "read / compress / blend / collect, total";

// The frame on rank 0 as premultiplied float RGBA, row-major, w x h.
using FrameFloats = std::vector<float>;

FrameFloats floatsOf(const farm::PartialImage& frame, int w, int h) {
  FrameFloats out(size_t(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const farm::RGBA p = frame.get(x, y);
      float* o = &out[(size_t(y) * w + x) * 4];
      o[0] = p.r, o[1] = p.g, o[2] = p.b, o[3] = p.a;
    }
  return out;
}

double maxDifference255(const FrameFloats& a, const FrameFloats& b) {
  if (a.size() != b.size()) return 1e9;
  double most = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = std::fabs(double(a[i]) - double(b[i]));
    if (!(d <= most)) most = std::isnan(d) ? 1e9 : d;
  }
  return most * 255.0;
}

class IceTPeer {
 public:
  IceTPeer(int w, int h, const farm::PartialImage& local, const std::vector<int>& order)
      : w_(w), h_(h), floats_(size_t(w) * h * 4, 0.0f), bytes_(size_t(w) * h * 4, 0) {
    communicator_ = icetCreateMPICommunicator(MPI_COMM_WORLD);
    context_ = icetCreateContext(communicator_);
    icetDiagnostics(ICET_DIAG_ERRORS | ICET_DIAG_ALL_NODES);
    icetResetTiles();
    icetAddTile(0, 0, w, h, 0);  // one tile, displayed (collected) on rank 0
    icetPhysicalRenderSize(w, h);
    icetSetDepthFormat(ICET_IMAGE_DEPTH_NONE);
    icetCompositeMode(ICET_COMPOSITE_MODE_BLEND);
    icetEnable(ICET_ORDERED_COMPOSITE);
    icetEnable(ICET_COLLECT_IMAGES);
    const std::vector<IceTInt> ranks(order.begin(), order.end());
    icetCompositeOrder(ranks.data());  // front to back
    icetStrategy(ICET_STRATEGY_REDUCE);  // ParaView's default; with one tile it runs the single-image strategy
    icetBoundingBoxd(-1, 1, -1, 1, -1, 1);  // with identity matrices: the whole viewport may hold geometry
    const farm::Rect2i r = local.rect();
    viewport_[0] = r.x0, viewport_[1] = r.y0, viewport_[2] = r.width(), viewport_[3] = r.height();
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) {
        const farm::RGBA p = local.at(x, y);
        const size_t i = (size_t(y) * w + x) * 4;
        const float c[4] = {p.r, p.g, p.b, p.a};
        for (int j = 0; j < 4; ++j) {
          floats_[i + size_t(j)] = c[j];
          bytes_[i + size_t(j)] = uint8_t(std::lround(std::clamp(c[j], 0.0f, 1.0f) * 255.0f));
        }
      }
  }
  ~IceTPeer() {
    icetDestroyContext(context_);
    icetDestroyMPICommunicator(communicator_);
  }
  IceTPeer(const IceTPeer&) = delete;
  IceTPeer& operator=(const IceTPeer&) = delete;

  // One frame; on rank 0 the image (valid until the next IceT call).
  IceTImage composite(const Variant& v) {
    icetSetColorFormat(v.ubyte ? ICET_IMAGE_COLOR_RGBA_UBYTE : ICET_IMAGE_COLOR_RGBA_FLOAT);
    icetSingleImageStrategy(v.singleImage);
    static const IceTDouble identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    const IceTFloat background[4] = {0, 0, 0, 0};
    const IceTVoid* colour = v.ubyte ? static_cast<const IceTVoid*>(bytes_.data()) : floats_.data();
    return icetCompositeImage(colour, nullptr, viewport_, identity, identity, background);
  }

  FrameFloats floatsOf(const IceTImage& image) const {
    FrameFloats out(size_t(w_) * h_ * 4);
    if (icetImageIsNull(image) || icetImageGetWidth(image) != w_ || icetImageGetHeight(image) != h_) return {};
    icetImageCopyColorf(image, out.data(), ICET_IMAGE_COLOR_RGBA_FLOAT);
    return out;
  }

 private:
  int w_, h_;
  FrameFloats floats_;
  std::vector<uint8_t> bytes_;
  IceTInt viewport_[4] = {0, 0, 0, 0};
  IceTCommunicator communicator_ = nullptr;
  IceTContext context_{};
};

std::vector<Variant> variants(bool withUbyte) {
  std::vector<Variant> v;
  const auto ours = [&](std::string label, std::string strategy, int k, bool f16) {
    Variant x;
    x.label = std::move(label), x.strategy = std::move(strategy), x.k = k, x.float16 = f16;
    v.push_back(x);
  };
  const auto theirs = [&](std::string label, IceTEnum s, bool ubyte) {
    Variant x;
    x.label = std::move(label), x.icet = true, x.singleImage = s, x.ubyte = ubyte;
    v.push_back(x);
  };
  ours("volfarm auto", "auto", 4, false);  // first: the frame the others are checked against
  ours("volfarm binary-swap", "binary-swap", 2, false);
  ours("volfarm radix-k k=4", "radix-k", 4, false);
  ours("volfarm direct-send", "direct-send", 0, false);
  theirs("IceT bswap", ICET_SINGLE_IMAGE_STRATEGY_BSWAP, false);
  theirs("IceT radix-k", ICET_SINGLE_IMAGE_STRATEGY_RADIXK, false);
  theirs("IceT radix-kr", ICET_SINGLE_IMAGE_STRATEGY_RADIXKR, false);
  theirs("IceT tree", ICET_SINGLE_IMAGE_STRATEGY_TREE, false);
  theirs("IceT automatic", ICET_SINGLE_IMAGE_STRATEGY_AUTOMATIC, false);
  if (withUbyte) {
    ours("volfarm auto float16", "auto", 4, true);
    theirs("IceT radix-k ubyte", ICET_SINGLE_IMAGE_STRATEGY_RADIXK, true);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int me = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  CLI::App app{"volfarm's compositing against IceT's, on the same ranks"};
  std::string sizesText = "1024x1024,1920x1080";
  int repeat = 20;
  bool fullFrame = false, noUbyte = false;
  app.add_option("--sizes", sizesText, "frame sizes, WxH[,WxH...]");
  app.add_option("--repeat", repeat, "timed frames of each variant (round-robin)");
  app.add_flag("--full-frame", fullFrame, "every partial covers the whole frame (worst case)");
  app.add_flag("--no-ubyte", noUbyte, "leave out the 8-bit rows (volfarm float16, IceT RGBA ubyte)");
  if (const auto rc = bench::parseOrFinalize(app, argc, argv)) return *rc;
  if (ranks < 2) {
    if (me == 0) std::fprintf(stderr, "bench_icet_compositing: run it under mpirun with 2 ranks or more\n");
    MPI_Finalize();
    return 2;
  }

  {
    const worker::NodeLayout layout(MPI_COMM_WORLD);
    worker::SharedImages space(MPI_COMM_WORLD);
    if (me == 0) {
      std::printf("volfarm against IceT %s, P = %d, %s partials, slowest rank's ms per frame over %d frames of each "
                  "(round-robin); load average %s\n",
                  ICET_VERSION, ranks, fullFrame ? "full-frame" : "overlapping column-band", repeat,
                  bench::loadAverage().c_str());
      std::printf("nodes:");
      for (int n = 0; n < layout.nodes(); ++n)
        std::printf(" %s (%zu rank%s)", layout.nodeName(n).c_str(), layout.ranksOn(n).size(),
                    layout.ranksOn(n).size() > 1 ? "s" : "");
      std::printf("\nerror: the largest channel difference on rank 0, x 255, to the serial \"over\" of all partials "
                  "and to volfarm auto's frame\n");
      std::printf("split: rank 0's ms in the fastest frame, volfarm's %s; IceT's %s (its own timers)\n",
                  kVolfarmSplit, kIceTSplit);
      std::printf("%-10s %2s  %-24s %-16s %9s %9s %8s %9s %9s   %s\n", "size", "P", "compositor", "ran", "median ms",
                  "best ms", "MB out", "err ser", "err auto", "split");
    }
    for (const bench::FrameSize& s : bench::parseSizes(sizesText)) {
      const farm::PartialImage local = bench::syntheticPartial(s.w, s.h, me, ranks, fullFrame);
      const std::vector<int> order = bench::benchOrder(layout, ranks);
      FrameFloats serial;
      if (me == 0) {  // the real thing: every rank's partial, over in order, on one rank
        std::vector<farm::PartialImage> all;
        for (int r = 0; r < ranks; ++r) all.push_back(bench::syntheticPartial(s.w, s.h, r, ranks, fullFrame));
        serial = floatsOf(worker::compositeSerial(all, order, s.w, s.h), s.w, s.h);
      }
      IceTPeer icet(s.w, s.h, local, order);
      std::vector<Variant> vs = variants(!noUbyte);
      farm::PartialImage frame;  // kept from frame to frame, as farm-render keeps it
      FrameFloats autoFrame;
      const auto runOnce = [&](Variant& v, bool check) {
        MPI_Barrier(MPI_COMM_WORLD);
        const double t0 = MPI_Wtime();
        double bytes = 0;
        FrameFloats got;
        if (v.icet) {
          const IceTImage image = icet.composite(v);
          const double t = MPI_Wtime() - t0;
          IceTInt sent = 0;
          icetGetIntegerv(ICET_BYTES_SENT, &sent);
          bytes = double(sent);
          std::vector<double> split;
          for (IceTEnum e : {ICET_BUFFER_READ_TIME, ICET_COMPRESS_TIME, ICET_BLEND_TIME, ICET_COLLECT_TIME,
                             ICET_TOTAL_DRAW_TIME}) {
            IceTDouble x = 0;
            icetGetDoublev(e, &x);
            split.push_back(x * 1e3);
          }
          v.splits.push_back(split);
          if (check && me == 0) got = icet.floatsOf(image);
          if (check) v.ran = icetGetSingleImageStrategyName();
          v.times.push_back(t);
        } else {
          worker::CompositeOptions o;
          o.strategy = farm::compositingByName().at(v.strategy);
          o.radixK = v.k;
          o.float16 = v.float16;
          if (v.strategy == "auto") {  // as farm-render: shared memory on one node, two levels across nodes
            o.shared = space.usable() ? &space : nullptr;
            o.nodes = layout.spansNodes() ? &layout : nullptr;
          }
          worker::CompositeStats stats;
          worker::compositeInto(MPI_COMM_WORLD, local, order, o, frame, &stats);
          v.times.push_back(MPI_Wtime() - t0);
          bytes = double(stats.bytesSent);
          v.splits.push_back({stats.packSeconds * 1e3, stats.waitSeconds * 1e3, stats.transferSeconds * 1e3,
                              stats.compositeSeconds * 1e3, stats.gatherSeconds * 1e3});
          if (check) {
            const std::string within = stats.withinNode == "shared-memory" ? "shm" : stats.withinNode;
            v.ran = stats.strategy == "two-level" ? within + "+" + stats.betweenNodes : stats.strategy;
            if (me == 0) got = floatsOf(frame, s.w, s.h);
          }
        }
        double slowest = 0, most = 0;
        MPI_Allreduce(&v.times.back(), &slowest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        MPI_Allreduce(&bytes, &most, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        v.times.back() = slowest;
        v.bytesOut = most;
        if (check && me == 0) {
          if (v.label == "volfarm auto") autoFrame = got;
          v.errorSerial = maxDifference255(got, serial);
          v.errorVolfarm = maxDifference255(got, autoFrame);
        }
      };
      for (Variant& v : vs) runOnce(v, true);  // warm-up and check
      for (Variant& v : vs) v.times.clear(), v.splits.clear();
      for (int i = 0; i < repeat; ++i)
        for (Variant& v : vs) runOnce(v, false);
      if (me == 0)
        for (const Variant& v : vs) {
          const size_t fastest = size_t(std::min_element(v.times.begin(), v.times.end()) - v.times.begin());
          const std::vector<double>& f = v.splits[fastest];
          std::printf("%4dx%-5d %2d  %-24s %-16s %9.2f %9.2f %8.2f %9.3f %9.3f   %.2f / %.2f / %.2f / %.2f, %.2f\n",
                      s.w, s.h, ranks, v.label.c_str(), v.ran.c_str(), bench::median(v.times) * 1e3,
                      v.times[fastest] * 1e3, v.bytesOut / 1e6, v.errorSerial, v.errorVolfarm, f[0], f[1], f[2], f[3],
                      f[4]);
        }
    }
    if (me == 0) std::printf("load average after: %s\n", bench::loadAverage().c_str());
  }
  MPI_Finalize();
  return 0;
}
