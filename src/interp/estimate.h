/* estimate.h — the per-point math of the field estimate (conventions §3), in one place for every
 * path: the CPU's march (interp.c, kriging.c), the image-order lists (render/lists/)
 * and the GPU's kernels (gpu/scene.h). RSV_HD static inline functions over plain data, so
 * the CPU tests check what the GPU runs: the anisotropic metric, IDW's weight and its
 * accumulator, the float pre-filter's bound, the exponential variogram, the order of the
 * nearest K, the assembly of kriging's system and the GPU's solve of it. No allocation, no
 * global state. A new interpolation method is a new accumulator here (and its tests). */
#ifndef RSV_INTERP_ESTIMATE_H
#define RSV_INTERP_ESTIMATE_H

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "../core/error.h"
#include "../core/hd.h"

struct rsv__index;

typedef struct rsv__interp {
    const struct rsv__index *ix;
    rsv_interp_method method;
    double r, r2;
    double power;
    int power_kind;  /* 1, 2, or 0 for any other power */
    int anisotropic; /* A != I */
    double a[6];     /* A's upper triangle: a00 a01 a02 a11 a12 a22 */
    double variogram_r;
    int kriging_max;
    int leaf_mode;
    int simd; /* the candidate loop's instruction set (rsv__simd_best at init) */
} rsv__interp;

/* Squared anisotropic distance (p - q)^T A (p - q) for an offset d. */
RSV_HD static inline double rsv__aniso2(const double a[6], double dx, double dy, double dz)
{
    return a[0] * dx * dx + a[3] * dy * dy + a[5] * dz * dz +
           2 * (a[1] * dx * dy + a[2] * dx * dz + a[4] * dy * dz);
}

/* The IDW weight of conventions §3 for a neighbour at squared Euclidean distance d2 > 0 and offset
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


/* The IDW weight the image-order lists use (render/lists/), for a neighbour at squared
 * distance d2 > 0: for the powers 1 and 2 in single precision (IEEE square root and
 * division, the same on every CPU; the sums stay in double), any other power_kind (0: see
 * rsv__idw_single_kind) in double, as rsv__idw_weight computes it. Isotropic only. */
RSV_HD static inline double rsv__idw_weight_single(int power_kind, double power, double d2)
{
    if (power_kind == 0)
        return pow(d2, -0.5 * power);
    float f = (float)d2;
    f = f < FLT_MIN ? FLT_MIN : f;
    return power_kind == 1 ? 1.0f / sqrtf(f) : 1.0f / f;
}

/* The power kind for rsv__idw_weight_single: single precision holds 1/d and 1/d^2 of every
 * neighbour well only while r^2 lies in [1e-20, 1e20]. */
RSV_HD static inline int rsv__idw_single_kind(const rsv__interp *in)
{
    return in->r2 >= 1e-20 && in->r2 <= 1e20 ? in->power_kind : 0;
}

/* ---- IDW's accumulator ------------------------------------------------------------------ */

/* A point's IDW sums over its neighbours: weights and weighted intensities of those at
 * distance > 0, and the intensities of those at distance 0 (whose mean is the estimate). */
typedef struct rsv__idw_sums {
    double sum_w, sum_wv, sum_zero;
    uint32_t count, zeros;
} rsv__idw_sums;

/* Adds a neighbour (within r, or of the leaf) at squared distance d2 and offset d, of
 * intensity v. */
RSV_HD static inline void rsv__idw_add(const rsv__interp *in, rsv__idw_sums *s, double d2,
                                       double dx, double dy, double dz, double v)
{
    s->count++;
    if (d2 == 0) {
        s->zeros++;
        s->sum_zero += v;
        return;
    }
    const double w = rsv__idw_weight(in, d2, dx, dy, dz);
    s->sum_w += w;
    s->sum_wv += w * v;
}

/* The estimate of conventions §3 from the sums: the mean of the neighbours at distance 0 if any,
 * else sum w v / sum w, or 0 without a neighbour. */
RSV_HD static inline double rsv__idw_value(const rsv__idw_sums *s)
{
    if (s->zeros)
        return s->sum_zero / s->zeros;
    return s->count ? s->sum_wv / s->sum_w : 0.0;
}

