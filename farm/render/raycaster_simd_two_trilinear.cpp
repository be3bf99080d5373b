// The inner loop's instances for two time steps blended, trilinear: every model of
// pipelines::Models on every width (tile_marchers-inl.h). One file per access
// of pipelines::Accesses, so that the instances build in parallel.
#include "farm/render/quiet_intrinsics.h"  // first: see there

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "farm/render/raycaster_simd_two_trilinear.cpp"
#ifndef HWY_DISABLED_TARGETS
#define HWY_DISABLED_TARGETS HWY_SSSE3
#endif
#define FARM_PIPELINE_ACCESS farm::TwoSteps<farm::TrilinearSampler>
#include "hwy/foreach_target.h"  // IWYU pragma: keep

#include "farm/render/tile_marchers-inl.h"
