// The XML twin of the manifest (manifest.h): written and read with pugixml,
// which does the escaping and the parsing; farm-recolor reads this one.
#include <pugixml.hpp>

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "farm/samples/manifest.h"

namespace farm {

namespace {

const char* const kChannelNames[] = {"r", "g", "b"};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void set(pugi::xml_node n, const char* name, const std::string& v) { n.append_attribute(name) = v.c_str(); }
void set(pugi::xml_node n, const char* name, double v) { set(n, name, num(v)); }
void set(pugi::xml_node n, const char* name, int v) { set(n, name, std::to_string(v)); }
void set(pugi::xml_node n, const char* name, int64_t v) { set(n, name, std::to_string(v)); }
void set(pugi::xml_node n, const char* name, bool v) { set(n, name, std::string(v ? "true" : "false")); }

// Reading: every attribute the viewer needs is required, with a clear error.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(const std::string& what) const { throw ManifestError(file_, what); }

  pugi::xml_node child(pugi::xml_node n, const char* name) const {
    pugi::xml_node c = n.child(name);
    if (!c) fail(std::string("<") + n.name() + "> has no <" + name + ">");
    return c;
  }
  std::string text(pugi::xml_node n, const char* name) const {
    pugi::xml_attribute a = n.attribute(name);
    if (!a) fail(std::string("<") + n.name() + "> has no attribute " + name);
    return a.value();
  }
  double number(pugi::xml_node n, const char* name) const {
    const std::string s = text(n, name);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != 0) fail(std::string("<") + n.name() + "> " + name + "=\"" + s + "\" is not a number");
    return v;
  }
  int integer(pugi::xml_node n, const char* name) const {
    const double v = number(n, name);
    if (v != double(int64_t(v))) fail(std::string("<") + n.name() + "> " + name + " must be an integer");
    return int(v);
  }
  bool boolean(pugi::xml_node n, const char* name) const {
    const std::string s = text(n, name);
    if (s != "true" && s != "false") fail(std::string("<") + n.name() + "> " + name + " must be true or false");
    return s == "true";
  }
  std::vector<double> numbers(pugi::xml_node n, const char* name, size_t count) const {
    std::istringstream in(text(n, name));
    std::vector<double> v;
    double x;
    while (in >> x) v.push_back(x);
    if (v.size() != count || !in.eof())
      fail(std::string("<") + n.name() + "> " + name + " must hold " + std::to_string(count) + " numbers");
    return v;
  }

 private:
  std::string file_;
};

std::string manifestPathOf(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path p(path);
  if (fs::is_directory(p)) return (p / "manifest.xml").string();
  if (p.extension() == ".json") return p.replace_extension(".xml").string();
  return path;
}

}  // namespace

