#include "farm/job/job_parser.h"

#include <pugixml.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "farm/core/path_confinement.h"
#include "farm/core/time_series.h"
#include "farm/job/scene_check.h"
#include "farm/scene/time_label.h"
#include "farm/surfaces/mesh_file.h"
#include "farm/transfer/transfer_function.h"
#include "farm/volume/generators.h"

namespace farm {

JobError::JobError(std::string file, int line, const std::string& message)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + message),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

namespace {

// Reads one element strictly: every attribute must be known and well formed.
class Reader {
 public:
  Reader(const std::string& file, const std::string& text) : file_(file) {
    lineStarts_.push_back(0);
    for (size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') lineStarts_.push_back(i + 1);
  }
  int lineOf(ptrdiff_t offset) const {
    if (offset < 0) return 0;
    return int(std::upper_bound(lineStarts_.begin(), lineStarts_.end(), size_t(offset)) - lineStarts_.begin());
  }
  int line(const pugi::xml_node& n) const { return lineOf(n.offset_debug()); }
  [[noreturn]] void fail(const pugi::xml_node& n, const std::string& msg) const { throw JobError(file_, line(n), msg); }
  [[noreturn]] void failAt(int line, const std::string& msg) const { throw JobError(file_, line, msg); }

  void allowOnly(const pugi::xml_node& n, std::initializer_list<const char*> names) const {
    for (const pugi::xml_attribute& a : n.attributes()) {
      bool ok = false;
      for (const char* k : names) ok = ok || std::string(a.name()) == k;
      if (!ok) {
        std::string list;
        for (const char* k : names) list += std::string(list.empty() ? "" : ", ") + k;
        fail(n, "unknown attribute '" + std::string(a.name()) + "' on <" + n.name() + "> (allowed: " + list + ")");
      }
    }
  }

  // Elements that take attributes only: any child element or text is refused.
  void noChildren(const pugi::xml_node& n) const {
    for (const pugi::xml_node& c : n.children()) {
      if (c.type() == pugi::node_element)
        fail(c, "unexpected element <" + std::string(c.name()) + "> inside <" + n.name() + ">");
      if ((c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) &&
          std::string(c.value()).find_first_not_of(" \t\r\n") != std::string::npos)
        fail(n, "unexpected text inside <" + std::string(n.name()) + ">");
    }
  }

  double number(const pugi::xml_node& n, const char* attr, double def, double lo, double hi, bool loOpen = false) const {
    const pugi::xml_attribute a = n.attribute(attr);
    if (!a) return def;
    const std::string s = a.value();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v))
      fail(n, std::string(n.name()) + " " + attr + "=\"" + s + "\" is not a number");
    if (v < lo || v > hi || (loOpen && v == lo)) {
      std::ostringstream os;
      os << n.name() << " " << attr << "=\"" << s << "\" is out of range " << (loOpen ? "(" : "[") << lo << ", "
         << hi << "]";
      fail(n, os.str());
    }
    return v;
  }
  int integer(const pugi::xml_node& n, const char* attr, int def, int lo, int hi) const {
    const double v = number(n, attr, def, lo, hi);
    if (v != std::floor(v)) fail(n, std::string(n.name()) + " " + attr + " must be a whole number");
    return int(v);
  }
  bool boolean(const pugi::xml_node& n, const char* attr, bool def) const {
    const pugi::xml_attribute a = n.attribute(attr);
    if (!a) return def;
    const std::string s = a.value();
    if (s == "true" || s == "1") return true;
    if (s == "false" || s == "0") return false;
    fail(n, std::string(n.name()) + " " + attr + "=\"" + s + "\" must be true or false");
  }
  template <class E>
  E choice(const pugi::xml_node& n, const char* attr, E def, const std::map<std::string, E>& options) const {
    const pugi::xml_attribute a = n.attribute(attr);
    if (!a) return def;
    auto it = options.find(a.value());
    if (it != options.end()) return it->second;
    std::string list;
    for (const auto& [k, v] : options) list += std::string(list.empty() ? "" : "|") + k;
    fail(n, std::string(n.name()) + " " + attr + "=\"" + a.value() + "\" must be one of " + list);
  }
  Color color(const pugi::xml_node& n, const char* attr, Color def) const {
    const pugi::xml_attribute a = n.attribute(attr);
    if (!a) return def;
    Color c;
    if (!Color::fromHex(a.value(), c))
      fail(n, std::string(n.name()) + " " + attr + "=\"" + a.value() + "\" must be a colour #rrggbb");
    return c;
  }
  // A short text for people (units, a label): trimmed, at most `maxBytes`
  // bytes of UTF-8, no control characters.
  std::string label(const pugi::xml_node& n, const char* attr, size_t maxBytes) const {
    std::string s = n.attribute(attr).value();
    const size_t first = s.find_first_not_of(" \t"), last = s.find_last_not_of(" \t");
    s = first == std::string::npos ? "" : s.substr(first, last - first + 1);
    if (s.size() > maxBytes)
      fail(n, std::string(n.name()) + " " + attr + "=\"" + s + "\" is longer than " + std::to_string(maxBytes) + " bytes");
    for (const unsigned char c : s)
      if (c < 0x20 || c == 0x7f) fail(n, std::string(n.name()) + " " + attr + " holds a control character");
    return s;
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::vector<size_t> lineStarts_;
};

int64_t parseBitrate(const Reader& r, const pugi::xml_node& n) {
  const pugi::xml_attribute a = n.attribute("bitrate");
  if (!a) return 4000000;
  std::string s = a.value();
  double scale = 1;
  if (!s.empty() && (s.back() == 'k' || s.back() == 'K')) scale = 1e3, s.pop_back();
  else if (!s.empty() && (s.back() == 'M' || s.back() == 'm')) scale = 1e6, s.pop_back();
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v) || v * scale < 10e3 || v * scale > 1e9)
    r.fail(n, "video bitrate=\"" + std::string(a.value()) + "\" must be bits per second like 4M or 800k, from 10k to 1000M");
  return int64_t(v * scale);
}

