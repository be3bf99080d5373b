#include "farm/samples/manifest.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "farm/core/atomic_file.h"
#include "farm/render/camera.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/transfer/transfer_function.h"

namespace farm {

namespace {

const char* const kChannelNames[] = {"r", "g", "b"};
const char* const kZenithRule = "zenith_r = 180 * (r + 0.5) / zenithSteps degrees (polar angle from +z)";
const char* const kAzimuthRule = "azimuth_k = 360 * k / n_r degrees about +z from +x, k = 0..n_r-1";
const char* const kPoleAwareRule = "n_r = max(1, round(azimuthSteps * sin(zenith_r))) when poleAware, else azimuthSteps";
const char* const kIntensityRule = "channel byte / 255 = accumulated opacity of the curve alone (peak opacity 1, white)";
const char* const kRecolorRule =
    "C_out = sum_i I_i * (alpha_i / alpha_T) * C_i, alpha_T = sum_i alpha_i; alpha_T = 0 gives black";
const char* const kDepthEncoding =
    "uint16 per pixel: 0 = opacity never reaches 0.5; else 1 + round(d * 65534), d = (t - near) / (far - near), "
    "t = ray distance from the eye, near/far = eye distance to the volume centre -/+ bounding-sphere radius";

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

const ManifestRing& SampleManifest::ring(int index) const {
  for (const ManifestRing& r : rings)
    if (r.index == index) return r;
  throw std::out_of_range("no ring " + std::to_string(index) + " (the manifest has " + std::to_string(rings.size()) +
                          ")");
}

int SampleManifest::timestepSlot(int t) const {
  for (size_t i = 0; i < timesteps.size(); ++i)
    if (timesteps[i] == t) return int(i);
  std::string have;
  for (int s : timesteps) have += (have.empty() ? "" : " ") + std::to_string(s);
  throw std::out_of_range("no time step " + std::to_string(t) + " (the manifest has: " + have + ")");
}

SampleManifest makeSampleManifest(const JobSpec& job, const VolumeInfo& info, const SampleLayout& l) {
  SampleManifest m;
  m.job = job.name;
  m.datasetName = info.name;
  m.datasetSource = toString(job.dataset.source);
  m.datasetPath = job.dataset.path;
  m.dims = info.dims;
  m.spacing = info.spacing;
  m.valueMin = info.valueMin;
  m.valueMax = info.valueMax;
  m.datasetTimesteps = job.dataset.source == DatasetSource::Vdb ? int(job.dataset.files.size()) : job.dataset.timesteps;
  m.fovDegrees = Camera::kFovDegrees;
  m.zoom = 1;
  m.width = l.width;
  m.height = l.height;
  m.jpegQuality = job.samples.jpegQuality;
  m.colorTransform = stripJpegColorTransform();
  m.zenithSteps = l.zenithSteps;
  m.azimuthSteps = l.azimuthSteps;
  m.poleAware = l.poleAware;
  m.views = l.views();
  m.pixelsPerTimestep = l.pixelsPerTimestep();
  m.fullLayoutPixels = l.fullLayoutPixels();
  m.curves = l.curves;
  m.sigma = job.transfer.sigma;
  for (int i = 0; i < l.curves; ++i) m.centres.push_back(GaussianTransfer::center(i, l.curves));
  m.timesteps = l.timesteps;
  m.colorStrips = l.colorStrips;
  if (m.colorStrips) {
    for (int i = 0; i < l.curves; ++i) m.colorRanges.push_back({i, defaultCurveColor(i, l.curves), 0.0f});
    for (const RangeSpec& r : job.keyframes.front().ranges)
      if (r.index >= 0 && r.index < l.curves) m.colorRanges[size_t(r.index)] = r;
  }
  m.depthLayers = l.depthLayers;
  for (size_t ri = 0; ri < l.rings.size(); ++ri) {
    const SampleRing& sr = l.rings[ri];
    ManifestRing r;
    r.index = sr.index;
    r.zenith = sr.zenith;
    r.azimuths = sr.azimuths;
    for (int v = 0; v < sr.views(); ++v) r.views.push_back(l.viewRect(int(ri), v));
    r.stripWidth = l.stripWidth(int(ri));
    r.stripHeight = l.height;
    for (int t : l.timesteps) {
      ManifestFiles f;
      f.timestep = t;
      for (int g = 0; g < channelGroups(l.curves); ++g) f.curveGroups.push_back(curveStripName(t, sr.index, g, l.curves));
      if (l.colorStrips) f.color = colorStripName(t, sr.index);
      if (l.depthLayers)
        for (int c = 0; c < l.curves; ++c) f.depth.push_back(depthStripName(t, sr.index, c));
      r.files.push_back(std::move(f));
    }
    m.rings.push_back(std::move(r));
  }
  return m;
}

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += char(c);  // UTF-8 passes through
        }
    }
  }
  return out + "\"";
}

