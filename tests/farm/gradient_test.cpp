// Shading's gradient (docs/rendering.md, "Gradients"): the gradient channel
// (a word per voxel: shared exponent, three 9-bit mantissas) gives the
// central-difference image within its quantisation, the same at every width
// within float rounding, for every sampler and time blend, at the volume's
// faces (where samples clamp), for renderers owning part of the volume and on
// a sparse import (unstored bricks beside stored ones); the trilinear cell's
// slopes are an approximation, measured here against central differences.
#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster_simd.h"
#include "farm/transfer/transfer_function.h"
#include "farm/volume/generators.h"
#include "farm/volume/gradient_bricks.h"
#include "test_scenes.h"

using namespace farm;

namespace {

std::vector<std::string> marchers() {
  std::vector<std::string> m{"scalar"};
  for (const std::string& t : simd::targets()) m.push_back(t);
  return m;
}

double psnrOf(const PartialImage& a, const PartialImage& b) {
  const double e = farmtest::rmse(a, b);
  return e > 0 ? 20 * std::log10(1 / e) : 999;
}

const OrbitView kViews[] = {{30, 60, 1}, {0, 90, 1}, {0, 0, 1}, {17, 0.001f, 1}, {200, 120, 1.6f}};

// The word as gradient_bricks.h defines it, spelled with libm: the largest
// component m = f 2^k (frexp), e = k - 8 (one more if m 2^-e rounds to 256),
// clamped to [low, low + 31]; each mantissa lround(c 2^-e), 9 bits.
uint32_t wordByDefinition(Vec3f g, int low) {
  float c[3], m = 0;
  for (int a = 0; a < 3; ++a) c[a] = std::isnan(g[a]) ? 0.0f : g[a], m = std::max(m, std::fabs(c[a]));
  if (m == 0) return 0;
  int e = low + GradientBricks::kTopExponent;
  if (!std::isinf(m)) {
    int k = 0;
    std::frexp(m, &k);
    e = k - 8;
    if (std::ldexp(double(m), -e) >= 255.5) ++e;
    e = std::min(std::max(e, low), low + GradientBricks::kTopExponent);
  }
  uint32_t word = uint32_t(e - low) << 27;
  for (int a = 0; a < 3; ++a) {
    const double q = std::min(std::max(std::ldexp(double(c[a]), -e), -255.0), 255.0);
    word |= (uint32_t(int32_t(std::lround(q))) & 511u) << ((2 - a) * 9);
  }
  return word;
}

// The central difference of voxel q (clamped into the volume), by BrickVolume::voxel.
Vec3f centralDifferenceOf(const BrickVolume& v, Vec3i q) {
  const Vec3i n = v.info().dims;
  const auto clampTo = [](int i, int hi) { return std::min(std::max(i, 0), hi - 1); };
  const Vec3i c{clampTo(q.x, n.x), clampTo(q.y, n.y), clampTo(q.z, n.z)};
  Vec3f g;
  for (int a = 0; a < 3; ++a) {
    Vec3i hi = c, lo = c;
    hi[a] = clampTo(c[a] + 1, n[a]), lo[a] = clampTo(c[a] - 1, n[a]);
    g[a] = (v.voxel(hi) - v.voxel(lo)) / v.info().spacing[a];
  }
  return g;
}

// The part of a volume a renderer owning the bricks `owned` loads (as
// FrameRenderer loads it): the box's voxels and the ghost layer.
BrickVolumePtr loadedPart(const VolumeSource& source, const Bounds3i& owned, const RenderSettings& s) {
  const int ghost = ghostVoxels(s);
  const auto voxelOf = [](Vec3i brick, int pad) {
    return Vec3i{brick.x * kBrickSize + pad, brick.y * kBrickSize + pad, brick.z * kBrickSize + pad};
  };
  const Bounds3i voxels{voxelOf(owned.lo, -ghost), voxelOf(owned.hi, ghost)};
  return source.load(0, voxels.intersect(source.info().voxelBounds()));
}

double residentBytes() {
  std::ifstream in("/proc/self/status");
  for (std::string k; in >> k;) {
    if (k == "VmRSS:") {
      double kb = 0;
      in >> kb;
      return kb * 1024;
    }
    std::getline(in, k);
  }
  return 0;
}

}  // namespace