// Units of the values and the physical time of the steps: labels for people.
void parseDatasetMeaning(const Reader& r, const pugi::xml_node& n, DatasetSpec& d) {
  d.units = r.label(n, "units", 32);
  if (n.attribute("time-per-step")) d.timePerStep = r.number(n, "time-per-step", 1, 0, 1e30, true);
  d.timeStart = r.number(n, "time-start", 0, -1e30, 1e30);
  d.timeUnits = r.label(n, "time-units", 16);
  if (!d.timePerStep && (n.attribute("time-start") || n.attribute("time-units")))
    r.fail(n, std::string("dataset ") + (n.attribute("time-start") ? "time-start" : "time-units") +
                  " needs time-per-step=\"...\" (the physical time between two steps)");
}

void parseDataset(const Reader& r, const pugi::xml_node& n, const std::string& baseDir, const ParseOptions& opt,
                  DatasetSpec& d, std::vector<std::string>& warnings) {
  r.allowOnly(n, {"source", "path", "grid", "resolution", "timesteps", "prefetch", "units", "time-start", "time-per-step",
                  "time-units"});
  r.noChildren(n);
  const std::string source = n.attribute("source").value();
  static const std::map<std::string, DatasetSource> sources = {{"gen:marschner-lobb", DatasetSource::MarschnerLobb},
                                                                {"gen:taylor-green", DatasetSource::TaylorGreen},
                                                                {"gen:sphere-shells", DatasetSource::SphereShells},
                                                                {"vdb", DatasetSource::Vdb}};
  if (source.empty()) r.fail(n, "dataset needs source=\"gen:marschner-lobb|gen:taylor-green|gen:sphere-shells|vdb\"");
  d.source = r.choice(n, "source", DatasetSource::MarschnerLobb, sources);
  d.resolution = r.integer(n, "resolution", 64, 2, 4096);
  d.timesteps = r.integer(n, "timesteps", d.source == DatasetSource::TaylorGreen ? 4 : 1, 1, 100000);
  d.grid = n.attribute("grid").value();
  d.path = n.attribute("path").value();
  d.prefetch = r.boolean(n, "prefetch", true);
  parseDatasetMeaning(r, n, d);
  if (d.source == DatasetSource::Vdb) {
    if (d.path.empty()) r.fail(n, "dataset source=\"vdb\" needs path=\"file.vdb\" (a file, a glob, or a ';' list)");
    if (n.attribute("resolution")) r.fail(n, "dataset resolution applies to generators only");
    if (!opt.dataRoot.empty()) {
      for (const std::string& item : splitTimeSeries(d.path))
        if (const std::string why = relativePathProblem(item); !why.empty()) r.fail(n, "dataset path " + why);
    }
    if (opt.checkFiles) {
      std::vector<std::string> gaps;
      try {
        d.files = expandTimeSeries(d.path, opt.dataRoot.empty() ? baseDir : opt.dataRoot, &gaps);
      } catch (const std::exception& e) {
        r.fail(n, std::string("dataset path: ") + e.what());
      }
      if (!opt.dataRoot.empty())
        for (const std::string& f : d.files)
          if (const std::string why = outsideRootProblem(f, opt.dataRoot); !why.empty())
            r.fail(n, "dataset path " + why);
      if (n.attribute("timesteps") && int(d.files.size()) != d.timesteps)
        r.fail(n, "dataset timesteps=\"" + std::to_string(d.timesteps) + "\" but path names " +
                      std::to_string(d.files.size()) + " files" + (gaps.empty() ? "" : " (" + gaps.front() + ")"));
      d.timesteps = int(d.files.size());
      for (const std::string& g : gaps)
        warnings.push_back(r.file() + ":" + std::to_string(r.line(n)) + ": dataset path: " + g);
    }
  } else if (!d.path.empty() || !d.grid.empty()) {
    r.fail(n, "dataset path and grid apply to source=\"vdb\" only");
  }
}

void parseRange(const Reader& r, const pugi::xml_node& n, int curves, RangeSpec& out) {
  r.allowOnly(n, {"index", "color", "alpha"});
  r.noChildren(n);
  if (!n.attribute("index")) r.fail(n, "range needs index=\"0..curves-1\"");
  out.index = r.integer(n, "index", 0, 0, curves - 1);
  out.color = r.color(n, "color", defaultCurveColor(out.index, curves));
  out.alpha = float(r.number(n, "alpha", 1, 0, 1));
}

