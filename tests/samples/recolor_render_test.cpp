// Recolouring JPEG maps against a direct render.
//
// One curve on at the maps' peak opacity (alpha_k = 0.5, the others 0): the
// recolour of curve k's map with colour C is C * (1 - exp(-tau_k)). A direct
// render with the colour transfer function whose only visible range is k
// (alpha 0.5) and whose colour is C is the same thing: its opacity is curve
// k's alone, and its colour is C wherever curve k is visible, because every
// node carries C. (Nodes of other colours tint the flanks of curve k; the
// colour moments of the depth layers follow that; explorer.fidelity_test
// measures the whole.) The difference is then only the code (8-bit log optical
// depth, map_coding.h) and JPEG. A code of the log optical depth is worth up
// to 3.6 8-bit steps of opacity (where tau is about 1; steepestCodeStep), a
// code of version 1's linear opacity one step, so the tolerances of then,
// counted in codes of JPEG error, grow by that factor. Measured on these
// scenes (96x96, 6 curves, every curve alone; 8-bit steps):
//   no JPEG:  mean <= 0.14, max 2 (half the steepest code and the rounding;
//             version 1: mean <= 0.02, max 1)
//   JPEG q95, RGB strips: mean <= 0.67, max 26, about 7 codes at the
//             steepest step (version 1: mean 0.18-0.29, max 8 codes).
//            Tolerances: mean < 1/255, max <= 9 codes at the steepest step
//            (32/255; version 1: 12 codes, 12/255).
//   (A YCbCr 4:4:4 JPEG measured mean 0.45-0.64, max 20-26, from chroma
//   crosstalk: why strips are RGB JPEGs, packed_jpeg.h.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "farm/image/image_io.h"
#include "farm/render/frame_setup.h"
#include "farm/samples/map_coding.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/recolor_view.h"
#include "farm/samples/strip_packing.h"
#include "farm/volume/generators.h"
#include "tests/scratch_dir.h"

