// The only translation unit of farm/ that includes OpenVDB (see vdb_file.h).
#include "farm/io/vdb_file.h"

#include "farm/core/bounded_text.h"
#include "farm/io/mapped_pages.h"
#include "farm/io/vdb_layout.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <tbb/enumerable_thread_specific.h>
#include <unistd.h>
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

namespace farm {
namespace {

namespace vdb = openvdb;
using FloatTree = vdb::FloatTree;
using LeafT = FloatTree::LeafNodeType;

constexpr const char* kDimsKey = "volfarm:dims";
constexpr const char* kOriginKey = "volfarm:origin";
constexpr const char* kMinKey = "volfarm:value_min";
constexpr const char* kMaxKey = "volfarm:value_max";
constexpr const char* kThresholdKey = "volfarm:threshold";
constexpr const char* kFormatKey = "volfarm:format";
// 2: the value range is that of the data voxels and a threshold is the
// background. Files of format 1 (no key) have the range of all input voxels.
constexpr int kFormat = 2;

void initOnce() {
  static std::once_flag once;
  std::call_once(once, [] { vdb::initialize(); });
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

// A library's message, fit to quote in ours (it may carry bytes of the file).
std::string quoted(const std::exception& e) { return boundedText(e.what(), 200); }

// OpenVDB's exceptions from deep inside a read (openvdb::Exception is no
// std::runtime_error; a corrupt leaf fails to decompress on a loading thread)
// as the std::runtime_error naming the file that vdb_file.h promises.
template <class F>
auto withFileErrors(const std::string& path, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const vdb::Exception& e) {
    fail(path, "not a valid OpenVDB file (" + quoted(e) + "; corrupt?)");
  }
}

Vec3i toVec(const vdb::Coord& c) { return {c.x(), c.y(), c.z()}; }
vdb::Coord toCoord(Vec3i v) { return vdb::Coord(v.x, v.y, v.z); }

bool metaVec3i(const vdb::GridBase& g, const char* key, Vec3i& out) {
  const auto m = g[key];
  if (!m || m->typeName() != vdb::Vec3IMetadata::staticTypeName()) return false;
  const vdb::Vec3i v = static_cast<const vdb::Vec3IMetadata&>(*m).value();
  out = {v.x(), v.y(), v.z()};
  return true;
}

bool metaInt(const vdb::GridBase& g, const char* key, int& out) {
  const auto m = g[key];
  if (!m || m->typeName() != vdb::Int32Metadata::staticTypeName()) return false;
  out = static_cast<const vdb::Int32Metadata&>(*m).value();
  return true;
}

bool metaFloat(const vdb::GridBase& g, const char* key, float& out) {
  const auto m = g[key];
  if (!m) return false;
  if (m->typeName() == vdb::FloatMetadata::staticTypeName())
    out = static_cast<const vdb::FloatMetadata&>(*m).value();
  else if (m->typeName() == vdb::DoubleMetadata::staticTypeName())
    out = float(static_cast<const vdb::DoubleMetadata&>(*m).value());
  else
    return false;
  return true;
}

// An open file and the name of the float grid that was asked for.
struct OpenGrid {
  std::unique_ptr<vdb::io::File> file;
  std::string name;
  vdb::GridBase::Ptr meta;  // metadata and transform, no tree
  VdbLayout layout;         // as checked before OpenVDB read it
  // The grid's background, read by the layout check (no tree needed).
  std::optional<float> background() const {
    for (const VdbLayoutGrid& l : layout.grids)
      if (l.walked && l.name == name) return l.background;
    return std::nullopt;
  }
};

// How OpenVDB reads leaf values: when first touched (delayed: for the
// topology alone, whose masks are all a caller touches), or all at once when
// a grid is read (eager: for a caller that reads values through OpenVDB).
// OpenVDB's delayed loading must never fail: a leaf whose values do not
// decompress is left half-loaded and crashes the tree's destructor.
enum class Loading { Delayed, Eager };

OpenGrid openGrid(const std::string& path, const std::string& grid, Loading loading = Loading::Delayed) {
  initOnce();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "no such file");
  // The header, every grid's descriptor, metadata and transform, and the
  // grid's topology, against the file's size, before OpenVDB reads any of it.
  OpenGrid g;
  g.layout = checkVdbFileLayout(path, grid, false);
  g.file = std::make_unique<vdb::io::File>(path);
  // No private copy of the file first (OpenVDB copies files under 500 MB to
  // TMPDIR for delayed loading): a load reads what it needs before it returns.
  g.file->setCopyMaxBytes(0);
  try {
    g.file->open(loading == Loading::Delayed);
  } catch (const vdb::Exception& e) {
    fail(path, "not a readable OpenVDB file (" + quoted(e) + ")");
  }
  vdb::GridPtrVecPtr all;
  try {
    all = g.file->readAllGridMetadata();
  } catch (const vdb::Exception& e) {
    fail(path, "cannot read grid metadata (" + quoted(e) + ")");
  }
  std::string listing;
  for (const auto& m : *all) listing += (listing.empty() ? "" : ", ") + m->getName() + " (" + m->valueType() + ")";
  if (listing.empty()) listing = "none";
  for (const auto& m : *all) {
    const bool isFloat = m->isType<vdb::FloatGrid>();
    if (grid.empty() ? isFloat : m->getName() == grid) {
      if (!isFloat) fail(path, "grid '" + grid + "' holds " + m->valueType() + " values, not float");
      g.name = m->getName();
      g.meta = m;
      break;
    }
  }
  if (!g.meta) {
    if (grid.empty()) fail(path, "no float grid in the file (grids: " + listing + ")");
    fail(path, "no grid named '" + grid + "' (grids: " + listing + ")");
  }
  if (!g.meta->transform().isLinear()) fail(path, "grid '" + g.name + "' has a non-linear transform");
  return g;
}

vdb::FloatGrid::Ptr readFloatGrid(OpenGrid& g, const std::string& path) {
  try {
    return vdb::gridPtrCast<vdb::FloatGrid>(g.file->readGrid(g.name));
  } catch (const vdb::Exception& e) {
    fail(path, "cannot read grid '" + g.name + "' (" + quoted(e) + ")");
  }
}

// Where the volume sits in index space and how big it is, without voxels when possible.
struct Placement {
  Vec3i origin, dims{1, 1, 1};
  bool known = false;
};

Placement placementFromMetadata(const vdb::GridBase& meta) {
  Placement p;
  if (metaVec3i(meta, kOriginKey, p.origin) && metaVec3i(meta, kDimsKey, p.dims)) {
    p.known = true;
    return p;
  }
  // OpenVDB's own write statistics: the active voxel box, inclusive.
  Vec3i lo, hi;
  if (metaVec3i(meta, vdb::GridBase::META_FILE_BBOX_MIN, lo) && metaVec3i(meta, vdb::GridBase::META_FILE_BBOX_MAX, hi)) {
    p.known = true;
    if (hi.x >= lo.x && hi.y >= lo.y && hi.z >= lo.z) {
      p.origin = lo;
      p.dims = hi - lo + Vec3i{1, 1, 1};
    }
  }
  return p;
}

Placement placementFromTree(const vdb::FloatGrid& grid) {
  Placement p;
  p.known = true;
  const vdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  if (!box.empty()) {
    p.origin = toVec(box.min());
    p.dims = toVec(box.dim());
  }
  return p;
}

Placement locate(OpenGrid& g, const std::string& path) {
  Placement p = placementFromMetadata(*g.meta);
  if (!p.known) p = placementFromTree(*readFloatGrid(g, path));
  return p;
}

Vec3f spacingOf(const vdb::GridBase& meta) {
  const vdb::Vec3d s = meta.transform().voxelSize();
  return {float(s.x()), float(s.y()), float(s.z())};
}

int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

std::string number(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", double(v));
  return buf;
}

// True when a comes before b in z, then y, then x order.
bool earlierZyx(Vec3i a, Vec3i b) {
  if (a.z != b.z) return a.z < b.z;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// The value range of a grid's data voxels inside the volume (finite values of
// active voxels and of inactive ones that differ from the background), and
// its NaN / Inf voxels.
struct ValueScan {
  float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
  uint64_t nonFinite = 0;
  Vec3i firstNonFinite{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), std::numeric_limits<int>::max()};
  bool any() const { return lo <= hi; }
  void add(float v, Vec3i p) {
    if (!std::isfinite(v)) {
      ++nonFinite;
      if (earlierZyx(p, firstNonFinite)) firstNonFinite = p;
      return;
    }
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void merge(const ValueScan& o) {
    lo = std::min(lo, o.lo);
    hi = std::max(hi, o.hi);
    nonFinite += o.nonFinite;
    if (earlierZyx(o.firstNonFinite, firstNonFinite)) firstNonFinite = o.firstNonFinite;
  }
};

ValueScan scanDataValues(const vdb::FloatGrid& grid, Vec3i origin, Vec3i dims) {
  const FloatTree& tree = grid.tree();
  const float bg = grid.background();
  const Bounds3i volume{{0, 0, 0}, dims};
  const auto isData = [bg](float v, bool active) { return active || !(v == bg); };  // NaN != bg: counted
  std::vector<const LeafT*> leaves;
  leaves.reserve(tree.leafCount());
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) leaves.push_back(leaf.getLeaf());
  ValueScan scan = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, leaves.size()), ValueScan{},
      [&](const tbb::blocked_range<size_t>& r, ValueScan acc) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
          const LeafT& leaf = *leaves[i];
          for (vdb::Index n = 0; n < LeafT::SIZE; ++n) {
            const float v = leaf.getValue(n);
            if (!isData(v, leaf.isValueOn(n))) continue;
            const Vec3i p = toVec(leaf.offsetToGlobalCoord(n)) - origin;
            if (volume.contains(p)) acc.add(v, p);
          }
        }
        return acc;
      },
      [](ValueScan a, const ValueScan& b) {
        a.merge(b);
        return a;
      });
  // Tiles above the leaf level: one value for a whole block.
  auto tile = tree.cbeginValueAll();
  tile.setMaxDepth(FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
  for (; tile; ++tile) {
    if (!isData(*tile, tile.isValueOn())) continue;
    vdb::CoordBBox b;
    tile.getBoundingBox(b);
    const Bounds3i box = Bounds3i{toVec(b.min()) - origin, toVec(b.max()) - origin + Vec3i{1, 1, 1}}.intersect(volume);
    if (!box.empty()) scan.add(*tile, box.lo);
    if (!box.empty() && !std::isfinite(*tile)) scan.nonFinite += uint64_t(box.volume()) - 1;
  }
  return scan;
}

VdbGridInfo gridInfoOf(const std::string& path, const std::string& grid) {
  OpenGrid g = openGrid(path, grid, Loading::Eager);  // the value scan reads every value
  VdbGridInfo out;
  out.grid = g.name;
  out.volume.name = std::filesystem::path(path).filename().string() + ":" + g.name;
  out.volume.spacing = spacingOf(*g.meta);

  Placement place = placementFromMetadata(*g.meta);
  float lo = 0, hi = 0;
  int format = 1;
  const bool volfarmRange = metaFloat(*g.meta, kMinKey, lo) && metaFloat(*g.meta, kMaxKey, hi);
  const bool currentFormat = metaInt(*g.meta, kFormatKey, format) && format >= kFormat;
  out.fromMetadata = place.known && volfarmRange && currentFormat;
  if (volfarmRange && !currentFormat)
    out.warnings.push_back(path + ": written by an older farm-convert; its value range is read from the voxels "
                                  "(convert it again to load faster)");

  vdb::FloatGrid::Ptr tree;
  std::optional<float> background = g.background();  // what the layout check read: no tree needed
  if (!out.fromMetadata || !background) {
    checkVdbFileLayout(path, g.name, true);  // OpenVDB reads the values with the sizes they claim
    tree = readFloatGrid(g, path);
    if (!place.known) place = placementFromTree(*tree);
    background = tree->background();
  }
  out.origin = place.origin;
  out.volume.dims = place.dims;
  const float bg = *background;
  if (!std::isfinite(bg)) fail(path, "grid '" + g.name + "' has a non-finite background value");
  out.volume.background = bg;
  if (out.fromMetadata) {
    out.volume.valueMin = lo;
    out.volume.valueMax = hi;
  } else {
    const ValueScan scan = scanDataValues(*tree, place.origin, place.dims);
    out.volume.valueMin = scan.any() ? scan.lo : bg;
    out.volume.valueMax = scan.any() ? scan.hi : bg;
    out.nonFiniteVoxels = scan.nonFinite;
    out.firstNonFinite = scan.firstNonFinite;
    if (scan.nonFinite > 0)
      out.warnings.push_back(path + ": " + std::to_string(scan.nonFinite) + " NaN/Inf voxel" +
                             (scan.nonFinite == 1 ? "" : "s") + " (the first at " +
                             (scan.firstNonFinite + place.origin).toString() + ", VDB index) read as the background " +
                             number(bg) + " and stay out of the value range");
  }
  // farm-convert's own lossless files keep zeros as the background on purpose (they are data).
  if (!out.fromMetadata && bg >= out.volume.valueMin && bg <= out.volume.valueMax &&
      out.volume.valueMin < out.volume.valueMax)
    out.warnings.push_back(path + ": the background " + number(bg) + " lies inside the value range [" +
                           number(out.volume.valueMin) + ", " + number(out.volume.valueMax) +
                           "], so inactive space reads as that value and the transfer function classifies it "
                           "(farm-convert --threshold makes it empty)");
  return out;
}

}  // namespace

