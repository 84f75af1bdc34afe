/* dataset.c — the rsv_dataset object: its creation and freeing (it frees the arrays it
 * owns, never borrowed ones), what it holds (counts, bounds, frames), the mark a failed load
 * rolls back to, and the removal of samples after a load (compact, threshold). Batches come
 * in through dataset_append.c; files through dataset_load.c. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dataset.h"

rsv_dataset *rsv_dataset_create(const rsv_load_options *options)
{
    rsv_dataset *ds = calloc(1, sizeof *ds);
    if (!ds)
        return NULL;
    if (options)
        ds->options = *options;
    else
        rsv_load_options_init(&ds->options);
    strcpy(ds->units, "1/angstrom");
    return ds;
}

void rsv_dataset_free(rsv_dataset *ds)
{
    if (!ds)
        return;
    if (!ds->borrowed) {
        free(ds->x);
        free(ds->y);
        free(ds->z);
        free(ds->intensity);
    }
    free(ds->run_frame);
    free(ds->run_start);
    free(ds);
}

const char *rsv_dataset_error(const rsv_dataset *ds) { return ds ? ds->err.message : "no dataset"; }

void rsv__dataset_mark_take(const rsv_dataset *ds, rsv__dataset_mark *m)
{
    m->count = ds->count;
    m->run_count = ds->run_count;
    m->origin_set = ds->origin_set;
    m->frames_known = ds->frames_known;
    memcpy(m->lo, ds->lo, sizeof m->lo);
    memcpy(m->hi, ds->hi, sizeof m->hi);
    m->i_min = ds->i_min;
    m->i_max = ds->i_max;
    m->report = ds->report;
    memcpy(m->units, ds->units, sizeof m->units);
    memcpy(m->source, ds->source, sizeof m->source);
}

void rsv__dataset_rollback(rsv_dataset *ds, const rsv__dataset_mark *m)
{
    ds->count = m->count;
    ds->run_count = m->run_count;
    ds->origin_set = m->origin_set;
    ds->frames_known = m->frames_known;
    memcpy(ds->lo, m->lo, sizeof m->lo);
    memcpy(ds->hi, m->hi, sizeof m->hi);
    ds->i_min = m->i_min;
    ds->i_max = m->i_max;
    ds->report = m->report;
    memcpy(ds->units, m->units, sizeof m->units);
    memcpy(ds->source, m->source, sizeof m->source);
}

size_t rsv_dataset_count(const rsv_dataset *ds) { return ds->count; }

void rsv_dataset_origin(const rsv_dataset *ds, double origin[3])
{
    memcpy(origin, ds->origin, 3 * sizeof(double));
}

void rsv_dataset_columns(const rsv_dataset *ds, const float **x, const float **y, const float **z,
                         const float **intensity)
{
    if (x)
        *x = ds->x;
    if (y)
        *y = ds->y;
    if (z)
        *z = ds->z;
    if (intensity)
        *intensity = ds->intensity;
}

void rsv_dataset_bounds(const rsv_dataset *ds, double lo[3], double hi[3])
{
    for (int a = 0; a < 3; a++) {
        lo[a] = ds->count ? ds->lo[a] : 0.0;
        hi[a] = ds->count ? ds->hi[a] : 0.0;
    }
}

void rsv_dataset_intensity_range(const rsv_dataset *ds, double *min, double *max)
{
    if (min)
        *min = ds->count ? ds->i_min : 0.0;
    if (max)
        *max = ds->count ? ds->i_max : 0.0;
}

int rsv_dataset_has_frames(const rsv_dataset *ds) { return ds->count > 0 && ds->frames_known; }

int32_t rsv_dataset_frame(const rsv_dataset *ds, size_t i)
{
    if (!rsv_dataset_has_frames(ds) || i >= ds->count)
        return -1;
    size_t lo = 0, hi = ds->run_count; /* the last run with run_start <= i */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (ds->run_start[mid] <= i)
            lo = mid;
        else
            hi = mid;
    }
    return ds->run_frame[lo];
}

