// Device-portability macros. Every per-sample function is OPTIVOL_HD so that a
// CUDA backend can compile the same headers (DESIGN.md §4, Owners and Views).
#pragma once

#if defined(__CUDACC__)
#define OPTIVOL_HD __host__ __device__
#define OPTIVOL_INLINE __forceinline__
#define OPTIVOL_NOINLINE __noinline__
#else
#define OPTIVOL_HD
#define OPTIVOL_INLINE inline __attribute__((always_inline))
// For a rare branch kept out of a hot loop's code (its call stays a call).
#define OPTIVOL_NOINLINE __attribute__((noinline))
#endif

#if defined(NDEBUG)
#define OPTIVOL_DASSERT(x) ((void)0)
#else
#include <cassert>
#define OPTIVOL_DASSERT(x) assert(x)
#endif