VdbGridInfo readVdbGridInfo(const std::string& path, const std::string& grid) {
  return withFileErrors(path, [&] { return gridInfoOf(path, grid); });
}

VolumeInfo readVdbInfo(const std::string& path, const std::string& grid) {
  return readVdbGridInfo(path, grid).volume;
}

namespace {

using LeafMask = LeafT::NodeMaskType;

// ---- reading leaf values ----------------------------------------------------

// A streambuf over bytes in memory (the mapped file): seeking is free.
class MemoryBuf final : public std::streambuf {
 public:
  MemoryBuf(const char* data, size_t size) {
    char* p = const_cast<char*>(data);
    setg(p, p, p + size);
  }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    if (!(which & std::ios_base::in)) return pos_type(off_type(-1));
    char* base = dir == std::ios_base::beg ? eback() : dir == std::ios_base::cur ? gptr() : egptr();
    if (off < eback() - base || off > egptr() - base) return pos_type(off_type(-1));
    setg(eback(), base + off, egptr());
    return pos_type(gptr() - eback());
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }
};

// A file mapped read-only; its resident pages can be dropped (they stay in
// the page cache), so a load's resident memory is its bricks, not the file.
class MappedBytes {
 public:
  explicit MappedBytes(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) fail(path, "cannot open");
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || st.st_size <= 0) fail(path, "cannot read its size");
    size_ = size_t(st.st_size);
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_SHARED, fd_, 0);
    if (p == MAP_FAILED) fail(path, "cannot map it");
    data_ = static_cast<const char*>(p);
  }
  ~MappedBytes() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
    if (fd_ >= 0) ::close(fd_);
  }
  MappedBytes(const MappedBytes&) = delete;
  MappedBytes& operator=(const MappedBytes&) = delete;
  const char* data() const { return data_; }
  size_t size() const { return size_; }
  void dropPages() const { ::madvise(const_cast<char*>(data_), size_, MADV_DONTNEED); }

 private:
  int fd_ = -1;
  const char* data_ = nullptr;
  size_t size_ = 0;
};

// Where a load gets the values of its leaves (x-major, LeafT's order), one
// layer of blocks at a time: prepare, values (from any thread), release.
class LeafReader {
 public:
  virtual ~LeafReader() = default;
  virtual FloatTree& tree() = 0;
  virtual void prepare(const std::vector<LeafT*>& leaves) { (void)leaves; }
  virtual const float* values(LeafT* leaf) = 0;
  virtual void release(const std::vector<LeafT*>& leaves) { (void)leaves; }
  virtual void dropPages() = 0;
};

// OpenVDB's own reader: the fallback for files the direct reader does not
// take. It reads the whole grid at once (eager: see Loading), so it holds the
// whole grid's values while the bricks are written.
class OpenVdbLeafReader final : public LeafReader {
 public:
  OpenVdbLeafReader(vdb::FloatGrid::Ptr grid, std::string path) : grid_(std::move(grid)), path_(std::move(path)) {}
  FloatTree& tree() override { return grid_->tree(); }
  const float* values(LeafT* leaf) override { return leaf->buffer().data(); }
  void dropPages() override { dropMappedPages(path_); }

 private:
  vdb::FloatGrid::Ptr grid_;
  std::string path_;
};

// Reads a float grid from the mapped file with OpenVDB's own decoder
// (io::readCompressedValues), as io::File does, but without delayed
// loading's per-leaf stream, stat and allocations: the header, the grid
// descriptors and the topology are read once, one pass finds where every
// leaf's values start, then any thread decodes any leaf from a stream of its
// own. An io::Archive for the protected header and stream tagging.
class DirectLeafReader final : public LeafReader, private vdb::io::Archive {
 public:
  // Null when the file is not one it takes (formats before 222, instanced
  // grids, multi-pass grids): OpenVDB's reader does those. A file it takes but
  // cannot read (an I/O error, leaf values past the grid's end) is an error.
  static std::unique_ptr<DirectLeafReader> open(const std::string& path, const std::string& gridName) {
    std::unique_ptr<DirectLeafReader> r(new DirectLeafReader(path));
    try {
      if (r->readGrid(gridName)) return r;
    } catch (const vdb::Exception& e) {
      fail(path, "cannot read grid '" + gridName + "' (" + quoted(e) + ")");
    }
    return nullptr;
  }