// One default on every path: a job file that does not name the gradient, a
// job built in code, and the renderer's own settings shade from the channel.
TEST(Gradients, EveryPathDefaultsToTheChannel) {
  const std::string xml = R"(<job kind="image"><dataset source="gen:marschner-lobb"/><effects shading="phong"/>)"
                          R"(<image width="8" height="8"/><keyframe/></job>)";
  const JobSpec parsed = parseJobString(xml, "g.xml", "/tmp");
  EXPECT_EQ(parsed.effects.gradient, Gradient::Precomputed);
  EXPECT_EQ(RenderSettings::fromJob(parsed).gradient, Gradient::Precomputed);
  EXPECT_EQ(RenderSettings::fromJob(JobSpec{}).gradient, Gradient::Precomputed);
  EXPECT_EQ(RenderSettings{}.gradient, Gradient::Precomputed);
}

// The word keeps each voxel's gradient to half a unit of its largest
// component's 8 bits, decodes exactly (a float's exponent and mantissa), and
// reads zero for nothing, NaN as 0 and beyond the range saturated.
TEST(Gradients, TheWordKeepsEightBitsOfEachVoxelsGradient) {
  const int low = -24;  // the top exponent's largest: 255 * 2^7
  float worst = 0;
  for (const Vec3f g : {Vec3f{1, 0, 0}, Vec3f{-0.3f, 0.2f, 1e-4f}, Vec3f{3e-5f, -2e-5f, 1e-5f}, Vec3f{1000, 999, -998},
                        Vec3f{0.0f, -255.5f, 0.0f}, Vec3f{0.00390625f, 0.5f, -0.125f}}) {
    const Vec3f d = GradientBricks::decode(GradientBricks::encode(g, low), low);
    const float largest = std::max(std::fabs(g.x), std::max(std::fabs(g.y), std::fabs(g.z)));
    for (int a = 0; a < 3; ++a) {
      EXPECT_LE(std::fabs(d[a] - g[a]), largest / 256) << g.x << " " << g.y << " " << g.z << " axis " << a;
      worst = std::max(worst, std::fabs(d[a] - g[a]) / largest);
    }
  }
  EXPECT_EQ(GradientBricks::encode({0, 0, 0}, low), 0u);
  EXPECT_EQ(GradientBricks::decode(0, low).x, 0.0f);
  const Vec3f nan = GradientBricks::decode(GradientBricks::encode({std::nanf(""), 1, 0}, low), low);
  EXPECT_EQ(nan.x, 0.0f);
  EXPECT_EQ(nan.y, 1.0f);
  // The top exponent's largest mantissa: 255 * 2^(31 + low).
  const Vec3f big = GradientBricks::decode(GradientBricks::encode({1e30f, -INFINITY, 0}, low), low);
  EXPECT_EQ(big.x, std::ldexp(255.0f, 31 + low));
  EXPECT_EQ(big.y, -std::ldexp(255.0f, 31 + low));
  // Far below the range's gradients: rounded at the lowest exponent (to 0 here).
  EXPECT_EQ(GradientBricks::decode(GradientBricks::encode({std::ldexp(1.0f, low - 2), 0, 0}, low), low).x, 0.0f);
  std::printf("  the word against the gradient: max error %.4f of the largest component\n", worst);
}

