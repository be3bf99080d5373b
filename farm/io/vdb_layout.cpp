// The walk mirrors OpenVDB 10's readers (io::Archive::readHeader,
// GridDescriptor::read, MetaMap::readMeta, math::Transform::read, the tree
// nodes' readTopology and readBuffers, io::readCompressedValues) field by
// field, without OpenVDB: no allocation larger than a field that has been
// checked to fit in the file.
#include "farm/io/vdb_layout.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace farm {
namespace {

constexpr int64_t kMagic = 0x56444220;  // "VDB " (OPENVDB_MAGIC)
// File format versions (openvdb/version.h).
constexpr uint32_t kLibraryVersionInHeader = 211, kGridOffsetsFlag = 212, kRootNodeMap = 213,
                   kInternalNodeCompression = 214, kGridInstancing = 216, kBoostUuid = 218, kNewTransform = 219,
                   kSelectiveCompression = 220, kFloatFrustumBbox = 221, kNodeMaskCompression = 222;
// Compression flags and the per-node metadata byte (openvdb/io/Compression.h).
constexpr uint32_t kZip = 0x1, kActiveMask = 0x2, kBlosc = 0x4;
enum : int8_t { kNoMaskOrInactiveVals, kNoMaskAndMinusBg, kNoMaskAndOneInactiveVal, kMaskAndNoInactiveVals,
                kMaskAndOneInactiveVal, kMaskAndTwoInactiveVals, kNoMaskAndAllVals };
constexpr const char* kFloatTree = "Tree_float_5_4_3";
constexpr const char* kHalfSuffix = "_HalfFloat";
constexpr size_t kMaxName = 4096;  // a grid, metadata or map name: longer is not a name

// Bytes of a fixed-size metadata value by its type name (TypedMetadata reads
// sizeof(T) whatever the stored size says, so the two must agree).
int fixedMetadataBytes(const std::string& type) {
  static const struct { const char* name; int bytes; } kTypes[] = {
      {"bool", 1},   {"int8", 1},   {"uint8", 1},   {"int16", 2},   {"uint16", 2},  {"half", 2},
      {"int32", 4},  {"uint32", 4}, {"float", 4},   {"int64", 8},   {"double", 8},  {"vec2i", 8},
      {"vec2s", 8},  {"vec2d", 16}, {"vec3u8", 3},  {"vec3u16", 6}, {"vec3i", 12},  {"vec3s", 12},
      {"vec3d", 24}, {"vec4i", 16}, {"vec4s", 16},  {"vec4d", 32},  {"mat3s", 36},  {"mat3d", 72},
      {"mat4s", 64}, {"mat4d", 128}, {"quats", 16}, {"quatd", 32}};
  for (const auto& t : kTypes)
    if (type == t.name) return t.bytes;
  return -1;
}

// Bytes a registered map's read() takes (openvdb/math/Maps.h); -1: not a map.
int mapBytes(const std::string& type, uint32_t version) {
  if (type == "AffineMap" || type == "UnitaryMap") return 128;            // Mat4d
  if (type == "ScaleMap" || type == "UniformScaleMap") return 5 * 24;      // five Vec3d
  if (type == "ScaleTranslateMap" || type == "UniformScaleTranslateMap") return 6 * 24;
  if (type == "TranslationMap") return 24;
  if (type == "NonlinearFrustumMap") return (version < kFloatFrustumBbox ? 24 : 48) + 16;  // + its second map
  return -1;
}

std::string hexStart(const unsigned char* bytes, size_t size) {
  std::string s;
  char b[4];
  for (size_t i = 0; i < size && i < 8; ++i) {
    std::snprintf(b, sizeof b, "%s%02x", i ? " " : "", bytes[i]);
    s += b;
  }
  return s;
}

// Reads little-endian fields of the file within [pos, limit): a field that
// runs past the end of the file means the file was cut short; one that runs
// past its grid's end, that the file is corrupt.
class Walk {
 public:
  Walk(const unsigned char* bytes, size_t size, const std::string& path) : bytes_(bytes), size_(size), path_(path) {}

