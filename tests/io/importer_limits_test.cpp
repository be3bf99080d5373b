// Regressions of the importers' size arithmetic and allocations, each with
// its input under tests/data/fuzz/<target>/ (the fuzz targets replay these
// files first on every run; fuzz/README.md). A header or a command line may
// promise any size: the importers refuse what cannot be, with a message
// that names the file, before allocating for it.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>

#include "farm/io/file_bytes.h"
#include "farm/io/nifti_reader.h"
#include "farm/io/nrrd_reader.h"
#include "farm/io/raw_reader.h"
#include "io_test_util.h"

using namespace farm;
using iotest::expectError;

namespace {

std::string fuzzData(const std::string& target, const std::string& name) {
  return std::string(VOLFARM_TEST_DATA) + "/fuzz/" + target + "/" + name;
}

std::vector<unsigned char> bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The layout an input of fuzz/targets/raw_size.cpp describes (its first 30 bytes).
struct RawCase {
  RawLayout layout;
  uint64_t claimedSize = 0;
  size_t fileSize = 0;
};
RawCase rawCase(const std::vector<unsigned char>& b) {
  RawCase c;
  int32_t d[3];
  std::memcpy(d, b.data(), 12);
  c.layout.dims = {d[0], d[1], d[2]};
  c.layout.type = SampleType(b[12] % 8);
  c.layout.endian = b[13] & 1 ? Endian::Big : Endian::Little;
  std::memcpy(&c.layout.headerBytes, &b[14], 8);
  std::memcpy(&c.claimedSize, &b[22], 8);
  c.fileSize = b.size() - 30;
  return c;
}

}  // namespace

// Found by fuzz_raw_size in its first second: dims whose product overflows
// int64 (undefined behaviour in Vec3i::volume()) before the size comparison.
TEST(ImporterLimits, RawDimsWhoseVoxelCountOverflows) {
  const RawCase c = rawCase(bytesOf(fuzzData("raw_size", "crash-volume-overflow.bin")));
  ASSERT_GT(int64_t(c.layout.dims.x) * c.layout.dims.y, int64_t(1) << 59) << "the input still has its huge dims";
  expectError([&] { checkRawFileSize(c.layout, c.claimedSize, "crash.raw"); }, "crash.raw", "are too large");
  expectError([&] { checkRawFileSize(c.layout, c.fileSize, "crash.raw"); }, "crash.raw", "are too large");
}

// 2^21 cubed float32 voxels are 2^65 bytes, which wrapped to 0: an empty file
// passed the size check, and farm-convert died with "vector::_M_default_append".
TEST(ImporterLimits, RawDimsWhoseByteCountWrapsToTheFileSize) {
  const RawCase c = rawCase(bytesOf(fuzzData("raw_size", "empty-file-2097152-cubed-float32.bin")));
  EXPECT_EQ(c.fileSize, 0u);
  expectError([&] { checkRawFileSize(c.layout, 0, "empty.raw"); }, "empty.raw",
              "dimensions (2097152, 2097152, 2097152) are too large");
  iotest::TempDir dir;
  iotest::writeFile(dir.file("empty.raw"), {});
  expectError([&] { readRaw(dir.file("empty.raw"), c.layout); }, dir.file("empty.raw"), "are too large");
}

TEST(ImporterLimits, RawHeaderAndDataSizesNeverWrap) {
  RawLayout l;
  l.dims = {4, 3, 2};
  l.headerBytes = ~uint64_t(0) - 10;  // + 24 bytes of voxels would wrap to 13
  expectError([&] { checkRawFileSize(l, 13, "h.raw"); }, "h.raw", "header of");
  l.headerBytes = 8;
  EXPECT_EQ(rawFileBytes(l, "h.raw"), 32u);
  l.dims = {1 << 30, 1 << 30, 4};  // 2^62 voxels
  expectError([&] { rawFileBytes(l, "h.raw"); }, "h.raw", "are too large");
  l.dims = {1 << 20, 1 << 20, 1 << 20};  // 2^60 uint8 voxels: 2^62 bytes as floats
  expectError([&] { rawFileBytes(l, "h.raw"); }, "h.raw", "are too large");
  l.dims = {1 << 20, 1 << 20, 1 << 19};
  EXPECT_EQ(rawFileBytes(l, "h.raw"), 8 + (uint64_t(1) << 59)) << "large but addressable";
}

// Found by review: a 6-byte ASCII body under "sizes: 1024 1024 512" made the
// reader allocate and zero 4 GiB before reading the first value (std::bad_alloc
// under a memory limit).
TEST(ImporterLimits, NrrdAsciiSizesBeyondTheData) {
  const std::string path = fuzzData("nrrd_header", "ascii-sizes-beyond-data.nrrd");
  expectError([&] { readNrrd(path); }, path, "ASCII data of 6 bytes holds at most 4 values; the header's sizes need 536870912");
}

// Found by review: 100 bytes of gzip under "sizes: 1024 1024 512" float made
// the reader allocate 2 GiB (13 s, 2 GB resident) before it found the stream short.
TEST(ImporterLimits, NrrdGzipSizesBeyondTheData) {
  const std::string path = fuzzData("nrrd_header", "gzip-sizes-beyond-data.nrrd");
  expectError([&] { readNrrd(path); }, path, "truncated voxel data: expected 2147483648 bytes");
  // The first allocation is bounded by what the compressed bytes can hold.
  const std::vector<unsigned char> gz = iotest::gzip(std::vector<unsigned char>(64, 0));
  EXPECT_EQ(gunzip(gz.data(), gz.size(), "x.gz", size_t(1) << 40).size(), 64u);
}

// Found by review: vox_offset was compared as a float; float(size) rounds for
// files over 16 MiB, so a vox_offset one byte past the end passed, and
// decodeNifti took size - voxOffset (wrapped) bytes as available.
TEST(ImporterLimits, NiftiVoxOffsetPastTheEndOfALargeFile) {
  const size_t size = (size_t(1) << 24) + 3;
  ASSERT_EQ(float(size), 16777220.0f) << "the size rounds up as a float";
  iotest::NiftiSpec spec;
  std::vector<unsigned char> file = iotest::niftiHeader(spec);
  const float voxOffset = 16777220.0f;  // = size + 1
  std::memcpy(&file[108], &voxOffset, 4);
  file.resize(size, 0);
  expectError([&] { parseNiftiHeader(file.data(), file.size(), "big.nii"); }, "big.nii", "bad vox_offset");
}