std::string manifestJson(const SampleManifest& m) {
  std::ostringstream o;
  auto str = [](const std::string& s) { return jsonString(s); };
  auto boolean = [](bool b) { return b ? "true" : "false"; };
  o << "{\n";
  o << "  \"format\": \"volfarm-samples\",\n  \"version\": " << SampleManifest::kVersion << ",\n";
  o << "  \"job\": " << str(m.job) << ",\n";
  o << "  \"dataset\": {\"name\": " << str(m.datasetName) << ", \"source\": " << str(m.datasetSource)
    << ", \"path\": " << str(m.datasetPath) << ", \"dims\": [" << m.dims.x << ", " << m.dims.y << ", " << m.dims.z
    << "], \"spacing\": [" << num(m.spacing.x) << ", " << num(m.spacing.y) << ", " << num(m.spacing.z)
    << "], \"valueRange\": [" << num(m.valueMin) << ", " << num(m.valueMax)
    << "], \"timesteps\": " << m.datasetTimesteps << "},\n";
  o << "  \"camera\": {\"model\": \"orbit\", \"projection\": \"perspective\", \"fovDegrees\": " << num(m.fovDegrees)
    << ", \"zoom\": " << num(m.zoom)
    << ", \"note\": \"eye on a sphere around the volume centre at the distance where the bounding sphere fills the "
       "field of view of the shorter image side; zenith = polar angle from +z, azimuth about +z from +x\"},\n";
  o << "  \"image\": {\"width\": " << m.width << ", \"height\": " << m.height << ", \"jpegQuality\": " << m.jpegQuality
    << ", \"chromaSubsampling\": " << str(m.chromaSubsampling)
    << ", \"colorTransform\": " << str(m.colorTransform) << ", \"background\": \"#000000\"},\n";
  o << "  \"layout\": {\"zenithSteps\": " << m.zenithSteps << ", \"azimuthSteps\": " << m.azimuthSteps
    << ", \"poleAware\": " << boolean(m.poleAware) << ", \"views\": " << m.views
    << ", \"pixelsPerTimestep\": " << m.pixelsPerTimestep << ", \"fullLayoutPixels\": " << m.fullLayoutPixels
    << ",\n    \"zenithRule\": " << str(kZenithRule) << ",\n    \"azimuthRule\": " << str(kAzimuthRule)
    << ",\n    \"viewsPerRingRule\": " << str(kPoleAwareRule)
    << ",\n    \"strips\": \"one file per ring, views side by side in azimuth order at the pixel rectangles listed\"},\n";
  o << "  \"curves\": {\"count\": " << m.curves << ", \"sigma\": " << num(m.sigma) << ", \"peakOpacity\": 1"
    << ", \"intensity\": " << str(kIntensityRule) << ", \"recolor\": " << str(kRecolorRule) << ",\n    \"list\": [";
  for (int i = 0; i < m.curves; ++i) {
    const CurveChannel c = channelOfCurve(i);
    o << (i ? ",\n      " : "\n      ") << "{\"index\": " << i << ", \"centre\": " << num(m.centres[size_t(i)])
      << ", \"group\": " << c.group << ", \"channel\": \"" << kChannelNames[c.channel] << "\"}";
  }
  o << "],\n    \"groups\": [";
  for (int g = 0; g < channelGroups(m.curves); ++g) {
    o << (g ? ", " : "") << "{\"index\": " << g << ", \"curves\": [";
    for (int c = firstCurveOfGroup(g); c <= lastCurveOfGroup(g, m.curves); ++c) o << (c > 3 * g ? ", " : "") << c;
    o << "], \"unusedChannels\": \"0\"}";
  }
  o << "]},\n";
  o << "  \"timesteps\": [";
  for (size_t i = 0; i < m.timesteps.size(); ++i) o << (i ? ", " : "") << m.timesteps[i];
  o << "],\n";
  o << "  \"colorStrips\": ";
  if (m.colorStrips) {
    o << "{\"background\": \"#000000\", \"ranges\": [";
    for (size_t i = 0; i < m.colorRanges.size(); ++i)
      o << (i ? ", " : "") << "{\"index\": " << m.colorRanges[i].index << ", \"color\": "
        << str(m.colorRanges[i].color.toHex()) << ", \"alpha\": " << num(m.colorRanges[i].alpha) << "}";
    o << "]},\n";
  } else {
    o << "null,\n";
  }
  o << "  \"depthLayers\": ";
  if (m.depthLayers) o << "{\"threshold\": 0.5, \"format\": \"png16-gray\", \"encoding\": " << str(kDepthEncoding) << "},\n";
  else o << "null,\n";
  o << "  \"rings\": [";
  for (size_t ri = 0; ri < m.rings.size(); ++ri) {
    const ManifestRing& r = m.rings[ri];
    o << (ri ? ",\n    " : "\n    ") << "{\"index\": " << r.index << ", \"zenith\": " << num(r.zenith)
      << ", \"stripWidth\": " << r.stripWidth << ", \"stripHeight\": " << r.stripHeight << ",\n     \"views\": [";
    for (size_t v = 0; v < r.views.size(); ++v) {
      const Rect2i& rc = r.views[v];
      o << (v ? ",\n       " : "\n       ") << "{\"index\": " << v << ", \"azimuth\": " << num(r.azimuths[v])
        << ", \"x\": " << rc.x0 << ", \"y\": " << rc.y0 << ", \"width\": " << rc.width()
        << ", \"height\": " << rc.height() << "}";
    }
    o << "],\n     \"files\": [";
    for (size_t t = 0; t < r.files.size(); ++t) {
      const ManifestFiles& f = r.files[t];
      o << (t ? ",\n       " : "\n       ") << "{\"timestep\": " << f.timestep << ", \"curveGroups\": [";
      for (size_t g = 0; g < f.curveGroups.size(); ++g) o << (g ? ", " : "") << str(f.curveGroups[g]);
      o << "], \"color\": " << (f.color.empty() ? std::string("null") : str(f.color)) << ", \"depth\": [";
      for (size_t c = 0; c < f.depth.size(); ++c) o << (c ? ", " : "") << str(f.depth[c]);
      o << "]}";
    }
    o << "]}";
  }
  o << "]\n}\n";
  return o.str();
}

}  // namespace farm

namespace farm {

uint64_t writeManifests(const std::string& dir, const SampleManifest& m) {
  uint64_t bytes = 0;
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"manifest.json", manifestJson(m)},
                                   std::pair<std::string, std::string>{"manifest.xml", manifestXml(m)}}) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    AtomicFile out(path);
    {
      std::ofstream f(out.tempPath(), std::ios::binary);
      f << text;
      f.flush();
      if (!f) throw std::runtime_error("cannot write " + path);
    }
    out.commit();
    bytes += text.size();
  }
  return bytes;
}

}  // namespace farm
