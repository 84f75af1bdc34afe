/* stats.c — exact intensity statistics of the kept samples. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../core/select.h"
#include "../io/dataset.h"

static const double levels[RSV_PERCENTILE_COUNT] = {1, 5, 25, 50, 75, 95, 99};

const double *rsv_percentile_levels(void) { return levels; }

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
        rsv__select_kth(v, from, n - 1, k);
        out->percentile[p] = v[k];
        from = k;
    }
    free(v);
    return RSV_OK;
}
