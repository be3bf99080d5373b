#include "farm/samples/recolor_view.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "farm/image/image_io.h"
#include "farm/samples/depth_layers.h"
#include "farm/samples/map_coding.h"
#include "farm/samples/sample_layout.h"

namespace farm {

namespace {

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

ImageRGB8 readStrip(const std::filesystem::path& path, const ManifestRing& ring) {
  ImageRGB8 s = decodeJpeg(path.string());
  if (s.width != ring.stripWidth || s.height != ring.stripHeight)
    throw std::runtime_error(path.string() + ": strip is " + sizeText(s.width, s.height) + ", the manifest says " +
                             sizeText(ring.stripWidth, ring.stripHeight));
  return s;
}

uint8_t channelAt(const std::vector<ImageRGB8>& strips, int curve, int x, int y) {
  const CurveChannel c = channelOfCurve(curve);
  const ImageRGB8& s = strips[size_t(c.group)];
  return s.rgb[(size_t(y) * size_t(s.width) + size_t(x)) * 3 + size_t(c.channel)];
}

// Version 1's opaque byte: half a step below 1, what the byte can tell.
constexpr double kOpaqueTau1 = 6.2363;  // -ln(1 / 510)

}  // namespace

RingStrips readRingStrips(const SampleManifest& m, const std::string& folder, const ManifestRing& ring, int slot) {
  const std::filesystem::path dir(folder);
  const ManifestFiles& f = ring.files.at(size_t(slot));
  RingStrips s;
  for (const std::string& name : f.curveGroups) s.maps.push_back(readStrip(dir / name, ring));
  if (!m.depthLayers) return s;
  for (const std::vector<std::string>& kind : f.layers) {
    std::vector<ImageRGB8>& out = s.layers.emplace_back();
    for (const std::string& name : kind) out.push_back(readStrip(dir / name, ring));
  }
  for (const std::string& name : f.depth) {
    DepthStripImage d;
    d.codes = readPngGray16((dir / name).string(), d.width, d.height);
    if (d.width != ring.stripWidth || d.height != ring.stripHeight)
      throw std::runtime_error((dir / name).string() + ": depth strip is " + sizeText(d.width, d.height) +
                               ", the manifest says " + sizeText(ring.stripWidth, ring.stripHeight));
    s.depth16.push_back(std::move(d));
  }
  return s;
}

void curveSamplesAt(const SampleManifest& m, const RingStrips& s, int x, int y, bool depthOrder, CurveSample* out) {
  const OpticalDepthCode code{m.tau0, m.tauMax};
  const bool layers = !s.layers.empty();  // version 2's: the colour moments in either blend
  const float even = evenCrossingMoment(m.sigma, m.curves);
  for (int c = 0; c < m.curves; ++c) {
    CurveSample& o = out[c];
    const uint8_t b = channelAt(s.maps, c, x, y);
    if (m.opticalDepthMaps) o.tau = code.decode(b);
    else o.tau = b >= 255 ? kOpaqueTau1 : -std::log1p(-double(b) / 255.0);
    o.up = o.down = even;
    o.runShare = 1;
    o.runDepth = o.restDepth = 2;
    if (layers) {
      o.up = float(decodeUnit(channelAt(s.layers[size_t(LayerKind::ColourUp)], c, x, y)));
      o.down = float(decodeUnit(channelAt(s.layers[size_t(LayerKind::ColourDown)], c, x, y)));
    }
    if (layers && depthOrder) {
      o.runShare = decodeUnit(channelAt(s.layers[size_t(LayerKind::RunShare)], c, x, y));
      o.runDepth = float(decodeUnit(channelAt(s.layers[size_t(LayerKind::RunDepth)], c, x, y)));
      o.restDepth = float(decodeUnit(channelAt(s.layers[size_t(LayerKind::RestDepth)], c, x, y)));
    } else if (depthOrder && !s.depth16.empty()) {
      const DepthStripImage& d = s.depth16[size_t(c)];
      const float depth = decodeDepth16(d.codes[size_t(y) * size_t(d.width) + size_t(x)]);
      o.runDepth = o.restDepth = depth < 0 ? 2.0f : depth;  // no crossing: behind every crossing
    }
  }
}

ImageRGB8 recolorView(const SampleManifest& m, const RingStrips& s, const Rect2i& rect, const std::vector<Color>& colors,
                      const std::vector<float>& alphas, RecolorBlend blend) {
  if (int(colors.size()) != m.curves || alphas.size() != colors.size())
    throw std::invalid_argument("recolorView: need one colour and one opacity per curve");
  if (int(s.maps.size()) != channelGroups(m.curves))
    throw std::invalid_argument("recolorView: " + std::to_string(m.curves) + " curves need " +
                                std::to_string(channelGroups(m.curves)) + " map strips, got " + std::to_string(s.maps.size()));
  const bool depthOrder = blend == RecolorBlend::DepthOrder;
  if (depthOrder && s.layers.empty() && s.depth16.empty())
    throw std::invalid_argument("recolorView: depth order needs the set's depth layers");
  for (const ImageRGB8& strip : s.maps)
    if (rect.empty() || rect.x0 < 0 || rect.y0 < 0 || rect.x1 > strip.width || rect.y1 > strip.height)
      throw std::invalid_argument("recolorView: view " + rect.toString() + " lies outside a " +
                                  sizeText(strip.width, strip.height) + " strip");
  const Recoloring r(colors, alphas, m.peakOpacity);
  ImageRGB8 out;
  out.width = rect.width();
  out.height = rect.height();
  out.rgb.resize(size_t(out.width) * size_t(out.height) * 3);
  auto byte = [](float v) { return uint8_t(std::lround(clamp01(v) * 255.0f)); };  // as toRGB8
  std::vector<CurveSample> px(static_cast<size_t>(m.curves));
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      curveSamplesAt(m, s, rect.x0 + x, rect.y0 + y, depthOrder, px.data());
      const Color c = recolorPixel(px.data(), r, blend);
      uint8_t* p = &out.rgb[(size_t(y) * out.width + x) * 3];
      p[0] = byte(c.r), p[1] = byte(c.g), p[2] = byte(c.b);
    }
  return out;
}

}  // namespace farm
