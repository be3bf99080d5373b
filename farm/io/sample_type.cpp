#include "farm/io/sample_type.h"

#include <cstring>
#include <stdexcept>

namespace farm {

size_t sampleBytes(SampleType t) {
  switch (t) {
    case SampleType::UInt8: case SampleType::Int8: return 1;
    case SampleType::UInt16: case SampleType::Int16: return 2;
    case SampleType::UInt32: case SampleType::Int32: case SampleType::Float32: return 4;
    case SampleType::Float64: return 8;
  }
  return 1;
}

std::string sampleTypeName(SampleType t) {
  switch (t) {
    case SampleType::UInt8: return "uint8";
    case SampleType::Int8: return "int8";
    case SampleType::UInt16: return "uint16";
    case SampleType::Int16: return "int16";
    case SampleType::UInt32: return "uint32";
    case SampleType::Int32: return "int32";
    case SampleType::Float32: return "float32";
    case SampleType::Float64: return "float64";
  }
  return "?";
}

bool parseSampleType(const std::string& name, SampleType& out) {
  for (SampleType t : {SampleType::UInt8, SampleType::Int8, SampleType::UInt16, SampleType::Int16,
                       SampleType::UInt32, SampleType::Int32, SampleType::Float32, SampleType::Float64})
    if (name == sampleTypeName(t)) {
      out = t;
      return true;
    }
  return false;
}

bool parseEndian(const std::string& name, Endian& out) {
  if (name == "little") out = Endian::Little;
  else if (name == "big") out = Endian::Big;
  else return false;
  return true;
}

Endian hostEndian() {
  const uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 1 ? Endian::Little : Endian::Big;
}

namespace {

// Reads one T from possibly unaligned bytes, swapping when the file's order differs.
template <typename T>
T load(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  if (swap)
    for (size_t i = 0; i < sizeof(T); ++i) b[i] = p[sizeof(T) - 1 - i];
  else
    std::memcpy(b, p, sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <typename T>
void decodeAs(const unsigned char* src, size_t count, bool swap, float* dst) {
  for (size_t i = 0; i < count; ++i) dst[i] = float(load<T>(src + i * sizeof(T), swap));
}

}  // namespace

void decodeSamples(const unsigned char* src, size_t count, SampleType type, Endian endian, float* dst) {
  const bool swap = endian != hostEndian();
  switch (type) {
    case SampleType::UInt8: return decodeAs<uint8_t>(src, count, false, dst);
    case SampleType::Int8: return decodeAs<int8_t>(src, count, false, dst);
    case SampleType::UInt16: return decodeAs<uint16_t>(src, count, swap, dst);
    case SampleType::Int16: return decodeAs<int16_t>(src, count, swap, dst);
    case SampleType::UInt32: return decodeAs<uint32_t>(src, count, swap, dst);
    case SampleType::Int32: return decodeAs<int32_t>(src, count, swap, dst);
    case SampleType::Float32: return decodeAs<float>(src, count, swap, dst);
    case SampleType::Float64: return decodeAs<double>(src, count, swap, dst);
  }
  throw std::logic_error("decodeSamples: unknown sample type");
}

}  // namespace farm
