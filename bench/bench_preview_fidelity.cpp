// The explorer's preview against the farm's render: which layers a sample
// set must store so that recolouring it offline gives what a video frame of
// the same view shows (issue 21, docs/explorer.md "Fidelity").
//
//   bench_preview_fidelity --job samples.xml [--views 2:0,1:3] [--size 256] [--aref 0.5] [--out DIR]
//
// For each view of the job's rings it marches every pixel's ray with the
// farm's own scalar marcher (farm/render/marcher.h) and records the pieces
// (depth, length, value). From them it builds every candidate layer set (the
// optical depth of each curve, depths of several kinds, colour moments),
// encodes them as a samples job would (8-bit JPEG channels at the job's
// quality, 16-bit PNG depths), decodes them, recolours as a viewer would for
// the test colourings (the job's, all x0.3, all x3, one curve off, one
// alone) and measures each against farm::render of the same view and
// transfer function: PSNR and the 99th percentile of the 8-bit error.
#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include <unistd.h>

#include "farm/image/image_io.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "farm/render/marcher.h"
#include "farm/render/raycaster.h"
#include "farm/samples/depth_layers.h"
#include "farm/samples/map_coding.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/recolor_view.h"
#include "farm/samples/sample_layout.h"
#include "farm/samples/strip_packing.h"
#include "farm/transfer/transfer_function.h"

using namespace farm;

