#include "farm/io/nrrd_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include "farm/core/bounded_text.h"
#include "farm/io/file_bytes.h"
#include "farm/io/raw_reader.h"

namespace farm {
namespace {

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

struct NrrdHeader {
  std::map<std::string, std::string> fields;  // lower-case field name -> value
  size_t dataOffset = 0;                      // first byte after the header (attached data)
  bool closed = false;                        // by the blank line before attached data
  std::string cutLine;                        // a malformed last line the file ends in
  int cutLineNo = 0;
};

// Messages quote header lines and values, which may be anything: bounded.
[[noreturn]] void fail(const std::string& path, int line, const std::string& what) {
  throw std::runtime_error(boundedText(path + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what));
}

NrrdHeader parseHeader(const unsigned char* bytes, size_t size, const std::string& path) {
  NrrdHeader h;
  size_t pos = 0;
  int lineNo = 0;
  bool first = true;
  const unsigned char* end = bytes + size;
  if (size == 0) fail(path, 0, "not a NRRD file (it is empty)");
  while (pos < size) {
    const unsigned char* nl = std::find(bytes + pos, end, '\n');
    std::string line(bytes + pos, nl);
    pos = size_t(nl - bytes) + (nl == end ? 0 : 1);
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (first) {
      if (nl == end && line.size() < 8 && std::string("NRRD000").compare(0, line.size(), line) == 0)
        fail(path, 0, "not a complete NRRD file: it ends inside its NRRD000x magic (truncated?)");
      if (line.rfind("NRRD000", 0) != 0) fail(path, 1, "not a NRRD file (no NRRD000x magic)");
      first = false;
      continue;
    }
    if (line.empty()) {  // end of header; attached data follows
      h.dataOffset = pos;
      h.closed = true;
      return h;
    }
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs carry no layout
    const size_t colon = line.find(": ");
    if (colon == std::string::npos && nl == end) {  // the file may have been cut inside this line
      h.cutLine = line;
      h.cutLineNo = lineNo;
      break;
    }
    if (colon == std::string::npos) fail(path, lineNo, "malformed header line '" + line + "'");
    h.fields[lower(trim(line.substr(0, colon)))] = trim(line.substr(colon + 2));
    if (nl == end) break;
  }
  h.dataOffset = size;  // a detached header may end without a blank line
  return h;
}

SampleType parseNrrdType(const std::string& raw, const std::string& path) {
  const std::string t = lower(raw);
  static const std::map<std::string, SampleType> names = {
      {"uchar", SampleType::UInt8}, {"unsigned char", SampleType::UInt8}, {"uint8", SampleType::UInt8},
      {"uint8_t", SampleType::UInt8}, {"signed char", SampleType::Int8}, {"int8", SampleType::Int8},
      {"int8_t", SampleType::Int8}, {"short", SampleType::Int16}, {"short int", SampleType::Int16},
      {"signed short", SampleType::Int16}, {"signed short int", SampleType::Int16},
      {"int16", SampleType::Int16}, {"int16_t", SampleType::Int16}, {"ushort", SampleType::UInt16},
      {"unsigned short", SampleType::UInt16}, {"unsigned short int", SampleType::UInt16},
      {"uint16", SampleType::UInt16}, {"uint16_t", SampleType::UInt16}, {"int", SampleType::Int32},
      {"signed int", SampleType::Int32}, {"int32", SampleType::Int32}, {"int32_t", SampleType::Int32},
      {"uint", SampleType::UInt32}, {"unsigned int", SampleType::UInt32}, {"uint32", SampleType::UInt32},
      {"uint32_t", SampleType::UInt32}, {"float", SampleType::Float32}, {"double", SampleType::Float64}};
  const auto it = names.find(t);
  if (it == names.end()) fail(path, 0, "unsupported NRRD type '" + raw + "'");
  return it->second;
}

const std::string& field(const NrrdHeader& h, const std::string& name, const std::string& path) {
  const auto it = h.fields.find(name);
  if (it == h.fields.end()) fail(path, 0, "NRRD header has no '" + name + "' field");
  return it->second;
}

const std::string* optionalField(const NrrdHeader& h, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    const auto it = h.fields.find(n);
    if (it != h.fields.end()) return &it->second;
  }
  return nullptr;
}

// "(1,0,0) (0,1,0) none ..." -> the length of each vector, "none" skipped.
std::vector<double> directionLengths(const std::string& value, const std::string& path) {
  std::vector<double> lengths;
  size_t pos = 0;
  while ((pos = value.find_first_not_of(" \t", pos)) != std::string::npos) {
    if (value.compare(pos, 4, "none") == 0) {
      pos += 4;
      continue;
    }
    if (value[pos] != '(') fail(path, 0, "malformed 'space directions': " + value);
    const size_t close = value.find(')', pos);
    if (close == std::string::npos) fail(path, 0, "malformed 'space directions': " + value);
    std::string inner = value.substr(pos + 1, close - pos - 1);
    std::replace(inner.begin(), inner.end(), ',', ' ');
    std::istringstream in(inner);
    double c, sum = 0;
    while (in >> c) sum += c * c;
    lengths.push_back(std::sqrt(sum));
    pos = close + 1;
  }
  return lengths;
}

Vec3f spacingOf(const NrrdHeader& h, const std::string& path) {
  std::vector<double> s;
  if (const std::string* v = optionalField(h, {"spacings"})) {
    std::istringstream in(*v);
    std::string tok;
    while (in >> tok) s.push_back(tok == "nan" || tok == "NaN" ? 1.0 : std::atof(tok.c_str()));
  } else if (const std::string* d = optionalField(h, {"space directions"})) {
    s = directionLengths(*d, path);
  }
  if (s.empty()) return {1, 1, 1};
  if (s.size() != 3) fail(path, 0, "expected 3 spacings, got " + std::to_string(s.size()));
  Vec3f out;
  for (int i = 0; i < 3; ++i) out[i] = (std::isfinite(s[i]) && s[i] > 0) ? float(std::fabs(s[i])) : 1.0f;
  return out;
}

// Re-encodes ASCII numbers as host-order float64 so that one decoder handles all encodings.
std::vector<unsigned char> decodeAscii(const unsigned char* data, size_t size, size_t count,
                                       const std::string& path) {
  // Every value takes a character and a separator: refuse a header that asks
  // for more before allocating for it (sizes 1024 1024 512 on a tiny file).
  if (count > size / 2 + 1)
    fail(path, 0, "ASCII data of " + std::to_string(size) + " bytes holds at most " + std::to_string(size / 2 + 1) +
                      " values; the header's sizes need " + std::to_string(count));
  std::vector<unsigned char> out(count * sizeof(double));
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  for (size_t i = 0; i < count; ++i) {
    double v;
    if (!(in >> v))
      fail(path, 0, "ASCII data ends after " + std::to_string(i) + " of " + std::to_string(count) + " values");
    std::memcpy(&out[i * sizeof(double)], &v, sizeof v);
  }
  return out;
}

}  // namespace

