// The inner loop's widths, chosen per frame: the scalar reference (width 1)
// and the SIMD packets of 4, 8 or 16 lanes on the instruction sets this CPU
// runs (SSE4, AVX2, AVX3 = AVX-512), all instances of one loop
// (packet_marcher-inl.h). One build runs on any x86-64; the default build
// has no -march flag. docs/rendering.md, "The inner loop".
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/render/camera.h"
#include "farm/render/march_frame.h"
#include "farm/render/packet_tables.h"
#include "farm/render/pipelines.h"

namespace farm::simd {

// The marchers, by index: 0 the scalar reference, then the vector targets.
constexpr int kScalar = 0, kSSE4 = 1, kAVX2 = 2, kAVX3 = 3, kMarchers = 4;

// The vector targets this build has and this CPU runs, best first: "AVX3",
// "AVX2", "SSE4". Empty: only the scalar reference renders.
std::vector<std::string> targets();
// The marcher a frame's setting names: "" the best this CPU runs, "scalar"
// the reference, or one of targets(). Throws std::invalid_argument on any
// other name (with the names this CPU has).
int marcherOf(const std::string& name);
const char* nameOf(int marcher);

// True when a vector marcher can render a frame: the pools of the volume (the
// larger step's `storedBricks`) are addressable by 32-bit offsets (below 2^31
// floats, 8 GiB). Otherwise the scalar reference renders it (64-bit offsets).
bool fits(size_t storedBricks);
// True when a ray's pieces at this step are countable in 32 bits (every marcher).
bool countable(const VolumeInfo& info, float worldStep);

template <class Access, class Model>
using TileMarcher = void (*)(const march::Frame<Access, Model>&, const PacketTables&, const Camera&, Vec3f voxelZero,
                             const Rect2i& tile, typename Model::Ray* rays, MarchCounters& stats);

// Every model of pipelines::Models on every marcher, for one access: built
// from the list in raycaster_simd_<access>.cpp (entries of a marcher this
// build has not are null).
using ErasedMarcher = void (*)();
using MarcherTable = std::array<std::array<ErasedMarcher, pipelines::Models::size>, kMarchers>;
template <class Access>
const MarcherTable& marchersOf();

// The tile marcher of pipeline (Access, Model) on `marcher`: marches the rays
// through the pixels of a tile, rays[i] (row-major over the tile,
// initialised by the caller) receiving the accumulators of pixel i's ray.
template <class Access, class Model>
TileMarcher<Access, Model> tileMarcher(int marcher) {
  const ErasedMarcher e = marchersOf<Access>()[size_t(marcher)][pipelines::IndexOf<Model, pipelines::Models>::value];
  return reinterpret_cast<TileMarcher<Access, Model>>(e);
}

}  // namespace farm::simd
