/* roi.c — regions of reciprocal space (rsv roi): the check of a box or a ball, and the kept
 * samples inside one (count, sum, mean, max). The field's integral is grid.c's. */
#include <math.h>
#include <stdio.h>

#include "../io/dataset.h"
#include "analysis.h"

rsv_status rsv_roi_check(const rsv_roi *r, char *error, size_t size)
{
    const char *bad = NULL;
    for (int a = 0; a < 3 && !bad; a++)
        if (r->sphere ? !isfinite(r->centre[a])
                      : !isfinite(r->lo[a]) || !isfinite(r->hi[a]) || !(r->lo[a] < r->hi[a]))
            bad = r->sphere ? "the sphere's centre must be finite"
                            : "the box needs X0,Y0,Z0,X1,Y1,Z1 with each low < high, finite";
    if (!bad && r->sphere && !(r->radius > 0 && isfinite(r->radius)))
        bad = "the sphere's radius must be finite and > 0";
    if (bad && error && size)
        snprintf(error, size, "%s", bad);
    return bad ? RSV_ERR_ARGUMENT : RSV_OK;
}

rsv_status rsv_dataset_roi(rsv_dataset *ds, const rsv_roi *r, rsv_roi_stats *out)
{
    rsv__error_clear(&ds->err);
    char why[200];
    RSV__FAIL_IF(rsv_roi_check(r, why, sizeof why) != RSV_OK, &ds->err, RSV_ERR_ARGUMENT, "%s",
                 why);
    uint64_t count = 0;
    double sum = 0, max = 0;
    const double r2 = r->radius * r->radius;
    for (size_t i = 0; i < ds->count; i++) {
        const double q[3] = {ds->origin[0] + ds->x[i], ds->origin[1] + ds->y[i],
                             ds->origin[2] + ds->z[i]};
        int in = 1;
        if (r->sphere) {
            double d2 = 0;
            for (int a = 0; a < 3; a++)
                d2 += (q[a] - r->centre[a]) * (q[a] - r->centre[a]);
            in = d2 <= r2;
        } else {
            for (int a = 0; a < 3; a++)
                in &= q[a] >= r->lo[a] && q[a] <= r->hi[a];
        }
        if (!in)
            continue;
        const double v = ds->intensity[i];
        max = count == 0 || v > max ? v : max;
        sum += v;
        count++;
    }
    out->count = count;
    out->sum = sum;
    out->mean = count ? sum / (double)count : 0;
    out->max = count ? max : 0;
    return RSV_OK;
}
