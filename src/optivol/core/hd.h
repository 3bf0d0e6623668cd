// Device-portability macros. Every per-sample function is OPTIVOL_HD so that a
// CUDA backend can compile the same headers (DESIGN.md §4, Owners and Views).
#pragma once

#if defined(__CUDACC__)
#define OPTIVOL_HD __host__ __device__
#define OPTIVOL_INLINE __forceinline__
#define OPTIVOL_NOINLINE __noinline__
#define OPTIVOL_LAMBDA_INLINE
#else
#define OPTIVOL_HD
#define OPTIVOL_INLINE inline __attribute__((always_inline))
// For a rare branch kept out of a hot loop's code (its call stays a call).
#define OPTIVOL_NOINLINE __attribute__((noinline))
// After a lambda's parameter list: always inlined, so it rounds as the
// including translation unit's flags say (an out-of-line copy of an inline
// function's lambda is the same symbol in every unit; the linker keeps one).
#define OPTIVOL_LAMBDA_INLINE __attribute__((always_inline))
#endif

#if defined(NDEBUG)
#define OPTIVOL_DASSERT(x) ((void)0)
#else
#include <cassert>
#define OPTIVOL_DASSERT(x) assert(x)
#endif