void parseKeyframe(const Reader& r, const pugi::xml_node& n, const JobSpec& job, Keyframe& k) {
  r.allowOnly(n, {"azimuth", "zenith", "zoom", "roll", "time", "hold", "transition", "interpolation"});
  k.line = r.line(n);
  k.azimuth = float(r.number(n, "azimuth", 0, 0, 360));
  k.zenith = float(r.number(n, "zenith", 90, 0, 180));
  k.zoom = float(r.number(n, "zoom", 1, 0.01, 100, true));
  k.roll = float(r.number(n, "roll", 0, -180, 180));
  k.time = float(r.number(n, "time", 0, 0, std::max(0, job.dataset.timesteps - 1)));
  k.hold = r.number(n, "hold", 0, 0, 36000);
  if (n.attribute("transition")) k.transition = r.number(n, "transition", 0, 0, 36000);
  k.easing = r.choice(n, "interpolation", KeyframeEasing::Linear,
                      {{"linear", KeyframeEasing::Linear}, {"smooth", KeyframeEasing::Smooth}, {"spline", KeyframeEasing::Spline}});
  const int curves = job.transfer.curves;
  std::vector<bool> given(size_t(curves), false);
  std::vector<RangeSpec> ranges;
  bool annotated = false;
  for (const pugi::xml_node& c : n.children()) {
    if (c.type() == pugi::node_pcdata) {
      const std::string t = c.value();
      if (t.find_first_not_of(" \t\r\n") != std::string::npos) r.fail(n, "text inside <keyframe> belongs in <annotation>");
      continue;
    }
    if (c.type() != pugi::node_element) continue;
    const std::string name = c.name();
    if (name == "range") {
      RangeSpec rs;
      parseRange(r, c, curves, rs);
      if (given[size_t(rs.index)]) r.fail(c, "range index=\"" + std::to_string(rs.index) + "\" given twice");
      given[size_t(rs.index)] = true;
      ranges.push_back(rs);
    } else if (name == "annotation") {
      r.allowOnly(c, {});
      for (const pugi::xml_node& t : c.children())
        if (t.type() == pugi::node_element)
          r.fail(t, "unexpected element <" + std::string(t.name()) + "> inside <annotation> (plain UTF-8 text only)");
      if (annotated) r.fail(c, "keyframe has more than one <annotation>");
      annotated = true;
      k.annotation = c.text().get();
      const size_t a = k.annotation.find_first_not_of(" \t\r\n"), b = k.annotation.find_last_not_of(" \t\r\n");
      k.annotation = a == std::string::npos ? "" : k.annotation.substr(a, b - a + 1);
    } else {
      r.fail(c, "unknown element <" + name + "> in <keyframe> (allowed: range, annotation)");
    }
  }
  // No ranges at all: every curve visible in the default palette. Some ranges:
  // exactly those are visible, the others have opacity 0.
  k.ranges.clear();
  for (int i = 0; i < curves; ++i) k.ranges.push_back({i, defaultCurveColor(i, curves), ranges.empty() ? 0.5f : 0.0f});
  for (const RangeSpec& rs : ranges) k.ranges[size_t(rs.index)] = rs;
}

// More keyframes than this in one job (after <repeat> expansion) are refused,
// and repeats nested deeper (each level is a stack frame here: 200000 levels
// overflowed the stack).
constexpr size_t kMaxKeyframes = 100000;
constexpr int kMaxRepeatDepth = 32;

void parseKeyframes(const Reader& r, const pugi::xml_node& parent, JobSpec& job, int depth) {
  for (const pugi::xml_node& c : parent.children()) {
    if (c.type() != pugi::node_element) continue;
    const std::string name = c.name();
    if (name == "keyframe") {
      Keyframe k;
      parseKeyframe(r, c, job, k);
      job.keyframes.push_back(k);
    } else if (name == "repeat") {
      if (depth + 1 > kMaxRepeatDepth)
        r.fail(c, "repeats nest more than " + std::to_string(kMaxRepeatDepth) + " deep");
      r.allowOnly(c, {"count"});
      if (!c.attribute("count")) r.fail(c, "repeat needs count=\"n\"");
      const int count = r.integer(c, "count", 1, 1, 1000);
      const size_t first = job.keyframes.size();
      parseKeyframes(r, c, job, depth + 1);
      const size_t last = job.keyframes.size();
      if (last == first) r.fail(c, "repeat holds no keyframe");
      // Nested repeats multiply: three of count="1000" would be 10^9 keyframes from 150 bytes.
      if (first + (last - first) * size_t(count) > kMaxKeyframes)
        r.fail(c, "repeat count=\"" + std::to_string(count) + "\" makes more than " + std::to_string(kMaxKeyframes) +
                      " keyframes (" + std::to_string(last - first) + " inside, " + std::to_string(first) + " before)");
      for (int i = 1; i < count; ++i)
        for (size_t j = first; j < last; ++j) job.keyframes.push_back(job.keyframes[j]);
    } else if (depth > 0) {
      r.fail(c, "unknown element <" + name + "> in <repeat> (allowed: keyframe, repeat)");
    }
  }
  if (depth > 0)
    for (const pugi::xml_node& c : parent.children())
      if ((c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) &&
          std::string(c.value()).find_first_not_of(" \t\r\n") != std::string::npos)
        r.fail(parent, "unexpected text inside <repeat>");
}

