/* median.c — the median filter of conventions §2 through the grid index, in parallel; decisions
 * are made on the unfiltered neighbourhood, so the result is deterministic. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../core/select.h"
#include "../index/index.h"
#include "../io/dataset.h"

typedef struct median_acc {
    const rsv__index *ix;
    const double *q;
    double r2;
    float *values;
    size_t count, capacity;
    int failed;
} median_acc;

static void collect(void *ctx, size_t start, size_t count)
{
    median_acc *m = ctx;
    if (m->failed)
        return;
    if (m->count + count > m->capacity) {
        size_t cap = m->capacity ? m->capacity : 256;
        while (cap < m->count + count)
            cap *= 2;
        float *p = realloc(m->values, cap * sizeof *p);
        if (!p) {
            m->failed = 1;
            return;
        }
        m->values = p;
        m->capacity = cap;
    }
    const rsv__index *ix = m->ix;
    for (size_t i = start; i < start + count; i++)
        if (rsv__dist2(ix->x[i], ix->y[i], ix->z[i], m->q) < m->r2)
            m->values[m->count++] = ix->v[i];
}

/* The median (the mean of the two middle values for an even count). */
static double median_of(float *v, size_t n)
{
    rsv__select_kth(v, 0, n - 1, n / 2);
    double upper = v[n / 2];
    if (n % 2)
        return upper;
    float lower = v[0]; /* after selection, v[0 .. n/2) are <= v[n/2]: their largest */
    for (size_t i = 1; i < n / 2; i++)
        lower = v[i] > lower ? v[i] : lower;
    return 0.5 * (upper + lower);
}

rsv_status rsv_dataset_median_filter(rsv_dataset *ds, double radius, double sigma, int threads)
{
    rsv__error_clear(&ds->err);
    RSV__FAIL_IF(!(radius > 0) || !isfinite(radius), &ds->err, RSV_ERR_ARGUMENT,
                 "MEDIAN_RADIUS must be a positive number (got %g)", radius);
    RSV__FAIL_IF(!(sigma >= 0) || !isfinite(sigma), &ds->err, RSV_ERR_ARGUMENT,
                 "THRESHOLD_MEDIAN_FILTER (sigma) must be >= 0 (got %g)", sigma);
    RSV__FAIL_IF(ds->borrowed, &ds->err, RSV_ERR_ARGUMENT,
                 "cannot filter a dataset that borrows the caller's arrays");
    if (ds->count == 0)
        return RSV_OK;
    rsv__index ix;
    RSV__TRY(rsv__index_build(&ix, &ds->err, RSV_INDEX_GRID, ds->count, ds->x, ds->y, ds->z,
                              ds->intensity, radius, 0, 1));
    unsigned char *drop = calloc(ds->count, 1);
    if (!drop) {
        rsv__index_free(&ix);
        return rsv__fail(&ds->err, RSV_ERR_NOMEM, "out of memory for the median filter");
    }
    int failed = 0;
    const double r2 = radius * radius;
#pragma omp parallel num_threads(threads > 0 ? threads : omp_get_max_threads())                    \
    reduction(|                                                                                    \
              : failed)
    {
        median_acc m = {.ix = &ix, .r2 = r2};
#pragma omp for schedule(dynamic, 256)
        for (long i = 0; i < (long)ix.n; i++) {
            const double q[3] = {ix.x[i], ix.y[i], ix.z[i]};
            m.q = q;
            m.count = 0;
            rsv__index_candidates(&ix, q, radius, collect, &m);
            if (m.failed || m.count == 0) { /* the sample itself is always within r */
                failed |= m.failed;
                continue;
            }
            const double med = median_of(m.values, m.count);
            drop[ix.perm[i]] = fabs(ix.v[i] - med) > sigma * sqrt(med > 1 ? med : 1);
        }
        free(m.values);
    }
    rsv__index_free(&ix);
    rsv_status st = failed ? rsv__fail(&ds->err, RSV_ERR_NOMEM,
                                       "out of memory gathering median neighbourhoods")
                           : RSV_OK;
    size_t removed = 0;
    for (size_t i = 0; st == RSV_OK && i < ds->count; i++)
        removed += drop[i];
    if (st == RSV_OK && removed)
        rsv__dataset_select(ds, ds, drop, -INFINITY);
    free(drop);
    if (st == RSV_OK) {
        ds->report.dropped_median += removed;
        ds->report.kept -= removed;
    }
    return st;
}
