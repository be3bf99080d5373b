// The body of raycaster_simd_<access>.cpp: the loop's instances for one
// volume access (FARM_PIPELINE_ACCESS) and every model of pipelines::Models,
// on each instruction set (Highway re-includes the file once per target
// through hwy/foreach_target.h): the scalar reference (width 1) on the
// build's static target, the packets on SSE4, AVX2 and AVX3. Every file of
// the loop is built with -ffp-contract=off: no fused multiply-add rounds a
// width differently from another.
//
// SSSE3 is left out (SSE4 CPUs are older than 2008's). The static target is
// Highway's HWY_SCALAR with GCC 12.2 (its EMU128 is marked broken before 12.3),
// one lane: the reference only where the CPU has no SSE4 (elsewhere the
// reference is SSE4's width-1 instance).

#include "farm/render/packet_marcher-inl.h"
#include "farm/render/raycaster_simd.h"
#include "hwy/highway.h"

HWY_BEFORE_NAMESPACE();
namespace farm {
namespace HWY_NAMESPACE {

// The reference: one lane. Compiled on every target, used on the static one.
template <class Access, class Model>
void marchTileScalar(const march::Frame<Access, Model>& f, const simd::PacketTables& t, const Camera& cam, Vec3f vz,
                     const Rect2i& tile, typename Model::Ray* rays, MarchCounters& st) {
  marchTileWith<hn::CappedTag<float, 1>>(f, t, cam, vz, tile, rays, st);
}
#if HWY_TARGET != HWY_SCALAR && HWY_TARGET != HWY_EMU128
// Full vectors: 4, 8 or 16 lanes (measured against 8 lanes on AVX3: bench_renderer).
template <class Access, class Model>
void marchTileVector(const march::Frame<Access, Model>& f, const simd::PacketTables& t, const Camera& cam, Vec3f vz,
                     const Rect2i& tile, typename Model::Ray* rays, MarchCounters& st) {
  marchTileWith<hn::ScalableTag<float>>(f, t, cam, vz, tile, rays, st);
}
#endif

}  // namespace HWY_NAMESPACE
}  // namespace farm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace farm::simd {

template <>
const MarcherTable& marchersOf<FARM_PIPELINE_ACCESS>() {
  using A = FARM_PIPELINE_ACCESS;
  static const MarcherTable table = [] {
    MarcherTable t{};
    size_t i = 0;
    pipelines::forEach(pipelines::Models{}, [&](auto tag) {
      using M = typename decltype(tag)::type;
      t[kScalar][i] = reinterpret_cast<ErasedMarcher>(&HWY_STATIC_DISPATCH(marchTileScalar)<A, M>);
#if HWY_TARGETS & HWY_SSE4
      // The reference's one lane in SSE registers where the CPU has SSE4:
      // Highway's HWY_SCALAR spells its operations out (masks as bytes, NaN
      // tests in Min and Max, float products in double), 2x the instructions
      // of a pre-integrated step (callgrind). Both instances are held to the double
      // march (farm_reference_tests; farm_reference_tests_static for HWY_SCALAR's).
      if (hwy::SupportedTargets() & HWY_SSE4) t[kScalar][i] = reinterpret_cast<ErasedMarcher>(&N_SSE4::marchTileScalar<A, M>);
#endif
#if HWY_TARGETS & HWY_SSE4
      t[kSSE4][i] = reinterpret_cast<ErasedMarcher>(&N_SSE4::marchTileVector<A, M>);
#endif
#if HWY_TARGETS & HWY_AVX2
      t[kAVX2][i] = reinterpret_cast<ErasedMarcher>(&N_AVX2::marchTileVector<A, M>);
#endif
#if HWY_TARGETS & HWY_AVX3
      t[kAVX3][i] = reinterpret_cast<ErasedMarcher>(&N_AVX3::marchTileVector<A, M>);
#endif
      ++i;
    });
    return t;
  }();
  return table;
}

}  // namespace farm::simd
#endif  // HWY_ONCE
