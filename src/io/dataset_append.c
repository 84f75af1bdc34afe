/* dataset_append.c — samples into a dataset: each batch filtered (NaN/Inf, the threshold)
 * and stored as float32 offsets from the origin with its frame runs, the arrays grown (and
 * shrunk at the end of a load) here; or the caller's float32 arrays borrowed, never freed. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../core/big_alloc.h"
#include "dataset.h"

/* Grows every sample array to hold at least `needed` samples (geometric growth). */
static rsv_status reserve_samples(rsv_dataset *ds, size_t needed)
{
    if (needed <= ds->capacity)
        return RSV_OK;
    size_t cap = ds->capacity + ds->capacity / 2;
    if (cap < needed)
        cap = needed;
    if (cap < 1024)
        cap = 1024;
    float **arrays[4] = {&ds->x, &ds->y, &ds->z, &ds->intensity};
    for (int a = 0; a < 4; a++) {
        float *p = realloc(*arrays[a], cap * sizeof(float));
        RSV__FAIL_IF(!p, &ds->err, RSV_ERR_NOMEM, "out of memory keeping %zu samples (%.1f MB)",
                     needed, 16.0 * (double)needed / 1e6);
        *arrays[a] = p;
    }
    ds->capacity = cap;
    return RSV_OK;
}

rsv_status rsv__dataset_reserve(rsv_dataset *ds, size_t total)
{
    if (ds->borrowed || total <= ds->capacity || !(ds->options.threshold <= 0))
        return RSV_OK;
    if (ds->capacity > 0)
        return reserve_samples(ds, total);
    float **arrays[4] = {&ds->x, &ds->y, &ds->z, &ds->intensity};
    for (int a = 0; a < 4; a++) {
        float *p = rsv__alloc_big(total * sizeof(float));
        RSV__FAIL_IF(!p, &ds->err, RSV_ERR_NOMEM, "out of memory keeping %zu samples (%.1f MB)",
                     total, 16.0 * (double)total / 1e6);
        free(*arrays[a]);
        *arrays[a] = p;
    }
    ds->capacity = total;
    return RSV_OK;
}

/* Grows the frame runs' arrays to hold at least `needed` runs. */
static rsv_status reserve_runs(rsv_dataset *ds, size_t needed)
{
    if (needed <= ds->run_capacity)
        return RSV_OK;
    int32_t *f = realloc(ds->run_frame, needed * sizeof *f);
    if (f)
        ds->run_frame = f;
    size_t *s = realloc(ds->run_start, needed * sizeof *s);
    if (s)
        ds->run_start = s;
    RSV__FAIL_IF(!f || !s, &ds->err, RSV_ERR_NOMEM, "out of memory for frame indices");
    ds->run_capacity = needed;
    return RSV_OK;
}

static rsv_status push_run(rsv_dataset *ds, int32_t frame, size_t start)
{
    if (ds->run_count == ds->run_capacity)
        RSV__TRY(reserve_runs(ds, ds->run_capacity ? 2 * ds->run_capacity : 64));
    ds->run_frame[ds->run_count] = frame;
    ds->run_start[ds->run_count] = start;
    ds->run_count++;
    return RSV_OK;
}

/* Finite, and small enough that float32 holds it (and its offset from the origin): values
 * beyond RSV_SAMPLE_LIMIT count as non-finite (docs/spec-decisions.md). */
#define RSV_SAMPLE_LIMIT 1e30
static int value_is_finite(double v) { return fabs(v) <= RSV_SAMPLE_LIMIT; }

static int sample_is_finite(double x, double y, double z, double v)
{
    return value_is_finite(x) && value_is_finite(y) && value_is_finite(z) && value_is_finite(v);
}

/* A finite intensity below the threshold drops its sample whatever the coordinates (so a
 * loader need not read the coordinates of a block that keeps nothing: intensity_keeps). */
static int below_threshold(double v, double threshold)
{
    return value_is_finite(v) && v < threshold;
}

size_t rsv__dataset_kept_bounds(const rsv_dataset *ds, size_t n, size_t stride, const double *qx,
                                const double *qy, const double *qz, const double *in, double lo[3],
                                double hi[3], size_t *nonfinite)
{
    size_t kept = 0, bad = 0;
    const double threshold = ds->options.threshold;
    for (size_t i = 0; i < n; i++) {
        const size_t j = i * stride;
        const double v = in[j];
        if (below_threshold(v, threshold))
            continue;
        if (!sample_is_finite(qx[j], qy[j], qz[j], v)) {
            bad++;
            continue;
        }
        kept++;
        const double p[3] = {qx[j], qy[j], qz[j]};
        for (int a = 0; a < 3; a++) {
            lo[a] = p[a] < lo[a] ? p[a] : lo[a];
            hi[a] = p[a] > hi[a] ? p[a] : hi[a];
        }
    }
    if (nonfinite)
        *nonfinite = bad;
    return kept;
}

