// The tests as on a CPU without SSE4: Highway reports only its static target
// (HWY_SCALAR with GCC 12.2), so the scalar reference is that target's
// width-1 instance (tile_marchers-inl.h) and no packet path is offered. On
// this machine the reference is otherwise SSE4's width-1 instance, and the
// static one would run in no test.
#include <gtest/gtest.h>

#include <cstdio>

#include "farm/render/raycaster_simd.h"
#include "hwy/targets.h"

int main(int argc, char** argv) {
  hwy::SetSupportedTargetsForTest(HWY_STATIC_TARGET);
  // The marchers' tables read the targets once, when first built: here.
  if (!farm::simd::targets().empty()) {
    std::fprintf(stderr, "the static target's run still sees packet targets\n");
    return 1;
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