// ----- <scene> and <overlays> (docs/job-format.md, docs/effects.md) ---------

// "x y z": three finite numbers separated by spaces or commas.
Vec3f vec3Attr(const Reader& r, const pugi::xml_node& n, const char* attr, Vec3f def, bool required) {
  const pugi::xml_attribute a = n.attribute(attr);
  if (!a) {
    if (required) r.fail(n, std::string(n.name()) + " needs " + attr + "=\"x y z\"");
    return def;
  }
  std::string s = a.value();
  for (char& c : s)
    if (c == ',') c = ' ';
  std::istringstream in(s);
  std::vector<double> v;
  std::string tok;
  bool numbers = true;
  while (in >> tok) {
    char* end = nullptr;
    errno = 0;
    v.push_back(std::strtod(tok.c_str(), &end));
    numbers = numbers && end == tok.c_str() + tok.size() && errno != ERANGE && std::isfinite(v.back());
  }
  if (v.size() != 3 || !numbers)
    r.fail(n, std::string(n.name()) + " " + attr + "=\"" + a.value() + "\" must be three numbers \"x y z\"");
  return {float(v[0]), float(v[1]), float(v[2])};
}

// Text between the children of an element that holds elements only.
void refuseText(const Reader& r, const pugi::xml_node& parent, const pugi::xml_node& c) {
  if ((c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) &&
      std::string(c.value()).find_first_not_of(" \t\r\n") != std::string::npos)
    r.fail(parent, "unexpected text inside <" + std::string(parent.name()) + ">");
}

SceneCoordinates coordinatesAttr(const Reader& r, const pugi::xml_node& n) {
  return r.choice(n, "coordinates", SceneCoordinates::Index,
                  {{"index", SceneCoordinates::Index}, {"world", SceneCoordinates::World}, {"unit", SceneCoordinates::Unit}});
}