int rsv__dataset_intensity_keeps(rsv_dataset *ds, size_t n, const double *in, int account)
{
    const double threshold = ds->options.threshold;
    size_t bad = 0;
    for (size_t i = 0; i < n; i++) {
        if (!value_is_finite(in[i]))
            bad++;
        else if (!below_threshold(in[i], threshold))
            return 1;
    }
    if (account) {
        ds->report.read += n;
        ds->report.dropped_nonfinite += bad;
        ds->report.dropped_threshold += n - bad;
    }
    return 0;
}

rsv_status rsv__dataset_append_batch(rsv_dataset *ds, size_t n, size_t stride, const double *qx,
                                     const double *qy, const double *qz, const double *in,
                                     const int32_t *frame)
{
    RSV__FAIL_IF(ds->borrowed, &ds->err, RSV_ERR_ARGUMENT,
                 "cannot append to a dataset that borrows the caller's arrays");
    const double threshold = ds->options.threshold;

    /* Pass 1: count what is kept and its bounds, so the arrays grow once. */
    size_t nonfinite;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    const size_t kept = rsv__dataset_kept_bounds(ds, n, stride, qx, qy, qz, in, lo, hi, &nonfinite);
    ds->report.read += n;
    ds->report.dropped_nonfinite += nonfinite;
    ds->report.dropped_threshold += n - nonfinite - kept;
    if (kept == 0) {
        if (frame == NULL && ds->count == 0)
            ds->frames_known = 0;
        return RSV_OK;
    }
    RSV__TRY(reserve_samples(ds, ds->count + kept));

    if (!ds->origin_set) {
        for (int a = 0; a < 3; a++)
            ds->origin[a] = 0.5 * (lo[a] + hi[a]);
        ds->origin_set = 1;
    }
    if (ds->count == 0) {
        memcpy(ds->lo, lo, sizeof lo);
        memcpy(ds->hi, hi, sizeof hi);
        ds->i_min = INFINITY;
        ds->i_max = -INFINITY;
        ds->frames_known = frame != NULL && ds->options.keep_frames;
        ds->run_count = 0;
    } else {
        for (int a = 0; a < 3; a++) {
            ds->lo[a] = lo[a] < ds->lo[a] ? lo[a] : ds->lo[a];
            ds->hi[a] = hi[a] > ds->hi[a] ? hi[a] : ds->hi[a];
        }
        if (frame == NULL || !ds->options.keep_frames)
            ds->frames_known = 0;
    }

    /* Pass 2: store relative float32 coordinates. */
    const double ox = ds->origin[0], oy = ds->origin[1], oz = ds->origin[2];
    size_t k = ds->count;
    double i_min = ds->i_min, i_max = ds->i_max;
    for (size_t i = 0; i < n; i++) {
        const size_t j = i * stride;
        if (!sample_is_finite(qx[j], qy[j], qz[j], in[j]) || in[j] < threshold)
            continue;
        ds->x[k] = (float)(qx[j] - ox);
        ds->y[k] = (float)(qy[j] - oy);
        ds->z[k] = (float)(qz[j] - oz);
        ds->intensity[k] = (float)in[j];
        i_min = in[j] < i_min ? in[j] : i_min;
        i_max = in[j] > i_max ? in[j] : i_max;
        if (ds->frames_known &&
            (ds->run_count == 0 || ds->run_frame[ds->run_count - 1] != frame[i]))
            RSV__TRY(push_run(ds, frame[i], k));
        k++;
    }
    ds->count = k;
    ds->i_min = i_min;
    ds->i_max = i_max;
    ds->report.kept += kept;
    return RSV_OK;
}

/* Gives back the slack of the geometric growth once a load is complete. */
void rsv__dataset_shrink_to_fit(rsv_dataset *ds)
{
    if (ds->borrowed || ds->capacity == ds->count || ds->count == 0)
        return;
    float **arrays[4] = {&ds->x, &ds->y, &ds->z, &ds->intensity};
    for (int a = 0; a < 4; a++) {
        float *p = realloc(*arrays[a], ds->count * sizeof(float));
        if (p)
            *arrays[a] = p; /* a failed shrink keeps a larger block: still >= count */
    }
    ds->capacity = ds->count; /* every array holds at least this many */
}

