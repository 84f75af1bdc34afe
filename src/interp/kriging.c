/* kriging.c — ordinary kriging (conventions §3): gamma(h) = 1 - exp(-h / R) with h the
 * anisotropic distance; [Gamma 1; 1^T 0][lambda; mu] = [gamma_0; 1], solved in double with
 * LAPACK's symmetric indefinite solver (the Lagrange row makes the system indefinite). */
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "interp.h"

/* Moves the K nearest of the gathered neighbours to the front, in rsv__nearer's order. */
static int keep_nearest(rsv__scratch *s, size_t count, size_t k)
{
    typedef struct {
        double d2;
        uint32_t order;
        uint32_t slot;
    } entry;
    /* working memory from the per-thread scratch: it grows, so a point allocates nothing
     * once the scratch has seen as many neighbours */
    const size_t need = count * sizeof(entry) + k * (5 * sizeof(double) + sizeof(uint32_t));
    if (need > s->keep_capacity) {
        void *p = realloc(s->keep, need + need / 2);
        if (!p)
            return -1;
        s->keep = p;
        s->keep_capacity = need + need / 2;
    }
    entry *e = s->keep;
    double *tmp = (double *)(e + count);
    uint32_t *otmp = (uint32_t *)(tmp + 5 * k);
    for (size_t i = 0; i < count; i++)
        e[i] = (entry){s->d2[i], s->order[i], (uint32_t)i};
    /* Shell sort by (d2, order): deterministic, no allocation beyond e, no global state. */
    static const size_t gaps[] = {701, 301, 132, 57, 23, 10, 4, 1};
    for (size_t g = 0; g < sizeof gaps / sizeof *gaps; g++)
        for (size_t i = gaps[g]; i < count; i++) {
            entry t = e[i];
            size_t j = i;
            while (j >= gaps[g] &&
                   rsv__nearer(t.d2, t.order, e[j - gaps[g]].d2, e[j - gaps[g]].order)) {
                e[j] = e[j - gaps[g]];
                j -= gaps[g];
            }
            e[j] = t;
        }
    for (size_t i = 0; i < k; i++) {
        size_t from = e[i].slot;
        tmp[5 * i] = s->d2[from];
        tmp[5 * i + 1] = s->px[from];
        tmp[5 * i + 2] = s->py[from];
        tmp[5 * i + 3] = s->pz[from];
        tmp[5 * i + 4] = s->v[from];
        otmp[i] = s->order[from];
    }
    for (size_t i = 0; i < k; i++) {
        s->d2[i] = tmp[5 * i];
        s->px[i] = tmp[5 * i + 1];
        s->py[i] = tmp[5 * i + 2];
        s->pz[i] = tmp[5 * i + 3];
        s->v[i] = tmp[5 * i + 4];
        s->order[i] = otmp[i];
    }
    return 0;
}

int rsv__kriging(const rsv__interp *in, rsv__scratch *s, size_t count, const double q[3],
                 double *value)
{
    size_t m = count;
    if (m > (size_t)in->kriging_max) {
        m = (size_t)in->kriging_max;
        if (keep_nearest(s, count, m) != 0)
            return 0;
    }
    const size_t n = m + 1;
    if (n * n > s->matrix_capacity) {
        double *a = realloc(s->matrix, n * n * sizeof *a);
        if (a)
            s->matrix = a;
        double *b = realloc(s->rhs, n * sizeof *b);
        if (b)
            s->rhs = b;
        int *p = realloc(s->pivots, n * sizeof *p);
        if (p)
            s->pivots = p;
        if (!a || !b || !p)
            return 0;
        s->matrix_capacity = n * n;
    }
    double *A = s->matrix, *b = s->rhs;
    /* column-major; the lower triangle is what LAPACK reads; the Lagrange row of ones */
    rsv__kriging_system(in, RSV__KRIGING_GAMMA, (int)m, s->px, s->py, s->pz, q, A, n, b);
    for (size_t j = 0; j < m; j++)
        A[j * n + m] = 1.0;
    A[m * n + m] = 0.0;
    b[m] = 1.0;
    /* the factorisation and the solve called directly (LAPACKE_dsysv would query and
     * allocate a workspace and scan for NaNs at every point): with a one-element workspace
     * dsytrf runs unblocked, the size of these systems */
    double work[1];
    lapack_int info = LAPACKE_dsytrf_work(LAPACK_COL_MAJOR, 'L', (lapack_int)n, A, (lapack_int)n,
                                          (lapack_int *)s->pivots, work, 1);
    if (info == 0)
        info = LAPACKE_dsytrs_work(LAPACK_COL_MAJOR, 'L', (lapack_int)n, 1, A, (lapack_int)n,
                                   (const lapack_int *)s->pivots, b, (lapack_int)n);
    if (info != 0)
        return 0;
    double v = 0;
    for (size_t i = 0; i < m; i++)
        v += b[i] * s->v[i];
    if (!isfinite(v))
        return 0;
    *value = v;
    return 1;
}