void parseScene(const Reader& r, const pugi::xml_node& n, const std::string& baseDir, const ParseOptions& opt,
                SceneSpec& s) {
  r.allowOnly(n, {});
  s.line = r.line(n);
  std::map<std::string, int> onceAt;  // outline, light, shadows: at most once
  for (const pugi::xml_node& c : n.children()) {
    refuseText(r, n, c);
    if (c.type() != pugi::node_element) continue;
    const std::string name = c.name();
    const int line = r.line(c);
    static const std::set<std::string> known = {"isosurface", "mesh", "outline", "light", "shadows", "clip-plane", "cut-away"};
    if (!known.count(name))
      r.fail(c, "unknown element <" + name +
                    "> in <scene> (allowed: isosurface, mesh, outline, light, shadows, clip-plane, cut-away)");
    if (name == "outline" || name == "light" || name == "shadows") {
      if (onceAt.count(name)) r.fail(c, "<" + name + "> given twice in <scene> (first at line " + std::to_string(onceAt[name]) + ")");
      onceAt[name] = line;
    }
    r.noChildren(c);
    if (name == "isosurface") {
      r.allowOnly(c, {"value", "normalized", "color", "opacity"});
      if (!c.attribute("value")) r.fail(c, "isosurface needs value=\"...\" (data units, or [0, 1] with normalized=\"true\")");
      IsosurfaceSpec iso;
      iso.normalized = r.boolean(c, "normalized", false);
      iso.value = iso.normalized ? r.number(c, "value", 0, 0, 1) : r.number(c, "value", 0, -1e30, 1e30);
      iso.color = r.color(c, "color", iso.color);
      iso.opacity = float(r.number(c, "opacity", 1, 0, 1));
      iso.line = line;
      if (s.isosurfaces.size() >= 64) r.fail(c, "more than 64 isosurfaces");
      s.isosurfaces.push_back(iso);
    } else if (name == "mesh") {
      r.allowOnly(c, {"path", "color", "opacity", "coordinates"});
      MeshSpec m;
      m.path = c.attribute("path").value();
      if (m.path.empty()) r.fail(c, "mesh needs path=\"file.obj|file.ply\"");
      const std::filesystem::path p(m.path);
      m.file = p.is_absolute() ? m.path : (std::filesystem::path(baseDir) / p).lexically_normal().string();
      m.color = r.color(c, "color", m.color);
      m.opacity = float(r.number(c, "opacity", 1, 0, 1));
      m.coordinates = coordinatesAttr(r, c);
      m.line = line;
      if (opt.checkFiles) {
        try {
          const TriangleMesh mesh = readMeshFile(m.file);
        } catch (const std::exception& e) {
          r.fail(c, std::string("mesh path: ") + e.what());
        }
      }
      if (s.meshes.size() >= 64) r.fail(c, "more than 64 meshes");
      s.meshes.push_back(m);
    } else if (name == "outline") {
      r.allowOnly(c, {"color", "opacity", "radius"});
      OutlineSpec o;
      o.color = r.color(c, "color", o.color);
      o.opacity = float(r.number(c, "opacity", 1, 0, 1));
      o.radius = float(r.number(c, "radius", 0, 0, 1000));
      o.line = line;
      s.outline = o;
    } else if (name == "light") {
      r.allowOnly(c, {"type", "direction", "color", "intensity", "ambient", "diffuse", "specular", "shininess"});
      LightSpec& l = s.light;
      l.kind = r.choice(c, "type", LightKind::Headlight, {{"headlight", LightKind::Headlight}, {"scene", LightKind::Scene}});
      if (l.kind == LightKind::Scene) {
        l.direction = vec3Attr(r, c, "direction", {}, true);
        if (!(length(l.direction) > 0)) r.fail(c, "light direction=\"0 0 0\" has no direction");
        l.direction = normalize(l.direction);
      } else if (c.attribute("direction")) {
        r.fail(c, "light direction applies to type=\"scene\" only (the headlight shines from the eye)");
      }
      l.color = r.color(c, "color", l.color);
      l.intensity = float(r.number(c, "intensity", 1, 0, 100));
      l.ambient = float(r.number(c, "ambient", 0.25, 0, 1));
      l.diffuse = float(r.number(c, "diffuse", 0.65, 0, 1));
      l.specular = float(r.number(c, "specular", 0.35, 0, 1));
      l.shininess = float(r.number(c, "shininess", 24, 0, 1000));
      l.line = line;
    } else if (name == "shadows") {
      r.allowOnly(c, {"step"});
      ShadowSpec sh;
      sh.step = float(r.number(c, "step", 1, 0, 16, true));
      sh.line = line;
      s.shadows = sh;
    } else if (name == "clip-plane") {
      r.allowOnly(c, {"origin", "normal", "coordinates"});
      ClipPlaneSpec cp;
      cp.origin = vec3Attr(r, c, "origin", {}, true);
      cp.normal = vec3Attr(r, c, "normal", {}, true);
      if (!(length(cp.normal) > 0)) r.fail(c, "clip-plane normal=\"0 0 0\" has no direction");
      cp.coordinates = coordinatesAttr(r, c);
      cp.line = line;
      if (s.clipPlanes.size() >= 16) r.fail(c, "more than 16 clip planes");
      s.clipPlanes.push_back(cp);
    } else if (name == "cut-away") {
      r.allowOnly(c, {"min", "max", "coordinates"});
      CutAwaySpec ca;
      ca.min = vec3Attr(r, c, "min", {}, true);
      ca.max = vec3Attr(r, c, "max", {}, true);
      if (!(ca.min.x < ca.max.x && ca.min.y < ca.max.y && ca.min.z < ca.max.z))
        r.fail(c, "cut-away min=\"" + std::string(c.attribute("min").value()) + "\" must be below max=\"" +
                      c.attribute("max").value() + "\" on every axis");
      ca.coordinates = coordinatesAttr(r, c);
      ca.line = line;
      if (s.cutAways.size() >= 16) r.fail(c, "more than 16 cut-aways");
      s.cutAways.push_back(ca);
    }
  }
  if (s.shadows && s.light.kind != LightKind::Scene)
    r.failAt(s.shadows->line, "shadows need <light type=\"scene\" direction=\"x y z\"> in the <scene> (the headlight casts no visible shadow)");
}

OverlayPosition positionAttr(const Reader& r, const pugi::xml_node& n, OverlayPosition def) {
  return r.choice(n, "position", def,
                  {{"upper-left", OverlayPosition::UpperLeft}, {"upper-center", OverlayPosition::UpperCenter},
                   {"upper-right", OverlayPosition::UpperRight}, {"lower-left", OverlayPosition::LowerLeft},
                   {"lower-center", OverlayPosition::LowerCenter}, {"lower-right", OverlayPosition::LowerRight}});
}

TextStyle textStyleAttrs(const Reader& r, const pugi::xml_node& n, TextStyle def) {
  def.size = float(r.number(n, "size", def.size, 0, 0.5, true));
  def.color = r.color(n, "color", def.color);
  def.shadow = r.boolean(n, "shadow", def.shadow);
  return def;
}