NrrdLayout parseNrrdHeader(const unsigned char* bytes, size_t size, const std::string& path) {
  const NrrdHeader h = parseHeader(bytes, size, path);
  // Attached data follows a blank line; a detached header (data file) may just end.
  if (!h.closed && !optionalField(h, {"data file", "datafile"}))
    fail(path, 0, "not a complete NRRD file: its header ends at byte " + std::to_string(size) +
                      " without the blank line that closes it (truncated?)");
  if (!h.cutLine.empty()) fail(path, h.cutLineNo, "malformed header line '" + h.cutLine + "'");
  NrrdLayout l;
  l.dataOffset = h.dataOffset;
  const int dimension = std::atoi(field(h, "dimension", path).c_str());
  if (dimension != 3) fail(path, 0, "NRRD dimension " + std::to_string(dimension) + " is not supported (need 3)");
  {
    std::istringstream in(field(h, "sizes", path));
    long long v;
    for (int i = 0; i < 3; ++i) {
      if (!(in >> v) || v <= 0 || v > (1 << 30)) fail(path, 0, "bad 'sizes': " + field(h, "sizes", path));
      l.dims[i] = int(v);
    }
  }
  l.type = parseNrrdType(field(h, "type", path), path);
  l.endian = hostEndian();
  if (sampleBytes(l.type) > 1) {
    const std::string* e = optionalField(h, {"endian"});
    if (!e) fail(path, 0, "NRRD header has no 'endian' field (required for multi-byte types)");
    if (!parseEndian(lower(*e), l.endian)) fail(path, 0, "bad endian '" + *e + "'");
  }
  l.encoding = lower(field(h, "encoding", path));
  if (l.encoding == "gz") l.encoding = "gzip";
  if (l.encoding == "text" || l.encoding == "txt") l.encoding = "ascii";
  if (l.encoding != "raw" && l.encoding != "gzip" && l.encoding != "ascii")
    fail(path, 0, "unsupported NRRD encoding '" + l.encoding + "' (supported: raw, gzip, ascii)");
  if (const std::string* df = optionalField(h, {"data file", "datafile"})) {
    if (df->rfind("LIST", 0) == 0 || df->find('%') != std::string::npos)
      fail(path, 0, "multi-file NRRD data ('" + *df + "') is not supported");
    l.dataFile = *df;
  }
  if (const std::string* ls = optionalField(h, {"line skip", "lineskip"})) l.lineSkip = std::atoi(ls->c_str());
  if (const std::string* bs = optionalField(h, {"byte skip", "byteskip"})) l.byteSkip = std::atoll(bs->c_str());
  l.spacing = spacingOf(h, path);
  return l;
}