  FloatTree& tree() override { return grid_->tree(); }

  void prepare(const std::vector<LeafT*>& leaves) override {
    for (LeafT* leaf : leaves) {
      Slot& s = slots_[ordinal(leaf)];
      if (s.values) continue;
      if (free_.empty()) {
        free_.push_back(std::make_unique<float[]>(LeafT::SIZE));
      }
      s.values = std::move(free_.back());
      free_.pop_back();
    }
  }

  const float* values(LeafT* leaf) override {
    Slot& s = slots_[ordinal(leaf)];
    uint8_t expected = 0;
    if (s.state.compare_exchange_strong(expected, 1)) {
      decode(s.offset, leaf->getValueMask(), s.values.get());
      s.state.store(2, std::memory_order_release);
    } else {
      while (s.state.load(std::memory_order_acquire) != 2) std::this_thread::yield();
    }
    return s.values.get();
  }

  void release(const std::vector<LeafT*>& leaves) override {
    for (LeafT* leaf : leaves) {
      Slot& s = slots_[ordinal(leaf)];
      if (s.values) free_.push_back(std::move(s.values));
    }
  }

  void dropPages() override { bytes_.dropPages(); }

 private:
  struct Slot {
    int64_t offset = 0;  // of the leaf's buffer in the file
    std::atomic<uint8_t> state{0};  // 0 not read, 1 being read, 2 ready
    std::unique_ptr<float[]> values;
  };
  // A stream over the mapping tagged like the grid's (versions, compression,
  // grid class, background), one per thread.
  struct ThreadStream {
    MemoryBuf buf;
    vdb::io::StreamMetadata::Ptr meta;  // the stream keeps a pointer to this pointer
    std::istream is;
    ThreadStream(const MappedBytes& bytes, const vdb::io::StreamMetadata& gridMeta)
        : buf(bytes.data(), bytes.size()), meta(std::make_shared<vdb::io::StreamMetadata>(gridMeta)), is(&buf) {
      vdb::io::setStreamMetadataPtr(is, meta, true);  // true: the stream's own tags from the metadata
    }
  };

  explicit DirectLeafReader(const std::string& path)
      : path_(path), bytes_(path), buf_(bytes_.data(), bytes_.size()), is_(&buf_), streams_([this] {
          return std::make_unique<ThreadStream>(bytes_, *gridMeta_);
        }) {}

  size_t ordinal(const LeafT* leaf) const { return leaf->transientData(); }

  // As io::File::open and io::Archive::readGrid do, up to the topology.
  bool readGrid(const std::string& name) {
    readHeader(is_);
    if (!inputHasGridOffsets()) return false;
    fileMeta_ = std::make_shared<vdb::io::StreamMetadata>();
    fileMeta_->setSeekable(true);
    vdb::io::setStreamMetadataPtr(is_, fileMeta_, false);  // the stream keeps a pointer to fileMeta_
    setFormatVersion(is_);
    setLibraryVersion(is_);
    setDataCompression(is_);
    if (vdb::io::getFormatVersion(is_) < vdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION) return false;
    vdb::MetaMap().readMeta(is_);
    std::optional<vdb::io::GridDescriptor> found;
    for (int32_t i = 0, n = readGridCount(is_); i < n; ++i) {
      vdb::io::GridDescriptor gd;
      gd.read(is_);
      if (!found && gd.gridName() == name) found = gd;
      gd.seekToEnd(is_);
    }
    if (!found || found->isInstance()) return false;
    const vdb::io::GridDescriptor& gd = *found;
    gd.seekToGrid(is_);
    grid_ = vdb::gridPtrCast<vdb::FloatGrid>(vdb::GridBase::createGrid(gd.gridType()));
    if (!grid_ || grid_->hasMultiPassIO()) return false;
    grid_->setSaveFloatAsHalf(gd.saveFloatAsHalf());
    readGridCompression(is_);
    gridMeta_ = std::make_shared<vdb::io::StreamMetadata>(*fileMeta_);
    gridMeta_->setHalfFloat(grid_->saveFloatAsHalf());
    vdb::io::setStreamMetadataPtr(is_, gridMeta_, false);
    vdb::io::setGridClass(is_, vdb::GRID_UNKNOWN);
    vdb::io::setGridBackgroundValuePtr(is_, nullptr);
    grid_->readMeta(is_);
    const vdb::VersionId version = vdb::io::getLibraryVersion(is_);
    if ((version.first < 6 || (version.first == 6 && version.second <= 1)) &&
        (*grid_)[vdb::GridBase::META_FILE_DELAYED_LOAD])
      grid_->removeMeta(vdb::GridBase::META_FILE_DELAYED_LOAD);  // possibly stale, as io::Archive does
    gridMeta_->gridMetadata() = static_cast<vdb::MetaMap&>(*grid_);
    // Without OpenVDB's table of compressed sizes, the pass below reads (and so
    // checks against the file) each leaf's own size fields, which decode() reads.
    gridMeta_->gridMetadata().removeMeta(vdb::GridBase::META_FILE_DELAYED_LOAD);
    vdb::io::setGridClass(is_, grid_->getGridClass());
    gridMeta_->setLeaf(0);
    grid_->readTransform(is_);
    grid_->readTopology(is_);  // leaves without values; tags the stream with the background
    if (int64_t(is_.tellg()) != gd.getBlockPos()) return false;
    // Where each leaf's values start: the buffers follow in tree order.
    // (Half floats as Grid::readBuffers has them: from the grid, not the stream.)
    half_ = grid_->saveFloatAsHalf();
    uint32_t n = 0;
    for (auto leaf = grid_->tree().beginLeaf(); leaf; ++leaf) leaf->setTransientData(n++);
    slots_ = std::make_unique<Slot[]>(n);
    for (auto leaf = grid_->tree().beginLeaf(); leaf; ++leaf) {
      slots_[leaf->transientData()].offset = int64_t(is_.tellg());
      LeafMask mask = leaf->getValueMask();
      mask.seek(is_);
      vdb::io::readCompressedValues<float, LeafMask>(is_, nullptr, LeafT::SIZE, mask, half_);  // skips
      gridMeta_->setLeaf(gridMeta_->leaf() + 1);
      if (!is_ || int64_t(is_.tellg()) > gd.getEndPos())
        fail(path_, "not a valid OpenVDB file: the leaf values of grid '" + name + "' run past its end (corrupt?)");
    }
    return true;
  }

