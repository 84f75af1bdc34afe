/* kriging.c — ordinary kriging (conventions §3): gamma(h) = 1 - exp(-h / R) with h the
 * anisotropic distance; the weights of [Gamma 1; 1^T 0][lambda; mu] = [gamma_0; 1], from the
 * positive definite covariance form C = 1 - Gamma solved by a Cholesky factorisation in
 * double: estimate.h's system and solve, the very code the GPU runs. Against LAPACK's symmetric
 * indefinite solver of the bordered system (dsytrf/dsytrs, before issue #24), whose calls
 * cost more than the arithmetic on systems of ~15 to 64 unknowns: kriging's rays 1.6x
 * faster, the same images (bench/RESULTS.md). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "interp.h"

#if RSV_HAVE_LIBMVEC
#include <emmintrin.h>
/* glibc's vector exp (libmvec, SSE4 or SSE2 chosen at load time): two at a time, within 4
 * ulp of exp() (glibc's manual), against ~40 cycles a call for the scalar one. */
__m128d _ZGVbN2v_exp(__m128d x);
#endif

/* e[i] = exp(e[i]) for i < n. */
static void exp_all(double *e, size_t n)
{
    size_t i = 0;
#if RSV_HAVE_LIBMVEC
    for (; i + 2 <= n; i += 2)
        _mm_storeu_pd(e + i, _ZGVbN2v_exp(_mm_loadu_pd(e + i)));
#endif
    for (; i < n; i++)
        e[i] = exp(e[i]);
}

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
    /* the packed factor and the two right-hand sides, from the per-thread scratch */
    const size_t need = m * (m + 1) / 2 + 2 * m;
    if (need > s->matrix_capacity) {
        double *a = realloc(s->matrix, need * sizeof *a);
        if (!a)
            return 0;
        s->matrix = a;
        s->matrix_capacity = need;
    }
    double *L = s->matrix, *x = L + m * (m + 1) / 2, *y = x + m;
    /* the system's exponents, then their exponentials four at a time (L and x are one array) */
    rsv__kriging_exponents(in, (int)m, s->px, s->py, s->pz, q, L, x);
    exp_all(L, m * (m + 1) / 2 + m);
    return rsv__kriging_solve_covariance((int)m, L, x, y, s->v, value);
}