rsv_status rsv_dataset_append(rsv_dataset *ds, size_t count, const double *qx, const double *qy,
                              const double *qz, const double *intensity, const int32_t *frame)
{
    rsv__error_clear(&ds->err);
    RSV__TRY(rsv__dataset_check_options(ds));
    RSV__FAIL_IF(count > 0 && (!qx || !qy || !qz || !intensity), &ds->err, RSV_ERR_ARGUMENT,
                 "rsv_dataset_append: a coordinate or intensity array is NULL");
    rsv__dataset_mark mark;
    rsv__dataset_mark_take(ds, &mark);
    double t0 = rsv__now();
    rsv_status st = rsv__dataset_append_batch(ds, count, 1, qx, qy, qz, intensity, frame);
    if (st != RSV_OK) {
        rsv__dataset_rollback(ds, &mark);
        return st;
    }
    ds->report.batches++;
    ds->report.seconds += rsv__now() - t0;
    if (ds->source[0] == '\0')
        strcpy(ds->source, "caller's arrays");
    return RSV_OK;
}

rsv_status rsv_dataset_share_f32(rsv_dataset *ds, size_t count, const double origin[3],
                                 const float *x, const float *y, const float *z,
                                 const float *intensity)
{
    rsv__error_clear(&ds->err);
    RSV__FAIL_IF(ds->count > 0 || ds->capacity > 0, &ds->err, RSV_ERR_ARGUMENT,
                 "rsv_dataset_share_f32: the dataset already holds samples");
    RSV__FAIL_IF(count > 0 && (!x || !y || !z || !intensity), &ds->err, RSV_ERR_ARGUMENT,
                 "rsv_dataset_share_f32: an array is NULL");
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double i_min = INFINITY, i_max = -INFINITY;
    for (size_t i = 0; i < count; i++) {
        RSV__FAIL_IF(!sample_is_finite(x[i], y[i], z[i], intensity[i]), &ds->err, RSV_ERR_ARGUMENT,
                     "rsv_dataset_share_f32: sample %zu is not finite", i);
        const double p[3] = {x[i], y[i], z[i]};
        for (int a = 0; a < 3; a++) {
            lo[a] = p[a] < lo[a] ? p[a] : lo[a];
            hi[a] = p[a] > hi[a] ? p[a] : hi[a];
        }
        i_min = intensity[i] < i_min ? intensity[i] : i_min;
        i_max = intensity[i] > i_max ? intensity[i] : i_max;
    }
    for (int a = 0; a < 3; a++) {
        ds->origin[a] = origin ? origin[a] : 0.0;
        ds->lo[a] = lo[a] + ds->origin[a];
        ds->hi[a] = hi[a] + ds->origin[a];
    }
    ds->origin_set = 1;
    ds->x = (float *)x;
    ds->y = (float *)y;
    ds->z = (float *)z;
    ds->intensity = (float *)intensity;
    ds->count = count;
    ds->borrowed = 1;
    ds->i_min = i_min;
    ds->i_max = i_max;
    ds->report.read = ds->report.kept = count;
    strcpy(ds->source, "caller's float32 arrays (borrowed)");
    return RSV_OK;
}

rsv_status rsv_dataset_copy(rsv_dataset *ds, const rsv_dataset *src, double threshold)
{
    rsv__error_clear(&ds->err);
    RSV__FAIL_IF(ds == src, &ds->err, RSV_ERR_ARGUMENT,
                 "rsv_dataset_copy: a dataset is copied into another, not into itself");
    RSV__FAIL_IF(ds->count > 0 || ds->borrowed, &ds->err, RSV_ERR_ARGUMENT,
                 "rsv_dataset_copy: the dataset already holds samples");
    RSV__FAIL_IF(isnan(threshold), &ds->err, RSV_ERR_ARGUMENT,
                 "rsv_dataset_copy: the threshold is NaN");
    size_t kept = 0;
    for (size_t i = 0; i < src->count; i++)
        kept += src->intensity[i] >= threshold;
    RSV__FAIL_IF(kept == 0, &ds->err, RSV_ERR_EMPTY, "no sample has I >= %g (of %zu in %s)",
                 threshold, src->count, src->source);
    RSV__TRY(reserve_samples(ds, kept));
    RSV__TRY(reserve_runs(ds, src->run_count)); /* never more runs than the source's */
    memcpy(ds->origin, src->origin, sizeof ds->origin);
    ds->origin_set = 1;
    const size_t k = rsv__dataset_select(ds, src, NULL, threshold);
    ds->options.threshold = threshold > src->options.threshold ? threshold : src->options.threshold;
    memcpy(ds->units, src->units, sizeof ds->units);
    memcpy(ds->source, src->source, sizeof ds->source);
    memset(&ds->report, 0, sizeof ds->report);
    ds->report.read = src->count;
    ds->report.kept = k;
    ds->report.dropped_threshold = src->count - k;
    return RSV_OK;
}