  void decode(int64_t offset, const LeafMask& mask, float* out) {
    std::istream& is = streams_.local()->is;
    is.clear();
    is.seekg(offset);
    LeafMask(mask).seek(is);
    vdb::io::readCompressedValues<float, LeafMask>(is, out, LeafT::SIZE, mask, half_);
    if (!is) fail(path_, "not a valid OpenVDB file: a leaf's values run past the file (corrupt?)");
  }

  std::string path_;
  MappedBytes bytes_;
  MemoryBuf buf_;
  std::istream is_;
  vdb::io::StreamMetadata::Ptr fileMeta_, gridMeta_;
  vdb::FloatGrid::Ptr grid_;
  bool half_ = false;
  std::unique_ptr<Slot[]> slots_;
  std::vector<std::unique_ptr<float[]>> free_;  // value buffers of released leaves, for reuse
  tbb::enumerable_thread_specific<std::unique_ptr<ThreadStream>> streams_;
};

// ---- writing bricks -----------------------------------------------------------

// Where the voxels of one 8^3 block of VDB index space (the place of a leaf)
// come from: a leaf's values, or one value for all (a tile's, or the background).
struct Block {
  LeafT* leaf = nullptr;
  float value = 0;
};

// The blocks under a box of VDB index space, x fastest.
class BlockGrid {
 public:
  BlockGrid(vdb::Coord lo, vdb::Coord hi, float background)  // voxels [lo, hi)
      : lo_(blockOf(lo)), dims_(blockOf(hi.offsetBy(-1)) - lo_ + Vec3i{1, 1, 1}) {
    blocks_.assign(size_t(dims_.volume()), Block{nullptr, background});
  }
  static Vec3i blockOf(vdb::Coord c) { return {c.x() >> 3, c.y() >> 3, c.z() >> 3}; }
  static Vec3i blockOf(Vec3i c) { return {c.x >> 3, c.y >> 3, c.z >> 3}; }
  bool contains(Vec3i b) const { return Bounds3i{lo_, lo_ + dims_}.contains(b); }
  Block& at(Vec3i b) { return blocks_[index(b)]; }
  const Block& at(Vec3i b) const { return blocks_[index(b)]; }
  Vec3i lo() const { return lo_; }
  Vec3i dims() const { return dims_; }

 private:
  size_t index(Vec3i b) const {
    return (size_t(b.z - lo_.z) * dims_.y + (b.y - lo_.y)) * dims_.x + (b.x - lo_.x);
  }
  Vec3i lo_, dims_;
  std::vector<Block> blocks_;
};

// The common case: a brick that is exactly a leaf (the origin is a multiple
// of 8) with leaves under all of its padding. The leaf's values are x-major
// (offset x << 6 | y << 3 | z), the brick's x-fastest: for each y an 8 x 8
// transpose, in 4 x 4 blocks of SSE2 registers.
void copyAlignedBrick(const float* const leaf[2][2][2], float* d) {
  constexpr int P = kPaddedSize;
  const float* own = leaf[0][0][0];
  for (int y = 0; y < 8; ++y)
    for (int xb = 0; xb < 8; xb += 4)
      for (int zb = 0; zb < 8; zb += 4) {
#if defined(__SSE2__)
        __m128 r0 = _mm_loadu_ps(own + ((xb + 0) << 6) + (y << 3) + zb);
        __m128 r1 = _mm_loadu_ps(own + ((xb + 1) << 6) + (y << 3) + zb);
        __m128 r2 = _mm_loadu_ps(own + ((xb + 2) << 6) + (y << 3) + zb);
        __m128 r3 = _mm_loadu_ps(own + ((xb + 3) << 6) + (y << 3) + zb);
        _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
        _mm_storeu_ps(d + ((zb + 0) * P + y) * P + xb, r0);
        _mm_storeu_ps(d + ((zb + 1) * P + y) * P + xb, r1);
        _mm_storeu_ps(d + ((zb + 2) * P + y) * P + xb, r2);
        _mm_storeu_ps(d + ((zb + 3) * P + y) * P + xb, r3);
#else
        for (int x = xb; x < xb + 4; ++x)
          for (int z = zb; z < zb + 4; ++z) d[(z * P + y) * P + x] = own[(x << 6) | (y << 3) | z];
#endif
      }
  // The padding: the - faces of the 7 leaves on the + sides.
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y) d[(z * P + y) * P + 8] = leaf[0][0][1][(y << 3) | z];
  for (int z = 0; z < 8; ++z)
    for (int x = 0; x < 8; ++x) d[(z * P + 8) * P + x] = leaf[0][1][0][(x << 6) | z];
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) d[(8 * P + y) * P + x] = leaf[1][0][0][(x << 6) | (y << 3)];
  for (int z = 0; z < 8; ++z) d[(z * P + 8) * P + 8] = leaf[0][1][1][z];
  for (int y = 0; y < 8; ++y) d[(8 * P + y) * P + 8] = leaf[1][0][1][y << 3];
  for (int x = 0; x < 8; ++x) d[(8 * P + 8) * P + x] = leaf[1][1][0][x << 6];
  d[(8 * P + 8) * P + 8] = leaf[1][1][1][0];
}


