#include "farm/samples/strip_packing.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <tbb/parallel_for.h>

#include "farm/samples/sample_layout.h"

namespace farm {

ImageRGB8 makeStrip(int views, int viewWidth, int viewHeight) {
  ImageRGB8 s;
  s.width = views * viewWidth;
  s.height = viewHeight;
  s.rgb.assign(size_t(s.width) * size_t(s.height) * 3, 0);
  return s;
}

PackedStrips::PackedStrips(int curves, int views, int viewWidth, int viewHeight)
    : curves_(curves), views_(views), w_(viewWidth), h_(viewHeight) {
  if (curves < 1 || views < 1 || viewWidth < 1 || viewHeight < 1)
    throw std::invalid_argument("PackedStrips: curves, views and view size must be positive");
  for (int g = 0; g < channelGroups(curves); ++g) strips_.push_back(makeStrip(views, viewWidth, viewHeight));  // no copies
}

uint8_t& PackedStrips::at(int view, int curve, int x, int y) {
  const CurveChannel c = channelOfCurve(curve);
  ImageRGB8& s = strips_[size_t(c.group)];
  return s.rgb[(size_t(y) * size_t(s.width) + size_t(view * w_ + x)) * 3 + size_t(c.channel)];
}

void PackedStrips::put(int view, int curve, const PartialImage& map) {
  if (view < 0 || view >= views_ || curve < 0 || curve >= curves_)
    throw std::out_of_range("PackedStrips::put: view " + std::to_string(view) + " curve " + std::to_string(curve));
  if (map.width() != w_ || map.height() != h_)
    throw std::invalid_argument("PackedStrips::put: opacity map is " + std::to_string(map.width()) + "x" +
                                std::to_string(map.height()) + ", views are " + std::to_string(w_) + "x" +
                                std::to_string(h_));
  // Row by row: the map's rect from its pixels, the rest of the view transparent.
  const Rect2i& r = map.rect();
  const int x0 = std::clamp(r.x0, 0, w_), x1 = std::clamp(r.x1, x0, w_);
  for (int y = 0; y < h_; ++y) {
    uint8_t* row = &at(view, curve, 0, y);
    for (int x = 0; x < w_; ++x) row[size_t(x) * 3] = 0;
    if (y < r.y0 || y >= r.y1 || x0 == x1) continue;
    const RGBA* src = &map.at(x0, y);
    for (int x = x0; x < x1; ++x) row[size_t(x) * 3] = quantiseOpacity((src++)->a);
  }
}

void PackedStrips::put(int view, const std::vector<PartialImage>& maps) {
  if (int(maps.size()) != curves_)
    throw std::invalid_argument("PackedStrips::put: " + std::to_string(maps.size()) + " maps for " +
                                std::to_string(curves_) + " curves");
  // Curves write disjoint bytes of the strips.
  tbb::parallel_for(0, curves_, [&](int c) { put(view, c, maps[size_t(c)]); });
}

void PackedStrips::put(int view, int curve, const std::vector<float>& opacity) {
  if (view < 0 || view >= views_ || curve < 0 || curve >= curves_)
    throw std::out_of_range("PackedStrips::put: view " + std::to_string(view) + " curve " + std::to_string(curve));
  if (opacity.size() != size_t(w_) * size_t(h_)) throw std::invalid_argument("PackedStrips::put: wrong map size");
  for (int y = 0; y < h_; ++y)
    for (int x = 0; x < w_; ++x) at(view, curve, x, y) = quantiseOpacity(opacity[size_t(y) * w_ + x]);
}

void PackedStrips::putCodes(int view, int curve, const std::vector<uint8_t>& codes) {
  if (view < 0 || view >= views_ || curve < 0 || curve >= curves_)
    throw std::out_of_range("PackedStrips::putCodes: view " + std::to_string(view) + " curve " + std::to_string(curve));
  if (codes.size() != size_t(w_) * size_t(h_)) throw std::invalid_argument("PackedStrips::putCodes: wrong map size");
  for (int y = 0; y < h_; ++y)
    for (int x = 0; x < w_; ++x) at(view, curve, x, y) = codes[size_t(y) * w_ + x];
}

float packedOpacity(const std::vector<ImageRGB8>& strips, int curve, int x, int y) {
  const CurveChannel c = channelOfCurve(curve);
  const ImageRGB8& s = strips.at(size_t(c.group));
  return float(s.rgb[(size_t(y) * size_t(s.width) + size_t(x)) * 3 + size_t(c.channel)]) / 255.0f;
}

void blitView(ImageRGB8& strip, const Rect2i& rect, const ImageRGB8& view) {
  if (view.width != rect.width() || view.height != rect.height() || rect.x1 > strip.width || rect.y1 > strip.height ||
      rect.x0 < 0 || rect.y0 < 0)
    throw std::invalid_argument("blitView: view does not fit its rectangle " + rect.toString());
  for (int y = 0; y < view.height; ++y)
    std::copy_n(&view.rgb[size_t(y) * view.width * 3], size_t(view.width) * 3,
                &strip.rgb[(size_t(rect.y0 + y) * strip.width + size_t(rect.x0)) * 3]);
}

ImageRGB8 copyView(const ImageRGB8& strip, const Rect2i& rect) {
  if (rect.empty() || rect.x1 > strip.width || rect.y1 > strip.height || rect.x0 < 0 || rect.y0 < 0)
    throw std::invalid_argument("copyView: rectangle " + rect.toString() + " lies outside its strip");
  ImageRGB8 view;
  view.width = rect.width();
  view.height = rect.height();
  view.rgb.resize(size_t(view.width) * size_t(view.height) * 3);
  for (int y = 0; y < view.height; ++y)
    std::copy_n(&strip.rgb[(size_t(rect.y0 + y) * strip.width + size_t(rect.x0)) * 3], size_t(view.width) * 3,
                &view.rgb[size_t(y) * view.width * 3]);
  return view;
}

}  // namespace farm
