// Raw, NRRD and NIfTI importers: values, dims, spacing, byte orders, and the
// errors for truncated, wrong-size and malformed files (always naming the file).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "farm/io/nifti_reader.h"
#include "farm/io/nrrd_reader.h"
#include "farm/io/raw_reader.h"
#include "farm/io/volume_import.h"
#include "io_test_util.h"

using namespace farm;
using iotest::Bytes;
using iotest::put;

using iotest::expectError;

namespace {

constexpr Vec3i kDims{5, 4, 3};

// A value every type can hold exactly: distinct per voxel, signed where the type is.
double sampleValue(int i, bool isSigned) { return isSigned ? (i % 2 ? -i : i) : i * 3; }

template <typename T>
Bytes encode(bool bigEndian, bool isSigned) {
  Bytes b;
  for (int i = 0; i < int(kDims.volume()); ++i) put(b, T(sampleValue(i, isSigned)), bigEndian);
  return b;
}

void expectValues(const DenseVolume& v, bool isSigned) {
  ASSERT_EQ(v.dims, kDims);
  ASSERT_EQ(v.values.size(), size_t(kDims.volume()));
  for (int i = 0; i < int(kDims.volume()); ++i) ASSERT_EQ(v.values[size_t(i)], float(sampleValue(i, isSigned))) << i;
}

}  // namespace

TEST(RawReader, EveryTypeAndByteOrder) {
  iotest::TempDir dir;
  struct Case {
    SampleType type;
    Bytes (*make)(bool, bool);
    bool isSigned;
  };
  const Case cases[] = {{SampleType::UInt8, encode<uint8_t>, false},
                        {SampleType::UInt16, encode<uint16_t>, false},
                        {SampleType::Int16, encode<int16_t>, true},
                        {SampleType::Float32, encode<float>, true}};
  for (const Case& c : cases)
    for (bool big : {false, true}) {
      SCOPED_TRACE(sampleTypeName(c.type) + (big ? " big" : " little"));
      Bytes b = {1, 2, 3};  // a 3-byte header to skip
      const Bytes data = c.make(big, c.isSigned);
      b.insert(b.end(), data.begin(), data.end());
      const std::string path = dir.file("v.raw");
      iotest::writeFile(path, b);
      RawLayout layout;
      layout.dims = kDims;
      layout.type = c.type;
      layout.endian = big ? Endian::Big : Endian::Little;
      layout.headerBytes = 3;
      layout.spacing = {1, 2, 3};
      const DenseVolume v = readRaw(path, layout);
      expectValues(v, c.isSigned);
      EXPECT_EQ(v.spacing.z, 3.0f);
    }
}

TEST(RawReader, WrongSizeSaysExpectedAndActual) {
  iotest::TempDir dir;
  const std::string path = dir.file("short.raw");
  iotest::writeFile(path, Bytes(59, 0));
  RawLayout layout;
  layout.dims = kDims;
  expectError([&] { readRaw(path, layout); }, path, "expected 60 bytes");
  expectError([&] { readRaw(path, layout); }, path, "actual 59 bytes");
  expectError([&] { readRaw(dir.file("missing.raw"), layout); }, dir.file("missing.raw"), "cannot read");
  layout.dims = {0, 4, 3};
  expectError([&] { readRaw(path, layout); }, path, "positive");
}

TEST(NrrdReader, AttachedRawWithSpacings) {
  iotest::TempDir dir;
  const std::string header =
      "NRRD0004\n# a comment\ntype: short\ndimension: 3\nsizes: 5 4 3\nendian: big\nencoding: raw\n"
      "spacings: 0.5 0.5 2.5\nkey:=value\n\n";
  Bytes b(header.begin(), header.end());
  const Bytes data = encode<int16_t>(true, true);
  b.insert(b.end(), data.begin(), data.end());
  const std::string path = dir.file("v.nrrd");
  iotest::writeFile(path, b);
  const DenseVolume v = readNrrd(path);
  expectValues(v, true);
  EXPECT_FLOAT_EQ(v.spacing.x, 0.5f);
  EXPECT_FLOAT_EQ(v.spacing.z, 2.5f);
}

TEST(NrrdReader, AttachedGzipWithSpaceDirections) {
  iotest::TempDir dir;
  const std::string header =
      "NRRD0005\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: 5 4 3\n"
      "space directions: (0,0.7,0) (-1.5,0,0) (0,0,3)\nendian: little\nencoding: gzip\n\n";
  Bytes b(header.begin(), header.end());
  const Bytes data = iotest::gzip(encode<float>(false, true));
  b.insert(b.end(), data.begin(), data.end());
  const std::string path = dir.file("v.nrrd");
  iotest::writeFile(path, b);
  const DenseVolume v = readNrrd(path);
  expectValues(v, true);
  EXPECT_FLOAT_EQ(v.spacing.x, 0.7f);
  EXPECT_FLOAT_EQ(v.spacing.y, 1.5f);
  EXPECT_FLOAT_EQ(v.spacing.z, 3.0f);

  // The same stream cut short is a truncation error, not a crash.
  Bytes cut(b.begin(), b.begin() + long(header.size() + data.size() / 2));
  iotest::writeFile(path, cut);
  expectError([&] { readNrrd(path); }, path, "truncated");
}