namespace {

// One piece of a ray as the marcher hands it to a model.
struct Piece {
  float t, len;
  double fraction;
  float x;
};

// Records every piece (no early termination, no skipping: every piece the
// farm's march could composite).
struct RecordingModel {
  struct Ray {
    std::vector<Piece>* out = nullptr;
  };
  static constexpr bool kPreIntegrated = false;
  bool transparent(float, float) const { return false; }
  bool done(const Ray&) const { return false; }
  void assign(Ray& r, const Ray& f) const { r = f; }
  bool addSurface(Ray&, const SurfaceHit&, Vec3f, Vec3f, RenderStats&) const { return false; }
  template <class Gradient>
  bool add(Ray& ray, const RayPiece& pc, const march::PieceValues& v, Gradient&&, Vec3f, Vec3f, RenderStats&) const {
    ray.out->push_back({pc.start, pc.length, pc.fraction, v.x});
    return false;
  }
};

using Access = OneStep<TrilinearSampler>;

// Calls f(x, y, pieces) for every pixel, rows in parallel.
template <class F>
void marchEveryPixel(const BrickVolume& vol, const Camera& cam, const RenderSettings& s, F&& f) {
  const VolumeInfo& info = vol.info();
  const Bounds3i owned{{0, 0, 0}, info.brickGrid()};
  march::Setup setup{info.spacing, toFloat(info.dims - Vec3i{1, 1, 1}), info.indexDomain(), owned,
                     info.sampleRegion(owned), s.step * info.unitLength(), false, info.normalisation()};
  march::Marcher<Access, RecordingModel> m{Access{TrilinearSampler{&vol}}, RecordingModel{}, setup, nullptr, {}};
  const Vec3f zero = info.voxelZeroWorld();
  tbb::parallel_for(0, cam.height(), [&](int y) {
    std::vector<Piece> pieces;
    RenderStats st;
    for (int x = 0; x < cam.width(); ++x) {
      pieces.clear();
      RecordingModel::Ray r{&pieces};
      const Ray ray = cam.ray(x, y);
      m.march((ray.origin - zero) / info.spacing, ray.direction / info.spacing, ray, r, st);
      f(x, y, pieces);
    }
  });
}

// What a samples job could store per pixel and curve, in floats before encoding.
struct CurveRaw {
  double tau = 0;        // optical depth at the reference opacity: -ln T, no early termination
  double tau1 = 0;       // ... at opacity 1 (today's maps, before their early termination)
  double tauLin = 0;     // ... at a tiny opacity, scaled back: the linear term, sum of G dt
  float I1 = 0;          // today's map: 1 - T at opacity 1 with the job's early termination
  float half1 = -1;      // today's depth: opacity 1 reaches 1/2
  float halfRef = -1;    // the reference opacity reaches 1/2
  float q[3] = {-1, -1, -1};  // depths where the cumulative tau reaches 1/4, 1/2, 3/4 of the total
  float front = -1, back = -1;  // first and last piece with opacity above 1/255 of a step at the reference
  double m1 = 0, m2 = 0, m3 = 0;  // tau-weighted moments of depth (normalised), divided by tau
  double mup = 0, mum = 0, wsum = 0;
  double aup = 0, adown = 0, aw = 0, tup = 0, tdown = 0, tw = 0;  // both weightings of the colour moments
  // The first run of pieces above the threshold: its optical depth and mean depth; the rest's mean depth.
  double runTau = 0, runW = 0, runT = 0, restW = 0, restT = 0, restT2 = 0;
  int runState = 0;  // 0 before, 1 in, 2 after the first run        // tau-weighted mean of the value's position beyond / before the curve's node (node units)
  float tHalfTau[2] = {-1, -1};   // depths where the reference opacity reaches 1/4 and 3/4
  double slab[16] = {};            // tau in 16 equal slabs of [near, far]
  // The curve's two halves (values below and above its node): tau, first and last depth, colour moment.
  double htau[2] = {0, 0}, hmu[2] = {0, 0};
  float hfront[2] = {-1, -1}, hback[2] = {-1, -1};
};

struct Variant {
  std::string name;
  std::vector<Color> colors;
  std::vector<float> alphas;
};

double psnrOf(const ImageRGB8& a, const ImageRGB8& b, double* p99 = nullptr) {
  double sum = 0;
  std::vector<int> d(a.rgb.size());
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    const int e = int(a.rgb[i]) - int(b.rgb[i]);
    d[i] = std::abs(e);
    sum += double(e) * e;
  }
  if (p99) {
    std::nth_element(d.begin(), d.begin() + ptrdiff_t(d.size() * 99 / 100), d.end());
    *p99 = d[d.size() * 99 / 100];
  }
  const double mse = sum / double(a.rgb.size());
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

uint8_t byteOf(float v) { return uint8_t(std::lround(clamp01(v) * 255.0f)); }

// 8-bit log code of an optical depth.
struct TauCode {
  double tau0 = 0.01, tauMax = 400;
  double scale() const { return std::log1p(tauMax / tau0); }
  uint8_t encode(double tau) const {
    if (!(tau > 0)) return 0;
    return uint8_t(std::lround(255.0 * std::min(1.0, std::log1p(tau / tau0) / scale())));
  }
  double decode(double code) const { return tau0 * std::expm1(code / 255.0 * scale()); }
};

// Maps (one float per curve and pixel) through 8-bit channels of the packed
// JPEG strips at `quality` and back; returns the decoded codes and adds the bytes.
std::vector<std::vector<float>> throughJpeg(const std::vector<std::vector<uint8_t>>& codes, int w, int h, int quality,
                                            size_t& bytes, const std::string& tmp) {
  const int n = int(codes.size());
  std::vector<std::vector<float>> out(size_t(n), std::vector<float>(size_t(w) * h));
  for (int g = 0; g < channelGroups(n); ++g) {
    ImageRGB8 img{w, h, std::vector<uint8_t>(size_t(w) * h * 3, 0)};
    for (int c = firstCurveOfGroup(g); c <= lastCurveOfGroup(g, n); ++c)
      for (size_t p = 0; p < size_t(w) * h; ++p) img.rgb[p * 3 + size_t(c - 3 * g)] = codes[size_t(c)][p];
    const std::vector<unsigned char> jpg = encodeStripJpeg(img, quality);
    bytes += jpg.size();
    std::ofstream(tmp, std::ios::binary).write(reinterpret_cast<const char*>(jpg.data()), std::streamsize(jpg.size()));
    const ImageRGB8 back = decodeJpeg(tmp);
    for (int c = firstCurveOfGroup(g); c <= lastCurveOfGroup(g, n); ++c)
      for (size_t p = 0; p < size_t(w) * h; ++p) out[size_t(c)][p] = back.rgb[p * 3 + size_t(c - 3 * g)];
  }
  return out;
}

// Depths (normalised, -1 = none) through a 16-bit PNG (depth_layers.h's code); adds the bytes.
std::vector<float> throughPng16(const std::vector<float>& d, int w, int h, size_t& bytes, const std::string& tmp,
                                int bits = 16) {
  std::vector<uint16_t> codes(d.size());
  const int top = (1 << bits) - 2;
  for (size_t i = 0; i < d.size(); ++i) codes[i] = d[i] < 0 ? 0 : uint16_t(1 + std::lround(clamp01(d[i]) * top));
  writePngGray16(tmp, w, h, codes);
  bytes += std::filesystem::file_size(tmp);
  std::vector<float> out(d.size());
  for (size_t i = 0; i < d.size(); ++i) out[i] = codes[i] == 0 ? -1.0f : float(codes[i] - 1) / float(top);
  return out;
}

// A layer of the page's composite: a curve's share of optical depth at a depth.
struct Layer {
  float depth;
  int curve;
  double tau;  // at the reference opacity
  Color color;
};

// Front to back "over" of layers, each of opacity 1 - exp(-scale_i * tau).
Color composite(std::vector<Layer>& layers, const std::vector<double>& scale) {
  std::stable_sort(layers.begin(), layers.end(), [](const Layer& a, const Layer& b) { return a.depth < b.depth; });
  Color c{0, 0, 0};
  double T = 1;
  for (const Layer& l : layers) {
    const double o = -std::expm1(-scale[size_t(l.curve)] * l.tau);
    c = c + l.color * float(T * o);
    T *= 1 - o;
  }
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The explorer's preview models against farm::render (issue 21)"};
  std::string jobPath, viewsArg = "", outDir;
  int size = 0, timestep = 0;
  float aref = 0.5f;
  double tauMax = 400, tau0 = 0.01;
  app.add_option("--job", jobPath, "a samples job")->required();
  app.add_option("--views", viewsArg, "ring:view,... (default: one view of each ring)");
  app.add_option("--size", size, "view size (default: the job's)");
  app.add_option("--time", timestep, "time step");
  app.add_option("--aref", aref, "reference opacity of the stored optical depths");
  app.add_option("--tau-max", tauMax, "largest optical depth the 8-bit code spans");
  app.add_option("--tau0", tau0, "the code's linear range");
  std::vector<int> probe;
  app.add_option("--probe", probe, "x y: print the pieces of this pixel's ray per curve");
  int qTau = 0;
  std::string only, save;
  int qMu = 0, qDepth = 0, jpegOverride = 0;
  app.add_option("--jpeg", jpegOverride, "JPEG quality of the implementation's strips (default: the job's)");
  bool alphaWeights = false, oracle = false, tWeights = false;
  app.add_flag("--t-weights", tWeights, "colour moments weighted by what each piece adds at the peak opacity");
  app.add_flag("--oracle", oracle, "also the models with exact optical depths (slow)");
  app.add_flag("--alpha-weights", alphaWeights, "colour moments weighted by each piece's opacity, not its optical depth");
  app.add_option("--q-mu", qMu, "JPEG quality of the colour moments (default: --q)");
  app.add_option("--q-depth", qDepth, "depths as 8-bit JPEG channels at this quality, holes filled (default: PNG)");
  app.add_option("--q", qTau, "JPEG quality of the optical-depth maps (default: the job's)");
  app.add_option("--only", only, "models whose name holds this");
  app.add_option("--save", save, "write this model's previews (with --out)");
  app.add_option("--out", outDir, "write PNGs of the references and the previews here");
  CLI11_PARSE(app, argc, argv);

  const JobSpec job = parseJobFile(jobPath);
  const auto source = makeVolumeSource(job.dataset);
  const VolumeInfo& info = source->info();
  const SampleLayout layout = makeSampleLayout(job, source->timesteps());
  const int n = job.transfer.curves;
  const int w = size > 0 ? size : job.samples.width, h = size > 0 ? size : job.samples.height;
  const RenderSettings s = RenderSettings::fromJob(job);
  const auto vol = source->loadAll(timestep);
  const std::string tmp = (std::filesystem::temp_directory_path() / ("preview-fidelity-" + std::to_string(::getpid()))).string();
  if (!outDir.empty()) std::filesystem::create_directories(outDir);

  std::vector<std::pair<int, int>> views;
  if (viewsArg.empty()) {
    for (const SampleRing& r : layout.rings) views.push_back({r.index, r.views() / 3});
  } else {
    std::string rest = viewsArg;
    while (!rest.empty()) {
      const size_t comma = rest.find(',');
      const std::string item = rest.substr(0, comma);
      views.push_back({std::stoi(item.substr(0, item.find(':'))), std::stoi(item.substr(item.find(':') + 1))});
      rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    }
  }

  // The colourings: the job's keyframe (or every curve at 0.5), all x0.3, all x3 (clamped to 1),
  // the brightest curve off and alone (chosen per view below).
  std::vector<RangeSpec> base;
  if (!job.keyframes.empty()) base = job.keyframes.front().ranges;
  else
    for (int i = 0; i < n; ++i) base.push_back({i, defaultCurveColor(i, n), 0.5f});
  std::vector<Color> baseColors(static_cast<size_t>(n));
  std::vector<float> baseAlphas(size_t(n), 0);
  for (const RangeSpec& r : base) baseColors[size_t(r.index)] = r.color, baseAlphas[size_t(r.index)] = r.alpha;

  // Tables: each curve alone at the reference opacity, at 1, and at a tiny one.
  auto curveTables = [&](float a) {
    std::vector<TransferTable> t;
    for (int c = 0; c < n; ++c) {
      std::vector<float> al(size_t(n), 0);
      al[size_t(c)] = a;
      const GaussianTransfer tf(n, job.transfer.sigma, std::vector<Color>(size_t(n), Color{1, 1, 1}), al);
      t.emplace_back([&](float x) { return tf(x); }, double(s.step));
    }
    return t;
  };
  const std::vector<TransferTable> refTables = curveTables(aref), oneTables = curveTables(1), tinyTables = curveTables(1e-4f);
  const double stopT = 1.0 - double(s.earlyTermination);
  const TauCode code{tau0, tauMax};
  std::printf("job %s: %s %dx%dx%d, %d curves sigma %g, step %g, %dx%d views, jpeg %d, aref %g, tau code [%g, %g]\n",
              job.name.c_str(), "dataset", info.dims.x, info.dims.y, info.dims.z, n,
              double(job.transfer.sigma), double(s.step), w, h, job.samples.jpegQuality, double(aref), tau0, tauMax);

  for (const auto& [ringIndex, viewIndex] : views) {
    const SampleRing& ring = layout.rings.at(size_t(ringIndex));
    const OrbitView view{ring.azimuths.at(size_t(viewIndex)), ring.zenith, 1.0f};
    const Camera cam = makeCamera(view, info, w, h);
    const DepthRange range = depthRangeOf(cam, info.worldBounds());
    const auto norm = [&](float t) { return clamp01((t - range.near) / (range.far - range.near)); };
    const size_t P = size_t(w) * h;
    std::vector<std::vector<CurveRaw>> raw(P, std::vector<CurveRaw>(static_cast<size_t>(n)));
    marchEveryPixel(*vol, cam, s, [&](int x, int y, const std::vector<Piece>& pieces) {
      std::vector<CurveRaw>& px = raw[size_t(y) * w + x];
      if (probe.size() == 2 && x == probe[0] && y == probe[1]) {
        for (const Piece& p : pieces) {
          std::printf("t %.4f x %.3f:", double(norm(p.t)), double(p.x));
          for (int c = 0; c < n; ++c)
            std::printf(" %.4f", -std::log1p(-std::min(0.999999, march::shortened(refTables[size_t(c)].lookup(p.x), p.fraction).alpha)));
          std::printf("\n");
        }
      }
      for (int c = 0; c < n; ++c) {
        CurveRaw& r = px[size_t(c)];
        const float node = GaussianTransfer::center(c, n);
        double T1 = 1, Tref = 1;
        bool stopped1 = false;
        std::vector<double> cum;
        cum.reserve(pieces.size());
        for (const Piece& p : pieces) {
          const double a = march::shortened(refTables[size_t(c)].lookup(p.x), p.fraction).alpha;
          const double a1 = march::shortened(oneTables[size_t(c)].lookup(p.x), p.fraction).alpha;
          const double at = march::shortened(tinyTables[size_t(c)].lookup(p.x), p.fraction).alpha;
          const double d = a >= 1 ? 50.0 : -std::log1p(-a);
          const float tm = norm(p.t + 0.5f * p.len);
          if (!stopped1 && a1 > 0) {
            const double before = T1;
            T1 -= T1 * a1;
            if (before > 0.5 && T1 <= 0.5) r.half1 = norm(p.t + p.len * float((before - 0.5) / (before - T1)));
            if (T1 <= stopT) stopped1 = true;
          }
          r.tau1 += a1 >= 1 ? 50.0 : -std::log1p(-a1);
          r.tauLin += -std::log1p(-at) / 1e-4;
          if (a > 0) {
            const double before = Tref;
            const double visible = Tref * a;
            Tref -= Tref * a;
            if (before > 0.5 && Tref <= 0.5) r.halfRef = norm(p.t + p.len * float((before - 0.5) / (before - Tref)));
            if (before > 0.75 && Tref <= 0.75) r.tHalfTau[0] = norm(p.t + p.len * float((before - 0.75) / (before - Tref)));
            if (before > 0.25 && Tref <= 0.25) r.tHalfTau[1] = norm(p.t + p.len * float((before - 0.25) / (before - Tref)));
            const bool above = a > 1.0 / 255 * s.step;
            if (above) {
              if (r.front < 0) r.front = tm;
              r.back = tm;
            }
            if (r.runState == 0 && above) r.runState = 1;
            else if (r.runState == 1 && !above) r.runState = 2;
            if (r.runState == 1) r.runTau += d, r.runW += a, r.runT += a * tm;
            else r.restW += a, r.restT += a * tm, r.restT2 += a * tm * tm;
            r.tau += d;
            r.slab[std::min(15, int(tm * 16))] += d;
            r.m1 += d * tm;
            r.m2 += d * tm * tm;
            r.m3 += d * tm * tm * tm;
            const double u = (p.x - node) * (n + 1);
            const double wgt = tWeights ? visible : alphaWeights ? a : d;
            r.mup += wgt * std::clamp(u, 0.0, 1.0);
            r.mum += wgt * std::clamp(-u, 0.0, 1.0);
            r.wsum += wgt;
            r.aup += a * std::clamp(u, 0.0, 1.0), r.adown += a * std::clamp(-u, 0.0, 1.0), r.aw += a;
            r.tup += visible * std::clamp(u, 0.0, 1.0), r.tdown += visible * std::clamp(-u, 0.0, 1.0), r.tw += visible;
            const int side = u < 0 ? 0 : 1;
            r.htau[side] += d;
            r.hmu[side] += d * std::fabs(u);
            if (a > 1.0 / 255 * s.step) {
              if (r.hfront[side] < 0) r.hfront[side] = tm;
              r.hback[side] = tm;
            }
          }
          cum.push_back(r.tau);
        }
        r.I1 = float(1 - T1);
        if (r.tau > 0) {
          for (int k = 0; k < 2; ++k)
            if (r.htau[k] > 0) r.hmu[k] /= r.htau[k];
          r.m1 /= r.tau, r.m2 /= r.tau, r.m3 /= r.tau, r.mup /= r.wsum, r.mum /= r.wsum;
          if (r.aw > 0) r.aup /= r.aw, r.adown /= r.aw;
          if (r.tw > 0) r.tup /= r.tw, r.tdown /= r.tw;
          for (int k = 0; k < 3; ++k) {
            const double target = r.tau * 0.25 * (k + 1);
            const auto it = std::lower_bound(cum.begin(), cum.end(), target);
            const size_t i = size_t(it - cum.begin());
            if (i < pieces.size()) {
              const double prev = i > 0 ? cum[i - 1] : 0;
              const double f = cum[i] > prev ? (target - prev) / (cum[i] - prev) : 0.5;
              r.q[k] = norm(pieces[i].t + pieces[i].len * float(f));
            }
          }
        }
      }
    });

    if (probe.size() == 2)
      for (int c = 0; c < n; ++c) {
        const CurveRaw& r = raw[size_t(probe[1]) * w + size_t(probe[0])][size_t(c)];
        std::printf("curve %d: tau %.3f tau1 %.3f tauLin %.3f I1 %.3f half1 %.4f halfRef %.4f q %.4f %.4f %.4f front %.4f back %.4f mean %.4f mu+ %.3f mu- %.3f\n",
                    c, r.tau, r.tau1, r.tauLin, double(r.I1), double(r.half1), double(r.halfRef), double(r.q[0]), double(r.q[1]),
                    double(r.q[2]), double(r.front), double(r.back), r.m1, r.mup, r.mum);
      }
    // The colourings of this view: the brightest curve at the base colouring is turned off, and shown alone.
    std::vector<double> weight(size_t(n), 0);
    for (size_t p = 0; p < P; ++p)
      for (int c = 0; c < n; ++c) weight[size_t(c)] += -std::expm1(-double(baseAlphas[size_t(c)]) / aref * raw[p][size_t(c)].tau);
    const int bright = int(std::max_element(weight.begin(), weight.end()) - weight.begin());
    std::vector<Variant> variants{{"default", baseColors, baseAlphas}};
    {
      Variant v{"all x0.3", baseColors, baseAlphas};
      for (float& a : v.alphas) a *= 0.3f;
      variants.push_back(v);
      v = {"all x3", baseColors, baseAlphas};
      for (float& a : v.alphas) a = std::min(1.0f, a * 3);
      variants.push_back(v);
      v = {"curve " + std::to_string(bright) + " off", baseColors, baseAlphas};
      v.alphas[size_t(bright)] = 0;
      variants.push_back(v);
      v = {"curve " + std::to_string(bright) + " alone", baseColors, std::vector<float>(static_cast<size_t>(n), 0)};
      v.alphas[size_t(bright)] = baseAlphas[size_t(bright)];
      variants.push_back(v);
    }
    const size_t V = variants.size();

    // Oracles: each curve's exact optical depth at each colouring's opacity, whole and in 16 slabs,
    // and the farm's composite from the same pieces (a check of this program against farm::render).
    std::vector<std::vector<TransferTable>> varTables(V);
    std::vector<TransferTable> varColour;
    for (const Variant& v : variants) {
      for (int c = 0; c < n; ++c) {
        std::vector<float> al(static_cast<size_t>(n), 0);
        al[size_t(c)] = v.alphas[size_t(c)];
        const GaussianTransfer tf(n, job.transfer.sigma, std::vector<Color>(static_cast<size_t>(n), Color{1, 1, 1}), al);
        varTables[size_t(&v - variants.data())].emplace_back([&](float x) { return tf(x); }, double(s.step));
      }
      const GaussianTransfer tf(n, job.transfer.sigma, v.colors, v.alphas);
      varColour.emplace_back([&](float x) { return tf(x); }, double(s.step));
    }
    std::vector<float> xExact(P * V * size_t(n)), xSlab(P * V * size_t(n) * 16);
    std::vector<Color> ownComposite(P * V);
    if (oracle) marchEveryPixel(*vol, cam, s, [&](int x, int y, const std::vector<Piece>& pieces) {
      const size_t p = size_t(y) * w + x;
      for (size_t vi = 0; vi < V; ++vi) {
        for (int c = 0; c < n; ++c) {
          double sum = 0;
          for (const Piece& pc : pieces) {
            const double a = march::shortened(varTables[vi][size_t(c)].lookup(pc.x), pc.fraction).alpha;
            const double d = a >= 1 ? 50.0 : -std::log1p(-a);
            sum += d;
            xSlab[((p * V + vi) * size_t(n) + size_t(c)) * 16 + size_t(std::min(15, int(norm(pc.t + 0.5f * pc.len) * 16)))] += float(d);
          }
          xExact[(p * V + vi) * size_t(n) + size_t(c)] = float(sum);
        }
        Color col{0, 0, 0};
        double T = 1;
        for (const Piece& pc : pieces) {
          const StepSample st = march::shortened(varColour[vi].lookup(pc.x), pc.fraction);
          col = col + Color{st.r, st.g, st.b} * float(T);
          T -= T * st.alpha;
          if (T <= stopT) break;
        }
        ownComposite[p * V + vi] = col;
      }
    });

    // Encodings.
    size_t bytesTau = 0, bytesI1 = 0, bytesMu = 0, bytesSlabs = 0;
    std::vector<std::vector<uint8_t>> tauCodes(static_cast<size_t>(n), std::vector<uint8_t>(P));
    auto i1Codes = tauCodes, mupCodes = tauCodes, mumCodes = tauCodes;
    for (size_t p = 0; p < P; ++p)
      for (int c = 0; c < n; ++c) {
        const CurveRaw& r = raw[p][size_t(c)];
        tauCodes[size_t(c)][p] = code.encode(r.tau);
        i1Codes[size_t(c)][p] = quantiseOpacity(r.I1);
        mupCodes[size_t(c)][p] = byteOf(float(2 * r.mup));
        mumCodes[size_t(c)][p] = byteOf(float(2 * r.mum));
      }
    const int q = qTau > 0 ? qTau : job.samples.jpegQuality;
    const auto tauJ = throughJpeg(tauCodes, w, h, q, bytesTau, tmp);
    const auto i1J = throughJpeg(i1Codes, w, h, job.samples.jpegQuality, bytesI1, tmp);
    const int qm = qMu > 0 ? qMu : q;
    const auto mupJ = throughJpeg(mupCodes, w, h, qm, bytesMu, tmp);
    const auto mumJ = throughJpeg(mumCodes, w, h, qm, bytesMu, tmp);
    std::vector<std::vector<std::vector<float>>> slabJ(16);  // [slab][curve][pixel]: the codes of 16 slabs
    {
      std::vector<std::vector<uint8_t>> codes(static_cast<size_t>(n), std::vector<uint8_t>(P));
      for (int k = 0; k < 16; ++k) {
        for (size_t p = 0; p < P; ++p)
          for (int c = 0; c < n; ++c) codes[size_t(c)][p] = code.encode(raw[p][size_t(c)].slab[k]);
        slabJ[size_t(k)] = throughJpeg(codes, w, h, q, bytesSlabs, tmp);
      }
    }
    // Half curves: 2n optical depths (curve c's lower half at 2c, upper at 2c + 1), colour moments, depths.
    size_t bytesHalf = 0, bytesHalfMu = 0, bytesHalfDepth = 0;
    std::vector<std::vector<float>> htauJ, hmuJ, hfrontJ, hbackJ;
    {
      std::vector<std::vector<uint8_t>> t(static_cast<size_t>(2 * n), std::vector<uint8_t>(P)), m = t, f = t, b = t;
      for (size_t p = 0; p < P; ++p)
        for (int c = 0; c < n; ++c)
          for (int k = 0; k < 2; ++k) {
            const CurveRaw& r = raw[p][size_t(c)];
            t[size_t(2 * c + k)][p] = code.encode(r.htau[k]);
            m[size_t(2 * c + k)][p] = byteOf(float(r.hmu[k]));
            f[size_t(2 * c + k)][p] = r.hfront[k] < 0 ? 0 : uint8_t(1 + std::lround(r.hfront[k] * 254));
            b[size_t(2 * c + k)][p] = r.hback[k] < 0 ? 0 : uint8_t(1 + std::lround(r.hback[k] * 254));
          }
      htauJ = throughJpeg(t, w, h, q, bytesHalf, tmp);
      hmuJ = throughJpeg(m, w, h, q, bytesHalfMu, tmp);
      // Depths as 8-bit PNG (lossless).
      for (auto* d : {&f, &b}) {
        std::vector<std::vector<float>> out;
        for (const auto& ch : *d) {
          std::vector<uint16_t> codes(ch.begin(), ch.end());
          std::vector<float> back(P);
          ImageRGB8 g{w, h, std::vector<uint8_t>(P * 3)};
          for (size_t p = 0; p < P; ++p) g.rgb[p * 3] = g.rgb[p * 3 + 1] = g.rgb[p * 3 + 2] = ch[p];
          writePng(tmp, g);  // RGB, a bound on the size of a grey PNG
          bytesHalfDepth += std::filesystem::file_size(tmp) / 3;
          for (size_t p = 0; p < P; ++p) back[p] = ch[p] == 0 ? -1.0f : float(ch[p] - 1) / 254.0f;
          out.push_back(back);
        }
        (d == &f ? hfrontJ : hbackJ) = out;
      }
    }
    // Depth kinds through PNG.
    std::map<std::string, size_t> depthBytes;
    std::map<std::string, std::vector<std::vector<float>>> depth;
    auto addDepth = [&](const std::string& kind, const std::function<float(const CurveRaw&)>& get, int bits = 16) {
      size_t b = 0;
      std::vector<std::vector<float>> d(static_cast<size_t>(n));
      for (int c = 0; c < n; ++c) {
        std::vector<float> v(P);
        for (size_t p = 0; p < P; ++p) v[p] = get(raw[p][size_t(c)]);
        d[size_t(c)] = throughPng16(v, w, h, b, tmp, bits);
      }
      if (qDepth > 0 && bits == 8) {
        // 8-bit codes 1..255 in JPEG channels; where a curve has no depth, the nearest depth of the row (or 128) fills in.
        b = 0;
        std::vector<std::vector<uint8_t>> codes(static_cast<size_t>(n), std::vector<uint8_t>(P));
        for (int c = 0; c < n; ++c)
          for (int y = 0; y < h; ++y) {
            float last = -1;
            for (int x = 0; x < w; ++x) {
              const size_t p = size_t(y) * w + x;
              float v = get(raw[p][size_t(c)]);
              if (v < 0) {
                // next defined to the right
                float next = -1;
                for (int x2 = x + 1; x2 < w && next < 0; ++x2) next = get(raw[size_t(y) * w + x2][size_t(c)]);
                v = last >= 0 ? last : next >= 0 ? next : 0.5f;
              } else {
                last = v;
              }
              codes[size_t(c)][p] = uint8_t(std::lround(clamp01(v) * 255));
            }
          }
        const auto back = throughJpeg(codes, w, h, qDepth, b, tmp);
        for (int c = 0; c < n; ++c)
          for (size_t p = 0; p < P; ++p) d[size_t(c)][p] = back[size_t(c)][p] / 255.0f;  // no "none": tau says
      }
      depthBytes[kind] = b;
      depth[kind] = std::move(d);
    };
    addDepth("half1", [](const CurveRaw& r) { return r.half1; });
    addDepth("halfRef", [](const CurveRaw& r) { return r.halfRef; }, 8);
    addDepth("q25", [](const CurveRaw& r) { return r.q[0]; }, 8);
    addDepth("q75", [](const CurveRaw& r) { return r.q[2]; }, 8);
    addDepth("front", [](const CurveRaw& r) { return r.front; }, 8);
    addDepth("back", [](const CurveRaw& r) { return r.back; }, 8);
    addDepth("q50", [](const CurveRaw& r) { return r.q[1]; }, 8);
    addDepth("runMean", [](const CurveRaw& r) { return r.runW > 0 ? float(r.runT / r.runW) : -1.0f; }, 8);
    addDepth("restMean", [](const CurveRaw& r) { return r.restW > 0 ? float(r.restT / r.restW) : -1.0f; }, 8);
    size_t bytesRun = 0;
    std::vector<std::vector<float>> runJ;
    {
      std::vector<std::vector<uint8_t>> c(static_cast<size_t>(n), std::vector<uint8_t>(P));
      for (size_t p = 0; p < P; ++p)
        for (int k = 0; k < n; ++k) {
          const CurveRaw& r = raw[p][size_t(k)];
          c[size_t(k)][p] = r.tau > 0 ? byteOf(float(r.runTau / r.tau)) : 0;
        }
      runJ = throughJpeg(c, w, h, qm, bytesRun, tmp);
    }
    addDepth("mean", [](const CurveRaw& r) { return r.tau > 0 ? float(r.m1) : -1.0f; }, 8);

    std::printf("\nring %d view %d (azimuth %g, zenith %g): bytes per view: tau %zu (q%d), today's maps %zu, colour moments %zu, 16 slabs %zu, half tau %zu mu %zu depths %zu (about);",
                ringIndex, viewIndex, double(view.azimuth), double(view.zenith), bytesTau, q, bytesI1, bytesMu, bytesSlabs,
                bytesHalf, bytesHalfMu, bytesHalfDepth);
    for (const auto& [k, b] : depthBytes) std::printf(" %s %zu", k.c_str(), b);
    std::printf("\n");

    // A curve's optical depth at a colouring's opacity, from what is stored:
    //   0 linear in alpha from the reference, 1 the shape of a crossing of the
    //   whole curve (Li_1.5), 2 the oracle (exact, from the pieces), 3 stored exactly (no coding).
    const auto li15 = [](double a) {
      double s = 0, ak = 1;
      for (int k = 1; k < 4000; ++k) {
        ak *= a;
        s += ak / (k * std::sqrt(double(k)));
        if (ak < 1e-12) break;
      }
      return s;
    };
    const auto tauAt = [&](int c, size_t p) { return code.decode(tauJ[size_t(c)][p]); };
    const auto userX = [&](size_t p, int c, size_t vi, double tau, int scaling) {
      const double a = variants[vi].alphas[size_t(c)];
      if (!(a > 0)) return 0.0;
      switch (scaling) {
        case 1: return tau * li15(a) / li15(aref);
        case 2: {
          const double total = raw[p][size_t(c)].tau;
          return total > 0 ? xExact[(p * V + vi) * size_t(n) + size_t(c)] * (tau / total) : 0.0;
        }
        default: return tau * a / aref;
      }
    };
    // Flat colour of curve c, or moved towards its neighbours' colours by the colour moments.
    const auto colorOf = [&](const Variant& v, int c, size_t p, int colorMode) {
      const Color& ci = v.colors[size_t(c)];
      if (colorMode == 0) return ci;
      const Color& up = v.colors[size_t(std::min(c + 1, n - 1))];
      const Color& dn = v.colors[size_t(std::max(c - 1, 0))];
      double mp, mm;
      if (colorMode == 1) mp = mm = job.transfer.sigma * (n + 1) / std::sqrt(2 * M_PI);  // a uniform crossing
      else mp = mupJ[size_t(c)][p] / 510.0, mm = mumJ[size_t(c)][p] / 510.0;
      const CurveRaw& rr = raw[p][size_t(c)];
      const auto q8 = [](double x) { return std::round(std::clamp(x, 0.0, 1.0) * 255) / 255; };
      if (colorMode == 5) mp = q8(rr.aup), mm = q8(rr.adown);
      if (colorMode == 6) mp = q8(rr.tup), mm = q8(rr.tdown);
      if (colorMode == 4) {
        // A slab whose colour moves evenly from front to back: seen at optical depth x, its mean
        // lies m(x) = 1/x - 1/(e^x - 1) of the way back; m(0) = 1/2 (the opacity-weighted mean).
        const auto m = [](double x) { return x < 1e-4 ? 0.5 - x / 12 : 1 / x - 1 / std::expm1(x); };
        const double tau = rr.tau, x = tau * opacityScale(v.alphas[size_t(c)], aref);
        const double mt = m(tau);
        const auto at = [&](double ma, double mtv) {
          if (0.5 - mt < 1e-3) return ma;
          const double D = (ma - mtv) / (0.5 - mt), front = ma - D / 2;
          return std::clamp(front + D * m(x), 0.0, 1.0);
        };
        mp = at(q8(rr.aup), q8(rr.tup)), mm = at(q8(rr.adown), q8(rr.tdown));
      }
      return ci * float(1 - mp - mm) + up * float(mp) + dn * float(mm);
    };

    using Model = std::function<Color(size_t p, size_t vi)>;
    std::vector<std::pair<std::string, Model>> models;
    models.push_back({"check: this march's own composite", [&](size_t p, size_t vi) { return ownComposite[p * V + vi]; }});
    models.push_back({"thesis weighted (I at 1)", [&](size_t p, size_t vi) {
                        const Variant& v = variants[vi];
                        float total = 0;
                        for (float a : v.alphas) total += a;
                        Color c{0, 0, 0};
                        if (!(total > 0)) return c;
                        for (int i = 0; i < n; ++i) c = c + v.colors[size_t(i)] * (i1J[size_t(i)][p] / 255.0f * v.alphas[size_t(i)] / total);
                        return c;
                      }});
    models.push_back({"today's depth order (I at 1, half1)", [&](size_t p, size_t vi) {
                        const Variant& v = variants[vi];
                        std::vector<Layer> l;
                        std::vector<double> k(static_cast<size_t>(n));
                        for (int i = 0; i < n; ++i) {
                          const double I = i1J[size_t(i)][p] / 255.0;
                          const double tau = I >= 1 ? 1e9 : -std::log1p(-I);
                          const float d = depth["half1"][size_t(i)][p];
                          l.push_back({d < 0 ? 2.0f : d, i, tau, v.colors[size_t(i)]});
                          k[size_t(i)] = v.alphas[size_t(i)];
                        }
                        return composite(l, k);
                      }});
    // Order-free: the curves mixed as one even medium.
    const auto mixed = [&](const std::string& name, int scaling, int colorMode) {
      models.push_back({name, [&, scaling, colorMode](size_t p, size_t vi) {
                          double X = 0;
                          Color sum{0, 0, 0};
                          for (int i = 0; i < n; ++i) {
                            const double x = userX(p, i, vi, tauAt(i, p), scaling);
                            X += x;
                            sum = sum + colorOf(variants[vi], i, p, colorMode) * float(x);
                          }
                          return X > 0 ? sum * float(-std::expm1(-X) / X) : Color{0, 0, 0};
                        }});
    };
    mixed("mix", 0, 0);
    mixed("mix, colour moments", 0, 2);
    mixed("mix, colour moments, Li1.5", 1, 2);
    mixed("mix, colour moments, oracle x", 2, 2);
    // Slabs: K equal slabs of [near, far] (merged from the 16 coded ones), the curves mixed evenly inside each.
    const auto slabs = [&](int K, int scaling, bool oracleSlabs) {
      models.push_back({"slabs " + std::to_string(K) + (scaling == 1 ? ", Li1.5" : scaling == 2 ? ", oracle x" : "") +
                            (oracleSlabs ? ", oracle slab x" : ""),
                        [&, K, scaling, oracleSlabs](size_t p, size_t vi) {
                          Color c{0, 0, 0};
                          double T = 1;
                          for (int sl = 0; sl < K; ++sl) {
                            double X = 0;
                            Color sum{0, 0, 0};
                            for (int i = 0; i < n; ++i) {
                              double x = 0;
                              for (int j = sl * 16 / K; j < (sl + 1) * 16 / K; ++j)
                                x += oracleSlabs ? xSlab[((p * V + vi) * size_t(n) + size_t(i)) * 16 + size_t(j)]
                                                 : userX(p, i, vi, code.decode(slabJ[size_t(j)][size_t(i)][p]), scaling);
                              X += x;
                              sum = sum + colorOf(variants[vi], i, p, 2) * float(x);
                            }
                            if (X > 0) {
                              const double o = -std::expm1(-X);
                              c = c + sum * float(T * o / X);
                              T *= 1 - o;
                            }
                          }
                          return c;
                        }});
    };
    for (int K : {4, 8, 16}) slabs(K, 0, false);
    slabs(16, 1, false);
    slabs(16, 0, true);
    // Layers: each curve's optical depth at one or two depths.
    const auto layered = [&](const std::string& name, int scaling, int colorMode, std::vector<std::string> kinds) {
      models.push_back({name, [&, scaling, colorMode, kinds](size_t p, size_t vi) {
                          std::vector<Layer> l;
                          std::vector<double> one(static_cast<size_t>(n), 1.0);
                          for (int i = 0; i < n; ++i) {
                            const double tau = tauAt(i, p);
                            if (!(tau > 0)) continue;
                            const Color c = colorOf(variants[vi], i, p, colorMode);
                            std::vector<float> d;
                            for (const std::string& k : kinds) d.push_back(depth[k][size_t(i)][p]);
                            for (float& x : d)
                              if (x < 0) x = *std::max_element(d.begin(), d.end());
                            for (float& x : d)
                              if (x < 0) x = 2.0f;
                            for (float x : d) l.push_back({x, i, userX(p, i, vi, tau / double(d.size()), scaling), c});
                          }
                          return composite(l, one);
                        }});
    };
    layered("half at aref", 0, 0, {"halfRef"});
    layered("half at aref, colour moments", 0, 2, {"halfRef"});
    layered("front/back", 0, 0, {"front", "back"});
    layered("front/back, colour moments", 0, 2, {"front", "back"});
    layered("front/back, colour: crossing", 0, 1, {"front", "back"});
    layered("front/back, colour moments, Li1.5", 1, 2, {"front", "back"});
    layered("front/back, colour moments, oracle x", 2, 2, {"front", "back"});
    layered("q25/q75, colour moments", 0, 2, {"q25", "q75"});
    layered("q25/q75, colour moments, oracle x", 2, 2, {"q25", "q75"});

    // Half curves as layers: front/back each with half of the half's tau.
    const auto halves = [&](const std::string& name, int scaling, int colorMode, int depthMode) {
      models.push_back({name, [&, scaling, colorMode, depthMode](size_t p, size_t vi) {
                          const Variant& v = variants[vi];
                          std::vector<Layer> l;
                          std::vector<double> one(static_cast<size_t>(n), 1.0);
                          for (int c = 0; c < n; ++c)
                            for (int k = 0; k < 2; ++k) {
                              const double tau = code.decode(htauJ[size_t(2 * c + k)][p]);
                              if (!(tau > 0)) continue;
                              const Color& ci = v.colors[size_t(c)];
                              const Color& nb = v.colors[size_t(std::clamp(c + (k ? 1 : -1), 0, n - 1))];
                              const double mu = colorMode == 0 ? 0.0 : colorMode == 1 ? job.transfer.sigma * (n + 1) * std::sqrt(2 / M_PI)
                                                                                         : hmuJ[size_t(2 * c + k)][p] / 255.0;
                              const Color col = ci * float(1 - mu) + nb * float(mu);
                              float f = hfrontJ[size_t(2 * c + k)][p], b = hbackJ[size_t(2 * c + k)][p];
                              if (f < 0) f = b;
                              if (b < 0) b = f;
                              if (f < 0) f = b = 2;
                              if (depthMode == 0) {
                                l.push_back({f, c, userX(p, c, vi, tau / 2, scaling), col});
                                l.push_back({b, c, userX(p, c, vi, tau / 2, scaling), col});
                              } else {
                                l.push_back({f, c, userX(p, c, vi, tau, scaling), col});
                              }
                            }
                          return composite(l, one);
                        }});
    };
    halves("halves front/back, colour moments, Li1.5", 1, 2, 0);
    halves("halves front/back, crossing colour, Li1.5", 1, 1, 0);
    halves("halves front, crossing colour, Li1.5", 1, 1, 1);
    halves("halves front/back, colour moments", 0, 2, 0);
    layered("front/back, colour: crossing, Li1.5", 1, 1, {"front", "back"});
    layered("q25/q75, colour moments, Li1.5", 1, 2, {"q25", "q75"});
    slabs(16, 2, false);
    layered("front/q50/back, colour moments, Li1.5", 1, 2, {"front", "q50", "back"});
    layered("front/mean/back, colour moments, Li1.5", 1, 2, {"front", "mean", "back"});

    // The first run of each curve and the rest.
    const auto runs = [&](const std::string& name, int restMode, int scaling) {
      models.push_back({name, [&, restMode, scaling](size_t p, size_t vi) {
                          std::vector<Layer> l;
                          std::vector<double> one(static_cast<size_t>(n), 1.0);
                          for (int i = 0; i < n; ++i) {
                            const double tau = tauAt(i, p);
                            if (!(tau > 0)) continue;
                            const Color c = colorOf(variants[vi], i, p, 2);
                            const double f = runJ[size_t(i)][p] / 255.0;
                            float d0 = restMode == 2 ? depth["front"][size_t(i)][p] : depth["runMean"][size_t(i)][p];
                            float d1 = restMode == 0 ? depth["restMean"][size_t(i)][p] : depth["back"][size_t(i)][p];
                            if (d0 < 0) d0 = d1;
                            if (d1 < 0) d1 = d0;
                            if (d0 < 0) d0 = d1 = 2;
                            l.push_back({d0, i, userX(p, i, vi, tau * f, scaling), c});
                            l.push_back({d1, i, userX(p, i, vi, tau * (1 - f), scaling), c});
                          }
                          return composite(l, one);
                        }});
    };
    runs("run + rest mean, Li1.5", 0, 1);
    for (const auto& [nm, mode] : {std::pair<const char*, int>{"run + rest, colour alpha-weighted", 5},
                                   {"run + rest, colour T-weighted", 6}, {"run + rest, colour between both", 4}})
      models.push_back({nm, [&, mode](size_t p, size_t vi) {
                          std::vector<Layer> l;
                          std::vector<double> one(static_cast<size_t>(n), 1.0);
                          for (int i = 0; i < n; ++i) {
                            const double tau = tauAt(i, p);
                            if (!(tau > 0)) continue;
                            const Color c = colorOf(variants[vi], i, p, mode);
                            const double f = runJ[size_t(i)][p] / 255.0;
                            float d0 = depth["runMean"][size_t(i)][p], d1 = depth["restMean"][size_t(i)][p];
                            if (d0 < 0) d0 = d1;
                            if (d1 < 0) d1 = d0;
                            if (d0 < 0) d0 = d1 = 2;
                            l.push_back({d0, i, userX(p, i, vi, tau * f, 1), c});
                            l.push_back({d1, i, userX(p, i, vi, tau * (1 - f), 1), c});
                          }
                          return composite(l, one);
                        }});
    // The rest as two points at mean -/+ sd, or as an even slab of the same mean and spread.
    const auto restSpread = [&](const std::string& name, bool slab) {
      models.push_back({name, [&, slab](size_t p, size_t vi) {
                          struct Ev {
                            float z;
                            int kind;  // 0 point, 1 slab start, 2 slab end
                            int curve;
                            double x;  // point: optical depth; slab: density per unit depth
                            Color c;
                          };
                          std::vector<Ev> ev;
                          for (int i = 0; i < n; ++i) {
                            const double tau = tauAt(i, p);
                            if (!(tau > 0)) continue;
                            const CurveRaw& r = raw[p][size_t(i)];
                            const Color c = colorOf(variants[vi], i, p, 2);
                            const double f = runJ[size_t(i)][p] / 255.0;
                            const double x = userX(p, i, vi, tau, 1);
                            float d0 = depth["runMean"][size_t(i)][p];
                            if (d0 < 0) d0 = 2;
                            ev.push_back({d0, 0, i, x * f, c});
                            if (r.restW > 0) {
                              const double m = r.restT / r.restW, sd = std::sqrt(std::max(0.0, r.restT2 / r.restW - m * m));
                              const double xr = x * (1 - f);
                              if (!slab || sd < 1e-4) {
                                ev.push_back({float(m - sd), 0, i, xr / 2, c});
                                ev.push_back({float(m + sd), 0, i, xr / 2, c});
                              } else {
                                const double a = m - std::sqrt(3.0) * sd, b = m + std::sqrt(3.0) * sd;
                                ev.push_back({float(a), 1, i, xr / (b - a), c});
                                ev.push_back({float(b), 2, i, xr / (b - a), c});
                              }
                            }
                          }
                          std::stable_sort(ev.begin(), ev.end(), [](const Ev& a, const Ev& b) { return a.z < b.z; });
                          Color out{0, 0, 0};
                          double T = 1, dens = 0;
                          Color dc{0, 0, 0};  // sum of density * colour of the open slabs
                          float z = ev.empty() ? 0 : ev.front().z;
                          for (const Ev& e : ev) {
                            if (e.z > z && dens > 0) {
                              const double X = dens * (e.z - z), o = -std::expm1(-X);
                              out = out + dc * float(T * o / dens);
                              T *= 1 - o;
                            }
                            z = std::max(z, e.z);
                            if (e.kind == 0) {
                              const double o = -std::expm1(-e.x);
                              out = out + e.c * float(T * o);
                              T *= 1 - o;
                            } else if (e.kind == 1) {
                              dens += e.x, dc = dc + e.c * float(e.x);
                            } else {
                              dens -= e.x, dc = dc + e.c * float(-e.x);
                              if (dens < 1e-12) dens = 0, dc = {0, 0, 0};
                            }
                          }
                          return out;
                        }});
    };
    restSpread("run + rest at mean -/+ sd, Li1.5", false);
    restSpread("run + rest as an even slab, Li1.5", true);
    runs("run + back, Li1.5", 1, 1);
    runs("run at front + back, Li1.5", 2, 1);

    // The implementation: the samples job's path (renderMaps with layers, the
    // strips through JPEG at the job's quality, farm::recolorView).
    std::vector<ImageRGB8> implementation[2];
    size_t implementationBytes[2] = {0, 0};
    {
      std::vector<TransferTable> tables;
      for (int c = 0; c < n; ++c) tables.push_back(makeCurveTable(job, c, kMapPeakOpacity));
      RenderSettings ms = s;
      ms.earlyTermination = 1.0f;
      MapLayers ml;
      for (int c = 0; c < n; ++c) ml.nodes.push_back(GaussianTransfer::center(c, n));
      ml.nodeScale = float(n + 1);
      ml.runOpacity = TransferTable::correctOpacity(kRunVoxelOpacity, s.step);
      RenderStats st;
      const std::vector<PartialImage> maps =
          renderMaps({vol.get(), nullptr, 0}, cam, tables, ms, {{0, 0, 0}, info.brickGrid()}, st, &ml);
      const Rect2i r = maps.front().rect();
      std::vector<std::vector<MapLayer>> full(static_cast<size_t>(n), std::vector<MapLayer>(P));
      for (int c = 0; c < n; ++c)
        for (int y = r.y0; y < r.y1; ++y)
          for (int x = r.x0; x < r.x1; ++x) full[size_t(c)][size_t(y) * w + x] = ml.pixels[size_t(c)][size_t(y - r.y0) * r.width() + (x - r.x0)];
      PackedStrips packed(n, 1, w, h);
      std::vector<uint8_t> codes(P);
      for (int c = 0; c < n; ++c) {
        for (size_t p = 0; p < P; ++p) codes[p] = kOpticalDepthCode.encode(full[size_t(c)][p].tau);
        packed.putCodes(0, c, codes);
      }
      LayerStrips ls(n, 1, w, h);
      ls.put(0, full, range);
      const int jq = jpegOverride > 0 ? jpegOverride : job.samples.jpegQuality;
      auto roundTrip = [&](const ImageRGB8& strip, size_t& bytes) {
        const std::vector<unsigned char> jpg = encodeStripJpeg(strip, jq);
        bytes += jpg.size();
        std::ofstream(tmp, std::ios::binary).write(reinterpret_cast<const char*>(jpg.data()), std::streamsize(jpg.size()));
        return decodeJpeg(tmp);
      };
      RingStrips rs;
      for (const ImageRGB8& strip : packed.strips()) rs.maps.push_back(roundTrip(strip, implementationBytes[0]));
      implementationBytes[1] = implementationBytes[0];
      for (int k = 0; k < kLayerKinds; ++k) {
        std::vector<ImageRGB8>& kind = rs.layers.emplace_back();
        for (const ImageRGB8& strip : ls.strips(layerKind(k)).strips()) kind.push_back(roundTrip(strip, implementationBytes[1]));
      }
      SampleManifest m;
      m.curves = n;
      m.sigma = job.transfer.sigma;
      m.peakOpacity = kMapPeakOpacity;
      m.tau0 = kOpticalDepthCode.tau0, m.tauMax = kOpticalDepthCode.tauMax;
      m.depthLayers = true;
      for (const Variant& v : variants) {
        implementation[0].push_back(recolorView(m, rs, {0, 0, w, h}, v.colors, v.alphas, RecolorBlend::Mix));
        implementation[1].push_back(recolorView(m, rs, {0, 0, w, h}, v.colors, v.alphas, RecolorBlend::DepthOrder));
      }
    }
    std::printf("the implementation: %zu bytes of maps, %zu with the depth layers (JPEG %d)\n", implementationBytes[0],
                implementationBytes[1], jpegOverride > 0 ? jpegOverride : job.samples.jpegQuality);
    for (int k = 0; k < 2; ++k)
      models.push_back({k ? "THE IMPLEMENTATION, depth order" : "THE IMPLEMENTATION, mixed",
                        [&, k](size_t p, size_t vi) {
                          const uint8_t* c = &implementation[k][vi].rgb[p * 3];
                          return Color{c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f};
                        }});

    // References and the table.
    std::vector<ImageRGB8> refs;
    for (const Variant& v : variants) {
      std::vector<RangeSpec> ranges;
      for (int i = 0; i < n; ++i) ranges.push_back({i, v.colors[size_t(i)], v.alphas[size_t(i)]});
      RenderStats st;
      refs.push_back(toRGB8(render({vol.get(), nullptr, 0}, cam, makeTransferTable(job, ranges), s, st), {0, 0, 0}));
      if (!outDir.empty())
        writePng(outDir + "/ring" + std::to_string(ringIndex) + "-view" + std::to_string(viewIndex) + "-" +
                     std::to_string(&v - variants.data()) + "-farm.png", refs.back());
    }
    std::printf("| model |");
    for (const Variant& v : variants) std::printf(" %s |", v.name.c_str());
    std::printf(" worst |\n|---|");
    for (size_t i = 0; i <= variants.size(); ++i) std::printf("---|");
    std::printf("\n");
    for (const auto& [name, model] : models) {
      if (!only.empty() && name.find(only) == std::string::npos && name.rfind("check", 0) != 0) continue;
      std::printf("| %s |", name.c_str());
      double worst = 99;
      for (size_t vi = 0; vi < V; ++vi) {
        ImageRGB8 img{w, h, std::vector<uint8_t>(P * 3)};
        tbb::parallel_for(size_t(0), P, [&](size_t p) {
          const Color c = model(p, vi);
          img.rgb[p * 3] = byteOf(c.r), img.rgb[p * 3 + 1] = byteOf(c.g), img.rgb[p * 3 + 2] = byteOf(c.b);
        });
        double p99 = 0;
        const double db = psnrOf(img, refs[vi], &p99);
        worst = std::min(worst, db);
        std::printf(" %.1f (%g) |", db, p99);
        if (!outDir.empty() && !save.empty() && name == save)
          writePng(outDir + "/ring" + std::to_string(ringIndex) + "-view" + std::to_string(viewIndex) + "-" +
                       std::to_string(vi) + "-model.png", img);
      }
      std::printf(" %.1f |\n", worst);
    }
  }
  std::filesystem::remove(tmp);
  return 0;
}