void parseOverlays(const Reader& r, const pugi::xml_node& n, const JobSpec& job, OverlaySpec& o) {
  if (job.kind == JobKind::Samples)
    r.fail(n, "<overlays> do not apply to kind=\"samples\" jobs: sample strips are data (opacity maps), not pictures");
  r.allowOnly(n, {"size", "color", "shadow"});
  o.line = r.line(n);
  const TextStyle base = textStyleAttrs(r, n, {});
  std::map<std::string, int> onceAt;
  for (const pugi::xml_node& c : n.children()) {
    refuseText(r, n, c);
    if (c.type() != pugi::node_element) continue;
    const std::string name = c.name();
    const int line = r.line(c);
    if (name != "title" && name != "time-label" && name != "legend")
      r.fail(c, "unknown element <" + name + "> in <overlays> (allowed: title, time-label, legend)");
    if (onceAt.count(name)) r.fail(c, "<" + name + "> given twice in <overlays> (first at line " + std::to_string(onceAt[name]) + ")");
    onceAt[name] = line;
    if (name == "title") {
      r.allowOnly(c, {"position", "size", "color", "shadow"});
      for (const pugi::xml_node& t : c.children())
        if (t.type() == pugi::node_element)
          r.fail(t, "unexpected element <" + std::string(t.name()) + "> inside <title> (plain UTF-8 text only)");
      TitleOverlaySpec t;
      // One line: runs of white space (line breaks too) become one space.
      std::string text;
      for (const char ch : std::string(c.text().get())) {
        const bool space = ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n';
        if (space && (text.empty() || text.back() == ' ')) continue;
        text += space ? ' ' : ch;
      }
      if (!text.empty() && text.back() == ' ') text.pop_back();
      t.text = text.empty() ? job.name : text;
      t.position = positionAttr(r, c, OverlayPosition::UpperCenter);
      t.style = textStyleAttrs(r, c, {base.size * 1.25f, base.color, base.shadow});
      t.line = line;
      o.title = t;
    } else if (name == "time-label") {
      r.noChildren(c);
      r.allowOnly(c, {"format", "time-start", "time-per-step", "position", "size", "color", "shadow"});
      TimeLabelSpec t;
      // The dataset's physical time, when it gives one, is the default.
      const DatasetSpec& d = job.dataset;
      if (!d.timeUnits.empty()) t.format += " " + timeLabelLiteral(d.timeUnits);
      if (c.attribute("format")) t.format = c.attribute("format").value();
      const std::string err = timeLabelFormatError(t.format);
      if (!err.empty()) r.fail(c, "time-label format=\"" + t.format + "\": " + err);
      t.timeStart = r.number(c, "time-start", d.timePerStep ? d.timeStart : 0, -1e30, 1e30);
      t.timePerStep = r.number(c, "time-per-step", d.timePerStep.value_or(1), -1e30, 1e30);
      t.position = positionAttr(r, c, OverlayPosition::UpperLeft);
      t.style = textStyleAttrs(r, c, base);
      t.line = line;
      o.timeLabel = t;
    } else if (name == "legend") {
      r.noChildren(c);
      r.allowOnly(c, {"position", "orientation", "title", "length", "opacity", "size", "color", "shadow"});
      LegendSpec l;
      l.position = positionAttr(r, c, OverlayPosition::LowerRight);
      l.vertical = r.choice(c, "orientation", true, {{"vertical", true}, {"horizontal", false}});
      l.title = c.attribute("title").value();
      l.length = float(r.number(c, "length", 0.4, 0.05, 1));
      l.opacity = r.boolean(c, "opacity", true);
      l.style = textStyleAttrs(r, c, base);
      l.line = line;
      o.legend = l;
    }
  }
}

void parseQuality(const Reader& r, const pugi::xml_node& n, QualitySpec& q) {
  r.allowOnly(n, {"step", "early-termination", "interpolation", "classification", "target-psnr", "estimate"});
  r.noChildren(n);
  q.line = r.line(n);
  q.step = float(r.number(n, "step", 0.5, 0, 16, true));
  q.earlyTermination = float(r.number(n, "early-termination", 0.998, 0, 1, true));
  q.interpolation = r.choice(n, "interpolation", Interpolation::Trilinear,
                             {{"trilinear", Interpolation::Trilinear}, {"nearest", Interpolation::Nearest}});
  q.classification = r.choice(n, "classification", QualitySpec{}.classification,
                              {{"point", Classification::Point}, {"preintegrated", Classification::PreIntegrated}});
  q.stepGiven = bool(n.attribute("step"));
  q.terminationGiven = bool(n.attribute("early-termination"));
  q.classificationGiven = bool(n.attribute("classification"));
  q.estimate = r.boolean(n, "estimate", true);
  if (n.attribute("target-psnr")) {
    q.targetPsnr = float(r.number(n, "target-psnr", 45, 10, 100));
    if (!q.estimate) r.fail(n, "quality target-psnr needs the estimate: remove estimate=\"false\"");
  }
}

void parseEffects(const Reader& r, const pugi::xml_node& n, EffectsSpec& e) {
  r.allowOnly(n, {"shading", "gradient", "time-blend"});
  r.noChildren(n);
  e.shading = r.choice(n, "shading", Shading::None, {{"none", Shading::None}, {"phong", Shading::Phong}});
  e.gradient = r.choice(n, "gradient", EffectsSpec{}.gradient,
                        {{"central-differences", Gradient::CentralDifferences},
                         {"precomputed", Gradient::Precomputed},
                         {"trilinear", Gradient::Trilinear}});
  e.timeBlend = r.boolean(n, "time-blend", false);
}

