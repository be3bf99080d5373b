// manifest.json written and read with nlohmann-json: the library does the
// escaping and the parsing; this file says what each field means and checks,
// on reading, everything a viewer relies on, naming the field that is wrong
// ("manifest.json: rings[1].views[2].width: must be a whole number").
#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "farm/core/atomic_file.h"
#include "farm/samples/depth_layers.h"
#include "farm/core/version.h"
#include "farm/samples/manifest.h"
#include "farm/transfer/transfer_function.h"  // defaultCurveColor

namespace farm {

namespace {

using Json = nlohmann::ordered_json;

const char* const kFormat = "volfarm-samples";
const char* const kChannelNames[] = {"r", "g", "b"};
const char* const kZenithRule = "zenith_r = 180 * (r + 0.5) / zenithSteps degrees (polar angle from +z)";
const char* const kAzimuthRule = "azimuth_k = 360 * k / n_r degrees about +z from +x, k = 0..n_r-1";
const char* const kPoleAwareRule = "n_r = max(1, round(azimuthSteps * sin(zenith_r))) when poleAware, else azimuthSteps";
// Version 1's maps and depth layers, written again only when a version 1 set is (sample_merge.cpp).
const char* const kOpacityRule = "channel byte / 255 = accumulated opacity of the curve alone (peak opacity 1, white)";
const char* const kThesisRecolorRule =
    "C_out = sum_i I_i * (alpha_i / alpha_T) * C_i, alpha_T = sum_i alpha_i; alpha_T = 0 gives black";
const char* const kDepth16Encoding =
    "uint16 per pixel: 0 = opacity never reaches 0.5; else 1 + round(d * 65534), d = (t - near) / (far - near), "
    "t = ray distance from the eye, near/far = eye distance to the volume centre -/+ bounding-sphere radius";
// Version 2 (farm/samples/map_coding.h, depth_layers.h, docs/explorer.md).
const char* const kOpticalDepthRule =
    "channel byte c: the optical depth of the curve alone at its peak opacity (white, whole ray), "
    "tau = tau0 * (exp(c / 255 * ln(1 + tauMax / tau0)) - 1)";
const char* const kLayersRecolorRule =
    "curve i at opacity alpha_i: x_i = tau_i * Li_1.5(alpha_i) / Li_1.5(peakOpacity); with depth layers its two "
    "layers (run: x_i * share at runDepth, rest: x_i * (1 - share) at restDepth) composited front to back, colour "
    "C_i (1 - up - down) + C_(i+1) up + C_(i-1) down; without, the curves mixed evenly: C = (1 - exp(-X)) * "
    "sum_i x_i C_i' / X, X = sum_i x_i";
const char* const kLayerRules[] = {
    "byte / 255: the share of the curve's optical depth in its first run (pieces of per-voxel opacity above "
    "runOpacity at the peak opacity, up to the next piece at or below it)",
    "byte / 255: the first run's opacity-weighted mean depth d = (t - near) / (far - near), t = ray distance from the "
    "eye, near/far = eye distance to the volume centre -/+ bounding-sphere radius; filled where the curve has none",
    "byte / 255: the same of the curve's other pieces",
    "byte / 255: the opacity-weighted mean hat weight of the next colour node, clamp((x - centre_i) * (N + 1), 0, 1)",
    "byte / 255: the same of the previous colour node, clamp((centre_i - x) * (N + 1), 0, 1)"};
const char* const kTransferAxisNote =
    "data values at the transfer function's x = 0 and x = 1: value = x0 + x * (x1 - x0); curve i is centred at "
    "x = centre";
const char* const kTimeRule = "physical time of dataset step t = start + perStep * t";
const char* const kCameraNote =
    "eye on a sphere around the volume centre at the distance where the bounding sphere fills the field of view of "
    "the shorter image side; zenith = polar angle from +z, azimuth about +z from +x";

// A float as the shortest decimal that reads back as the same float (0.04,
// not 0.039999999105930328), for people who read the file.
double decimal(float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  *r.ptr = 0;
  return std::strtod(buf, nullptr);
}

Json vec3(float x, float y, float z) { return Json::array({decimal(x), decimal(y), decimal(z)}); }

// Reading with the path of every value, for the error messages.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw ManifestError(file_, where.empty() ? what : where + ": " + what);
  }
  static std::string at(const std::string& where, const char* key) { return where.empty() ? key : where + "." + key; }
  static std::string at(const std::string& where, size_t i) { return where + "[" + std::to_string(i) + "]"; }

