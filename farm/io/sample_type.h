// Scalar sample types of raw, NRRD and NIfTI files, and their decoding to float.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace farm {

enum class SampleType { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };
enum class Endian { Little, Big };

size_t sampleBytes(SampleType t);
std::string sampleTypeName(SampleType t);  // "uint8", "int16", ...
// Parses the names of sampleTypeName; false for anything else.
bool parseSampleType(const std::string& name, SampleType& out);
bool parseEndian(const std::string& name, Endian& out);  // "little" | "big"
Endian hostEndian();

// Decodes `count` samples stored at `src` in the given type and byte order.
void decodeSamples(const unsigned char* src, size_t count, SampleType type, Endian endian, float* dst);

}  // namespace farm