std::string manifestXml(const SampleManifest& m) {
  pugi::xml_document doc;
  pugi::xml_node root = doc.append_child("samples-manifest");
  set(root, "format", std::string("volfarm-samples"));
  set(root, "version", SampleManifest::kVersion);
  set(root, "job", m.job);
  pugi::xml_node d = root.append_child("dataset");
  set(d, "name", m.datasetName);
  set(d, "source", m.datasetSource);
  set(d, "path", m.datasetPath);
  set(d, "dims", std::to_string(m.dims.x) + " " + std::to_string(m.dims.y) + " " + std::to_string(m.dims.z));
  set(d, "spacing", num(m.spacing.x) + " " + num(m.spacing.y) + " " + num(m.spacing.z));
  set(d, "value-min", double(m.valueMin));
  set(d, "value-max", double(m.valueMax));
  set(d, "timesteps", m.datasetTimesteps);
  pugi::xml_node c = root.append_child("camera");
  set(c, "model", std::string("orbit"));
  set(c, "fov-degrees", double(m.fovDegrees));
  set(c, "zoom", double(m.zoom));
  pugi::xml_node im = root.append_child("image");
  set(im, "width", m.width);
  set(im, "height", m.height);
  set(im, "jpeg-quality", m.jpegQuality);
  set(im, "chroma-subsampling", m.chromaSubsampling);
  set(im, "color-transform", m.colorTransform);
  set(im, "background", std::string("#000000"));
  pugi::xml_node l = root.append_child("layout");
  set(l, "zenith-steps", m.zenithSteps);
  set(l, "azimuth-steps", m.azimuthSteps);
  set(l, "pole-aware", m.poleAware);
  set(l, "views", m.views);
  set(l, "pixels-per-timestep", m.pixelsPerTimestep);
  set(l, "full-layout-pixels", m.fullLayoutPixels);
  pugi::xml_node cs = root.append_child("curves");
  set(cs, "count", m.curves);
  set(cs, "sigma", double(m.sigma));
  for (int i = 0; i < m.curves; ++i) {
    pugi::xml_node cv = cs.append_child("curve");
    const CurveChannel ch = channelOfCurve(i);
    set(cv, "index", i);
    set(cv, "centre", double(m.centres[size_t(i)]));
    set(cv, "group", ch.group);
    set(cv, "channel", std::string(kChannelNames[ch.channel]));
  }
  pugi::xml_node ts = root.append_child("timesteps");
  for (int t : m.timesteps) set(ts.append_child("timestep"), "index", t);
  if (m.colorStrips) {
    pugi::xml_node col = root.append_child("color-strips");
    for (const RangeSpec& r : m.colorRanges) {
      pugi::xml_node rn = col.append_child("range");
      set(rn, "index", r.index);
      set(rn, "color", r.color.toHex());
      set(rn, "alpha", double(r.alpha));
    }
  }
  if (m.depthLayers) {
    pugi::xml_node dl = root.append_child("depth-layers");
    set(dl, "threshold", 0.5);
    set(dl, "format", std::string("png16-gray"));
  }
  for (const ManifestRing& r : m.rings) {
    pugi::xml_node rn = root.append_child("ring");
    set(rn, "index", r.index);
    set(rn, "zenith", double(r.zenith));
    set(rn, "strip-width", r.stripWidth);
    set(rn, "strip-height", r.stripHeight);
    for (size_t v = 0; v < r.views.size(); ++v) {
      pugi::xml_node vn = rn.append_child("view");
      set(vn, "index", int(v));
      set(vn, "azimuth", double(r.azimuths[v]));
      set(vn, "x", r.views[v].x0);
      set(vn, "y", r.views[v].y0);
      set(vn, "width", r.views[v].width());
      set(vn, "height", r.views[v].height());
    }
    for (const ManifestFiles& f : r.files) {
      pugi::xml_node fn = rn.append_child("files");
      set(fn, "timestep", f.timestep);
      for (size_t g = 0; g < f.curveGroups.size(); ++g) {
        pugi::xml_node gn = fn.append_child("curve-group");
        set(gn, "index", int(g));
        set(gn, "file", f.curveGroups[g]);
      }
      if (!f.color.empty()) set(fn.append_child("color"), "file", f.color);
      for (size_t k = 0; k < f.depth.size(); ++k) {
        pugi::xml_node dn = fn.append_child("depth");
        set(dn, "curve", int(k));
        set(dn, "file", f.depth[k]);
      }
    }
  }
  std::ostringstream out;
  doc.save(out, "  ", pugi::format_default, pugi::encoding_utf8);
  return out.str();
}