void parseTransfer(const Reader& r, const pugi::xml_node& n, TransferSpec& t) {
  r.allowOnly(n, {"type", "curves", "sigma"});
  t.kind = r.choice(n, "type", TransferKind::Gaussian, {{"gaussian", TransferKind::Gaussian}, {"piecewise", TransferKind::Piecewise}});
  t.curves = r.integer(n, "curves", 6, 1, 64);
  t.sigma = float(r.number(n, "sigma", 0.04, 0, 1, true));
  for (const pugi::xml_node& p : n.children()) {
    if (p.type() != pugi::node_element) continue;
    if (std::string(p.name()) != "point") r.fail(p, "unknown element <" + std::string(p.name()) + "> in <transfer> (allowed: point)");
    if (t.kind != TransferKind::Piecewise) r.fail(p, "<point> needs <transfer type=\"piecewise\">");
    r.allowOnly(p, {"value", "color", "alpha"});
    r.noChildren(p);
    if (!p.attribute("value")) r.fail(p, "point needs value=\"0..1\"");
    t.points.push_back({float(r.number(p, "value", 0, 0, 1)), r.color(p, "color", {1, 1, 1}),
                        float(r.number(p, "alpha", 1, 0, 1))});
  }
  if (t.kind == TransferKind::Piecewise && t.points.empty())
    r.fail(n, "transfer type=\"piecewise\" needs at least one <point>");
}

void parseImage(const Reader& r, const pugi::xml_node& n, JobSpec& job) {
  if (job.kind != JobKind::Image) r.fail(n, "<image> belongs to kind=\"image\" jobs");
  r.allowOnly(n, {"width", "height", "format", "jpeg-quality", "background"});
  r.noChildren(n);
  job.image.width = r.integer(n, "width", 512, 1, 16384);
  job.image.height = r.integer(n, "height", 512, 1, 16384);
  job.image.format = r.choice(n, "format", ImageFormat::Png, {{"png", ImageFormat::Png}, {"jpeg", ImageFormat::Jpeg}, {"raw", ImageFormat::Raw}});
  job.image.formatLine = n.attribute("format") ? r.line(n) : 0;
  job.image.jpegQuality = r.integer(n, "jpeg-quality", 90, 1, 100);
  job.image.background = r.color(n, "background", {0, 0, 0});
}

void parseVideo(const Reader& r, const pugi::xml_node& n, JobSpec& job) {
  if (job.kind != JobKind::Video) r.fail(n, "<video> belongs to kind=\"video\" jobs");
  r.allowOnly(n, {"width", "height", "fps", "duration", "bitrate", "codec", "container", "background"});
  r.noChildren(n);
  job.video.width = r.integer(n, "width", 640, 16, 7680);
  job.video.height = r.integer(n, "height", 360, 16, 4320);
  if (job.video.width % 2 || job.video.height % 2)
    r.fail(n, "video width and height must be even for H.264 yuv420p, got " + std::to_string(job.video.width) + "x" +
                  std::to_string(job.video.height));
  job.video.fps = r.number(n, "fps", 25, 0, 240, true);
  job.video.duration = r.number(n, "duration", 4, 0, 36000, true);
  job.video.bitrate = parseBitrate(r, n);
  job.video.codec = r.choice<std::string>(n, "codec", "h264", {{"h264", "h264"}});
  job.video.container = r.choice<std::string>(n, "container", "mkv", {{"mkv", "mkv"}});
  job.video.background = r.color(n, "background", {0, 0, 0});
}

void parseSamples(const Reader& r, const pugi::xml_node& n, JobSpec& job) {
  if (job.kind != JobKind::Samples) r.fail(n, "<samples> belongs to kind=\"samples\" jobs");
  r.allowOnly(n, {"zenith-steps", "azimuth-steps", "width", "height", "jpeg-quality", "timesteps", "pole-aware", "depth"});
  r.noChildren(n);
  SamplesSpec& s = job.samples;
  s.zenithSteps = r.integer(n, "zenith-steps", 5, 1, 90);
  s.azimuthSteps = r.integer(n, "azimuth-steps", 18, 1, 360);
  s.width = r.integer(n, "width", 256, 8, 4096);
  s.height = r.integer(n, "height", 256, 8, 4096);
  s.jpegQuality = r.integer(n, "jpeg-quality", 60, 1, 100);
  s.poleAware = r.boolean(n, "pole-aware", false);
  s.depth = r.boolean(n, "depth", true);
  const std::string ts = n.attribute("timesteps") ? n.attribute("timesteps").value() : "all";
  const int last = job.dataset.timesteps - 1;
  if (ts == "all") {
    s.firstTimestep = 0;
    s.lastTimestep = last;
  } else {
    int a = -1, b = -1, used = 0;
    int got = std::sscanf(ts.c_str(), "%d-%d%n", &a, &b, &used);
    if (got != 2) {
      used = 0;
      got = std::sscanf(ts.c_str(), "%d%n", &a, &used) == 1 ? 1 : 0;
      b = a;
    }
    if (got == 0 || used != int(ts.size()) || a < 0 || b < a || b > last)
      r.fail(n, "samples timesteps=\"" + ts + "\" must be all, A or A-B within 0-" + std::to_string(last));
    s.firstTimestep = a;
    s.lastTimestep = b;
  }
}

