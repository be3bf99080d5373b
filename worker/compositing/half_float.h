// IEEE 754 binary16 conversion for the compositing wire format: round to
// nearest, ties to even; subnormals, infinities and NaN (made quiet) preserved. Our own
// code so the wire format does not depend on compiler support for _Float16.
#pragma once

#include <cstdint>

namespace worker {

uint16_t floatToHalf(float value);
float halfToFloat(uint16_t half);

}  // namespace worker
