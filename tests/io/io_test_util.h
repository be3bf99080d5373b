// Helpers of the farm/io tests: a scratch folder, byte encoders for writing
// synthetic raw / NRRD / NIfTI files, and gzip.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace iotest {

// Expects a std::runtime_error whose message names `file` and contains `what`.
template <typename F>
void expectError(F&& f, const std::string& file, const std::string& what) {
  try {
    f();
    FAIL() << "no error for " << file;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}


using Bytes = std::vector<unsigned char>;

// A fresh folder under /tmp, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string t = (std::filesystem::temp_directory_path() / "volfarm-io-XXXXXX").string();
    if (!mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
    path_ = t;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(path_)) out.push_back(e.path().filename().string());
    return out;
  }

 private:
  std::filesystem::path path_;
};

inline void writeFile(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
inline void writeText(const std::string& path, const std::string& s) { writeFile(path, Bytes(s.begin(), s.end())); }

// Appends the bytes of `v` in little or big endian order.
template <typename T>
void put(Bytes& b, T v, bool bigEndian) {
  unsigned char raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));  // the host (x86) is little endian
  for (size_t i = 0; i < sizeof(T); ++i) b.push_back(raw[bigEndian ? sizeof(T) - 1 - i : i]);
}

inline Bytes gzip(const Bytes& in) {
  z_stream zs{};
  deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);  // +16: gzip wrapper
  Bytes out(deflateBound(&zs, uLong(in.size())) + 64);
  zs.next_in = const_cast<unsigned char*>(in.data());
  zs.avail_in = uInt(in.size());
  zs.next_out = out.data();
  zs.avail_out = uInt(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

// A NIfTI-1 single-file image: 348-byte header, 4 bytes of extension flag, data at 352.
struct NiftiSpec {
  int16_t dims[3] = {4, 3, 2};
  int16_t datatype = 4;  // int16
  int16_t bitpix = 16;
  float pixdim[3] = {1, 1, 1};
  float slope = 0, inter = 0;
  bool bigEndian = false;
};

inline Bytes niftiHeader(const NiftiSpec& s) {
  Bytes h(352, 0);
  auto at = [&](size_t off, auto v) {
    Bytes tmp;
    put(tmp, v, s.bigEndian);
    std::memcpy(&h[off], tmp.data(), tmp.size());
  };
  at(0, int32_t(348));
  at(40, int16_t(3));
  for (int i = 0; i < 3; ++i) at(42 + 2 * size_t(i), s.dims[i]);
  for (int i = 3; i < 7; ++i) at(42 + 2 * size_t(i), int16_t(1));
  at(70, s.datatype);
  at(72, s.bitpix);
  at(76, 1.0f);  // qfac
  for (int i = 0; i < 3; ++i) at(80 + 4 * size_t(i), s.pixdim[i]);
  at(108, 352.0f);
  at(112, s.slope);
  at(116, s.inter);
  std::memcpy(&h[344], "n+1", 4);
  return h;
}

}  // namespace iotest