// The channel holds, bit for bit, the word of each padded voxel's central
// difference as the definitions above spell it (the build reads the pool
// row by row and encodes without libm), for every brick cell: on an odd
// size (partial bricks at the + faces), a sparse volume, a part of a volume
// loaded with a ghost layer, a non-cubic spacing, and for random gradients
// over 60 octaves.
TEST(Gradients, TheChannelHoldsEachVoxelsCentralDifferenceWord) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<float> unit(-1, 1), octave(-40, 20);
  for (int low : {-126, -40, -24, 0, 96})
    for (int i = 0; i < 20000; ++i) {
      const Vec3f g{std::ldexp(unit(rng), int(octave(rng))), std::ldexp(unit(rng), int(octave(rng))),
                    i % 3 ? std::ldexp(unit(rng), int(octave(rng))) : 0.0f};
      ASSERT_EQ(GradientBricks::encode(g, low), wordByDefinition(g, low)) << g.x << " " << g.y << " " << g.z << " low " << low;
    }
  for (const float special : {1e-45f, 1e-40f, 255.5f, 255.49998f, 127.99999f, 3e38f, INFINITY})
    EXPECT_EQ(GradientBricks::encode({special, -special / 3, 0}, -126), wordByDefinition({special, -special / 3, 0}, -126));

  auto sparse = farmtest::volumeOf(40, [](int i, int j, int k) {
    const float r = std::sqrt(float((i - 20) * (i - 20) + (j - 20) * (j - 20) + (k - 20) * (k - 20)));
    return r < 13 ? 0.2f + 0.06f * (13 - r) : 0.0f;
  });
  const auto ml = makeMarschnerLobb(48);
  const BrickVolumePtr part = ml->load(0, {{14, 3, 0}, {35, 48, 27}});
  const auto tg = makeTaylorGreen(30, 1);
  BrickVolumePtr odd = makeMarschnerLobb(33)->loadAll(0), flow = tg->loadAll(0);
  VolumeInfo info;
  info.dims = {19, 26, 11};
  info.spacing = {1.0f, 1.5f, 0.7f};
  info.valueMin = -1, info.valueMax = 1;
  auto spaced = std::make_shared<BrickVolume>(info, info.voxelBounds());
  spaced->fill([](int i, int j, int k) { return std::sin(0.4f * float(i)) * std::cos(0.3f * float(j + 2 * k)); });
  spaced->finalize();
  const std::pair<const char*, const BrickVolume*> volumes[] = {
      {"Marschner-Lobb 33^3", odd.get()},      {"sparse sphere", sparse.get()},
      {"part of Marschner-Lobb 48^3", part.get()}, {"Taylor-Green 30^3", flow.get()},
      {"19 x 26 x 11, spacing 1, 1.5, 0.7", spaced.get()}};
  for (const auto& [name, v] : volumes) {
    SCOPED_TRACE(name);
    const GradientBricks& g = v->gradients();
    const Vec3i grid = v->brickGrid();
    size_t words = 0;
    for (int bz = 0; bz < grid.z; ++bz)
      for (int by = 0; by < grid.y; ++by)
        for (int bx = 0; bx < grid.x; ++bx) {
          const int32_t id = g.brickId({bx, by, bz});
          for (int lz = 0; lz < kPaddedSize; ++lz)
            for (int ly = 0; ly < kPaddedSize; ++ly)
              for (int lx = 0; lx < kPaddedSize; ++lx) {
                const Vec3i q{bx * kBrickSize + lx, by * kBrickSize + ly, bz * kBrickSize + lz};
                const uint32_t want = wordByDefinition(centralDifferenceOf(*v, q), g.lowExponent());
                uint32_t got = 0;
                if (id >= 0)
                  std::memcpy(&got, g.pool() + size_t(id) * GradientBricks::kBrickFloats +
                                        size_t((lz * kPaddedSize + ly) * kPaddedSize + lx), sizeof got);
                ASSERT_EQ(got, want) << "voxel " << q.x << "," << q.y << "," << q.z << (id < 0 ? " (brick not stored)" : "");
                ++words;
              }
        }
    EXPECT_GT(words, 0u);
  }
}

// What the channel's words cost the image against central differences (its
// quantisation, measured), and that every width renders the channel's image
// within float rounding with the same counters.
TEST(Gradients, TheChannelGivesTheCentralDifferenceImage) {
  const auto tg = makeTaylorGreen(30, 2);
  const BrickVolumePtr a = tg->loadAll(0), b = tg->loadAll(1);
  const auto ml = makeMarschnerLobb(33);  // odd: a partial brick at the + faces
  const BrickVolumePtr m = ml->loadAll(0);
  const TransferTable tf = farmtest::gaussianTable(6, 0.05f, 0.7f, 0.5);
  float worst = 0, worstWidths = 0;
  double worstPsnr = 999;
  for (const OrbitView& view : kViews)
    for (const Interpolation interp : {Interpolation::Trilinear, Interpolation::Nearest})
      for (const bool blend : {false, true}) {
        PartialImage scalar;
        for (const std::string& marcher : marchers()) {
          SCOPED_TRACE(testing::Message() << "view " << view.azimuth << "," << view.zenith << " "
                                          << toString(interp) << (blend ? " blended" : "") << " " << marcher);
          const FrameVolume v = blend ? FrameVolume{a.get(), b.get(), 0.4f} : FrameVolume{m.get()};
          const Camera cam = makeCamera(view, v.a->info(), 41, 37);
          RenderSettings s;
          s.shading = Shading::Phong;
          s.gradient = Gradient::CentralDifferences;
          s.interpolation = interp;
          s.marcher = marcher;
          RenderStats cd, pre;
          const PartialImage ref = render(v, cam, tf, s, cd);
          s.gradient = Gradient::Precomputed;
          const PartialImage img = render(v, cam, tf, s, pre);
          const float d = maxAbsDifference(img, ref);
          const double p = psnrOf(img, ref);
          EXPECT_LE(d, 2e-2f);  // measured 0.016 (4 levels in 255) in the odd pixel
          EXPECT_GE(p, 60.0);  // measured 66.4 dB
          EXPECT_EQ(pre.gradients, cd.gradients);
          EXPECT_EQ(pre.samples, cd.samples);
          worst = std::max(worst, d), worstPsnr = std::min(worstPsnr, p);
          if (marcher == "scalar") {
            scalar = img;
          } else {
            // pow's last bits (shading), as tests/farm/packet_marcher_test.cpp's kRounding.
            EXPECT_LE(maxAbsDifference(img, scalar), 2e-6f);
            worstWidths = std::max(worstWidths, maxAbsDifference(img, scalar));
          }
        }
      }
  std::printf("  gradient channel against central differences: max |d| %g, PSNR >= %.1f dB; packets against the "
              "scalar reference: max |d| %g\n",
              worst, worstPsnr, worstWidths);
}