std::shared_ptr<BrickVolume> loadBricks(const std::string& path, const std::string& grid, const Bounds3i& region,
                                        const VolumeInfo& info) {
  OpenGrid g = openGrid(path, grid);
  const Placement place = locate(g, path);
  auto volume = std::make_shared<BrickVolume>(info, region);
  const Bounds3i r = volume->loaded();
  if (r.empty()) {
    volume->finalize();
    return volume;
  }
  const Vec3i o = place.origin;
  const vdb::Coord lo = toCoord(o + r.lo), hi = toCoord(o + r.hi);
  const vdb::CoordBBox want(lo, hi.offsetBy(-1));
  // The topology only; leaf values are read when a brick first needs them.
  // (No clip box: OpenVDB prunes a clipped tree, which reads and decompresses
  // every leaf inside it, serially, up front.)
  // Every leaf chunk checked against the file first: OpenVDB (and Blosc) read
  // a chunk as far as its own header says.
  checkVdbFileLayout(path, g.name, true);
  std::unique_ptr<LeafReader> reader = DirectLeafReader::open(path, g.name);
  if (!reader) {
    OpenGrid eager = openGrid(path, g.name, Loading::Eager);
    reader = std::make_unique<OpenVdbLeafReader>(readFloatGrid(eager, path), path);
  }
  g.file.reset();
  FloatTree& tree = reader->tree();
  const float bg = tree.background();
  {
    std::vector<vdb::Coord> outside;  // leaves no voxel of the region lies in
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf)
      if (!want.hasOverlap(leaf->getNodeBoundingBox())) outside.push_back(leaf->origin());
    for (const vdb::Coord& c : outside) tree.addTile(1, c, bg, false);
  }
  reader->dropPages();

  // Where every voxel of the region comes from: tiles (constant blocks above
  // the leaf level, inactive ones too when they differ from the background),
  // then leaves (all their values, as an accessor reads them: a level set's
  // inactive interior too).
  BlockGrid blocks(lo, hi, bg);
  auto tile = tree.cbeginValueAll();
  tile.setMaxDepth(FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
  for (; tile; ++tile) {
    const float v = *tile;
    if (v == bg) continue;
    vdb::CoordBBox b;
    tile.getBoundingBox(b);
    b.intersect(want);
    if (b.empty()) continue;
    const Vec3i b0 = BlockGrid::blockOf(b.min()), b1 = BlockGrid::blockOf(b.max());
    for (int z = b0.z; z <= b1.z; ++z)
      for (int y = b0.y; y <= b1.y; ++y)
        for (int x = b0.x; x <= b1.x; ++x) blocks.at({x, y, z}).value = v;
  }
  // The leaves of each x layer of blocks (the file stores a node's leaves
  // x-major, so a layer is a few contiguous runs of the file).
  std::vector<std::vector<LeafT*>> layers(size_t(blocks.dims().x));
  for (auto leaf = tree.beginLeaf(); leaf; ++leaf) {
    const Vec3i b = BlockGrid::blockOf(leaf->origin());
    if (!blocks.contains(b)) continue;
    blocks.at(b).leaf = leaf.getLeaf();
    layers[size_t(b.x - blocks.lo().x)].push_back(leaf.getLeaf());
  }

  // A brick's padded box from the (at most 2 x 2 x 2) blocks under it, row
  // by row, transposed from the leaf's x-major order (offset x << 6 | y << 3 | z).
  // A leaf is read from the file by the first brick that needs it, so its
  // values are still in cache for the brick that owns them.
  const bool aligned = (o.x & 7) == 0 && (o.y & 7) == 0 && (o.z & 7) == 0;
  const BrickVolume::BrickWriter write = [&](Vec3i brick, const Bounds3i& bbox, float* d) {
    const Vec3i b0 = BlockGrid::blockOf(o + bbox.lo), b1 = BlockGrid::blockOf(o + bbox.hi - Vec3i{1, 1, 1});
    const float* src[2][2][2] = {};
    float value[2][2][2] = {};
    bool allLeaves = true;
    for (int z = 0; z < 2; ++z)
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) {
          if (z > b1.z - b0.z || y > b1.y - b0.y || x > b1.x - b0.x) {
            allLeaves = false;
            continue;
          }
          const Block& blk = blocks.at(b0 + Vec3i{x, y, z});
          src[z][y][x] = blk.leaf ? reader->values(blk.leaf) : nullptr;
          value[z][y][x] = blk.value;
          allLeaves = allLeaves && blk.leaf;
        }
    if (aligned && allLeaves && bbox.extent() == Vec3i{kPaddedSize, kPaddedSize, kPaddedSize}) {
      copyAlignedBrick(src, d);
      return;
    }
    // The row's x runs: up to the end of block b0.x, then the next block.
    const int split = std::min(bbox.hi.x, (b0.x + 1) * 8 - o.x);
    const Vec3i base{brick.x * kBrickSize, brick.y * kBrickSize, brick.z * kBrickSize};
    for (int z = bbox.lo.z; z < bbox.hi.z; ++z)
      for (int y = bbox.lo.y; y < bbox.hi.y; ++y) {
        float* row = d + ((z - base.z) * kPaddedSize + (y - base.y)) * kPaddedSize;  // local x
        const int vy = o.y + y, vz = o.z + z, bz = (vz >> 3) - b0.z, by = (vy >> 3) - b0.y;
        const int yz = ((vy & 7) << 3) | (vz & 7);
        const int runs[3] = {bbox.lo.x, split, bbox.hi.x};
        for (int run = 0; run < 2; ++run) {
          if (const float* p = src[bz][by][run])
            for (int x = runs[run]; x < runs[run + 1]; ++x) row[x - base.x] = p[(((o.x + x) & 7) << 6) | yz];
          else
            std::fill(row + (runs[run] - base.x), row + (runs[run + 1] - base.x), value[bz][by][run]);
        }
      }
  };
  // A brick is written when a leaf or a non-background tile lies under its padded box.
  const auto needed = [&](const Bounds3i& bbox) {
    const Vec3i b0 = BlockGrid::blockOf(o + bbox.lo), b1 = BlockGrid::blockOf(o + bbox.hi - Vec3i{1, 1, 1});
    for (int z = b0.z; z <= b1.z; ++z)
      for (int y = b0.y; y <= b1.y; ++y)
        for (int x = b0.x; x <= b1.x; ++x) {
          const Block& blk = blocks.at({x, y, z});
          if (blk.leaf || !(blk.value == bg)) return true;  // NaN tiles too: they are counted
        }
    return false;
  };

  // Slabs of bricks along x (the file's major order), each written in
  // parallel. Everything runs from high to low indices, so the first brick
  // to need a leaf (which reads it from the file) is the brick that owns its
  // voxels: the bricks below it only read a face of it, later. After a slab
  // the leaf layers no later slab needs are freed (values and topology) and
  // the file pages read are dropped.
  const Bounds3i bricks = volume->bricksTouching(r);
  std::vector<Vec3i> slab;
  int freeFrom = int(layers.size());  // layers from here up are freed
  for (int bx = bricks.hi.x - 1; bx >= bricks.lo.x; --bx) {
    slab.clear();
    for (int bz = bricks.hi.z - 1; bz >= bricks.lo.z; --bz)
      for (int by = bricks.hi.y - 1; by >= bricks.lo.y; --by) {
        const Bounds3i bbox = volume->paddedRegion({bx, by, bz});
        if (!bbox.empty() && needed(bbox)) slab.push_back({bx, by, bz});
      }
    const int x0 = std::max(bx * kBrickSize, r.lo.x), x1 = std::min(bx * kBrickSize + kPaddedSize, r.hi.x);
    for (int l = ((o.x + x0) >> 3) - blocks.lo().x; l <= ((o.x + x1 - 1) >> 3) - blocks.lo().x; ++l)
      reader->prepare(layers[size_t(l)]);
    volume->writeBricks(slab, write);
    // The next slab (bx - 1) reads voxels up to x = 8 bx: layers above it are done.
    const int keep = ((o.x + bx * kBrickSize) >> 3) - blocks.lo().x;
    for (; freeFrom > keep + 1; --freeFrom) {
      std::vector<LeafT*>& layer = layers[size_t(freeFrom - 1)];
      reader->release(layer);
      for (LeafT* leaf : layer) tree.addTile(1, leaf->origin(), bg, false);  // deletes the leaf
      layer.clear();
    }
    reader->dropPages();
  }
  volume->finalize();
  return volume;
}

}  // namespace

