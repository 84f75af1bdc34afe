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

#endif