// Renderers owning part of the volume read gradients built from their loaded
// region (their box and the ghost layer): the same as one renderer's.
TEST(Gradients, PartialRenderersWithTheirGhostLayerSeeTheSameGradients) {
  const auto ml = makeMarschnerLobb(48);
  const BrickVolumePtr whole = ml->loadAll(0);
  const Vec3i g = whole->brickGrid();
  const TransferTable tf = farmtest::gaussianTable(6, 0.04f, 0.7f, 0.5);
  RenderSettings s;
  s.shading = Shading::Phong;
  s.gradient = Gradient::Precomputed;
  const Bounds3i halves[] = {{{0, 0, 0}, {g.x / 2, g.y, g.z}}, {{g.x / 2, 0, 0}, g}};
  for (const OrbitView& view : kViews) {
    const Camera cam = makeCamera(view, whole->info(), 45, 45);
    for (const Bounds3i& owned : halves) {
      const BrickVolumePtr part = loadedPart(*ml, owned, s);
      RenderStats a, b;
      const PartialImage ref = renderPartial({whole.get()}, cam, tf, s, owned, a);
      const PartialImage img = renderPartial({part.get()}, cam, tf, s, owned, b);
      EXPECT_EQ(maxAbsDifference(img, ref), 0.0f) << "view " << view.azimuth << "," << view.zenith;
    }
  }
}