std::shared_ptr<BrickVolume> loadVdb(const std::string& path, const std::string& grid, const Bounds3i& region,
                                     const VolumeInfo& info) {
  return withFileErrors(path, [&] { return loadBricks(path, grid, region, info); });
}

VdbLeafReading vdbLeafReading(const std::string& path, const std::string& grid) {
  return withFileErrors(path, [&] {
    const OpenGrid g = openGrid(path, grid);
    return DirectLeafReader::open(path, g.name) ? VdbLeafReading::Direct : VdbLeafReading::OpenVdb;
  });
}

namespace {

std::vector<BrickWeight> brickOccupancyOf(const std::string& path, const std::string& grid,
                                          const VolumeInfo& info) {
  OpenGrid g = openGrid(path, grid);
  const Placement place = locate(g, path);
  const vdb::FloatGrid::Ptr fg = readFloatGrid(g, path);  // delayed load: masks only are touched
  const FloatTree& tree = fg->tree();
  const Vec3i bgrid = info.brickGrid();
  const Bounds3i volumeBox = info.voxelBounds();
  const auto brickKey = [&](Vec3i b) { return (int64_t(b.z) * bgrid.y + b.y) * bgrid.x + b.x; };
  const auto brickOf = [](Vec3i p) {
    return Vec3i{floorDiv(p.x, kBrickSize), floorDiv(p.y, kBrickSize), floorDiv(p.z, kBrickSize)};
  };
  std::map<int64_t, std::pair<Vec3i, uint64_t>> counts;
  const auto add = [&](Vec3i brick, uint64_t n) {
    auto& e = counts[brickKey(brick)];
    e.first = brick;
    e.second += n;
  };

  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    if (leaf->isEmpty()) continue;
    const Vec3i lo = toVec(leaf->origin()) - place.origin;
    const Bounds3i leafBox{lo, lo + Vec3i{kBrickSize, kBrickSize, kBrickSize}};
    const bool aligned = lo.x % kBrickSize == 0 && lo.y % kBrickSize == 0 && lo.z % kBrickSize == 0;
    if (aligned && leafBox.intersect(volumeBox) == leafBox) {
      add(brickOf(lo), leaf->onVoxelCount());  // the common case: one leaf is one brick
      continue;
    }
    // Misaligned or cut by the volume's edge: count voxel by voxel from the mask.
    for (auto on = leaf->getValueMask().beginOn(); on; ++on) {
      const Vec3i p = toVec(leaf->offsetToGlobalCoord(on.pos())) - place.origin;
      if (volumeBox.contains(p)) add(brickOf(p), 1);
    }
  }
  auto tile = tree.cbeginValueOn();
  tile.setMaxDepth(FloatTree::ValueOnCIter::LEAF_DEPTH - 1);
  for (; tile; ++tile) {
    vdb::CoordBBox cb;
    tile.getBoundingBox(cb);
    const Bounds3i b = Bounds3i{toVec(cb.min()) - place.origin, toVec(cb.max()) - place.origin + Vec3i{1, 1, 1}}
                           .intersect(volumeBox);
    if (b.empty()) continue;
    const Vec3i b0 = brickOf(b.lo), b1 = brickOf(b.hi - Vec3i{1, 1, 1});
    for (int z = b0.z; z <= b1.z; ++z)
      for (int y = b0.y; y <= b1.y; ++y)
        for (int x = b0.x; x <= b1.x; ++x) {
          const Vec3i bl{x * kBrickSize, y * kBrickSize, z * kBrickSize};
          const Bounds3i overlap = b.intersect({bl, bl + Vec3i{kBrickSize, kBrickSize, kBrickSize}});
          add({x, y, z}, uint64_t(overlap.volume()));
        }
  }