  const Json& field(const Json& object, const char* key, const std::string& where) const {
    if (!object.is_object()) fail(where, "must be an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(at(where, key), "missing");
    return *it;
  }
  bool has(const Json& object, const char* key) const {
    const auto it = object.find(key);
    return it != object.end() && !it->is_null();
  }
  std::string text(const Json& object, const char* key, const std::string& where) const {
    const Json& v = field(object, key, where);
    if (!v.is_string()) fail(at(where, key), "must be a string");
    return v.get<std::string>();
  }
  double number(const Json& v, const std::string& where) const {
    if (!v.is_number()) fail(where, "must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(where, "must be finite");
    return d;
  }
  double number(const Json& object, const char* key, const std::string& where) const {
    return number(field(object, key, where), at(where, key));
  }
  int64_t whole(const Json& v, const std::string& where) const {
    const double d = number(v, where);
    if (d != std::floor(d) || std::fabs(d) > 9e15) fail(where, "must be a whole number");
    return int64_t(d);
  }
  int integer(const Json& object, const char* key, const std::string& where, int min = INT32_MIN) const {
    const int64_t v = whole(field(object, key, where), at(where, key));
    if (v < min || v > INT32_MAX) fail(at(where, key), "must be at least " + std::to_string(min));
    return int(v);
  }
  bool boolean(const Json& object, const char* key, const std::string& where) const {
    const Json& v = field(object, key, where);
    if (!v.is_boolean()) fail(at(where, key), "must be true or false");
    return v.get<bool>();
  }
  const Json& array(const Json& object, const char* key, const std::string& where) const {
    const Json& v = field(object, key, where);
    if (!v.is_array()) fail(at(where, key), "must be an array");
    return v;
  }
  std::vector<double> numbers(const Json& object, const char* key, const std::string& where, size_t count) const {
    const Json& a = array(object, key, where);
    if (a.size() != count) fail(at(where, key), "must hold " + std::to_string(count) + " numbers");
    std::vector<double> v;
    for (size_t i = 0; i < a.size(); ++i) v.push_back(number(a[i], at(at(where, key), i)));
    return v;
  }

 private:
  std::string file_;
};

// The maps' code: version 2 names it; version 1's maps are opacity at peak 1.
void readMapCode(const Reader& r, const Json& cs, SampleManifest& m) {
  m.peakOpacity = r.has(cs, "peakOpacity") ? float(r.number(cs, "peakOpacity", "curves")) : 1.0f;
  if (!(m.peakOpacity > 0 && m.peakOpacity <= 1)) r.fail("curves.peakOpacity", "must lie in (0, 1]");
  m.opticalDepthMaps = m.version >= 2;
  if (!m.opticalDepthMaps) return;
  const Json& code = r.field(cs, "opticalDepthCode", "curves");
  m.tau0 = r.number(code, "tau0", "curves.opticalDepthCode");
  m.tauMax = r.number(code, "tauMax", "curves.opticalDepthCode");
  if (!(m.tau0 > 0 && m.tauMax > m.tau0)) r.fail("curves.opticalDepthCode", "needs 0 < tau0 < tauMax");
}

void readDepthLayers(const Reader& r, const Json& d, SampleManifest& m) {
  const Json& kinds = r.array(d, "kinds", "depthLayers");
  if (int(kinds.size()) != kLayerKinds) r.fail("depthLayers.kinds", "must list " + std::to_string(kLayerKinds) + " kinds");
  for (int k = 0; k < kLayerKinds; ++k)
    if (!kinds[size_t(k)].is_string() || kinds[size_t(k)].get<std::string>() != layerKindName(layerKind(k)))
      r.fail(Reader::at("depthLayers.kinds", size_t(k)), std::string("must be \"") + layerKindName(layerKind(k)) + "\"");
  m.runOpacity = r.number(d, "runOpacity", "depthLayers");
}

// Version 1: one 16-bit PNG per curve.
void readDepthFiles(const Reader& r, const Json& files, const std::string& fw, const SampleManifest& m, ManifestFiles& f) {
  if (r.has(files, "depth")) {
    const Json& depth = r.array(files, "depth", fw);
    for (size_t k = 0; k < depth.size(); ++k) {
      if (!depth[k].is_string()) r.fail(Reader::at(fw + ".depth", k), "must be a file name");
      f.depth.push_back(depth[k].get<std::string>());
    }
  }
  if (m.depthLayers && int(f.depth.size()) != m.curves)
    r.fail(fw + ".depth", "lists " + std::to_string(f.depth.size()) + " depth files for " + std::to_string(m.curves) + " curves");
}

// Version 2: per layer kind, one JPEG per channel group.
void readLayerFiles(const Reader& r, const Json& files, const std::string& fw, const SampleManifest& m, ManifestFiles& f) {
  if (!m.depthLayers) return;
  const Json& layers = r.field(files, "layers", fw);
  for (int k = 0; k < kLayerKinds; ++k) {
    const char* kind = layerKindName(layerKind(k));
    const std::string where = Reader::at(fw + ".layers", kind);
    const Json& names = r.array(layers, kind, fw + ".layers");
    if (int(names.size()) != channelGroups(m.curves))
      r.fail(where, "lists " + std::to_string(names.size()) + " files, " + std::to_string(m.curves) + " curves need " +
                        std::to_string(channelGroups(m.curves)));
    std::vector<std::string>& out = f.layers.emplace_back();
    for (size_t g = 0; g < names.size(); ++g) {
      if (!names[g].is_string()) r.fail(Reader::at(where, g), "must be a file name");
      out.push_back(names[g].get<std::string>());
    }
  }
}

std::string manifestFileOf(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path p(path);
  if (fs::is_directory(p)) return (p / "manifest.json").string();
  if (p.extension() == ".xml") return p.replace_extension(".json").string();  // the twin of older sets
  return path;
}

// The depth layers' description (null without them).
Json depthLayersJson(const SampleManifest& m) {
  if (!m.depthLayers) return nullptr;
  if (m.version < 2) return {{"threshold", 0.5}, {"format", "png16-gray"}, {"encoding", kDepth16Encoding}};
  Json kinds = Json::array(), rules = Json::object();
  for (int k = 0; k < kLayerKinds; ++k) {
    kinds.push_back(layerKindName(layerKind(k)));
    rules[layerKindName(layerKind(k))] = kLayerRules[k];
  }
  return {{"format", "jpeg-rgb"}, {"kinds", kinds}, {"runOpacity", m.runOpacity}, {"encoding", rules}};
}

Json layerFilesJson(const SampleManifest& m, const ManifestFiles& f) {
  if (!m.depthLayers) return nullptr;
  Json out = Json::object();
  for (int k = 0; k < kLayerKinds && k < int(f.layers.size()); ++k) out[layerKindName(layerKind(k))] = f.layers[size_t(k)];
  return out;
}

// What the values mean: the variable, its units (null when not given) and
// the data values at the transfer function's x = 0 and 1 (its axis).
Json variableJson(const SampleManifest& m) {
  return {{"name", m.variable},
          {"units", m.units.empty() ? Json(nullptr) : Json(m.units)},
          {"transferAxis", {decimal(m.axisMin), decimal(m.axisMax)}},
          {"note", kTransferAxisNote}};
}

// The steps' physical time, null when the job gave none.
Json timeJson(const SampleManifest& m) {
  if (!m.hasTime) return nullptr;
  return {{"start", m.timeStart},
          {"perStep", m.timePerStep},
          {"units", m.timeUnits.empty() ? Json(nullptr) : Json(m.timeUnits)},
          {"rule", kTimeRule}};
}

// Both optional: sets written before them read with the variable unnamed and
// the axis from the dataset's value range.
void readVariable(const Reader& r, const Json& j, SampleManifest& m) {
  m.axisMin = m.valueMin;
  m.axisMax = m.valueMax;
  if (!r.has(j, "variable")) return;
  const Json& v = r.field(j, "variable", "");
  m.variable = r.text(v, "name", "variable");
  if (r.has(v, "units")) m.units = r.text(v, "units", "variable");
  const auto axis = r.numbers(v, "transferAxis", "variable", 2);
  if (!(axis[1] > axis[0])) r.fail("variable.transferAxis", "must rise");
  m.axisMin = float(axis[0]);
  m.axisMax = float(axis[1]);
}

void readTime(const Reader& r, const Json& j, SampleManifest& m) {
  if (!r.has(j, "time")) return;
  const Json& t = r.field(j, "time", "");
  m.hasTime = true;
  m.timeStart = r.number(t, "start", "time");
  m.timePerStep = r.number(t, "perStep", "time");
  if (!(m.timePerStep > 0)) r.fail("time.perStep", "must be positive");
  if (r.has(t, "units")) m.timeUnits = r.text(t, "units", "time");
}

}  // namespace

std::string manifestJson(const SampleManifest& m) {
  Json j;
  j["format"] = kFormat;
  j["version"] = m.version;
  j["generator"] = "volfarm " + versionString();  // the build that wrote the set (readers ignore it)
  j["job"] = m.job;
  j["dataset"] = {{"name", m.datasetName},
                  {"source", m.datasetSource},
                  {"path", m.datasetPath},
                  {"grid", m.datasetGrid},
                  {"dims", {m.dims.x, m.dims.y, m.dims.z}},
                  {"spacing", vec3(m.spacing.x, m.spacing.y, m.spacing.z)},
                  {"valueRange", {decimal(m.valueMin), decimal(m.valueMax)}},
                  {"timesteps", m.datasetTimesteps}};
  j["variable"] = variableJson(m);
  j["time"] = timeJson(m);
  j["camera"] = {{"model", "orbit"},
                 {"projection", "perspective"},
                 {"fovDegrees", decimal(m.fovDegrees)},
                 {"zoom", decimal(m.zoom)},
                 {"note", kCameraNote}};
  j["image"] = {{"width", m.width},
                {"height", m.height},
                {"jpegQuality", m.jpegQuality},
                {"mapQuality", m.mapQuality},
                {"chromaSubsampling", m.chromaSubsampling},
                {"colorTransform", m.colorTransform},
                {"background", "#000000"}};
  j["layout"] = {{"zenithSteps", m.zenithSteps},
                 {"azimuthSteps", m.azimuthSteps},
                 {"poleAware", m.poleAware},
                 {"views", m.views},
                 {"pixelsPerTimestep", m.pixelsPerTimestep},
                 {"fullLayoutPixels", m.fullLayoutPixels},
                 {"zenithRule", kZenithRule},
                 {"azimuthRule", kAzimuthRule},
                 {"viewsPerRingRule", kPoleAwareRule},
                 {"strips", "one file per ring, views side by side in azimuth order at the pixel rectangles listed"}};
  Json list = Json::array(), groups = Json::array();
  for (int i = 0; i < m.curves; ++i) {
    const CurveChannel c = channelOfCurve(i);
    list.push_back({{"index", i},
                    {"centre", decimal(m.centres[size_t(i)])},
                    {"group", c.group},
                    {"channel", kChannelNames[c.channel]},
                    {"defaultColor", defaultCurveColor(i, m.curves).toHex()}});
  }
  for (int g = 0; g < channelGroups(m.curves); ++g) {
    Json curves = Json::array();
    for (int c = firstCurveOfGroup(g); c <= lastCurveOfGroup(g, m.curves); ++c) curves.push_back(c);
    groups.push_back({{"index", g}, {"curves", curves}, {"unusedChannels", "0"}});
  }
  j["curves"] = {{"count", m.curves},
                 {"sigma", decimal(m.sigma)},
                 {"peakOpacity", decimal(m.peakOpacity)},
                 {"intensity", m.opticalDepthMaps ? kOpticalDepthRule : kOpacityRule}};
  if (m.opticalDepthMaps) j["curves"]["opticalDepthCode"] = {{"tau0", m.tau0}, {"tauMax", m.tauMax}};
  j["curves"]["recolor"] = m.version >= 2 ? kLayersRecolorRule : kThesisRecolorRule;
  j["curves"]["list"] = list;
  j["curves"]["groups"] = groups;
  j["timesteps"] = m.timesteps;
  if (m.colorStrips) {
    Json ranges = Json::array();
    for (const RangeSpec& r : m.colorRanges)
      ranges.push_back({{"index", r.index}, {"color", r.color.toHex()}, {"alpha", decimal(r.alpha)}});
    j["colorStrips"] = {{"background", "#000000"}, {"ranges", ranges}};
  } else {
    j["colorStrips"] = nullptr;
  }
  j["depthLayers"] = depthLayersJson(m);
  Json rings = Json::array();
  for (const ManifestRing& r : m.rings) {
    Json views = Json::array(), files = Json::array();
    for (size_t v = 0; v < r.views.size(); ++v) {
      const Rect2i& rc = r.views[v];
      views.push_back({{"index", v},
                       {"azimuth", decimal(r.azimuths[v])},
                       {"x", rc.x0},
                       {"y", rc.y0},
                       {"width", rc.width()},
                       {"height", rc.height()}});
    }
    for (const ManifestFiles& f : r.files) {
      Json entry = {{"timestep", f.timestep},
                    {"curveGroups", f.curveGroups},
                    {"color", f.color.empty() ? Json(nullptr) : Json(f.color)}};
      entry["accuracy"] = f.accuracy ? accuracyJson(*f.accuracy) : Json(nullptr);
      if (m.version < 2) entry["depth"] = f.depth;
      else entry["layers"] = layerFilesJson(m, f);
      files.push_back(entry);
    }
    rings.push_back({{"index", r.index},
                     {"zenith", decimal(r.zenith)},
                     {"stripWidth", r.stripWidth},
                     {"stripHeight", r.stripHeight},
                     {"views", views},
                     {"files", files}});
  }
  j["rings"] = rings;
  return j.dump(2) + "\n";
}

uint64_t writeManifest(const std::string& dir, const SampleManifest& m) {
  const std::string text = manifestJson(m);
  const std::string path = (std::filesystem::path(dir) / "manifest.json").string();
  AtomicFile out(path);
  {
    std::ofstream f(out.tempPath(), std::ios::binary);
    f << text;
    f.flush();
    if (!f) throw std::runtime_error("cannot write " + path);
  }
  out.commit();
  return text.size();
}

SampleManifest parseManifestJson(const std::string& text, const std::string& file) {
  Reader r(file);
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::parse_error& e) {
    r.fail("", std::string("not valid JSON at byte ") + std::to_string(e.byte) + ": " + e.what());
  }
  if (!j.is_object()) r.fail("", "not a sample manifest (not a JSON object)");
  if (!r.has(j, "format") || r.text(j, "format", "") != kFormat) r.fail("format", std::string("must be \"") + kFormat + "\"");
  SampleManifest m;
  m.version = r.integer(j, "version", "");
  if (m.version < 1 || m.version > SampleManifest::kVersion)
    r.fail("version", std::to_string(m.version) + ", this reader knows 1 to " + std::to_string(SampleManifest::kVersion));
  m.job = r.text(j, "job", "");
  const Json& d = r.field(j, "dataset", "");
  m.datasetName = r.text(d, "name", "dataset");
  m.datasetSource = r.text(d, "source", "dataset");
  m.datasetPath = r.text(d, "path", "dataset");
  if (r.has(d, "grid")) m.datasetGrid = r.text(d, "grid", "dataset");  // written since the one-manifest change
  const auto dims = r.numbers(d, "dims", "dataset", 3), sp = r.numbers(d, "spacing", "dataset", 3);
  for (double v : dims)
    if (v < 1 || v != std::floor(v)) r.fail("dataset.dims", "must be whole numbers of at least 1");
  m.dims = {int(dims[0]), int(dims[1]), int(dims[2])};
  m.spacing = {float(sp[0]), float(sp[1]), float(sp[2])};
  const auto range = r.numbers(d, "valueRange", "dataset", 2);
  m.valueMin = float(range[0]);
  m.valueMax = float(range[1]);
  m.datasetTimesteps = r.integer(d, "timesteps", "dataset", 1);
  readVariable(r, j, m);
  readTime(r, j, m);
  const Json& c = r.field(j, "camera", "");
  m.fovDegrees = float(r.number(c, "fovDegrees", "camera"));
  m.zoom = float(r.number(c, "zoom", "camera"));
  const Json& im = r.field(j, "image", "");
  m.width = r.integer(im, "width", "image", 1);
  m.height = r.integer(im, "height", "image", 1);
  m.jpegQuality = r.integer(im, "jpegQuality", "image", 1);
  // Optional: sets written before it coded their maps at jpegQuality too.
  m.mapQuality = r.has(im, "mapQuality") ? r.integer(im, "mapQuality", "image", 1) : m.jpegQuality;
  m.chromaSubsampling = r.text(im, "chromaSubsampling", "image");
  m.colorTransform = r.text(im, "colorTransform", "image");
  const Json& l = r.field(j, "layout", "");
  m.zenithSteps = r.integer(l, "zenithSteps", "layout", 1);
  m.azimuthSteps = r.integer(l, "azimuthSteps", "layout", 1);
  m.poleAware = r.boolean(l, "poleAware", "layout");
  m.views = r.integer(l, "views", "layout", 1);
  m.pixelsPerTimestep = r.whole(r.field(l, "pixelsPerTimestep", "layout"), "layout.pixelsPerTimestep");
  m.fullLayoutPixels = r.whole(r.field(l, "fullLayoutPixels", "layout"), "layout.fullLayoutPixels");
  const Json& cs = r.field(j, "curves", "");
  m.curves = r.integer(cs, "count", "curves", 1);
  m.sigma = float(r.number(cs, "sigma", "curves"));
  readMapCode(r, cs, m);
  const Json& list = r.array(cs, "list", "curves");
  if (int(list.size()) != m.curves)
    r.fail("curves.list", "lists " + std::to_string(list.size()) + " of " + std::to_string(m.curves) + " curves");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = Reader::at("curves.list", i);
    const CurveChannel ch = channelOfCurve(int(i));
    if (r.integer(list[i], "index", where) != int(i)) r.fail(where + ".index", "out of order");
    if (r.integer(list[i], "group", where) != ch.group || r.text(list[i], "channel", where) != kChannelNames[ch.channel])
      r.fail(where, "curve i must be in group i/3, channel r|g|b of i%3");
    m.centres.push_back(float(r.number(list[i], "centre", where)));
  }
  const Json& ts = r.array(j, "timesteps", "");
  for (size_t i = 0; i < ts.size(); ++i) m.timesteps.push_back(int(r.whole(ts[i], Reader::at("timesteps", i))));
  if (m.timesteps.empty()) r.fail("timesteps", "must list at least one time step");
  if (r.has(j, "colorStrips")) {
    m.colorStrips = true;
    const Json& ranges = r.array(r.field(j, "colorStrips", ""), "ranges", "colorStrips");
    for (size_t i = 0; i < ranges.size(); ++i) {
      const std::string where = Reader::at("colorStrips.ranges", i);
      RangeSpec rs;
      rs.index = r.integer(ranges[i], "index", where, 0);
      if (!Color::fromHex(r.text(ranges[i], "color", where), rs.color)) r.fail(where + ".color", "must be #rrggbb");
      rs.alpha = float(r.number(ranges[i], "alpha", where));
      m.colorRanges.push_back(rs);
    }
  }
  m.depthLayers = r.has(j, "depthLayers");
  if (m.depthLayers && m.version >= 2) readDepthLayers(r, r.field(j, "depthLayers", ""), m);
  const Json& rings = r.array(j, "rings", "");
  if (rings.empty()) r.fail("rings", "must list at least one ring");
  for (size_t ri = 0; ri < rings.size(); ++ri) {
    const std::string where = Reader::at("rings", ri);
    const Json& rn = rings[ri];
    ManifestRing ring;
    ring.index = r.integer(rn, "index", where, 0);
    ring.zenith = float(r.number(rn, "zenith", where));
    ring.stripWidth = r.integer(rn, "stripWidth", where, 1);
    ring.stripHeight = r.integer(rn, "stripHeight", where, 1);
    const Json& views = r.array(rn, "views", where);
    if (views.empty()) r.fail(where + ".views", "must list at least one view");
    for (size_t v = 0; v < views.size(); ++v) {
      const std::string vw = Reader::at(where + ".views", v);
      ring.azimuths.push_back(float(r.number(views[v], "azimuth", vw)));
      const int x = r.integer(views[v], "x", vw), y = r.integer(views[v], "y", vw);
      const Rect2i rect{x, y, x + r.integer(views[v], "width", vw, 1), y + r.integer(views[v], "height", vw, 1)};
      if (rect.x0 < 0 || rect.y0 < 0 || rect.x1 > ring.stripWidth || rect.y1 > ring.stripHeight)
        r.fail(vw, rect.toString() + " lies outside its " + std::to_string(ring.stripWidth) + "x" +
                       std::to_string(ring.stripHeight) + " strip");
      ring.views.push_back(rect);
    }
    const Json& files = r.array(rn, "files", where);
    if (files.size() != m.timesteps.size())
      r.fail(where + ".files", "lists files for " + std::to_string(files.size()) + " of " +
                                   std::to_string(m.timesteps.size()) + " time steps");
    for (size_t t = 0; t < files.size(); ++t) {
      const std::string fw = Reader::at(where + ".files", t);
      ManifestFiles f;
      f.timestep = r.integer(files[t], "timestep", fw);
      if (f.timestep != m.timesteps[t]) r.fail(fw + ".timestep", "must be " + std::to_string(m.timesteps[t]) + ", the time step of its slot");
      const Json& groups = r.array(files[t], "curveGroups", fw);
      if (int(groups.size()) != channelGroups(m.curves))
        r.fail(fw + ".curveGroups", "lists " + std::to_string(groups.size()) + " files, " + std::to_string(m.curves) +
                                        " curves need " + std::to_string(channelGroups(m.curves)));
      for (size_t g = 0; g < groups.size(); ++g) {
        if (!groups[g].is_string()) r.fail(Reader::at(fw + ".curveGroups", g), "must be a file name");
        f.curveGroups.push_back(groups[g].get<std::string>());
      }
      if (r.has(files[t], "color")) f.color = r.text(files[t], "color", fw);
      if (m.version < 2) readDepthFiles(r, files[t], fw, m, f);
      else readLayerFiles(r, files[t], fw, m, f);
      if (r.has(files[t], "accuracy")) try {
          f.accuracy = parseStripAccuracy(files[t]["accuracy"]);
        } catch (const std::invalid_argument& e) {
          r.fail(fw + ".accuracy", e.what());
        }
      const std::vector<std::string> names = f.allFiles();
      for (const std::string& name : names)  // a viewer opens them beside the manifest, never elsewhere
        if (name.empty() || name == "." || name == ".." || name.find_first_of("/\\") != std::string::npos)
          r.fail(fw, "file name '" + name + "' must be a plain name inside the set's folder");
      ring.files.push_back(std::move(f));
    }
    m.rings.push_back(std::move(ring));
  }
  return m;
}

SampleManifest readManifest(const std::string& given) {
  const std::string path = manifestFileOf(given);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ManifestError(path, std::filesystem::exists(path) ? "cannot be read" : "no such file");
  std::stringstream text;
  text << in.rdbuf();
  return parseManifestJson(text.str(), path);
}

}  // namespace farm
