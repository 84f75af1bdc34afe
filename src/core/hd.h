/* hd.h — RSV_HD marks a static inline function that both the C compiler and nvcc compile:
 * __host__ __device__ under nvcc, nothing otherwise. The GPU backend runs these functions,
 * the CPU path and its tests run the very same source. */
#ifndef RSV_HD_H
#define RSV_HD_H

#ifdef __CUDACC__
#define RSV_HD __host__ __device__
#else
#define RSV_HD
#endif

/* RSV_HOT asks the C compiler to inline a function of the per-point hot path wherever it is
 * called (as it did when these functions lived in the file that calls them: the march's
 * two interleaved rays overlap only when their steps are inlined). nvcc decides alone. */
#if defined(__GNUC__) && !defined(__CUDACC__)
#define RSV_HOT __attribute__((always_inline))
#else
#define RSV_HOT
#endif

#endif