  std::vector<BrickWeight> out;
  out.reserve(counts.size());
  for (const auto& [key, e] : counts) out.push_back({e.first, uint32_t(e.second)});
  return out;
}

}  // namespace

std::vector<BrickWeight> vdbBrickOccupancy(const std::string& path, const std::string& grid,
                                           const VolumeInfo& info) {
  return withFileErrors(path, [&] { return brickOccupancyOf(path, grid, info); });
}

VdbWriteStats writeVdb(const std::string& path, const DenseVolume& v, float threshold, const std::string& gridName) {
  initOnce();
  if (v.dims.x <= 0 || v.dims.y <= 0 || v.dims.z <= 0) fail(path, "cannot write a volume of dims " + v.dims.toString());
  if (v.values.size() != size_t(v.dims.volume()))
    fail(path, "volume has " + std::to_string(v.values.size()) + " values for dims " + v.dims.toString());
  for (int i = 0; i < 3; ++i)
    if (!(v.spacing[i] > 0) || !std::isfinite(v.spacing[i])) fail(path, "bad voxel spacing " + v.spacing.toString());

  VdbWriteStats stats;
  stats.totalVoxels = v.values.size();

  // Without a threshold zeros are inactive background (lossless); with one,
  // everything at or below it is, and the threshold is the background.
  const bool thresholded = threshold > -std::numeric_limits<float>::infinity();
  if (thresholded && !std::isfinite(threshold)) fail(path, "the threshold must be finite");
  const float background = thresholded ? threshold : 0.0f;
  const auto active = [&](float val) { return thresholded ? val > threshold : val != 0.0f; };
  // Data voxels: the active ones, and without a threshold the zeros too.
  const auto isData = [&](float val) { return thresholded ? val > threshold : true; };

  // Leaves are built independently per z row of blocks, then added in order.
  const Vec3i blocks{(v.dims.x + 7) / 8, (v.dims.y + 7) / 8, (v.dims.z + 7) / 8};
  struct Row {
    std::vector<std::unique_ptr<LeafT>> leaves;
    uint64_t active = 0;
    ValueScan scan;
  };
  std::vector<Row> rows(size_t(blocks.z) * blocks.y);
  tbb::parallel_for(size_t(0), rows.size(), [&](size_t rowIndex) {
    Row& row = rows[rowIndex];
    const int bz = int(rowIndex / blocks.y), by = int(rowIndex % blocks.y);
    for (int bx = 0; bx < blocks.x; ++bx) {
      auto leaf = std::make_unique<LeafT>(vdb::Coord(bx * 8, by * 8, bz * 8), background, false);
      for (int z = bz * 8; z < std::min(bz * 8 + 8, v.dims.z); ++z)
        for (int y = by * 8; y < std::min(by * 8 + 8, v.dims.y); ++y)
          for (int x = bx * 8; x < std::min(bx * 8 + 8, v.dims.x); ++x) {
            const float val = v.at(x, y, z);
            if (std::isfinite(val) && !isData(val)) continue;
            row.scan.add(val, {x, y, z});  // counts NaN / Inf, ranges the rest
            if (!std::isfinite(val) || !active(val)) continue;
            leaf->setValueOn(LeafT::coordToOffset(vdb::Coord(x, y, z)), val);
            ++row.active;
          }
      if (!leaf->isEmpty()) row.leaves.push_back(std::move(leaf));
    }
  });

  auto grid = vdb::FloatGrid::create(background);
  grid->setName(gridName.empty() ? "density" : gridName);
  ValueScan scan;
  for (Row& row : rows) {
    for (auto& leaf : row.leaves) grid->tree().addLeaf(leaf.release());
    stats.activeVoxels += row.active;
    scan.merge(row.scan);
  }
  const float lo = scan.any() ? scan.lo : background, hi = scan.any() ? scan.hi : background;  // no data at all
  stats.valueMin = lo;
  stats.valueMax = hi;
  stats.background = background;
  stats.nonFiniteVoxels = scan.nonFinite;
  stats.firstNonFinite = scan.firstNonFinite;

  auto xf = vdb::math::Transform::createLinearTransform(1.0);
  xf->preScale(vdb::Vec3d(v.spacing.x, v.spacing.y, v.spacing.z));
  grid->setTransform(xf);
  grid->insertMeta(kDimsKey, vdb::Vec3IMetadata(vdb::Vec3i(v.dims.x, v.dims.y, v.dims.z)));
  grid->insertMeta(kOriginKey, vdb::Vec3IMetadata(vdb::Vec3i(0, 0, 0)));
  grid->insertMeta(kMinKey, vdb::FloatMetadata(lo));
  grid->insertMeta(kMaxKey, vdb::FloatMetadata(hi));
  grid->insertMeta(kThresholdKey, vdb::FloatMetadata(threshold));
  grid->insertMeta(kFormatKey, vdb::Int32Metadata(kFormat));

  // Atomic output: a temporary file beside the target, renamed on success.
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(path, "output folder " + dir.string() + " does not exist");
  std::string tmp = (dir / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  const int fd = mkstemp(tmp.data());
  if (fd < 0) fail(path, "cannot create a temporary file in " + dir.string());
  close(fd);
  try {
    vdb::io::File file(tmp);
    file.write({grid});
    file.close();
    // mkstemp makes the file private; a volume is data to share, like any output.
    fs::permissions(tmp, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                             fs::perms::others_read);
    fs::rename(tmp, target);
  } catch (const std::exception& e) {
    fs::remove(tmp, ec);
    fail(path, "write failed (" + quoted(e) + ")");
  }
  stats.fileBytes = fs::file_size(target, ec);
  return stats;
}

}  // namespace farm