namespace farm {
namespace {

struct Scene {
  JobSpec job;
  std::shared_ptr<const VolumeSource> source;
  std::shared_ptr<const BrickVolume> volume;
};

Scene makeScene(DatasetSource which, int resolution, int curves) {
  Scene s;
  s.job.kind = JobKind::Samples;
  s.job.dataset.source = which;
  s.job.dataset.resolution = resolution;
  s.job.transfer.curves = curves;
  s.job.transfer.sigma = 0.04f;
  s.source = makeGenerator(s.job.dataset);
  s.volume = s.source->loadAll(0);
  return s;
}

PartialImage renderWith(const Scene& s, const TransferTable& tf, const OrbitView& view, int w, int h) {
  RenderStats stats;
  const FrameVolume fv{s.volume.get(), nullptr, 0};
  return render(fv, makeCamera(view, s.source->info(), w, h), tf, RenderSettings::fromJob(s.job), stats);
}

struct Error {
  double mean = 0;  // mean absolute error per channel, 8-bit steps
  int max = 0;      // largest, 8-bit steps
  double meanVisible = 0;  // over pixels where the direct render is not black
};

Error compare(const ImageRGB8& a, const ImageRGB8& b) {
  Error e;
  double sumVisible = 0;
  size_t visible = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    const int d = std::abs(int(a.rgb[i]) - int(b.rgb[i]));
    e.mean += d;
    e.max = std::max(e.max, d);
    if (a.rgb[i] > 0) {
      sumVisible += d;
      ++visible;
    }
  }
  e.mean /= double(a.rgb.size());
  e.meanVisible = visible ? sumVisible / double(visible) : 0;
  return e;
}

// For each curve in turn alone: direct render vs recolour of (JPEG-coded) packed maps.
Error worstOverCurves(const Scene& s, const OrbitView& view, int w, int h, int quality, bool viaJpeg) {
  const int n = s.job.transfer.curves;
  PackedStrips packed(n, 1, w, h);
  for (int c = 0; c < n; ++c) {
    const PartialImage map = renderWith(s, makeCurveTable(s.job, c, kMapPeakOpacity), view, w, h);
    std::vector<uint8_t> codes(size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) codes[size_t(y) * w + x] = kOpticalDepthCode.encode(-std::log1p(-double(map.get(x, y).a)));
    packed.putCodes(0, c, codes);
  }
  std::vector<ImageRGB8> strips = packed.strips();
  if (viaJpeg) {
    for (size_t g = 0; g < strips.size(); ++g) {
      const std::string path = (farmtest::processScratchDir() / ("recolor_strip_" + std::to_string(g) + ".jpg")).string();
      writeStripJpeg(path, strips[g], quality);
      strips[g] = decodeJpeg(path);
    }
  }
  const Color c{1.0f, 0.55f, 0.2f};
  Error worst;
  for (int k = 0; k < n; ++k) {
    std::vector<RangeSpec> ranges;
    for (int i = 0; i < n; ++i) ranges.push_back({i, c, i == k ? kMapPeakOpacity : 0.0f});
    const ImageRGB8 direct = toRGB8(renderWith(s, makeTransferTable(s.job, ranges), view, w, h), {0, 0, 0});
    // The farm colours values between nodes with the neighbours' colours,
    // whatever their opacity (recolor.h's colour moments): the same colours as the direct render.
    const std::vector<Color> colors(size_t(n), c);
    std::vector<float> alphas(size_t(n), 0.0f);
    alphas[size_t(k)] = kMapPeakOpacity;
    SampleManifest m;
    m.curves = n;
    m.sigma = s.job.transfer.sigma;
    const ImageRGB8 recolored = recolorView(m, {strips, {}, {}}, {0, 0, w, h}, colors, alphas, RecolorBlend::Mix);
    const Error e = compare(direct, recolored);
    worst.mean = std::max(worst.mean, e.mean);
    worst.meanVisible = std::max(worst.meanVisible, e.meanVisible);
    worst.max = std::max(worst.max, e.max);
  }
  return worst;
}

struct Case {
  const char* name;
  DatasetSource source;
  OrbitView view;
};
const Case kCases[] = {{"marschner-lobb", DatasetSource::MarschnerLobb, {30, 60, 1}},
                       {"taylor-green", DatasetSource::TaylorGreen, {200, 110, 1}},
                       {"sphere-shells", DatasetSource::SphereShells, {75, 20, 1}}};

// The largest change of a curve's opacity at the maps' peak between two
// neighbouring codes, in 8-bit steps (3.6, where tau is about 1).
double steepestCodeStep() {
  double worst = 0;
  for (int c = 0; c < 255; ++c)
    worst = std::max(worst, 255 * (std::exp(-kOpticalDepthCode.decode(c)) - std::exp(-kOpticalDepthCode.decode(c + 1))));
  return worst;
}

TEST(RecolorVsDirectRender, WithoutJpegOnlyQuantisationDiffers) {
  for (const Case& cs : kCases) {
    const Scene s = makeScene(cs.source, 48, 6);
    const Error e = worstOverCurves(s, cs.view, 96, 96, 0, false);
    std::printf("%-15s no JPEG:  mean %.3f, mean over visible %.3f, max %d (8-bit steps)\n", cs.name, e.mean,
                e.meanVisible, e.max);
    EXPECT_LE(e.max, 0.5 * steepestCodeStep() + 0.5) << cs.name;  // half a code and the rounding of C * opacity
  }
}

TEST(RecolorVsDirectRender, JpegQuality95StaysWithinTheStatedTolerance) {
  for (const Case& cs : kCases) {
    const Scene s = makeScene(cs.source, 48, 6);
    const Error e = worstOverCurves(s, cs.view, 96, 96, 95, true);
    std::printf("%-15s JPEG q95: mean %.3f, mean over visible %.3f, max %d (8-bit steps)\n", cs.name, e.mean,
                e.meanVisible, e.max);
    RecordProperty(std::string(cs.name) + "_mean", std::to_string(e.mean));
    RecordProperty(std::string(cs.name) + "_max", std::to_string(e.max));
    EXPECT_STREQ(stripJpegColorTransform(), "RGB");
    // JPEG's error of a few codes at edges, each worth up to steepestCodeStep()
    // (measured: mean <= 0.67, max 26; see the top of this file).
    EXPECT_LT(e.mean, 1.0) << cs.name;
    EXPECT_LE(e.max, 9 * steepestCodeStep()) << cs.name;
  }
}

TEST(RecolorVsDirectRender, LowerJpegQualityGivesSmallerFiles) {
  const Scene s = makeScene(DatasetSource::MarschnerLobb, 48, 6);
  PackedStrips packed(6, 2, 96, 96);
  for (int v = 0; v < 2; ++v)
    for (int c = 0; c < 6; ++c)
      packed.put(v, c, renderWith(s, makeCurveTable(s.job, c, kMapPeakOpacity), {float(90 * v), 60, 1}, 96, 96));
  size_t previous = 0;
  for (int q : {20, 40, 60, 80, 95}) {
    size_t bytes = 0;
    for (const ImageRGB8& strip : packed.strips()) bytes += encodeStripJpeg(strip, q).size();
    std::printf("quality %3d: %zu bytes\n", q, bytes);
    EXPECT_GT(bytes, previous) << "quality " << q;
    previous = bytes;
  }
}

}  // namespace
}  // namespace farm