void parseCompositing(const Reader& r, const pugi::xml_node& n, JobSpec& job) {
  r.allowOnly(n, {"strategy", "radix-k", "group-size", "float16", "balance"});
  r.noChildren(n);
  job.compositingLine = r.line(n);
  job.compositing = r.choice(n, "strategy", Compositing::Auto, compositingByName());
  job.radixK = r.integer(n, "radix-k", 4, 2, 64);
  job.groupSize = r.integer(n, "group-size", 0, 0, 1 << 20);
  job.float16Wire = r.boolean(n, "float16", false);
  job.balance = r.choice(n, "balance", Balance::View, balanceByName());
}

JobSpec parse(const std::string& text, const std::string& file, const std::string& baseDir, const ParseOptions& opt) {
  Reader r(file, text);
  pugi::xml_document doc;
  const pugi::xml_parse_result res = doc.load_buffer(text.data(), text.size(), pugi::parse_default, pugi::encoding_utf8);
  if (!res) r.failAt(r.lineOf(res.offset), std::string("XML is not well formed: ") + res.description());
  const pugi::xml_node root = doc.document_element();
  if (std::string(root.name()) != "job") r.fail(root, "the root element must be <job>, not <" + std::string(root.name()) + ">");
  r.allowOnly(root, {"kind", "name"});
  JobSpec job;
  job.sourceFile = file;
  if (!root.attribute("kind")) r.fail(root, "job needs kind=\"image|video|samples\"");
  job.kind = r.choice(root, "kind", JobKind::Image, {{"image", JobKind::Image}, {"video", JobKind::Video}, {"samples", JobKind::Samples}});
  job.name = root.attribute("name").value();
  if (job.name.empty()) job.name = std::filesystem::path(file).stem().string();

  // Elements that may appear once, in any order; keyframes come last so that
  // their ranges can be checked against the transfer function.
  static const std::set<std::string> known = {"dataset", "quality", "effects", "transfer", "image",
                                              "video", "samples", "keyframe", "repeat", "compositing",
                                              "scene", "overlays"};
  std::map<std::string, pugi::xml_node> once;
  for (const pugi::xml_node& c : root.children()) {
    if ((c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) &&
        std::string(c.value()).find_first_not_of(" \t\r\n") != std::string::npos)
      r.fail(root, "unexpected text inside <job>");
    if (c.type() != pugi::node_element) continue;
    const std::string name = c.name();
    if (!known.count(name))
      r.fail(c, "unknown element <" + name + "> (allowed: dataset, quality, effects, transfer, image, video, samples, keyframe, repeat, compositing, scene, overlays)");
    if (name == "keyframe" || name == "repeat") continue;
    if (once.count(name)) r.fail(c, "<" + name + "> given twice (first at line " + std::to_string(r.line(once[name])) + ")");
    once[name] = c;
  }
  if (!once.count("dataset")) r.fail(root, "job needs a <dataset>");
  parseDataset(r, once["dataset"], baseDir, opt, job.dataset, job.warnings);

  if (auto n = once["quality"]) parseQuality(r, n, job.quality);
  if (auto n = once["effects"]) parseEffects(r, n, job.effects);
  if (auto n = once["transfer"]) parseTransfer(r, n, job.transfer);
  if (auto n = once["image"]) parseImage(r, n, job);
  if (auto n = once["video"]) parseVideo(r, n, job);
  if (auto n = once["samples"]) parseSamples(r, n, job);
  if (auto n = once["compositing"]) parseCompositing(r, n, job);

  if (auto n = once["scene"]) parseScene(r, n, baseDir, opt, job.scene);
  if (auto n = once["overlays"]) parseOverlays(r, n, job, job.overlays);

  parseKeyframes(r, root, job, 0);
  switch (job.kind) {
    case JobKind::Image:
      if (!once.count("image")) r.fail(root, "kind=\"image\" needs an <image>");
      if (job.keyframes.size() != 1)
        r.fail(root, "kind=\"image\" renders one <keyframe>; this job has " + std::to_string(job.keyframes.size()));
      break;
    case JobKind::Video:
      if (!once.count("video")) r.fail(root, "kind=\"video\" needs a <video>");
      if (job.keyframes.empty()) r.fail(root, "kind=\"video\" needs at least one <keyframe>");
      break;
    case JobKind::Samples:
      if (!once.count("samples")) r.fail(root, "kind=\"samples\" needs a <samples>");
      break;
  }
  // A generator's geometry and value range are known without data: check the scene against them now
  // (for files farm-render does, once their description is read).
  if (job.dataset.source != DatasetSource::Vdb && sceneNeedsVolumeCheck(job))
    checkScene(job, makeGenerator(job.dataset)->info());
  return job;
}

}  // namespace

JobSpec parseJobString(const std::string& xml, const std::string& name, const std::string& baseDir,
                       const ParseOptions& options) {
  return parse(xml, name, baseDir, options);
}

JobSpec parseJobFile(const std::string& path, const ParseOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw JobError(path, 0, "cannot open the job file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string dir = std::filesystem::absolute(path).parent_path().string();
  return parse(ss.str(), path, dir, options);
}

}  // namespace farm
