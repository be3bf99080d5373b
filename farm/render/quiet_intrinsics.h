// GCC 12's x86 intrinsics headers start many AVX2 and AVX-512 operations
// (shuffles, extracts, unpacks, unmasked gathers) from _mm*_undefined_*(), a
// variable initialised with itself; -Wuninitialized and -Wmaybe-uninitialized
// then report it at every call the inner loop inlines (thousands per build,
// issue 26), though no such value is ever read. The warnings are silenced
// for these system headers alone: included first by the loop's translation
// units, before Highway includes them, the pragmas cover the headers' text,
// where GCC places the warnings.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && (defined(__x86_64__) || defined(__i386__))
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif
