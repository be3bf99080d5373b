// The SIMD path of the ray caster: the rays of a tile marched in packets, one
// ray per lane (packet_marcher-inl.h), on the best instruction set of this CPU,
// chosen at run time. One build runs on any x86-64; the default build has no
// -march flag. Images equal the scalar reference (marcher.h) within float
// rounding: docs/rendering.md, "SIMD packets".
#pragma once

#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/render/camera.h"
#include "farm/render/marcher.h"
#include "farm/render/packet_tables.h"

namespace farm::simd {

// The instruction sets packets are compiled for that this CPU runs, best
// first: "AVX3" (AVX-512), "AVX2", "SSE4". Empty on a CPU without SSE4.
std::vector<std::string> targets();
// The one packets run on: the best of targets(), or the one named by
// useTarget() or the environment variable VOLFARM_SIMD_TARGET; "" when none
// (then the scalar marcher renders).
std::string target();
// Runs packets on `name` (one of targets(); "" for the best). For tests and
// benchmarks; not while a frame renders. Throws on a name not in targets().
void useTarget(const std::string& name);

// True when packets can render a frame: a target is there, the pools of the
// volume (the larger step's `storedBricks`) are addressable by 32-bit offsets (below 2^31 floats, 8 GiB) and a
// ray's pieces are countable in 32 bits at this step.
bool fits(size_t storedBricks, const VolumeInfo& info, float worldStep);

// The models packets are compiled for: colour images (point or pre-integrated,
// shaded or not) and opacity maps. Not shadows, and no marcher with surfaces
// (Marcher<.., true>): those frames are rendered by the scalar marcher.
// Clip planes and cut-aways are marched in packets (a lane per ray, span by span).
template <class Model>
inline constexpr bool kPackets = false;
template <class C, bool kShade>
inline constexpr bool kPackets<march::ColorModel<C, kShade, false>> = true;
template <class C, bool kDepth>
inline constexpr bool kPackets<march::MapsModel<C, kDepth>> = true;

// One frame of one renderer in packets. For the BrickDda and None skipping
// (m.intervals must be null) and a volume that fits().
template <class Access, class Model>
class Packets {
 public:
  // Builds the frame's tables (packet_tables.h); `m` must outlive this.
  explicit Packets(const march::Marcher<Access, Model>& m);
  // Marches the rays through the pixels of `tile` as Marcher::march does:
  // rays[i] (row-major over the tile, initialised by the caller) gets the
  // accumulators of pixel i's ray. Thread-safe.
  void marchTile(const Camera& camera, Vec3f voxelZero, const Rect2i& tile, typename Model::Ray* rays,
                 RenderStats& stats) const;

 private:
  const march::Marcher<Access, Model>& m_;
  PacketTables tables_;
};

}  // namespace farm::simd