TEST(NrrdReader, DetachedHeader) {
  iotest::TempDir dir;
  std::filesystem::create_directory(dir.path() / "data");
  iotest::writeFile(dir.file("data/v.raw.gz"), iotest::gzip(encode<uint16_t>(false, false)));
  const std::string path = dir.file("v.nhdr");
  iotest::writeText(path,
                    "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 5 4 3\nendian: little\nencoding: gz\n"
                    "data file: data/v.raw.gz\n");
  const DenseVolume v = importVolume(path, detectVolumeFormat(path));
  expectValues(v, false);

  std::filesystem::remove(dir.file("data/v.raw.gz"));
  expectError([&] { readNrrd(path); }, dir.file("data/v.raw.gz"), "cannot open");
}

TEST(NrrdReader, BadHeadersNameTheFile) {
  iotest::TempDir dir;
  const std::string path = dir.file("bad.nrrd");
  iotest::writeText(path, "PNG\n");
  expectError([&] { readNrrd(path); }, path, "not a NRRD file");
  iotest::writeText(path, "NRRD0004\ntype: short\ndimension: 2\nsizes: 5 4\nendian: little\nencoding: raw\n\n");
  expectError([&] { readNrrd(path); }, path, "dimension 2");
  iotest::writeText(path, "NRRD0004\ntype: complex\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n\n");
  expectError([&] { readNrrd(path); }, path, "unsupported NRRD type 'complex'");
  iotest::writeText(path, "NRRD0004\ntype: short\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n\n");
  expectError([&] { readNrrd(path); }, path, "'endian'");
  iotest::writeText(path, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 5 4 3\nencoding: bzip2\n\n");
  expectError([&] { readNrrd(path); }, path, "unsupported NRRD encoding");
  iotest::writeText(path, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n\nshort");
  expectError([&] { readNrrd(path); }, path, "truncated");
  iotest::writeText(path, "NRRD0004\ntype uchar\n\n");
  expectError([&] { readNrrd(path); }, path + ":2", "malformed header line");
}

TEST(NiftiReader, SyntheticLittleAndBigEndianAndGzip) {
  iotest::TempDir dir;
  for (bool big : {false, true})
    for (bool gz : {false, true}) {
      SCOPED_TRACE(std::string(big ? "big" : "little") + (gz ? " gz" : ""));
      iotest::NiftiSpec spec;
      spec.dims[0] = 5, spec.dims[1] = 4, spec.dims[2] = 3;
      spec.pixdim[0] = 0.9f, spec.pixdim[1] = 0.9f, spec.pixdim[2] = 4.0f;
      spec.bigEndian = big;
      Bytes b = iotest::niftiHeader(spec);
      const Bytes data = encode<int16_t>(big, true);
      b.insert(b.end(), data.begin(), data.end());
      const std::string path = dir.file(gz ? "v.nii.gz" : "v.nii");
      iotest::writeFile(path, gz ? iotest::gzip(b) : b);
      const DenseVolume v = importVolume(path, detectVolumeFormat(path));
      expectValues(v, true);
      EXPECT_FLOAT_EQ(v.spacing.x, 0.9f);
      EXPECT_FLOAT_EQ(v.spacing.z, 4.0f);
    }
}

TEST(NiftiReader, SlopeAndInterceptAndTypes) {
  iotest::TempDir dir;
  iotest::NiftiSpec spec;
  spec.dims[0] = 5, spec.dims[1] = 4, spec.dims[2] = 3;
  spec.datatype = 512;  // uint16
  spec.slope = 0.5f;
  spec.inter = -10.0f;
  Bytes b = iotest::niftiHeader(spec);
  const Bytes data = encode<uint16_t>(false, false);
  b.insert(b.end(), data.begin(), data.end());
  const std::string path = dir.file("scaled.nii");
  iotest::writeFile(path, b);
  const DenseVolume v = readNifti(path);
  for (int i = 0; i < int(kDims.volume()); ++i) ASSERT_FLOAT_EQ(v.values[size_t(i)], float(i * 3) * 0.5f - 10.0f);

  spec.slope = 0;
  spec.datatype = 64;  // float64
  b = iotest::niftiHeader(spec);
  const Bytes d64 = encode<double>(false, true);
  b.insert(b.end(), d64.begin(), d64.end());
  iotest::writeFile(path, b);
  expectValues(readNifti(path), true);
}

TEST(NiftiReader, TruncatedAndBadHeadersNameTheFile) {
  iotest::TempDir dir;
  iotest::NiftiSpec spec;
  Bytes b = iotest::niftiHeader(spec);
  const std::string path = dir.file("bad.nii");
  iotest::writeFile(path, Bytes(b.begin(), b.begin() + 200));
  expectError([&] { readNifti(path); }, path, "truncated NIfTI header");
  iotest::writeFile(path, b);  // header only, no voxels
  expectError([&] { readNifti(path); }, path, "truncated voxel data");
  const std::string gzPath = dir.file("bad.nii.gz");
  const Bytes z = iotest::gzip(b);
  iotest::writeFile(gzPath, Bytes(z.begin(), z.begin() + long(z.size() / 2)));
  expectError([&] { readNifti(gzPath); }, gzPath, "truncated");
  Bytes wrongMagic = b;
  std::memcpy(&wrongMagic[344], "ni1", 4);
  iotest::writeFile(path, wrongMagic);
  expectError([&] { readNifti(path); }, path, "header/image pairs");
  Bytes notNifti = b;
  notNifti[0] = 7;
  iotest::writeFile(path, notNifti);
  expectError([&] { readNifti(path); }, path, "sizeof_hdr");
  spec.datatype = 128;  // RGB
  iotest::writeFile(path, iotest::niftiHeader(spec));
  expectError([&] { readNifti(path); }, path, "unsupported NIfTI datatype 128");
}

TEST(VolumeImport, FormatByExtension) {
  EXPECT_EQ(detectVolumeFormat("a/b.NII.GZ"), VolumeFormat::Nifti);
  EXPECT_EQ(detectVolumeFormat("b.nhdr"), VolumeFormat::Nrrd);
  EXPECT_EQ(detectVolumeFormat("b.raw"), VolumeFormat::Raw);
  expectError([] { detectVolumeFormat("scan.dcm"); }, "scan.dcm", "unknown volume format");
}

// Real data from Debian packages (deploy/install-deps.sh installs them).
const char* const kItkT1 = "/usr/share/doc/insighttoolkit5-examples/examples/Data/KmeansTest_T1UCharRaw.nii.gz";
const char* const kBrainSmall = "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den";

TEST(DebianData, ItkT1NiftiIsAnisotropic) {
  if (!std::filesystem::exists(kItkT1)) GTEST_SKIP() << "insighttoolkit5-examples not installed";
  const DenseVolume v = importVolume(kItkT1, detectVolumeFormat(kItkT1));
  EXPECT_EQ(v.dims, Vec3i(128, 128, 62));
  EXPECT_FLOAT_EQ(v.spacing.x, 2.0f);
  EXPECT_FLOAT_EQ(v.spacing.y, 2.0f);
  EXPECT_FLOAT_EQ(v.spacing.z, 3.0f);
  float lo = v.values[0], hi = v.values[0];
  for (float x : v.values) lo = std::min(lo, x), hi = std::max(hi, x);
  EXPECT_EQ(lo, 0.0f);
  EXPECT_GT(hi, 100.0f);  // a head, not an empty box
}

TEST(DebianData, BrainSmallDenAsRaw) {
  if (!std::filesystem::exists(kBrainSmall)) GTEST_SKIP() << "libvolpack1-dev not installed";
  RawLayout layout;
  layout.dims = {128, 128, 84};
  layout.headerBytes = 62;
  const DenseVolume v = readRaw(kBrainSmall, layout);
  ASSERT_EQ(v.values.size(), size_t(128 * 128 * 84));
  double sum = 0;
  for (float x : v.values) sum += x;
  EXPECT_GT(sum / double(v.values.size()), 1.0);
  layout.headerBytes = 0;
  expectError([&] { readRaw(kBrainSmall, layout); }, kBrainSmall, "expected 1376256 bytes");
}

TEST(VolumeImport, EverySampleUnderTestDataImportReads) {
  // Small volumes of each format and encoding (also the fuzz targets' seeds): 4 x 3 x 2, values rising with the index.
  int read = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(VOLFARM_TEST_DATA) + "/import")) {
    const std::string path = entry.path().string();
    if (entry.path().extension() == ".raw") continue;  // the detached data of ramp-detached.nhdr
    SCOPED_TRACE(path);
    const DenseVolume v = importVolume(path, detectVolumeFormat(path));
    EXPECT_EQ(v.dims, Vec3i(4, 3, 2));
    for (size_t i = 1; i < v.values.size(); ++i) EXPECT_GT(v.values[i], v.values[i - 1]);
    ++read;
  }
  EXPECT_EQ(read, 7);
}