DenseVolume decodeNrrdData(const NrrdLayout& l, const unsigned char* data, size_t size, const std::string& path,
                           const std::string& dataName) {
  for (int n = l.lineSkip; n > 0 && size > 0; --n) {
    const unsigned char* nl = static_cast<const unsigned char*>(std::memchr(data, '\n', size));
    if (!nl) fail(dataName, 0, "fewer lines than 'line skip' " + std::to_string(l.lineSkip));
    size -= size_t(nl + 1 - data);
    data = nl + 1;
  }
  long long byteSkip = l.byteSkip;
  const uint64_t need = denseBytes(l.dims, l.type, path);
  DenseVolume v;
  if (l.encoding == "raw") {
    if (byteSkip == -1) {  // data is the last `need` bytes of the file
      if (size < need) byteSkip = 0;
      else byteSkip = (long long)(size - need);
    }
    if (byteSkip < 0 || size_t(byteSkip) > size) fail(path, 0, "bad 'byte skip'");
    v = decodeDense(data + byteSkip, size - size_t(byteSkip), l.dims, l.type, l.endian, dataName);
  } else if (l.encoding == "gzip") {
    const std::vector<unsigned char> inflated = gunzip(data, size, dataName, size_t(need));
    if (byteSkip < 0) fail(path, 0, "'byte skip' -1 is not allowed with gzip encoding");
    if (size_t(byteSkip) > inflated.size()) fail(path, 0, "'byte skip' beyond the decompressed data");
    v = decodeDense(inflated.data() + byteSkip, inflated.size() - size_t(byteSkip), l.dims, l.type, l.endian, dataName);
  } else {
    const std::vector<unsigned char> values = decodeAscii(data, size, size_t(l.dims.volume()), dataName);
    v = decodeDense(values.data(), values.size(), l.dims, SampleType::Float64, hostEndian(), dataName);
  }
  v.spacing = l.spacing;
  return v;
}

DenseVolume readNrrd(const std::string& path) {
  const std::vector<unsigned char> file = readFileBytes(path);
  const NrrdLayout l = parseNrrdHeader(file.data(), file.size(), path);
  if (l.dataFile.empty())
    return decodeNrrdData(l, file.data() + l.dataOffset, file.size() - l.dataOffset, path, path);
  std::filesystem::path p(l.dataFile);
  if (p.is_relative()) p = std::filesystem::path(path).parent_path() / p;
  const std::vector<unsigned char> detached = readFileBytes(p.string());
  return decodeNrrdData(l, detached.data(), detached.size(), path, p.string());
}

}  // namespace farm
