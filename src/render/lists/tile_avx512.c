/* tile_avx512.c — one tile of the image-order path compiled for AVX-512F (tile_parts.h),
 * chosen at run time where the CPU has it: the same pixels as tile.c. */
#include "lists.h"

#if RSV__HAVE_AVX512
#include <immintrin.h>

#define RSV__LISTS_AVX512 1
#include "tile_parts.h"

/* tile_c compiled for AVX-512F: its scalar code VEX-encoded, floor and ceil instructions
 * (no contraction: the same values), and the AVX-512 kernels (rays, estimates, bright
 * intervals) called from it */
__attribute__((target("avx512f"))) int rsv__lists_tile_avx512(const rsv_renderer *r,
                                                              const lists_samples *s,
                                                              const tile_job *job, long t,
                                                              lists_tile *tb, rsv__ray_counts *mine)
{
    return tile_body(r, s, job, t, tb, mine);
}
#endif
