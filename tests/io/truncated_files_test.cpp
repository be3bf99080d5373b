// Files cut short, foreign files and corrupt lengths, for .vdb, NRRD, NIfTI
// and raw alike: wherever a file was cut, the reader refuses it with one
// std::runtime_error that names the file, says what is wrong in at most
// farm::kMaxMessageBytes, and takes well under a second (OpenVDB once read a
// length from a cut .vdb as a string of gigabytes, for seconds, and put it
// in its message).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "farm/core/bounded_text.h"
#include "farm/io/nifti_reader.h"
#include "farm/io/nrrd_reader.h"
#include "farm/io/raw_reader.h"
#include "farm/io/vdb_file.h"
#include "farm/io/vdb_layout.h"
#include "tests/io/io_test_util.h"

using namespace farm;
using iotest::Bytes;

namespace {

Bytes readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A ball with a threshold (leaves and empty space) and a dense ramp.
DenseVolume ball(Vec3i dims) {
  DenseVolume v;
  v.dims = dims;
  v.values.resize(size_t(dims.volume()));
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const float dx = float(x) - dims.x * 0.5f, dy = float(y) - dims.y * 0.5f, dz = float(z) - dims.z * 0.5f;
        v.values[v.index(x, y, z)] = std::sqrt(dx * dx + dy * dy + dz * dz) < dims.x * 0.4f ? float(x + y + z) : 0.0f;
      }
  return v;
}

// Where to cut a file of `size` bytes: every byte of the first 300 (header,
// descriptors, metadata, transform, topology), 150 points spread over the
// rest, and each of the last 40 bytes.
std::vector<size_t> cutPoints(size_t size) {
  std::vector<size_t> cuts;
  for (size_t n = 0; n < std::min<size_t>(size, 300); ++n) cuts.push_back(n);
  for (int i = 1; i < 150; ++i) cuts.push_back(size * size_t(i) / 150);
  for (size_t n = size > 40 ? size - 40 : 0; n < size; ++n) cuts.push_back(n);
  return cuts;
}

