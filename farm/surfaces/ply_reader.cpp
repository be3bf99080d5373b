// PLY (Turk 1994): ascii and binary_little_endian 1.0. The vertex element
// gives x, y, z (and nx, ny, nz when all three are there), the face element a
// list vertex_indices (or vertex_index); other properties and elements are
// read past.
#include <cstdint>
#include <cstring>
#include <map>

#include "farm/surfaces/mesh_file.h"
#include "farm/surfaces/mesh_text.h"

namespace farm {

namespace {

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64 };

bool typeOf(const std::string& s, Type& t) {
  static const std::map<std::string, Type> types = {
      {"char", Type::I8},    {"int8", Type::I8},     {"uchar", Type::U8},   {"uint8", Type::U8},
      {"short", Type::I16},  {"int16", Type::I16},   {"ushort", Type::U16}, {"uint16", Type::U16},
      {"int", Type::I32},    {"int32", Type::I32},   {"uint", Type::U32},   {"uint32", Type::U32},
      {"float", Type::F32},  {"float32", Type::F32}, {"double", Type::F64}, {"float64", Type::F64}};
  auto it = types.find(s);
  if (it == types.end()) return false;
  t = it->second;
  return true;
}

size_t sizeOf(Type t) {
  switch (t) {
    case Type::I8: case Type::U8: return 1;
    case Type::I16: case Type::U16: return 2;
    case Type::I32: case Type::U32: case Type::F32: return 4;
    case Type::F64: return 8;
  }
  return 0;
}

bool isInteger(Type t) { return t != Type::F32 && t != Type::F64; }

struct Property {
  std::string name;
  Type type = Type::F32;
  bool list = false;
  Type countType = Type::U8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
  int headerLine = 0;
};

// Little-endian binary values (this reader runs on little-endian hosts only).
double readBinary(const unsigned char* p, Type t) {
  switch (t) {
    case Type::I8: return double(int8_t(p[0]));
    case Type::U8: return double(p[0]);
    case Type::I16: { int16_t v; std::memcpy(&v, p, 2); return v; }
    case Type::U16: { uint16_t v; std::memcpy(&v, p, 2); return v; }
    case Type::I32: { int32_t v; std::memcpy(&v, p, 4); return v; }
    case Type::U32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    case Type::F32: { float v; std::memcpy(&v, p, 4); return v; }
    case Type::F64: { double v; std::memcpy(&v, p, 8); return v; }
  }
  return 0;
}

// One element instance's values: scalars in order, lists as (count, values...).
class Body {
 public:
  Body(const std::string& bytes, size_t start, bool ascii, const std::string& name)
      : bytes_(bytes), pos_(start), ascii_(ascii), name_(name) {
    if (ascii_) lines_ = meshtext::lines(bytes_, start);
  }
  int headerLines = 0;

  // Reads element instance `i` of `e` into `values` (lists: the count, then the items).
  void read(const Element& e, uint64_t i, std::vector<double>& values) {
    values.clear();
    if (ascii_) return readAscii(e, i, values);
    for (const Property& p : e.props) {
      if (!p.list) {
        values.push_back(take(e, i, p.type));
        continue;
      }
      const double n = take(e, i, p.countType);
      if (n < 0) fail(e, i, "list '" + p.name + "' has a negative length");
      values.push_back(n);
      for (int64_t k = 0; k < int64_t(n); ++k) values.push_back(take(e, i, p.type));
    }
  }
  [[noreturn]] void fail(const Element& e, uint64_t i, const std::string& msg) const {
    if (ascii_) throw MeshFileError(name_ + ":" + std::to_string(headerLines + int(line_)) + ": " + msg);
    throw MeshFileError(name_ + ": " + e.name + " " + std::to_string(i) + " of " + std::to_string(e.count) + ": " + msg);
  }
  // Lines left after the last element (ascii; binary files may carry padding).
  bool trailingData() const {
    if (!ascii_) return false;
    for (size_t l = line_; l < lines_.size(); ++l)
      if (!meshtext::tokens(lines_[l]).empty()) return true;
    return false;
  }

 private:
  double take(const Element& e, uint64_t i, Type t) {
    const size_t n = sizeOf(t);
    if (pos_ + n > bytes_.size()) fail(e, i, "the file ends here (truncated)");
    const double v = readBinary(reinterpret_cast<const unsigned char*>(bytes_.data()) + pos_, t);
    pos_ += n;
    return v;
  }
  void readAscii(const Element& e, uint64_t i, std::vector<double>& values) {
    while (line_ < lines_.size() && meshtext::tokens(lines_[line_]).empty()) ++line_;
    if (line_ >= lines_.size()) {
      line_ = lines_.size();
      fail(e, i, "the file ends before " + e.name + " " + std::to_string(i) + " of " + std::to_string(e.count) + " (truncated)");
    }
    ++line_;  // error lines count from 1
    const std::vector<std::string> t = meshtext::tokens(lines_[line_ - 1]);
    size_t k = 0;
    auto next = [&](Type type, const std::string& what) {
      if (k >= t.size()) fail(e, i, e.name + " has too few values (" + what + " missing)");
      double v;
      const std::string err = meshtext::number(t[k++], v);
      if (!err.empty()) fail(e, i, what + ": " + err);
      if (isInteger(type) && v != std::floor(v)) fail(e, i, what + ": '" + t[k - 1] + "' is not a whole number");
      return v;
    };
    for (const Property& p : e.props) {
      if (!p.list) {
        values.push_back(next(p.type, p.name));
        continue;
      }
      const double n = next(p.countType, p.name + " count");
      if (n < 0) fail(e, i, "list '" + p.name + "' has a negative length");
      values.push_back(n);
      for (int64_t j = 0; j < int64_t(n); ++j) values.push_back(next(p.type, p.name));
    }
    if (k != t.size()) fail(e, i, e.name + " has " + std::to_string(t.size() - k) + " values more than its properties");
  }

  const std::string& bytes_;
  size_t pos_;
  bool ascii_;
  std::string name_;
  std::vector<std::string> lines_;
  size_t line_ = 0;
};

}  // namespace