// A frame builds the channel of the bricks it shades only: its renderer's
// bricks that its transfer function does not make transparent (the brick
// table's), before its march, and the image is the whole channel's bit for
// bit (a brick's words are its own). Two renderers of halves, each with the
// part it loads, each build about half of one renderer's bricks; a
// renderer whose box changes (the per-view balancer) adds the bricks it
// lacks; without skipping every owned brick is built.
TEST(Gradients, AFrameBuildsTheChannelOfTheBricksItShades) {
  const auto ml = makeMarschnerLobb(64);
  const BrickVolumePtr whole = ml->loadAll(0);
  whole->gradients();  // every brick: the reference channel
  const Vec3i g = whole->brickGrid();
  // Opacity only above 0.6 of the range: some bricks are transparent.
  const TransferTable tf = farmtest::constantTable({0.9f, 0.6f, 0.3f}, 0.3f, 0.5, 0.6f);
  RenderSettings s;
  s.shading = Shading::Phong;
  s.gradient = Gradient::Precomputed;
  const Normalisation norm = whole->info().normalisation();
  const auto shown = [&](Vec3i b) {  // Frame::transparentBrick's test, for one step
    const int32_t id = whole->brickId(b);
    const float bg = whole->info().background;
    return !tf.transparentOver(norm(id >= 0 ? whole->brickMin(id) : bg), norm(id >= 0 ? whole->brickMax(id) : bg));
  };
  const auto shownIn = [&](const Bounds3i& box) {
    size_t n = 0;
    for (int z = box.lo.z; z < box.hi.z; ++z)
      for (int y = box.lo.y; y < box.hi.y; ++y)
        for (int x = box.lo.x; x < box.hi.x; ++x) n += shown({x, y, z});
    return n;
  };
  // Exactly the owned bricks shown are built (every brick of Marschner-Lobb is stored).
  const auto expectBuilt = [&](const BrickVolume& v, const Bounds3i& owned) {
    const GradientBricks& c = v.gradientChannel();
    EXPECT_EQ(c.builtBricks(), shownIn(owned));
    for (int z = 0; z < g.z; ++z)
      for (int y = 0; y < g.y; ++y)
        for (int x = 0; x < g.x; ++x) {
          const Vec3i b{x, y, z};
          ASSERT_EQ(c.built(b), owned.contains(b) && shown(b)) << "brick " << x << "," << y << "," << z;
        }
  };
  const Bounds3i all{{0, 0, 0}, g};
  const size_t total = shownIn(all);
  ASSERT_GT(total, 0u);
  ASSERT_LT(total, size_t(g.volume())) << "some bricks transparent under the table";
  const Camera cam = makeCamera(kViews[0], whole->info(), 48, 48);
  RenderStats one;
  const BrickVolumePtr fresh = ml->loadAll(0);
  const PartialImage wholeImage = renderPartial({fresh.get()}, cam, tf, s, all, one);
  EXPECT_EQ(maxAbsDifference(wholeImage, renderPartial({whole.get()}, cam, tf, s, all, one)), 0.0f);
  EXPECT_EQ(one.gradientBricks, total) << "the second frame builds nothing";
  expectBuilt(*fresh, all);

  // Two renderers (two ranks' halves, their loaded parts).
  const Bounds3i halves[] = {{{0, 0, 0}, {g.x / 2, g.y, g.z}}, {{g.x / 2, 0, 0}, g}};
  size_t sum = 0;
  for (const Bounds3i& owned : halves) {
    const BrickVolumePtr part = loadedPart(*ml, owned, s);
    RenderStats rank;
    const PartialImage img = renderPartial({part.get()}, cam, tf, s, owned, rank);
    RenderStats ref;
    EXPECT_EQ(maxAbsDifference(img, renderPartial({whole.get()}, cam, tf, s, owned, ref)), 0.0f);
    EXPECT_EQ(rank.gradientBricks, shownIn(owned));
    expectBuilt(*part, owned);
    EXPECT_GT(double(rank.gradientBricks), 0.3 * double(total));
    EXPECT_LT(double(rank.gradientBricks), 0.7 * double(total));
    sum += rank.gradientBricks;
  }
  EXPECT_EQ(sum, total);

  // A box that grows between frames (another view's split): the bricks it lacks, then.
  const BrickVolumePtr moving = ml->loadAll(0);
  const Bounds3i quarter{{0, 0, 0}, {g.x / 4, g.y, g.z}};
  RenderStats first, second;
  renderPartial({moving.get()}, cam, tf, s, quarter, first);
  EXPECT_EQ(first.gradientBricks, shownIn(quarter));
  const PartialImage grown = renderPartial({moving.get()}, cam, tf, s, halves[0], second);
  EXPECT_EQ(second.gradientBricks, shownIn(halves[0]) - shownIn(quarter));
  expectBuilt(*moving, halves[0]);
  RenderStats ref;
  EXPECT_EQ(maxAbsDifference(grown, renderPartial({whole.get()}, cam, tf, s, halves[0], ref)), 0.0f);

  // Without skipping every piece is classified: every owned brick is built.
  s.skipping = SpaceSkipping::None;
  const BrickVolumePtr unskipped = ml->loadAll(0);
  RenderStats every;
  EXPECT_EQ(maxAbsDifference(renderPartial({unskipped.get()}, cam, tf, s, halves[1], every),
                             renderPartial({whole.get()}, cam, tf, s, halves[1], ref)),
            0.0f);
  EXPECT_EQ(every.gradientBricks, size_t(halves[1].volume()));
  std::printf("  gradient bricks built: %zu of %zu by one renderer, %zu and %zu by two\n", size_t(one.gradientBricks),
              size_t(g.volume()), shownIn(halves[0]), shownIn(halves[1]));
}

