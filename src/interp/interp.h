/* interp.h — the CPU's field estimate at one point (conventions §3) over an index: the candidate
 * loops, the per-thread scratch, kriging's solve (internal). The per-point math they
 * share with the GPU and the image-order path is estimate.h. */
#ifndef RSV_INTERP_H
#define RSV_INTERP_H

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "../index/index.h"
#include "estimate.h"


/* The candidate loop's instruction sets: the portable one (SSE2 on x86-64, what the compiler
 * vectorises), or AVX-512F where the CPU has it. Same neighbours, same sums, either way. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__CUDACC__)
#define RSV__HAVE_AVX512 1
#else
#define RSV__HAVE_AVX512 0
#endif
enum { RSV__SIMD_NONE = 0, RSV__SIMD_AVX512 = 1 };

/* The best instruction set of this CPU (none when RSV_NO_AVX512 is set in the environment). */
int rsv__simd_best(void);

/* Per-thread working memory; grows as needed, never shrinks, freed by rsv__scratch_free. */
typedef struct rsv__scratch {
    rsv__block_cache blocks; /* the last grid query's candidate blocks */
    size_t capacity;
    double *d2, *px, *py, *pz, *v;
    uint32_t *order;
    size_t matrix_capacity;
    double *matrix; /* kriging's packed factor and right-hand sides */
    void *keep;     /* kriging's nearest-K selection */
    size_t keep_capacity;
    uint64_t tested, within; /* candidates tested against r, and those within r */
} rsv__scratch;

void rsv__scratch_free(rsv__scratch *s);

/* Checks A and fills the interpolator; the message names the bad value. */
rsv_status rsv__interp_init(rsv__interp *in, rsv__error *err, const rsv__index *ix,
                            const rsv_field_params *p);

/* The estimate at q (relative coordinates). *neighbours gets the count used; *fallback is
 * set to 1 when a kriging system was singular and IDW was used. */
double rsv__estimate(const rsv__interp *in, rsv__scratch *s, const double q[3],
                     uint32_t *neighbours, int *fallback);

/* Collects the neighbours of q (within r, or the leaf) into s; returns the count, or
 * SIZE_MAX if out of memory. */
size_t rsv__gather(const rsv__interp *in, rsv__scratch *s, const double q[3]);

/* Ordinary kriging over the gathered neighbours (kriging.c). Returns 0 if the system was
 * singular (the caller falls back to IDW). */
int rsv__kriging(const rsv__interp *in, rsv__scratch *s, size_t count, const double q[3],
                 double *value);

#endif
