/* stats.c — exact intensity statistics of the kept samples. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../io/dataset_internal.h"

static const double levels[RSV_PERCENTILE_COUNT] = {1, 5, 25, 50, 75, 95, 99};

const double *rsv_percentile_levels(void) { return levels; }

/* Moves the k-th smallest of v[lo..hi] to v[k] (Hoare selection, median of three). */
static void select_kth(float *v, size_t lo, size_t hi, size_t k)
{
    while (hi > lo) {
        size_t mid = lo + (hi - lo) / 2;
        float a = v[lo], b = v[mid], c = v[hi];
        float pivot = (a < b) ? ((b < c) ? b : (a < c ? c : a)) : ((a < c) ? a : (b < c ? c : b));
        size_t i = lo, j = hi;
        while (i <= j) {
            while (v[i] < pivot)
                i++;
            while (v[j] > pivot)
                j--;
            if (i <= j) {
                float t = v[i];
                v[i] = v[j];
                v[j] = t;
                i++;
                if (j == 0)
                    break;
                j--;
            }
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            return;
    }
}

rsv_status rsv_dataset_intensity_stats(rsv_dataset *ds, rsv_intensity_stats *out)
{
    rsv__error_clear(&ds->err);
    RSV__FAIL_IF(ds->count == 0, &ds->err, RSV_ERR_EMPTY, "the dataset holds no samples");
    const size_t n = ds->count;
    float *v = malloc(n * sizeof *v);
    RSV__FAIL_IF(!v, &ds->err, RSV_ERR_NOMEM, "out of memory for statistics of %zu samples", n);
    memcpy(v, ds->intensity, n * sizeof *v);
    double sum = 0;
    for (size_t i = 0; i < n; i++)
        sum += v[i];
    out->min = ds->i_min;
    out->max = ds->i_max;
    out->mean = sum / (double)n;
    size_t from = 0;
    for (int p = 0; p < RSV_PERCENTILE_COUNT; p++) {
        /* Nearest rank: the smallest value with at least p% of the samples at or below. */
        size_t rank = (size_t)ceil(levels[p] / 100.0 * (double)n);
        size_t k = rank > 0 ? rank - 1 : 0;
        select_kth(v, from, n - 1, k);
        out->percentile[p] = v[k];
        from = k;
    }
    free(v);
    return RSV_OK;
}
