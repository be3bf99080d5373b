// Run-time dispatch of the packet marcher (raycaster_simd.h). Highway
// re-includes this file once per instruction set (hwy/foreach_target.h): the
// kernel of packet_marcher-inl.h is compiled for SSE4, AVX2 and AVX3
// (AVX-512), and the best one this CPU runs is chosen when the first frame
// renders. SSSE3 is left out (SSE4 CPUs are older than 2008's; it would only
// cost compile time), and so is Highway's scalar emulation: without SSE4 the
// scalar reference renders, which is faster than emulated vectors.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "farm/render/raycaster_simd.cpp"
#ifndef HWY_DISABLED_TARGETS
#define HWY_DISABLED_TARGETS HWY_SSSE3
#endif
#include "hwy/foreach_target.h"  // IWYU pragma: keep

#include "farm/render/packet_marcher-inl.h"
#include "farm/render/raycaster_simd.h"
#include "hwy/highway.h"

HWY_BEFORE_NAMESPACE();
namespace farm {
namespace HWY_NAMESPACE {

#if HWY_TARGET != HWY_SCALAR && HWY_TARGET != HWY_EMU128
constexpr bool kHasPackets = true;
// Full vectors: 4, 8 or 16 lanes (measured against 8 lanes on AVX3: bench_renderer).
template <class Access, class Model>
void marchTile(const march::Marcher<Access, Model>& m, const simd::PacketTables& tables, const Camera& cam,
               Vec3f voxelZero, const Rect2i& tile, typename Model::Ray* rays, RenderStats& st) {
  marchTileWith<hn::ScalableTag<float>>(m, tables, cam, voxelZero, tile, rays, st);
}
#else
constexpr bool kHasPackets = false;
#endif

}  // namespace HWY_NAMESPACE
}  // namespace farm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE

#include <cstdlib>
#include <mutex>
#include <stdexcept>

namespace farm::simd {
namespace {

struct Target {
  int64_t bit;
  const char* name;
};

// Compiled targets with packets, best first.
std::vector<Target> compiled() {
  std::vector<Target> t;
#if HWY_TARGETS & HWY_AVX3
  if (N_AVX3::kHasPackets) t.push_back({HWY_AVX3, "AVX3"});
#endif
#if HWY_TARGETS & HWY_AVX2
  if (N_AVX2::kHasPackets) t.push_back({HWY_AVX2, "AVX2"});
#endif
#if HWY_TARGETS & HWY_SSE4
  if (N_SSE4::kHasPackets) t.push_back({HWY_SSE4, "SSE4"});
#endif
  return t;
}

std::vector<Target> supported() {
  std::vector<Target> out;
  const int64_t cpu = hwy::SupportedTargets();
  for (const Target& t : compiled())
    if (cpu & t.bit) out.push_back(t);
  return out;
}

int64_t& chosen() {
  static int64_t bit = [] {
    const std::vector<Target> s = supported();
    if (const char* env = std::getenv("VOLFARM_SIMD_TARGET"))
      for (const Target& t : s)
        if (std::string(env) == t.name) return t.bit;
    return s.empty() ? int64_t(0) : s.front().bit;
  }();
  return bit;
}

}  // namespace

std::vector<std::string> targets() {
  std::vector<std::string> names;
  for (const Target& t : supported()) names.push_back(t.name);
  return names;
}

std::string target() {
  for (const Target& t : supported())
    if (t.bit == chosen()) return t.name;
  return "";
}

void useTarget(const std::string& name) {
  const std::vector<Target> s = supported();
  if (name.empty()) {
    chosen() = s.empty() ? 0 : s.front().bit;
    return;
  }
  for (const Target& t : s)
    if (name == t.name) {
      chosen() = t.bit;
      return;
    }
  throw std::invalid_argument("SIMD target " + name + " is not available on this CPU");
}

bool fits(size_t storedBricks, const VolumeInfo& info, float worldStep) {
  if (chosen() == 0) return false;
  if (double(storedBricks) * kPaddedVoxels >= double(1u << 31)) return false;
  const Bounds3f w = info.worldBounds();
  const Vec3f e = w.hi - w.lo;
  const double diagonal = std::sqrt(double(e.x) * e.x + double(e.y) * e.y + double(e.z) * e.z);
  return worldStep > 0 && diagonal / worldStep < double(1 << 30);
}

template <class Access, class Model>
Packets<Access, Model>::Packets(const march::Marcher<Access, Model>& m) : m_(m), tables_(packetTables(m)) {
  if (chosen() == 0) throw std::logic_error("simd::Packets without a SIMD target (check simd::fits first)");
}

template <class Access, class Model>
void Packets<Access, Model>::marchTile(const Camera& cam, Vec3f voxelZero, const Rect2i& tile,
                                       typename Model::Ray* rays, RenderStats& st) const {
  switch (chosen()) {
#if HWY_TARGETS & HWY_AVX3
    case HWY_AVX3:
      return N_AVX3::marchTile(m_, tables_, cam, voxelZero, tile, rays, st);
#endif
#if HWY_TARGETS & HWY_AVX2
    case HWY_AVX2:
      return N_AVX2::marchTile(m_, tables_, cam, voxelZero, tile, rays, st);
#endif
#if HWY_TARGETS & HWY_SSE4
    case HWY_SSE4:
      return N_SSE4::marchTile(m_, tables_, cam, voxelZero, tile, rays, st);
#endif
    default:
      throw std::logic_error("simd::Packets without a SIMD target");
  }
}

// Every pipeline raycaster.cpp builds: 4 volume accesses x 8 models.
#define FARM_PACKET_TILE(A, M) template class Packets<A, M>;
#define FARM_PACKET_MODELS(A)                                               \
  FARM_PACKET_TILE(A, march::ColorModel<march::PointClassify FARM_COMMA false>)          \
  FARM_PACKET_TILE(A, march::ColorModel<march::PointClassify FARM_COMMA true>)           \
  FARM_PACKET_TILE(A, march::ColorModel<march::PreIntegratedClassify FARM_COMMA false>)  \
  FARM_PACKET_TILE(A, march::ColorModel<march::PreIntegratedClassify FARM_COMMA true>)   \
  FARM_PACKET_TILE(A, march::MapsModel<march::PointClassify FARM_COMMA false>)           \
  FARM_PACKET_TILE(A, march::MapsModel<march::PointClassify FARM_COMMA true>)            \
  FARM_PACKET_TILE(A, march::MapsModel<march::PreIntegratedClassify FARM_COMMA false>)   \
  FARM_PACKET_TILE(A, march::MapsModel<march::PreIntegratedClassify FARM_COMMA true>)
#define FARM_COMMA ,
FARM_PACKET_MODELS(OneStep<TrilinearSampler>)
FARM_PACKET_MODELS(OneStep<NearestSampler>)
FARM_PACKET_MODELS(TwoSteps<TrilinearSampler>)
FARM_PACKET_MODELS(TwoSteps<NearestSampler>)
#undef FARM_PACKET_MODELS
#undef FARM_PACKET_TILE
#undef FARM_COMMA

}  // namespace farm::simd

#endif  // HWY_ONCE
