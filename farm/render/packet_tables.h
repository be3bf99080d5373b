// What the inner loop reads besides the voxels, built once per frame and
// renderer in scalar code: the brick table (which owned brick is transparent,
// where the others' voxels are) and the point classification's colours laid
// out for vector loads. Read-only while the tiles render, by every thread.
#pragma once

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include "farm/render/march_frame.h"

namespace farm::simd {

struct PacketTables {
  // Per owned brick (x fastest over Setup::owned): kTransparent when
  // Frame::transparentBrick says so, else its brick id in the first time
  // step (-1: not stored, background).
  static constexpr int32_t kTransparent = -2;
  std::vector<int32_t> bricks;
  // Point classification: premultiplied colour and straight colour (for
  // shading) of the table's entries, one array per channel, so that entries
  // i and i + 1 load as one 64-bit pair. Empty for pre-integration and maps.
  std::vector<float> colour[3], straight[3];
  // Point classification's opacities (the table's float values, exactly), for
  // the colour model (one array) or each map of a samples job: pairs of
  // floats where the table's doubles would need two gathers.
  std::vector<std::vector<float>> alpha;
  // Per array of `alpha`: the entries i whose lookup (i, i + 1) can give a
  // non-zero opacity, [first, last] (empty when the map is transparent). A
  // map none of a packet's lanes reaches adds nothing: its lookup is skipped.
  struct Support {
    int32_t first, last;
  };
  std::vector<Support> support;
};

template <class Access, class Model>
PacketTables packetTables(const march::Frame<Access, Model>& m) {
  PacketTables t;
  const Bounds3i& o = m.s.owned;
  const Vec3i n = o.hi - o.lo;
  t.bricks.resize(size_t(n.volume()));
  tbb::parallel_for(o.lo.z, o.hi.z, [&](int z) {
    for (int y = o.lo.y; y < o.hi.y; ++y)
      for (int x = o.lo.x; x < o.hi.x; ++x) {
        const Vec3i b{x, y, z};
        const auto ref = m.vol.brick(b);
        int32_t& cell = t.bricks[(size_t(z - o.lo.z) * n.y + (y - o.lo.y)) * n.x + (x - o.lo.x)];
        int32_t id;
        if constexpr (Access::kBlend) id = ref.ia;
        else id = ref.id;
        cell = m.transparentBrick(ref) ? PacketTables::kTransparent : std::max(id, int32_t(-1));
      }
  });
  // One entry of `alpha` and of `support` per table.
  const auto addOpacities = [&t](const TransferTable& tf) {
    std::vector<float> a(TransferTable::kEntries);
    PacketTables::Support s{TransferTable::kEntries, -1};
    for (int i = 0; i < TransferTable::kEntries; ++i) {
      a[size_t(i)] = float(tf.entries()[i].alpha);
      if (a[size_t(i)] > 0) s.first = std::min(s.first, std::max(i - 1, 0)), s.last = i;
    }
    t.alpha.push_back(std::move(a));
    t.support.push_back(s);
  };
  if constexpr (Model::kMaps && !Model::kPreIntegrated) {
    for (int i = 0; i < m.model.count; ++i) addOpacities(*m.model.maps[i].tf);
  }
  if constexpr (!Model::kMaps && !Model::kPreIntegrated) {
    addOpacities(*m.model.cls.tf);
    const TransferTable& tf = *m.model.cls.tf;
    for (int c = 0; c < 3; ++c) t.colour[c].resize(TransferTable::kEntries), t.straight[c].resize(TransferTable::kEntries);
    for (int i = 0; i < TransferTable::kEntries; ++i) {
      const StepSample& e = tf.entries()[i];
      const Color& s = tf.straight(i);
      t.colour[0][size_t(i)] = e.r, t.colour[1][size_t(i)] = e.g, t.colour[2][size_t(i)] = e.b;
      t.straight[0][size_t(i)] = s.r, t.straight[1][size_t(i)] = s.g, t.straight[2][size_t(i)] = s.b;
    }
  }
  return t;
}

}  // namespace farm::simd
