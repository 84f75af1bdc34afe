/* interp.h — the field estimate at one point (SPEC §3) over an index (internal). */
#ifndef RSV_INTERP_H
#define RSV_INTERP_H

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "../index/index.h"

typedef struct rsv__interp {
    const rsv__index *ix;
    rsv_interp_method method;
    double r, r2;
    double power;
    int power_kind;   /* 1, 2, or 0 for any other power */
    int anisotropic;  /* A != I */
    double a[6];      /* A's upper triangle: a00 a01 a02 a11 a12 a22 */
    double variogram_r;
    int kriging_max;
    int leaf_mode;
    int simd;         /* the candidate loop's instruction set (rsv__simd_best at init) */
} rsv__interp;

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
    double *matrix, *rhs;
    int *pivots;
    void *keep;               /* kriging's nearest-K selection */
    size_t keep_capacity;
    uint64_t tested, within;  /* candidates tested against r, and those within r */
} rsv__scratch;

void rsv__scratch_free(rsv__scratch *s);

/* Checks A and fills the interpolator; the message names the bad value. */
rsv_status rsv__interp_init(rsv__interp *in, rsv__error *err, const rsv__index *ix,
                            const rsv_field_params *p);

/* The estimate at q (relative coordinates). *neighbours gets the count used; *fallback is
 * set to 1 when a kriging system was singular and IDW was used. */
double rsv__estimate(const rsv__interp *in, rsv__scratch *s, const double q[3],
                     uint32_t *neighbours, int *fallback);

/* Squared anisotropic distance (p - q)^T A (p - q) for an offset d. */
RSV_HD static inline double rsv__aniso2(const double a[6], double dx, double dy, double dz)
{
    return a[0] * dx * dx + a[3] * dy * dy + a[5] * dz * dz +
           2 * (a[1] * dx * dy + a[2] * dx * dz + a[4] * dy * dz);
}

/* The IDW weight of SPEC §3 for a neighbour at squared Euclidean distance d2 > 0 and offset
 * d: 1 / h^u with h the (anisotropic) distance. */
RSV_HD static inline double rsv__idw_weight(const rsv__interp *in, double d2, double dx, double dy,
                                            double dz)
{
    double h2 = in->anisotropic ? rsv__aniso2(in->a, dx, dy, dz) : d2;
    switch (in->power_kind) {
    case 1: return 1 / sqrt(h2);
    case 2: return 1 / h2;
    default: return pow(h2, -0.5 * in->power);
    }
}

/* The exponential variogram of SPEC §3, gamma(h) = 1 - exp(-h / R), for an offset d. */
RSV_HD static inline double rsv__variogram(const rsv__interp *in, double dx, double dy, double dz)
{
    double h2 = in->anisotropic ? rsv__aniso2(in->a, dx, dy, dz) : dx * dx + dy * dy + dz * dz;
    return 1 - exp(-sqrt(h2) / in->variogram_r);
}

/* The covariance of that model, C(h) = 1 - gamma(h) = exp(-h / R), computed directly (1 -
 * gamma would cancel where h << R). */
RSV_HD static inline double rsv__covariance(const rsv__interp *in, double dx, double dy, double dz)
{
    double h2 = in->anisotropic ? rsv__aniso2(in->a, dx, dy, dz) : dx * dx + dy * dy + dz * dz;
    return exp(-sqrt(h2) / in->variogram_r);
}

/* The float pre-filter's bound: (r + margin)^2, the margin covering the rounding of the
 * float differences (a few float ulps of the largest coordinate in play). A candidate
 * whose float squared distance is not below it is certainly farther than r. */
RSV_HD static inline float rsv__prefilter_bound(double r, double coord_max, const double q[3])
{
    double big = coord_max;
    for (int a = 0; a < 3; a++)
        big = fabs(q[a]) > big ? fabs(q[a]) : big;
    const double margin = 16 * FLT_EPSILON * (big + r) + 1e-30;
    const double b = r + margin;
    return (float)(b * b * (1 + 16 * FLT_EPSILON));
}

/* Collects the neighbours of q (within r, or the leaf) into s; returns the count, or
 * SIZE_MAX if out of memory. */
size_t rsv__gather(const rsv__interp *in, rsv__scratch *s, const double q[3]);

/* Ordinary kriging over the gathered neighbours (kriging.c). Returns 0 if the system was
 * singular (the caller falls back to IDW). */
int rsv__kriging(const rsv__interp *in, rsv__scratch *s, size_t count, const double q[3],
                 double *value);

#endif
