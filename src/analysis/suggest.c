/* suggest.c — the settings a careful user would pick, chosen from the data (rsv_dataset_suggest;
 * the rules and why: docs/suggest.md). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/select.h"
#include "../index/cell_grid.h"
#include "../io/dataset.h"
#include "analysis.h"

#define EXAMINED_MAX ((size_t)1 << 20) /* intensities the background is measured on */
#define BACKGROUND_SIGMAS 3.0          /* the threshold: background + 3 sigma */
#define MAD_TO_SIGMA 1.4826            /* sigma of a normal distribution from its MAD */
#define BRIGHT_SAMPLES 40000           /* the spacing is probed among the brightest 40,000 */
#define SPACING_PROBES 4000
#define LARGE_SET ((size_t)1 << 24)     /* samples above which 1000 probes are enough */
#define BOUNDS_TAIL 0.005               /* robust bounds: 0.5 % of the signal cut at each end */
#define CHORD_SAMPLES ((size_t)1 << 22) /* signal samples the feature size is measured on */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The k-th smallest of v[0..n) (v is reordered). */
static double kth(float *v, size_t n, size_t k)
{
    rsv__select_kth(v, 0, n - 1, k < n ? k : n - 1);
    return v[k < n ? k : n - 1];
}

/* Background level and spread of n intensities (reordered): the median, and the larger of
 * the MAD's sigma and, for counts, Poisson's sqrt(level). */
static void background_of(float *v, size_t n, double *level, double *sigma)
{
    int counts = 1;
    for (size_t i = 0; i < n && counts; i++)
        counts = v[i] == floorf(v[i]);
    const double m = kth(v, n, n / 2);
    for (size_t i = 0; i < n; i++)
        v[i] = fabsf(v[i] - (float)m);
    const double mad = MAD_TO_SIGMA * kth(v, n, n / 2);
    const double poisson = counts ? sqrt(m > 1 ? m : 1) : 0;
    *level = m;
    *sigma = mad > poisson ? mad : poisson;
}

/* The frames' background levels: the lowest and highest per-frame median (over at most
 * EXAMINED_MAX intensities a frame). */
static void frame_levels(const rsv_dataset *ds, float *scratch, double range[2])
{
    range[0] = INFINITY;
    range[1] = -INFINITY;
    for (size_t r = 0; r < ds->run_count; r++) {
        const size_t a = ds->run_start[r],
                     b = r + 1 < ds->run_count ? ds->run_start[r + 1] : ds->count;
        const size_t stride = (b - a + EXAMINED_MAX - 1) / EXAMINED_MAX;
        size_t n = 0;
        for (size_t i = a; i < b; i += stride ? stride : 1)
            scratch[n++] = ds->intensity[i];
        if (n == 0)
            continue;
        const double m = kth(scratch, n, n / 2);
        range[0] = m < range[0] ? m : range[0];
        range[1] = m > range[1] ? m : range[1];
    }
}