/* The lists' variant: the weighted sums kept in RSV__IDW_LANES lanes (entry i of a list
 * always in lane i mod 8, so the estimate does not depend on the order in which the lanes'
 * vectors are visited) and summed pairwise, in one order on every CPU. */
#define RSV__IDW_LANES 8
typedef struct rsv__idw_lanes {
    double sw[RSV__IDW_LANES], swv[RSV__IDW_LANES], sz;
    uint32_t count, zeros;
} rsv__idw_lanes;

RSV_HD static inline double rsv__idw_lanes_value(const rsv__idw_lanes *a)
{
    if (a->zeros)
        return a->sz / a->zeros;
    if (!a->count)
        return 0.0;
    const double *w = a->sw, *wv = a->swv;
    const double sw = ((w[0] + w[1]) + (w[2] + w[3])) + ((w[4] + w[5]) + (w[6] + w[7]));
    const double swv = ((wv[0] + wv[1]) + (wv[2] + wv[3])) + ((wv[4] + wv[5]) + (wv[6] + wv[7]));
    return swv / sw;
}

/* ---- kriging ----------------------------------------------------------------------------- */

/* The order of kriging's neighbours: ascending by squared distance, ties by index order.
 * The K nearest are the first K of it (kriging.c sorts, the GPU inserts: the same K). */
RSV_HD static inline int rsv__nearer(double d2a, uint32_t ia, double d2b, uint32_t ib)
{
    return d2a < d2b || (d2a == d2b && ia < ib);
}

/* The largest kriging neighbour cap the GPU serves: its per-thread system (the packed
 * Cholesky factor of 64 x 64 doubles) lives in local memory. */
#define RSV__GPU_KRIGING_MAX 64

/* The nearest neighbours of a point, kept in rsv__nearer's order while candidates stream
 * in (the GPU's selection). */
typedef struct rsv__knn {
    int count;
    double d2[RSV__GPU_KRIGING_MAX];
    uint32_t idx[RSV__GPU_KRIGING_MAX];
} rsv__knn;

RSV_HD static inline void rsv__knn_insert(rsv__knn *k, int k_max, double d2, uint32_t idx)
{
    int pos = k->count;
    if (pos == k_max) { /* full: only a nearer one enters, dropping the farthest */
        if (!rsv__nearer(d2, idx, k->d2[pos - 1], k->idx[pos - 1]))
            return;
        pos--;
    } else {
        k->count++;
    }
    while (pos > 0 && rsv__nearer(d2, idx, k->d2[pos - 1], k->idx[pos - 1])) {
        k->d2[pos] = k->d2[pos - 1];
        k->idx[pos] = k->idx[pos - 1];
        pos--;
    }
    k->d2[pos] = d2;
    k->idx[pos] = idx;
}

/* The exponents of kriging's covariance C(h) = 1 - gamma(h) = exp(-h / R) (computed directly:
 * 1 - gamma would cancel where h << R) for the m neighbours at (px, py, pz) and the point q:
 * A packed by rows (entry (i, j), i >= j, at i (i + 1) / 2 + j) gets -h(p_i - p_j) / R, its
 * diagonal 0; rhs[j] gets -h(p_j - q) / R. Row by row, so that the inner loop runs over
 * contiguous entries (the CPU's compiler vectorises it). */
RSV_HD static inline void rsv__kriging_exponents(const rsv__interp *in, int m, const double *px,
                                                 const double *py, const double *pz,
                                                 const double q[3], double *A, double *rhs)
{
    const double inv_r = 1 / in->variogram_r;
    const double *a = in->a;
    for (int i = 0; i < m; i++) {
        double *ai = &A[i * (i + 1) / 2];
        const double xi = px[i], yi = py[i], zi = pz[i];
        if (in->anisotropic) /* two loops, each without a branch: both vectorise */
            for (int j = 0; j < i; j++) {
                const double dx = xi - px[j], dy = yi - py[j], dz = zi - pz[j];
                ai[j] = -sqrt(rsv__aniso2(a, dx, dy, dz)) * inv_r;
            }
        else
            for (int j = 0; j < i; j++) {
                const double dx = xi - px[j], dy = yi - py[j], dz = zi - pz[j];
                ai[j] = -sqrt(dx * dx + dy * dy + dz * dz) * inv_r;
            }
        ai[i] = 0;
        const double dx = xi - q[0], dy = yi - q[1], dz = zi - q[2];
        const double h2 = in->anisotropic ? rsv__aniso2(a, dx, dy, dz)
                                          : dx * dx + dy * dy + dz * dz;
        rhs[i] = -sqrt(h2) * inv_r;
    }
}