  [[noreturn]] void truncated(const std::string& what, uint64_t end) const {
    throw std::runtime_error(path_ + ": not a complete OpenVDB file: " + what + " ends at byte " + std::to_string(end) +
                             ", the file has " + std::to_string(size_) + " (truncated?)");
  }
  [[noreturn]] void corrupt(const std::string& what) const {
    throw std::runtime_error(path_ + ": not a valid OpenVDB file: " + what + " (corrupt?)");
  }

  uint64_t pos() const { return pos_; }
  void seek(uint64_t pos, uint64_t limit) {
    pos_ = pos;
    limit_ = limit;
  }
  void skip(uint64_t n, const std::string& what) {
    need(n, what);
    pos_ += n;
  }
  template <class T>
  T read(const std::string& what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, bytes_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string string(const std::string& what) {
    const uint32_t n = read<uint32_t>(what);
    if (n > kMaxName) corrupt(what + " is " + std::to_string(n) + " bytes long");
    need(n, what);
    std::string s(reinterpret_cast<const char*>(bytes_ + pos_), n);
    pos_ += n;
    return s;
  }
  // A node mask of `bits` bits: its set bits.
  uint64_t maskOnCount(uint64_t bits, const std::string& what) {
    const uint64_t bytes = bits / 8;
    need(bytes, what);
    uint64_t on = 0;
    for (uint64_t i = 0; i < bytes; i += 8) {
      uint64_t word;
      std::memcpy(&word, bytes_ + pos_ + i, 8);
      on += uint64_t(__builtin_popcountll(word));
    }
    pos_ += bytes;
    return on;
  }
  // The positions of the set bits of a node mask, without moving.
  std::vector<uint32_t> maskOn(uint64_t at, uint64_t bits) const {
    std::vector<uint32_t> on;
    for (uint64_t i = 0; i < bits; ++i)
      if (bytes_[at + i / 8] & (1u << (i % 8))) on.push_back(uint32_t(i));
    return on;
  }

 private:
  void need(uint64_t n, const std::string& what) const {
    if (pos_ > limit_ || n > limit_ - pos_) {
      if (limit_ >= size_) truncated(what, pos_ + n);
      corrupt(what + " runs past the end of its grid");
    }
  }
  const unsigned char* bytes_;
  uint64_t size_, pos_ = 0, limit_ = 0;
  std::string path_;
  friend class Checker;
};

class Checker {
 public:
  Checker(const unsigned char* bytes, size_t size, const std::string& path) : w_(bytes, size, path), size_(size) {
    w_.seek(0, size);
  }

  VdbLayout run(const std::string& wantedGrid, bool leafBuffers) {
    header();
    metaMap(w_, "the file's metadata");
    // A stream (openvdb::io::Stream, written to a pipe) stores no offsets:
    // nothing bounds its grids before OpenVDB reads them all.
    if (!layout_.hasGridOffsets)
      w_.corrupt("it holds no grid offsets (an OpenVDB stream, not a file: write it with openvdb::io::File, "
                 "e.g. by farm-convert)");
    const int32_t count = w_.read<int32_t>("the grid count");
    if (count < 0 || uint64_t(count) > size_ / 24) w_.corrupt("a grid count of " + std::to_string(count));
    for (int32_t i = 0; i < count; ++i) layout_.grids.push_back(descriptor());
    for (VdbLayoutGrid& g : layout_.grids) {
      const bool walkTopology = !g.instance && g.type == kFloatTree &&
                                (wantedGrid.empty() ? !walked_ : g.name == wantedGrid);
      gridHead(g, walkTopology, walkTopology && leafBuffers);
      walked_ = walked_ || walkTopology;
    }
    return layout_;
  }

 private:
  void header() {
    const unsigned char magic[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};  // kMagic as stored
    if (size_ > 0 && size_ < 8 && std::memcmp(w_.bytes_, magic, size_) == 0) w_.truncated("the header", 8);
    if (size_ < 8 || w_.read<int64_t>("the header") != kMagic)
      throw std::runtime_error(w_.path_ + ": not an OpenVDB file (" +
                               (size_ == 0 ? std::string("it is empty")
                                           : "it starts with " + hexStart(w_.bytes_, size_) + ", not the VDB magic") +
                               ")");
    uint32_t v = w_.read<uint32_t>("the header");
    if (v < kLibraryVersionInHeader) {  // separate major, minor and patch numbers
      v = 100 * v + 10 * w_.read<uint32_t>("the header");
      v += w_.read<uint32_t>("the header");
    } else {
      w_.skip(8, "the header");  // the library's major and minor version
    }
    layout_.fileVersion = v;
    if (v >= kGridOffsetsFlag) layout_.hasGridOffsets = w_.read<char>("the header") != 0;
    if (v >= kSelectiveCompression && v < kNodeMaskCompression) w_.skip(1, "the header");  // compressed or not
    w_.skip(v >= kBoostUuid ? 36 : 16, "the header");                                      // the file's UUID
  }