static int compare_u64(const void *a, const void *b)
{
    const uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static int has_key(const uint64_t *k, size_t n, uint64_t key)
{
    return bsearch(&key, k, n, sizeof *k, compare_u64) != NULL;
}

/* The mean chord of the signal: the space within cells of side `cell` that hold a signal
 * sample, by Cauchy's formula 4 V / S (V its volume, S its surface, both counted in cell
 * faces). A ray that meets a feature of the signal crosses this length of it on average.
 * On more than CHORD_SAMPLES signal samples a strided subset is used, with cells widened so
 * that they hold as many samples. 0 if there is no signal. */
static rsv_status mean_chord(rsv_dataset *ds, double threshold, size_t signal, double cell,
                             double *chord)
{
    *chord = 0;
    if (signal == 0 || !(cell > 0))
        return RSV_OK;
    const size_t stride = (signal + CHORD_SAMPLES - 1) / CHORD_SAMPLES;
    cell *= cbrt((double)stride);
    const size_t m = (signal + stride - 1) / stride;
    uint64_t *key = malloc(m * sizeof *key);
    RSV__FAIL_IF(!key, &ds->err, RSV_ERR_NOMEM, "out of memory for %zu cells", m);
    const float *c3[3] = {ds->x, ds->y, ds->z};
    size_t k = 0;
    for (size_t i = 0, seen = 0; i < ds->count && k < m; i++) {
        if (!(ds->intensity[i] >= threshold) || seen++ % stride)
            continue;
        uint64_t code = 0;
        for (int a = 0; a < 3; a++) {
            const double u = floor((ds->origin[a] + c3[a][i] - ds->lo[a]) / cell) + 1;
            code = code << 21 | (uint64_t)(u < 0 ? 0 : u > 2097150 ? 2097150 : u);
        }
        key[k++] = code;
    }
    qsort(key, k, sizeof *key, compare_u64);
    size_t v = 0;
    for (size_t i = 0; i < k; i++)
        if (v == 0 || key[i] != key[v - 1])
            key[v++] = key[i];
    size_t faces = 0;
    static const uint64_t unit[3] = {(uint64_t)1 << 42, (uint64_t)1 << 21, 1};
    for (size_t i = 0; i < v; i++)
        for (int a = 0; a < 3; a++)
            faces += !has_key(key, v, key[i] + unit[a]) + !has_key(key, v, key[i] - unit[a]);
    free(key);
    *chord = faces ? 4.0 * cell * (double)v / (double)faces : 0;
    return RSV_OK;
}

rsv_status rsv_dataset_suggest(rsv_dataset *ds, int threads, rsv_suggestion *out)
{
    return rsv_dataset_suggest_parts(ds, threads, RSV_SUGGEST_ALL, 0, out);
}

/* 3. the spacing where the signal is brightest (inside spots, rods and fringes, where the
 * detector's pixel lattice is complete), against every sample: isolated noise pixels above
 * the threshold, and the threshold itself, hardly move it */
static rsv_status spacing_where_bright(rsv_dataset *ds, int threads, double floor_level,
                                       rsv_suggestion *out)
{
    const size_t n = ds->count;
    size_t bright = 0;
    for (size_t i = 0; i < n; i++)
        bright += ds->intensity[i] >= out->bright;
    /* probes spread over a large data set need most of it near them: fewer there */
    const size_t want = n > LARGE_SET ? SPACING_PROBES / 4 : SPACING_PROBES;
    const size_t probes = bright < want ? bright : want;
    size_t *chosen = malloc((probes ? probes : 1) * sizeof *chosen);
    RSV__FAIL_IF(!chosen, &ds->err, RSV_ERR_NOMEM, "out of memory for %zu probes", probes);
    for (size_t i = 0, seen = 0, k = 0; i < n && k < probes; i++)
        if (ds->intensity[i] >= out->bright) {
            if (seen * probes / bright == k) /* evenly spread over the bright samples */
                chosen[k++] = i;
            seen++;
        }
    rsv_status st = rsv__spacing_at(ds, chosen, probes, floor_level, threads, &out->spacing);
    free(chosen);
    RSV__TRY(st);
    out->radius = out->spacing.suggested_radius;
    out->step = out->spacing.suggested_step;
    return RSV_OK;
}

rsv_status rsv_dataset_suggest_parts(rsv_dataset *ds, int threads, unsigned parts, double radius,
                                     rsv_suggestion *out)
{
    rsv__error_clear(&ds->err);
    memset(out, 0, sizeof *out);
    const double t0 = now();
    const size_t n = ds->count;
    RSV__FAIL_IF(n < 2, &ds->err, RSV_ERR_EMPTY,
                 "choosing settings needs at least 2 samples (the dataset has %zu)", n);
    RSV__FAIL_IF(!(parts & RSV_SUGGEST_SPACING) && (parts & ~RSV_SUGGEST_SPACING) &&
                     !(radius > 0 && isfinite(radius)),
                 &ds->err, RSV_ERR_ARGUMENT,
                 "the analysis without the spacing needs the radius in use (> 0), not %g", radius);
    const size_t stride = (n + EXAMINED_MAX - 1) / EXAMINED_MAX, m = (n + stride - 1) / stride;
    float *v = malloc(m * sizeof *v);
    RSV__FAIL_IF(!v, &ds->err, RSV_ERR_NOMEM, "out of memory for %zu intensities", m);

    /* 1. the background: level, spread, and the threshold above it */
    for (size_t i = 0, k = 0; k < m; i += stride, k++)
        v[k] = ds->intensity[i];
    background_of(v, m, &out->background, &out->background_sigma);
    out->examined = m;
    out->frame_background[0] = out->frame_background[1] = out->background;
    if (ds->frames_known && ds->run_count > 1)
        frame_levels(ds, v, out->frame_background);
    double threshold = out->background + BACKGROUND_SIGMAS * out->background_sigma;

    /* 2. the signal: the examined samples at or above the threshold; if too few are (no
     * background to remove), all of them */
    size_t s = 0;
    for (size_t i = 0, k = 0; k < m; i += stride, k++)
        if (ds->intensity[i] >= threshold)
            v[s++] = ds->intensity[i];
    if (s < 2) {
        threshold = ds->i_min;
        s = 0;
        for (size_t i = 0, k = 0; k < m; i += stride, k++)
            v[s++] = ds->intensity[i];
    }
    out->threshold = threshold;
    /* the bright part: the BRIGHT_SAMPLES brightest samples (half of them in a small data
     * set), a level that a threshold below it does not move */
    const double top = fmin((double)BRIGHT_SAMPLES, 0.5 * (double)n) / (double)n;
    for (size_t i = 0, k = 0; k < m; i += stride, k++)
        v[k] = ds->intensity[i];
    out->bright = kth(v, m, (size_t)((1 - top) * (double)(m - 1)));
    /* ... and never below the signal: the load's threshold if it cut the data (the
     * background's estimate is then biased, and its threshold would move with the user's),
     * else the one chosen here */
    const double floor_level = ds->options.threshold > 0 ? ds->options.threshold : threshold;
    if (!(out->bright >= floor_level))
        out->bright = floor_level;
    free(v);

    size_t signal = 0;
    for (size_t i = 0; i < n; i++)
        signal += ds->intensity[i] >= threshold;
    out->signal = signal;
    out->parts = parts & RSV_SUGGEST_ALL;
    if (parts & RSV_SUGGEST_SPACING)
        RSV__TRY(spacing_where_bright(ds, threads, floor_level, out));
    else
        out->radius = radius; /* the caller's: the cells and the widening below use it */

    /* 4. the transfer function: from the top of the background to the maximum */
    out->tf_low = threshold > 1 ? threshold : 1;
    out->tf_high = ds->i_max;
    if (!(out->tf_low < out->tf_high))
        out->tf_low = 1;

    /* the opacity: a ray through a typical feature of the signal at value u gathers sqrt(u),
     * whether features are a few steps across (sparse spots) or hundreds (a dense peak) */
    if (parts & RSV_SUGGEST_FEATURES)
        RSV__TRY(mean_chord(ds, threshold, signal, 2 * out->radius, &out->feature_size));
    out->feature_steps = out->step > 0 ? out->feature_size / out->step : 1;
    out->feature_steps = out->feature_steps < 1                        ? 1
                         : out->feature_steps > RSV__FEATURE_STEPS_MAX ? RSV__FEATURE_STEPS_MAX
                                                                       : out->feature_steps;

    /* 5. the camera frames the signal: its robust bounds, widened by the radius */
    if (!(parts & RSV_SUGGEST_BOUNDS)) {
        for (int a = 0; a < 3; a++) {
            out->lo[a] = ds->lo[a];
            out->hi[a] = ds->hi[a];
        }
        out->seconds = now() - t0;
        return RSV_OK;
    }
    const size_t sstride = (signal + EXAMINED_MAX - 1) / EXAMINED_MAX;
    const size_t sm = signal ? (signal + sstride - 1) / sstride : 0;
    float *c = sm ? malloc(3 * sm * sizeof *c) : NULL;
    RSV__FAIL_IF(sm && !c, &ds->err, RSV_ERR_NOMEM, "out of memory for %zu coordinates", sm);
    size_t k = 0; /* one pass: every sstride-th signal sample's x, y and z */
    for (size_t i = 0, seen = 0; i < n && k < sm; i++)
        if (ds->intensity[i] >= threshold && seen++ % sstride == 0) {
            c[k] = ds->x[i];
            c[sm + k] = ds->y[i];
            c[2 * sm + k] = ds->z[i];
            k++;
        }
    for (int a = 0; a < 3; a++) {
        if (k == 0) {
            out->lo[a] = ds->lo[a];
            out->hi[a] = ds->hi[a];
            continue;
        }
        float *ca = c + (size_t)a * sm;
        const double lo = ds->origin[a] + kth(ca, k, (size_t)(BOUNDS_TAIL * (double)(k - 1)));
        const double hi = ds->origin[a] + kth(ca, k, (size_t)((1 - BOUNDS_TAIL) * (double)(k - 1)));
        out->lo[a] = fmax(ds->lo[a], lo - out->radius);
        out->hi[a] = fmin(ds->hi[a], hi + out->radius);
    }
    free(c);
    out->seconds = now() - t0;
    return RSV_OK;
}