// The channel's memory is what it holds: the pages its stored bricks
// touched (the pool's reservation for every brick that can have a gradient
// is address space only), so the process's resident memory rises by it. A
// block of constant value: its inner bricks are stored values with a zero
// gradient, so half the bricks that could have a gradient have none.
TEST(Gradients, TheChannelsMemoryIsWhatItHolds) {
  mallopt(M_MMAP_THRESHOLD, 1 << 20);  // the build's scratch returns when freed
  const auto vol = farmtest::volumeOf(160, [](int i, int j, int k) {
    const auto in = [](int c) { return c >= 8 && c < 152; };
    return in(i) && in(j) && in(k) ? 0.5f : 0.0f;
  });
  const double before = residentBytes();
  const size_t volumeBefore = vol->memoryBytes();
  const GradientBricks& c = vol->gradients();
  const double rise = residentBytes() - before;
  const double brickBytes = GradientBricks::kBrickFloats * sizeof(float);
  EXPECT_LT(double(c.storedBricks()), 0.6 * double(vol->storedBricks())) << "the block's inside has no gradient";
  EXPECT_GE(double(c.memoryBytes()), double(c.storedBricks()) * brickBytes);
  EXPECT_LE(double(c.memoryBytes()), double(c.storedBricks()) * brickBytes + 5.0 * double(vol->brickGrid().volume()) + 4096);
  EXPECT_EQ(vol->memoryBytes(), volumeBefore + c.memoryBytes());
  EXPECT_GT(rise, 0.9 * double(c.memoryBytes()));
  EXPECT_LT(rise, 1.1 * double(c.memoryBytes()) + 1.0 * (1 << 20));
  std::printf("  the channel: %zu bricks stored of %zu built, %.1f MiB counted, resident memory +%.1f MiB\n",
              c.storedBricks(), c.builtBricks(), double(c.memoryBytes()) / 1048576, rise / 1048576);
}

// A sparse volume (stored bricks next to unstored background ones, whose
// gradient at their faces is not zero) and the channel's memory.
TEST(Gradients, SparseVolumesKeepTheGradientsBesideStoredBricks) {
  auto vol = farmtest::volumeOf(40, [](int i, int j, int k) {
    const float r = std::sqrt(float((i - 20) * (i - 20) + (j - 20) * (j - 20) + (k - 20) * (k - 20)));
    return r < 13 ? 0.2f + 0.06f * (13 - r) : 0.0f;  // reaches voxel 8: brick 0's face sees it
  });
  ASSERT_LT(vol->storedBricks(), size_t(vol->brickGrid().volume())) << "empty space is not stored";
  // Opacity at the background's value too (curve 0's tail): unstored bricks are sampled and shaded.
  const TransferTable tf = farmtest::gaussianTable(4, 0.15f, 0.5f, 0.5);
  const size_t before = vol->memoryBytes();
  for (const std::string& marcher : marchers())
    for (const OrbitView& view : kViews) {
      SCOPED_TRACE(marcher);
      const Camera cam = makeCamera(view, vol->info(), 33, 33);
      RenderSettings s;
      s.shading = Shading::Phong;
      s.gradient = Gradient::CentralDifferences;
      s.marcher = marcher;
      RenderStats st;
      const PartialImage ref = render({vol.get()}, cam, tf, s, st);
      s.gradient = Gradient::Precomputed;
      EXPECT_LE(maxAbsDifference(render({vol.get()}, cam, tf, s, st), ref), 2e-2f);
    }
  const GradientBricks& g = vol->gradients();
  EXPECT_GT(g.storedBricks(), vol->storedBricks()) << "bricks beside stored ones have gradients at their faces";
  EXPECT_EQ(vol->memoryBytes(), before + g.memoryBytes()) << "the step's memory counts its gradient channel";
}

// The trilinear cell's slopes: no memory, no extra reads, discontinuous at
// the cells' faces. Measured against central differences (PSNR), and
// checked to be a gradient at all (the same image within a few levels).
TEST(Gradients, TheTrilinearSlopesApproximateCentralDifferences) {
  const auto ml = makeMarschnerLobb(64);
  const BrickVolumePtr m = ml->loadAll(0);
  const TransferTable tf = farmtest::gaussianTable(6, 0.04f, 0.7f, 0.5);
  double worstPsnr = 999;
  for (const OrbitView& view : kViews)
    for (const std::string& marcher : marchers()) {
      const Camera cam = makeCamera(view, m->info(), 64, 64);
      RenderSettings s;
      s.shading = Shading::Phong;
      s.gradient = Gradient::CentralDifferences;
      s.marcher = marcher;
      RenderStats st;
      const PartialImage ref = render({m.get()}, cam, tf, s, st);
      s.gradient = Gradient::Trilinear;
      const PartialImage img = render({m.get()}, cam, tf, s, st);
      const double p = psnrOf(img, ref);
      EXPECT_GT(p, 20.0) << marcher;
      worstPsnr = std::min(worstPsnr, p);
    }
  std::printf("  trilinear slopes against central differences: PSNR >= %.1f dB\n", worstPsnr);
}