// The verdict on every refused file: named, short, fast, saying `what`.
void expectRefused(const std::function<void()>& read, const std::string& path,
                   const std::vector<std::string>& whats, double& slowest) {
  const auto start = std::chrono::steady_clock::now();
  try {
    read();
    ADD_FAILURE() << "no error for " << path;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_LE(msg.size(), kMaxMessageBytes) << msg.substr(0, 600);
    bool said = false;
    for (const std::string& w : whats) said = said || msg.find(w) != std::string::npos;
    EXPECT_TRUE(said) << msg;
  }
  slowest = std::max(slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

}  // namespace

TEST(TruncatedFiles, AVdbCutAnywhereIsRefusedAtOnce) {
  iotest::TempDir dir;
  const std::string whole = dir.file("whole.vdb"), cut = dir.file("cut.vdb");
  writeVdb(whole, ball({40, 33, 27}), 0, "density");
  const Bytes bytes = readBytes(whole);
  ASSERT_GT(bytes.size(), 4000u);
  double slowest = 0;
  for (const size_t n : cutPoints(bytes.size())) {
    SCOPED_TRACE("cut at " + std::to_string(n) + " of " + std::to_string(bytes.size()));
    iotest::writeFile(cut, Bytes(bytes.begin(), bytes.begin() + long(n)));
    expectRefused([&] { readVdbGridInfo(cut, ""); }, cut,
                  {"not a complete OpenVDB file", "not an OpenVDB file (it is empty)"}, slowest);
    if (n % 97 == 0) expectRefused([&] { loadVdb(cut, "", {{0, 0, 0}, {40, 33, 27}}, readVdbInfo(whole, "")); }, cut,
                                   {"not a complete OpenVDB file", "not an OpenVDB file (it is empty)"}, slowest);
  }
  EXPECT_LT(slowest, 1.0) << "seconds for the slowest refusal";
  // The whole file still reads.
  EXPECT_EQ(readVdbGridInfo(whole, "").volume.dims, Vec3i(40, 33, 27));
}

TEST(TruncatedFiles, AForeignFileIsNotAVdb) {
  iotest::TempDir dir;
  const std::string path = dir.file("foreign.vdb");
  double slowest = 0;
  const std::vector<Bytes> foreign = {
      {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0, 13},
      Bytes(5000, 0),
      Bytes({'N', 'R', 'R', 'D', '0', '0', '0', '4', '\n'}),
      Bytes(100000, 'x')};
  for (const Bytes& b : foreign) {
    iotest::writeFile(path, b);
    expectRefused([&] { readVdbGridInfo(path, ""); }, path, {"not an OpenVDB file (it starts with"}, slowest);
  }
  EXPECT_LT(slowest, 1.0);
}

// Lengths and offsets that point past their grid (or the file) in a file of the
// right size: refused by the layout check before OpenVDB reads them.
TEST(TruncatedFiles, CorruptLengthsAreRefusedBeforeOpenVdbReadsThem) {
  iotest::TempDir dir;
  const std::string whole = dir.file("whole.vdb"), bad = dir.file("bad.vdb");
  writeVdb(whole, ball({24, 24, 24}), 0, "density");
  const Bytes bytes = readBytes(whole);
  const VdbLayout layout = checkVdbFileLayout(whole, "", true);
  ASSERT_EQ(layout.grids.size(), 1u);
  EXPECT_EQ(layout.grids[0].name, "density");
  EXPECT_EQ(layout.grids[0].type, "Tree_float_5_4_3");
  EXPECT_EQ(uint64_t(layout.grids[0].endPos), bytes.size());
  double slowest = 0;
  const auto corrupt = [&](const std::string& marker, uint32_t value, const std::string& what) {
    SCOPED_TRACE(marker);
    const auto at = std::search(bytes.begin(), bytes.end(), marker.begin(), marker.end());
    ASSERT_NE(at, bytes.end());
    Bytes b = bytes;
    std::memcpy(&b[size_t(at - bytes.begin()) - 4], &value, 4);  // the length in front of the string
    iotest::writeFile(bad, b);
    expectRefused([&] { readVdbGridInfo(bad, ""); }, bad, {what}, slowest);
  };
  // The transform's map type: OpenVDB read it as a string of that length.
  corrupt("UniformScaleMap", 0x6d000000u, "not a valid OpenVDB file");
  corrupt("ScaleMap", 0x6d000000u, "not a valid OpenVDB file");
  corrupt("ScaleMap", 7u, "not a valid OpenVDB file");  // "ScaleMa": no map type
  corrupt("volfarm:dims", 0xfffffff0u, "not a valid OpenVDB file");
  EXPECT_LT(slowest, 1.0);
}

TEST(TruncatedFiles, NrrdNiftiAndRawCutAnywhereAreRefusedAtOnce) {
  iotest::TempDir dir;
  double slowest = 0;
  // NRRD: raw and gzip encodings, attached data; 32^3 16-bit voxels.
  Bytes voxels;
  for (int i = 0; i < 32 * 32 * 32; ++i) iotest::put(voxels, int16_t(i % 1000), false);
  for (const bool gz : {false, true}) {
    const std::string head = std::string("NRRD0004\ntype: short\ndimension: 3\nsizes: 32 32 32\nendian: little\n") +
                             "encoding: " + (gz ? "gzip" : "raw") + "\nspacings: 1 1 2\n\n";
    Bytes file(head.begin(), head.end());
    const Bytes data = gz ? iotest::gzip(voxels) : voxels;
    file.insert(file.end(), data.begin(), data.end());
    const std::string path = dir.file(gz ? "cut-gz.nrrd" : "cut.nrrd");
    for (const size_t n : cutPoints(file.size())) {
      SCOPED_TRACE("NRRD cut at " + std::to_string(n));
      iotest::writeFile(path, Bytes(file.begin(), file.begin() + long(n)));
      expectRefused([&] { readNrrd(path); }, path,
                    {"(truncated?)", "truncated", "not a NRRD file (it is empty)"}, slowest);
    }
  }
  // NIfTI: a .nii and a .nii.gz.
  iotest::NiftiSpec spec;
  spec.dims[0] = spec.dims[1] = spec.dims[2] = 32;
  Bytes nii = iotest::niftiHeader(spec);
  nii.insert(nii.end(), voxels.begin(), voxels.end());
  for (const bool gz : {false, true}) {
    const Bytes file = gz ? iotest::gzip(nii) : nii;
    const std::string path = dir.file(gz ? "cut.nii.gz" : "cut.nii");
    for (const size_t n : cutPoints(file.size())) {
      SCOPED_TRACE("NIfTI cut at " + std::to_string(n));
      iotest::writeFile(path, Bytes(file.begin(), file.begin() + long(n)));
      expectRefused([&] { readNifti(path); }, path, {"truncated", "vox_offset"}, slowest);
    }
  }
  // Raw: the layout says how many bytes there must be.
  const std::string path = dir.file("cut.raw");
  RawLayout raw;
  raw.dims = {32, 32, 32};
  raw.type = SampleType::Int16;
  for (const size_t n : cutPoints(voxels.size())) {
    SCOPED_TRACE("raw cut at " + std::to_string(n));
    iotest::writeFile(path, Bytes(voxels.begin(), voxels.begin() + long(n)));
    expectRefused([&] { readRaw(path, raw); }, path, {"file size does not match"}, slowest);
  }
  EXPECT_LT(slowest, 1.0);
}

TEST(BoundedText, CollapsesBlanksReplacesControlsAndCuts) {
  EXPECT_EQ(boundedText("a  b\n\tc"), "a b c");
  EXPECT_EQ(boundedText("bell\x07 and\x01"), "bell? and?");
  EXPECT_EQ(boundedText("Map " + std::string(1000, ' ') + "is not registered"), "Map is not registered");
  // Gigabytes of blanks are not scanned to their end: the cap holds in time too.
  const std::string blanks = boundedText("Map " + std::string(1u << 24, ' ') + "is not registered");
  EXPECT_EQ(blanks.rfind("Map ... (", 0), 0u) << blanks;
  const std::string cut = boundedText(std::string(1000, 'x'), 100);
  EXPECT_EQ(cut.rfind(std::string(100, 'x') + " ... (900 bytes more)", 0), 0u) << cut;
  EXPECT_LE(boundedText(std::string(1u << 20, 'y')).size(), kMaxMessageBytes + 40);
  // A cut never splits a UTF-8 character: "é" is 2 bytes.
  const std::string accents = boundedText(std::string(99, 'a') + "ééé", 100);
  EXPECT_EQ(accents.rfind(std::string(99, 'a') + " ...", 0), 0u) << accents;
}

// What fuzz_vdb_file found (tests/data/fuzz/vdb_file/crash-*): complete files
// whose compressed chunks do not inflate, in the topology or in a leaf (once a
// crash in OpenVDB's delayed loading, which left the leaf half-loaded), and a
// leaf chunk whose size OpenVDB allocated (1.7e19 bytes: std::bad_alloc), and
// delayed-load metadata whose chunk ran past its value (OpenVDB then read the
// next metadata name from the wrong place: a string of 1.8 GB), and a file
// whose flag said it has no grid offsets (OpenVDB then reads every grid at open).
TEST(TruncatedFiles, ChunksThatDoNotInflateAreRefusedInOneLine) {
  double slowest = 0;
  for (const char* name : {"crash-leaf-does-not-inflate.vdb", "crash-topology-does-not-inflate.vdb",
                           "crash-leaf-half-loaded.vdb", "crash-leaf-chunk-size-huge.vdb",
                           "crash-delayed-load-sizes.vdb", "crash-no-grid-offsets.vdb"}) {
    const std::string path = std::string(VOLFARM_TEST_DATA) + "/fuzz/vdb_file/" + name;
    SCOPED_TRACE(path);
    expectRefused(
        [&] {
          const VdbGridInfo info = readVdbGridInfo(path, "");
          loadVdb(path, "", info.volume.voxelBounds(), info.volume);
        },
        path, {"decompress", "run past its end", "not a valid OpenVDB file"}, slowest);
  }
  EXPECT_LT(slowest, 1.0);
}