/* Kriging's system in covariance form (positive definite): C packed by rows and c0 in rhs,
 * the exponentials of rsv__kriging_exponents (the GPU's; the CPU takes them four at a time,
 * kriging.c). */
RSV_HD static inline void rsv__kriging_system(const rsv__interp *in, int m, const double *px,
                                              const double *py, const double *pz, const double q[3],
                                              double *A, double *rhs)
{
    rsv__kriging_exponents(in, m, px, py, pz, q, A, rhs);
    for (int e = 0; e < m * (m + 1) / 2; e++)
        A[e] = exp(A[e]);
    for (int j = 0; j < m; j++)
        rhs[j] = exp(rhs[j]);
}

/* Solves the covariance form of m neighbours (intensities v) in double, as the GPU does:
 * with C packed by rows (rsv__kriging_system) and x = c0 on entry, C x = c0 and
 * C y = 1 by a Cholesky factorisation in place, then lambda = x - mu y with
 * mu = (1.x - 1) / 1.y: the weights of conventions §3's system [Gamma 1; 1^T 0]. y is scratch of
 * m entries (the factorisation's column k first). Returns 0 when C is singular (duplicate positions) or the value is not finite:
 * the caller uses IDW over the same neighbours, as the CPU does. The factorisation and the
 * substitutions are right-looking (each step updates what is left of the matrix or the
 * right-hand sides): independent multiply-subtracts, not the long chains of dot products of
 * the row-by-row form, which left the CPU waiting on each subtraction (issue #24). */
RSV_HD static inline int rsv__kriging_solve_covariance(int m, double *L, double *x, double *y,
                                                       const double *v, double *value)
{
    for (int k = 0; k < m; k++) { /* Cholesky, column by column: L L^T = C */
        double *lk = &L[k * (k + 1) / 2];
        if (!(lk[k] > 1e-12)) /* the diagonal is 1: a pivot this small is a singular C */
            return 0;
        const double pivot = sqrt(lk[k]);
        lk[k] = pivot;
        for (int i = k + 1; i < m; i++) { /* column k, also into y (contiguous) */
            double *lik = &L[i * (i + 1) / 2 + k];
            *lik /= pivot;
            y[i] = *lik;
        }
        for (int i = k + 1; i < m; i++) { /* the trailing matrix, row i: C_ij -= L_ik L_jk */
            double *li = &L[i * (i + 1) / 2];
            const double lik = y[i];
            for (int j = k + 1; j <= i; j++)
                li[j] -= lik * y[j];
        }
    }
    for (int i = 0; i < m; i++)
        y[i] = 1;
    for (int t = 0; t < m; t++) { /* forward: L u = b, both right-hand sides */
        const double pivot = L[t * (t + 1) / 2 + t];
        const double xt = x[t] / pivot, yt = y[t] / pivot;
        x[t] = xt;
        y[t] = yt;
        for (int i = t + 1; i < m; i++) {
            const double lit = L[i * (i + 1) / 2 + t];
            x[i] -= lit * xt;
            y[i] -= lit * yt;
        }
    }
    for (int i = m - 1; i >= 0; i--) { /* backward: L^T w = u */
        const double *li = &L[i * (i + 1) / 2];
        const double xi = x[i] / li[i], yi = y[i] / li[i];
        x[i] = xi;
        y[i] = yi;
        for (int t = 0; t < i; t++) {
            x[t] -= li[t] * xi;
            y[t] -= li[t] * yi;
        }
    }
    double sum_x = 0, sum_y = 0;
    for (int i = 0; i < m; i++) {
        sum_x += x[i];
        sum_y += y[i];
    }
    if (!(sum_y != 0))
        return 0;
    const double mu = (sum_x - 1) / sum_y;
    double e = 0;
    for (int i = 0; i < m; i++)
        e += (x[i] - mu * y[i]) * v[i];
    if (!isfinite(e))
        return 0;
    *value = e;
    return 1;
}

#endif