SampleManifest readManifestXml(const std::string& given) {
  const std::string path = manifestPathOf(given);
  Reader r(path);
  pugi::xml_document doc;
  const pugi::xml_parse_result pr = doc.load_file(path.c_str());
  if (!pr) {
    if (!std::filesystem::exists(path)) r.fail("no such file (farm-recolor reads the XML twin of the manifest)");
    r.fail(std::string("not valid XML at byte ") + std::to_string(pr.offset) + ": " + pr.description());
  }
  pugi::xml_node root = doc.child("samples-manifest");
  if (!root) r.fail("not a sample manifest (no <samples-manifest>)");
  if (r.text(root, "format") != "volfarm-samples") r.fail("format is not volfarm-samples");
  if (r.integer(root, "version") != SampleManifest::kVersion)
    r.fail("manifest version " + r.text(root, "version") + ", this reader knows " +
           std::to_string(SampleManifest::kVersion));
  SampleManifest m;
  m.job = r.text(root, "job");
  pugi::xml_node d = r.child(root, "dataset");
  m.datasetName = r.text(d, "name");
  m.datasetSource = r.text(d, "source");
  m.datasetPath = r.text(d, "path");
  const auto dims = r.numbers(d, "dims", 3), sp = r.numbers(d, "spacing", 3);
  m.dims = {int(dims[0]), int(dims[1]), int(dims[2])};
  m.spacing = {float(sp[0]), float(sp[1]), float(sp[2])};
  m.valueMin = float(r.number(d, "value-min"));
  m.valueMax = float(r.number(d, "value-max"));
  m.datasetTimesteps = r.integer(d, "timesteps");
  pugi::xml_node c = r.child(root, "camera");
  m.fovDegrees = float(r.number(c, "fov-degrees"));
  m.zoom = float(r.number(c, "zoom"));
  pugi::xml_node im = r.child(root, "image");
  m.width = r.integer(im, "width");
  m.height = r.integer(im, "height");
  m.jpegQuality = r.integer(im, "jpeg-quality");
  m.chromaSubsampling = r.text(im, "chroma-subsampling");
  m.colorTransform = r.text(im, "color-transform");
  pugi::xml_node l = r.child(root, "layout");
  m.zenithSteps = r.integer(l, "zenith-steps");
  m.azimuthSteps = r.integer(l, "azimuth-steps");
  m.poleAware = r.boolean(l, "pole-aware");
  m.views = r.integer(l, "views");
  m.pixelsPerTimestep = int64_t(r.number(l, "pixels-per-timestep"));
  m.fullLayoutPixels = int64_t(r.number(l, "full-layout-pixels"));
  pugi::xml_node cs = r.child(root, "curves");
  m.curves = r.integer(cs, "count");
  m.sigma = float(r.number(cs, "sigma"));
  if (m.curves < 1) r.fail("<curves> count must be at least 1");
  for (pugi::xml_node cv : cs.children("curve")) {
    const int i = r.integer(cv, "index");
    const CurveChannel ch = channelOfCurve(i);
    if (i != int(m.centres.size())) r.fail("<curve> index " + std::to_string(i) + " out of order");
    if (r.integer(cv, "group") != ch.group || r.text(cv, "channel") != kChannelNames[ch.channel])
      r.fail("<curve index=\"" + std::to_string(i) + "\"> is not in group i/3, channel r|g|b of i%3");
    m.centres.push_back(float(r.number(cv, "centre")));
  }
  if (int(m.centres.size()) != m.curves) r.fail("<curves> lists " + std::to_string(m.centres.size()) + " of " +
                                                std::to_string(m.curves) + " curves");
  for (pugi::xml_node t : r.child(root, "timesteps").children("timestep")) m.timesteps.push_back(r.integer(t, "index"));
  if (pugi::xml_node col = root.child("color-strips")) {
    m.colorStrips = true;
    for (pugi::xml_node rn : col.children("range")) {
      RangeSpec rs;
      rs.index = r.integer(rn, "index");
      if (!Color::fromHex(r.text(rn, "color"), rs.color)) r.fail("<range> color must be #rrggbb");
      rs.alpha = float(r.number(rn, "alpha"));
      m.colorRanges.push_back(rs);
    }
  }
  m.depthLayers = bool(root.child("depth-layers"));
  for (pugi::xml_node rn : root.children("ring")) {
    ManifestRing ring;
    ring.index = r.integer(rn, "index");
    ring.zenith = float(r.number(rn, "zenith"));
    ring.stripWidth = r.integer(rn, "strip-width");
    ring.stripHeight = r.integer(rn, "strip-height");
    for (pugi::xml_node vn : rn.children("view")) {
      ring.azimuths.push_back(float(r.number(vn, "azimuth")));
      const int x = r.integer(vn, "x"), y = r.integer(vn, "y");
      const Rect2i rect{x, y, x + r.integer(vn, "width"), y + r.integer(vn, "height")};
      if (rect.empty() || rect.x0 < 0 || rect.y0 < 0 || rect.x1 > ring.stripWidth || rect.y1 > ring.stripHeight)
        r.fail("ring " + std::to_string(ring.index) + " view " + std::to_string(ring.views.size()) + " " +
               rect.toString() + " lies outside its strip");
      ring.views.push_back(rect);
    }
    for (pugi::xml_node fn : rn.children("files")) {
      ManifestFiles f;
      f.timestep = r.integer(fn, "timestep");
      for (pugi::xml_node gn : fn.children("curve-group")) f.curveGroups.push_back(r.text(gn, "file"));
      if (int(f.curveGroups.size()) != channelGroups(m.curves))
        r.fail("ring " + std::to_string(ring.index) + " time step " + std::to_string(f.timestep) + " lists " +
               std::to_string(f.curveGroups.size()) + " curve groups, " + std::to_string(m.curves) + " curves need " +
               std::to_string(channelGroups(m.curves)));
      if (pugi::xml_node cn = fn.child("color")) f.color = r.text(cn, "file");
      for (pugi::xml_node dn : fn.children("depth")) f.depth.push_back(r.text(dn, "file"));
      ring.files.push_back(std::move(f));
    }
    if (ring.files.size() != m.timesteps.size())
      r.fail("ring " + std::to_string(ring.index) + " lists files for " + std::to_string(ring.files.size()) + " of " +
             std::to_string(m.timesteps.size()) + " time steps");
    m.rings.push_back(std::move(ring));
  }
  if (m.rings.empty()) r.fail("no <ring>");
  return m;
}

}  // namespace farm
