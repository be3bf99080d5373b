// The readers of vdb_leaf_reader.h. DirectLeafReader follows io::File::open
// and io::Archive::readGrid up to the topology on a stream over the mapped
// file, then finds where every leaf's values start in one pass, so that any
// thread decodes any leaf from a stream of its own.
#include "farm/io/vdb_leaf_reader.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <tbb/enumerable_thread_specific.h>
#include <unistd.h>

#include <atomic>
#include <optional>
#include <streambuf>
#include <thread>

#include "farm/io/mapped_pages.h"

namespace farm::vdbfile {
namespace {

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

}  // namespace

std::unique_ptr<LeafReader> openLeafReader(const std::string& path, OpenGrid& g) {
  checkVdbFileLayout(path, g.name, true);
  if (std::unique_ptr<LeafReader> direct = DirectLeafReader::open(path, g.name)) return direct;
  OpenGrid eager = openGrid(path, g.name, Loading::Eager);
  return std::make_unique<OpenVdbLeafReader>(readFloatGrid(eager, path), path);
}

bool readsDirectly(const std::string& path, const std::string& name) {
  return DirectLeafReader::open(path, name) != nullptr;
}

}  // namespace farm::vdbfile