TriangleMesh readPly(const std::string& bytes, const std::string& name) {
  // --- header -------------------------------------------------------------
  size_t pos = 0;
  int lineNo = 0;
  auto headerFail = [&](const std::string& msg) { throw MeshFileError(name + ":" + std::to_string(lineNo) + ": " + msg); };
  auto nextLine = [&]() {
    if (pos >= bytes.size()) {
      ++lineNo;
      headerFail("the header has no end_header line");
    }
    size_t e = bytes.find('\n', pos);
    if (e == std::string::npos) e = bytes.size();
    std::string l = bytes.substr(pos, e - pos);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    pos = e + 1;
    ++lineNo;
    return l;
  };
  if (bytes.compare(0, 3, "ply") != 0 || nextLine() != "ply") {
    lineNo = 1;
    headerFail("not a PLY file (the first line must be 'ply')");
  }
  bool ascii = false, formatSeen = false;
  std::vector<Element> elements;
  while (true) {
    const std::string l = nextLine();
    const std::vector<std::string> t = meshtext::tokens(l);
    if (t.empty()) continue;
    if (t[0] == "end_header") break;
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "format") {
      if (t.size() != 3 || t[2] != "1.0") headerFail("format must be 'format ascii|binary_little_endian 1.0'");
      if (t[1] == "ascii") ascii = true;
      else if (t[1] == "binary_little_endian") ascii = false;
      else if (t[1] == "binary_big_endian") headerFail("binary_big_endian PLY is not supported: write ascii or binary_little_endian");
      else headerFail("unknown PLY format '" + t[1] + "'");
      formatSeen = true;
    } else if (t[0] == "element") {
      double n = 0;
      if (t.size() != 3 || !meshtext::number(t[2], n).empty() || n < 0 || n != std::floor(n))
        headerFail("element needs a name and a count: 'element vertex 8'");
      elements.push_back({t[1], uint64_t(n), {}, lineNo});
    } else if (t[0] == "property") {
      if (elements.empty()) headerFail("property before any element");
      Property p;
      if (t.size() == 5 && t[1] == "list") {
        p.list = true;
        if (!typeOf(t[2], p.countType) || !isInteger(p.countType)) headerFail("list count type '" + t[2] + "' must be an integer type");
        if (!typeOf(t[3], p.type)) headerFail("unknown property type '" + t[3] + "'");
        p.name = t[4];
      } else if (t.size() == 3) {
        if (!typeOf(t[1], p.type)) headerFail("unknown property type '" + t[1] + "'");
        p.name = t[2];
      } else {
        headerFail("property must be 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
      }
      elements.back().props.push_back(p);
    } else {
      headerFail("unknown header line '" + t[0] + "'");
    }
  }
  if (!formatSeen) throw MeshFileError(name + ": the header has no format line");

  // --- which properties are what -----------------------------------------
  const Element* vertexEl = nullptr;
  const Element* faceEl = nullptr;
  for (const Element& e : elements) {
    if (e.name == "vertex") vertexEl = &e;
    if (e.name == "face") faceEl = &e;
  }
  if (!vertexEl) throw MeshFileError(name + ": no vertex element");
  if (!faceEl || faceEl->count == 0) throw MeshFileError(name + ": no faces (a face element with a vertex_indices list)");
  auto scalarIndex = [&](const Element& e, const char* prop) {
    int k = 0;
    for (const Property& p : e.props) {
      if (p.name == prop) return p.list ? -2 : k;
      k += 1;
    }
    return -1;
  };
  // Offsets of scalars in the values read per instance (no lists before them in a vertex).
  const int ix = scalarIndex(*vertexEl, "x"), iy = scalarIndex(*vertexEl, "y"), iz = scalarIndex(*vertexEl, "z");
  if (ix < 0 || iy < 0 || iz < 0) {
    lineNo = vertexEl->headerLine;
    headerFail("the vertex element needs scalar properties x, y and z");
  }
  const int inx = scalarIndex(*vertexEl, "nx"), iny = scalarIndex(*vertexEl, "ny"), inz = scalarIndex(*vertexEl, "nz");
  const bool hasNormals = inx >= 0 && iny >= 0 && inz >= 0;
  for (const Property& p : vertexEl->props)
    if (p.list) {
      lineNo = vertexEl->headerLine;
      headerFail("list properties in the vertex element are not supported");
    }
  int faceList = -1;
  for (size_t k = 0; k < faceEl->props.size(); ++k)
    if (faceEl->props[k].list && (faceEl->props[k].name == "vertex_indices" || faceEl->props[k].name == "vertex_index"))
      faceList = int(k);
  if (faceList < 0) {
    lineNo = faceEl->headerLine;
    headerFail("the face element needs a list property vertex_indices");
  }
  if (!isInteger(faceEl->props[size_t(faceList)].type)) {
    lineNo = faceEl->headerLine;
    headerFail("vertex_indices must have an integer type");
  }
  if (!ascii) {
    // A corrupt count must not allocate more than the file could hold.
    for (const Element& e : elements) {
      size_t minBytes = 0;
      for (const Property& p : e.props) minBytes += p.list ? sizeOf(p.countType) : sizeOf(p.type);
      if (minBytes > 0 && e.count > (bytes.size() - std::min(bytes.size(), pos)) / minBytes)
        throw MeshFileError(name + ": element " + e.name + " claims " + std::to_string(e.count) +
                            " entries but the file is too short for them (truncated)");
    }
  }

  // --- body -----------------------------------------------------------------
  Body body(bytes, pos, ascii, name);
  body.headerLines = lineNo;
  TriangleMesh mesh;
  std::vector<double> v;
  for (const Element& e : elements) {
    const bool isVertex = &e == vertexEl, isFace = &e == faceEl;
    if (isVertex) mesh.positions.reserve(size_t(std::min<uint64_t>(e.count, 1u << 26)));
    for (uint64_t i = 0; i < e.count; ++i) {
      body.read(e, i, v);
      if (isVertex) {
        const Vec3f p{float(v[size_t(ix)]), float(v[size_t(iy)]), float(v[size_t(iz)])};
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
          body.fail(e, i, "vertex " + std::to_string(i) + " is not finite: " + p.toString());
        mesh.positions.push_back(p);
        if (hasNormals) {
          const Vec3f n{float(v[size_t(inx)]), float(v[size_t(iny)]), float(v[size_t(inz)])};
          if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z))
            body.fail(e, i, "normal of vertex " + std::to_string(i) + " is not finite: " + n.toString());
          mesh.normals.push_back(normalize(n));
        }
      } else if (isFace) {
        // Find the list among the values: scalars count one, lists 1 + n.
        size_t at = 0;
        for (int k = 0; k < faceList; ++k) at += faceEl->props[size_t(k)].list ? 1 + size_t(v[at]) : 1;
        const size_t n = size_t(v[at]);
        if (n < 3) body.fail(e, i, "a face needs at least three vertices, this one has " + std::to_string(n));
        std::vector<uint32_t> ids(n);
        for (size_t k = 0; k < n; ++k) {
          const double id = v[at + 1 + k];
          if (id < 0 || id >= double(vertexEl->count))
            body.fail(e, i, "face " + std::to_string(i) + " names vertex " + std::to_string(int64_t(id)) + " of " +
                                std::to_string(vertexEl->count));
          ids[k] = uint32_t(id);
        }
        for (size_t k = 1; k + 1 < n; ++k) mesh.triangles.push_back({ids[0], ids[k], ids[k + 1]});
      }
    }
  }
  if (body.trailingData()) throw MeshFileError(name + ": data after the last element (a count in the header is too small)");
  // Faces may come before vertices in the file: check indices against what was read.
  const std::string problem = mesh.problem();
  if (!problem.empty()) throw MeshFileError(name + ": " + problem);
  return mesh;
}

}  // namespace farm