  // MetaMap::readMeta: a count, then name, type name, byte count and value.
  static void metaMap(Walk& w, const std::string& what) {
    const uint32_t count = w.read<uint32_t>(what);
    for (uint32_t i = 0; i < count; ++i) {
      const std::string name = w.string(what);
      const std::string type = w.string(what + " ('" + name + "')");
      const uint32_t bytes = w.read<uint32_t>(what + " ('" + name + "')");
      const int fixed = fixedMetadataBytes(type);
      if (fixed >= 0 && bytes != uint32_t(fixed))
        w.corrupt(what + ": '" + name + "' of type " + type + " holds " + std::to_string(bytes) + " bytes, not " +
                  std::to_string(fixed));
      if (type == "__delayedload" && bytes > 0) {
        delayedLoad(w, bytes, what);
        continue;
      }
      w.skip(bytes, what + " ('" + name + "')");
    }
  }

  // io::DelayedLoadMetadata (OpenVDB's table of each leaf's mask byte and
  // compressed size, "file_delayed_load"): a count of leaves, then two arrays,
  // each a byte count (0: stored raw, count elements; ~0: absent) and its
  // bytes, raw or a Blosc chunk (the layout as OpenVDB 10 writes it). OpenVDB reads the chunks with the sizes they claim and
  // inflates them to what their header says: those must fit in the value (or
  // the stream reads on into the next metadata) and in a bound set by the count.
  static void delayedLoad(Walk& w, uint32_t bytes, const std::string& what) {
    const uint64_t end = w.pos() + bytes;
    const std::string item = what + " (delayed-load data)";
    const uint64_t count = w.read<uint32_t>(item);
    if (count > w.size_) w.corrupt(item + " for " + std::to_string(count) + " leaves");
    for (const uint64_t element : {uint64_t(1), uint64_t(8)}) {
      const uint32_t chunk = w.read<uint32_t>(item);
      if (chunk == 0xffffffffu) continue;  // no such array (uncompressed files store no sizes)
      const uint64_t stored = chunk == 0 ? count * element : chunk;
      if (w.pos() > end || stored > end - w.pos()) w.corrupt(item + " runs past its " + std::to_string(bytes) + " bytes");
      if (chunk != 0 && chunk != count * element) bloscChunk(w, chunk, 16 * count * element + 1024, item);
      w.skip(stored, item);
    }
    if (w.pos() != end) w.corrupt(item + " does not fill its " + std::to_string(bytes) + " bytes");
  }

  // A Blosc chunk of `bytes` at the current position, not moving: Blosc reads
  // as far as its 16-byte header says (cbytes at offset 12), whatever buffer
  // OpenVDB gave it, and inflates to nbytes (offset 4).
  static void bloscChunk(Walk& w, uint64_t bytes, uint64_t maxInflated, const std::string& what) {
    if (bytes < 16) w.corrupt(what + " holds a Blosc chunk of " + std::to_string(bytes) + " bytes");
    const uint64_t at = w.pos();
    w.skip(4, what);
    const uint32_t inflated = w.read<uint32_t>(what), blocksize = w.read<uint32_t>(what), stored = w.read<uint32_t>(what);
    if (stored != bytes || inflated > maxInflated || blocksize == 0)
      w.corrupt(what + " holds a Blosc chunk whose header does not fit it");
    w.seek(at, w.limit_);
  }