const char *rsv_dataset_units(const rsv_dataset *ds) { return ds->units; }

const char *rsv_dataset_source(const rsv_dataset *ds) { return ds->source; }

void rsv_dataset_report(const rsv_dataset *ds, rsv_load_report *report) { *report = ds->report; }

size_t rsv_dataset_memory(const rsv_dataset *ds)
{
    size_t bytes = ds->run_capacity * (sizeof(int32_t) + sizeof(size_t));
    if (!ds->borrowed)
        bytes += ds->capacity * 4 * sizeof(float);
    return bytes;
}

/* The bounds and intensity range of the kept samples, from scratch. */
void rsv__dataset_update_ranges(rsv_dataset *ds)
{
    ds->i_min = INFINITY;
    ds->i_max = -INFINITY;
    for (int a = 0; a < 3; a++) {
        ds->lo[a] = INFINITY;
        ds->hi[a] = -INFINITY;
    }
    const float *c3[3] = {ds->x, ds->y, ds->z};
    for (size_t i = 0; i < ds->count; i++) {
        for (int a = 0; a < 3; a++) {
            double v = ds->origin[a] + c3[a][i];
            ds->lo[a] = v < ds->lo[a] ? v : ds->lo[a];
            ds->hi[a] = v > ds->hi[a] ? v : ds->hi[a];
        }
        ds->i_min = ds->intensity[i] < ds->i_min ? ds->intensity[i] : ds->i_min;
        ds->i_max = ds->intensity[i] > ds->i_max ? ds->intensity[i] : ds->i_max;
    }
}

size_t rsv__dataset_select(rsv_dataset *dst, const rsv_dataset *src, const unsigned char *drop,
                           double threshold)
{
    const int frames = rsv_dataset_has_frames(src);
    const size_t count = src->count, runs = src->run_count;
    size_t k = 0, r = 0, kept_runs = 0;
    for (size_t i = 0; i < count; i++) {
        while (frames && r + 1 < runs && src->run_start[r + 1] <= i)
            r++; /* the run of sample i: a cursor, never a search */
        if ((drop && drop[i]) || !(src->intensity[i] >= threshold))
            continue;
        dst->x[k] = src->x[i];
        dst->y[k] = src->y[i];
        dst->z[k] = src->z[i];
        dst->intensity[k] = src->intensity[i];
        /* in place, the new run kept_runs <= r: what is overwritten was read already */
        const int32_t frame = frames ? src->run_frame[r] : 0;
        if (frames && (kept_runs == 0 || dst->run_frame[kept_runs - 1] != frame)) {
            dst->run_frame[kept_runs] = frame;
            dst->run_start[kept_runs++] = k;
        }
        k++;
    }
    dst->run_count = kept_runs;
    dst->frames_known = frames;
    dst->count = k;
    rsv__dataset_update_ranges(dst);
    return k;
}

rsv_status rsv_dataset_threshold(rsv_dataset *ds, double threshold)
{
    rsv__error_clear(&ds->err);
    RSV__FAIL_IF(isnan(threshold), &ds->err, RSV_ERR_ARGUMENT, "the threshold is NaN");
    RSV__FAIL_IF(ds->borrowed, &ds->err, RSV_ERR_ARGUMENT,
                 "cannot filter a dataset that borrows the caller's arrays");
    size_t removed = 0;
    for (size_t i = 0; i < ds->count; i++)
        removed += ds->intensity[i] < threshold;
    if (removed == 0)
        return RSV_OK;
    rsv__dataset_select(ds, ds, NULL, threshold);
    ds->report.dropped_threshold += removed;
    ds->report.kept -= removed;
    if (threshold > ds->options.threshold)
        ds->options.threshold = threshold;
    return RSV_OK;
}
