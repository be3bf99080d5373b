// The one list of the inner loop's pipelines: volume accesses x models. The
// frame's choices (raycaster.cpp) pick a pipeline from it, and the
// instantiations of the loop (raycaster_simd*.cpp, one file per access) are
// generated from it: a pipeline that is not listed does not compile, and a
// listed one is compiled for every width (docs/rendering.md, "The inner loop").
#pragma once

#include <cstddef>
#include <type_traits>

#include "farm/render/march_frame.h"
#include "farm/render/volume_sampler.h"

namespace farm::pipelines {

template <class... T>
struct List {
  static constexpr size_t size = sizeof...(T);
};

using Accesses = List<OneStep<TrilinearSampler>, OneStep<NearestSampler>, TwoSteps<TrilinearSampler>,
                      TwoSteps<NearestSampler>>;

// Colour images (classification x shading x surface hits) and opacity maps
// (classification x depth layers). Lights, shadows and clipping are
// inputs of these, not other models.
using Models = List<march::ColorModel<march::PointClassify, false, false>,
                    march::ColorModel<march::PointClassify, true, false>,
                    march::ColorModel<march::PointClassify, false, true>,
                    march::ColorModel<march::PointClassify, true, true>,
                    march::ColorModel<march::PreIntegratedClassify, false, false>,
                    march::ColorModel<march::PreIntegratedClassify, true, false>,
                    march::ColorModel<march::PreIntegratedClassify, false, true>,
                    march::ColorModel<march::PreIntegratedClassify, true, true>,
                    march::MapsModel<march::PointClassify, false>,
                    march::MapsModel<march::PointClassify, true>,
                    march::MapsModel<march::PreIntegratedClassify, false>,
                    march::MapsModel<march::PreIntegratedClassify, true>>;

// The position of T in a list (a compile error when it is not listed).
template <class T, class L>
struct IndexOf;
template <class T, class... R>
struct IndexOf<T, List<T, R...>> {
  static constexpr size_t value = 0;
};
template <class T, class U, class... R>
struct IndexOf<T, List<U, R...>> {
  static constexpr size_t value = 1 + IndexOf<T, List<R...>>::value;
};
template <class T>
struct IndexOf<T, List<>> {
  static_assert(!std::is_same_v<T, T>, "not in the pipeline list (farm/render/pipelines.h)");
};

// Calls f(type tag) for every type of the list, in order.
template <class T>
struct Tag {
  using type = T;
};
template <class... T, class F>
void forEach(List<T...>, F&& f) {
  (f(Tag<T>{}), ...);
}

}  // namespace farm::pipelines