  VdbLayoutGrid descriptor() {
    VdbLayoutGrid g;
    const std::string what = "grid " + std::to_string(layout_.grids.size() + 1) + "'s descriptor";
    g.name = w_.string(what);
    const size_t suffix = g.name.find('\x1e');  // OpenVDB's unique-name separator
    if (suffix != std::string::npos) g.name.resize(suffix);
    g.type = w_.string(what);
    const size_t half = g.type.rfind(kHalfSuffix);
    if (half != std::string::npos && half + std::strlen(kHalfSuffix) == g.type.size()) {
      g.halfFloat = true;
      g.type.resize(half);
    }
    if (layout_.fileVersion >= kGridInstancing) g.instance = !w_.string(what).empty();
    g.gridPos = w_.read<int64_t>(what);
    g.blockPos = w_.read<int64_t>(what);
    g.endPos = w_.read<int64_t>(what);
    const std::string grid = "grid '" + g.name + "'";
    if (g.endPos < 0 || uint64_t(g.endPos) > size_) w_.truncated(grid, uint64_t(std::max<int64_t>(g.endPos, 0)));
    // An instance has no leaf buffers of its own: block position 0.
    const int64_t block = g.instance && g.blockPos == 0 ? g.endPos : g.blockPos;
    if (!(int64_t(w_.pos()) <= g.gridPos && g.gridPos <= block && block <= g.endPos))
      w_.corrupt(grid + "'s offsets " + std::to_string(g.gridPos) + ", " + std::to_string(g.blockPos) + ", " +
                 std::to_string(g.endPos) + " are out of order");
    w_.seek(uint64_t(g.endPos), size_);  // the next descriptor follows the grid
    return g;
  }

  // The grid's compression, metadata and transform, and, when asked, its topology and buffers.
  void gridHead(VdbLayoutGrid& g, bool topology, bool buffers) {
    const std::string grid = "grid '" + g.name + "'";
    w_.seek(uint64_t(g.gridPos), uint64_t(g.instance && g.blockPos == 0 ? g.endPos : g.blockPos));
    compression_ = kZip | kActiveMask;
    if (layout_.fileVersion >= kNodeMaskCompression) compression_ = w_.read<uint32_t>(grid + "'s compression");
    metaMap(w_, grid + "'s metadata");
    if (layout_.fileVersion < kNewTransform) return;  // old transforms: OpenVDB's own reader
    const std::string map = w_.string(grid + "'s transform");
    const int bytes = mapBytes(map, layout_.fileVersion);
    if (bytes < 0) w_.corrupt(grid + "'s transform is of no known type");
    w_.skip(uint64_t(bytes), grid + "'s transform");
    if (map == "NonlinearFrustumMap") {
      const std::string second = w_.string(grid + "'s transform");
      if (mapBytes(second, layout_.fileVersion) < 0 || second == "NonlinearFrustumMap")
        w_.corrupt(grid + "'s transform is of no known type");
      w_.skip(uint64_t(mapBytes(second, layout_.fileVersion)), grid + "'s transform");
    }
    if (!topology || layout_.fileVersion < kNodeMaskCompression) return;
    half_ = g.halfFloat;
    leaves_.clear();
    w_.skip(4, grid + "'s tree");  // the buffer count
    g.background = w_.read<float>(grid + "'s tree");
    g.walked = true;
    const uint32_t tiles = w_.read<uint32_t>(grid + "'s tree"), children = w_.read<uint32_t>(grid + "'s tree");
    if (uint64_t(tiles) * 17 > uint64_t(g.blockPos) || uint64_t(children) * 8204 > uint64_t(g.blockPos))
      w_.corrupt(grid + "'s root holds " + std::to_string(tiles) + " tiles and " + std::to_string(children) +
                 " children");
    w_.skip(uint64_t(tiles) * 17, grid + "'s tree");  // origin, value, active flag
    for (uint32_t i = 0; i < children; ++i) {
      w_.skip(12, grid + "'s tree");  // the child's origin
      internalNode(5, 2, grid + "'s tree");
    }
    if (w_.pos() != uint64_t(g.blockPos)) w_.corrupt(grid + "'s tree does not end where its leaf buffers start");
    if (!buffers) return;
    w_.seek(uint64_t(g.blockPos), uint64_t(g.endPos));
    for (uint64_t leaf = 0; leaf < leaves_.size(); ++leaf) {
      if (w_.maskOnCount(512, grid + "'s leaf buffers") != leaves_[leaf])
        w_.corrupt(grid + "'s leaf " + std::to_string(leaf) + " has another value mask than its topology");
      compressedValues(512, leaves_[leaf], grid + "'s leaf buffers");
    }
  }

  // InternalNode::readTopology at `log2` (5 or 4) of 2^(3 log2) entries: child
  // and value masks, the values (compressed), then each child.
  void internalNode(int log2, int level, const std::string& what) {
    const uint64_t entries = uint64_t(1) << (3 * log2);
    const uint64_t childMaskAt = w_.pos();
    w_.maskOnCount(entries, what);
    const uint64_t valuesOn = w_.maskOnCount(entries, what);
    const std::vector<uint32_t> childOn = w_.maskOn(childMaskAt, entries);
    compressedValues(entries, valuesOn, what);
    for (size_t i = 0; i < childOn.size(); ++i) {
      if (level == 2) {
        internalNode(4, 1, what);
      } else {
        leaves_.push_back(w_.maskOnCount(512, what));  // a leaf's topology: its value mask
      }
    }
  }

  // io::readCompressedValues of `count` values with `on` set in the node's
  // value mask: metadata byte, inactive values, selection mask, then the data
  // (a zip or Blosc chunk whose size is checked against the file, or raw values).
  void compressedValues(uint64_t count, uint64_t on, const std::string& what) {
    const int8_t meta = w_.read<int8_t>(what);
    if (meta < kNoMaskOrInactiveVals || meta > kNoMaskAndAllVals) w_.corrupt(what + ": a node's value header is " + std::to_string(meta));
    if (meta == kNoMaskAndOneInactiveVal || meta == kMaskAndOneInactiveVal || meta == kMaskAndTwoInactiveVals)
      w_.skip(meta == kMaskAndTwoInactiveVals ? 8 : 4, what);
    if (meta == kMaskAndNoInactiveVals || meta == kMaskAndOneInactiveVal || meta == kMaskAndTwoInactiveVals)
      w_.skip(count / 8, what);  // the selection mask
    const uint64_t values = (compression_ & kActiveMask) && meta != kNoMaskAndAllVals ? on : count;
    const uint64_t bytes = values * (half_ ? 2 : 4);
    if (half_ && values == 0) return;  // HalfReader reads nothing at all for no values
    if (compression_ & (kZip | kBlosc)) {
      const int64_t chunk = w_.read<int64_t>(what);
      if (chunk <= 0) {  // stored raw: exactly the values
        const uint64_t raw = 0 - uint64_t(chunk);  // in unsigned arithmetic: -INT64_MIN is no int64_t
        if (raw != bytes) w_.corrupt(what + ": a raw chunk of " + std::to_string(raw) + " bytes for " + std::to_string(bytes));
        w_.skip(bytes, what);
      } else {
        if (compression_ & kBlosc) bloscChunk(w_, uint64_t(chunk), bytes, what);
        w_.skip(uint64_t(chunk), what);
      }
    } else {
      w_.skip(bytes, what);
    }
  }

  Walk w_;
  uint64_t size_;
  VdbLayout layout_;
  uint32_t compression_ = 0;
  bool half_ = false, walked_ = false;
  std::vector<uint64_t> leaves_;  // active voxels of each leaf, in file order
};

}  // namespace

VdbLayout checkVdbLayout(const unsigned char* bytes, size_t size, const std::string& path, const std::string& grid,
                         bool leafBuffers) {
  return Checker(bytes, size, path).run(grid, leafBuffers);
}

VdbLayout checkVdbFileLayout(const std::string& path, const std::string& grid, bool leafBuffers) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(path + ": cannot open (" + std::strerror(errno) + ")");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    throw std::runtime_error(path + ": cannot read its size");
  }
  const size_t size = size_t(st.st_size);
  void* p = size ? ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0) : nullptr;
  ::close(fd);
  if (p == MAP_FAILED) throw std::runtime_error(path + ": cannot map it (" + std::strerror(errno) + ")");
  struct Unmap {
    void* p;
    size_t n;
    ~Unmap() {
      if (p) ::munmap(p, n);
    }
  } unmap{p, size};
  return checkVdbLayout(static_cast<const unsigned char*>(p), size, path, grid, leafBuffers);
}

}  // namespace farm
