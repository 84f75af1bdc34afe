/* dataset.c — the kept samples: structure-of-arrays storage, filtering of batches, frames. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "dataset_internal.h"

void rsv_load_options_init(rsv_load_options *options)
{
    options->threshold = 0.0;
    options->batch_size = 10000000;
    options->keep_frames = 1;
    options->units = RSV_UNITS_FILE;
    options->columns[0] = '\0';
}

rsv_q_units rsv_q_units_parse(const char *name)
{
    char k[64];
    size_t n = 0;
    for (const unsigned char *p = (const unsigned char *)name; p && *p && n + 4 < sizeof k; p++) {
        if (*p == ' ' || *p == '_' || *p == '(' || *p == ')')
            continue;
        if (p[0] == 0xC3 && (p[1] == 0xA5 || p[1] == 0x85)) { /* å, Å */
            k[n++] = 'a';
            p++;
        } else if (p[0] == 0xE2 && p[1] == 0x81 && p[2] == 0xBB) { /* superscript minus */
            k[n++] = '-';
            p += 2;
        } else if (p[0] == 0xC2 && p[1] == 0xB9) { /* superscript one */
            k[n++] = '1';
            p++;
        } else {
            k[n++] = (char)(*p >= 'A' && *p <= 'Z' ? *p - 'A' + 'a' : *p);
        }
    }
    k[n] = '\0';
    static const char *const angstrom[] = {"1/angstrom", "1/angstroms", "1/a", "1/ang",
                                           "angstrom^-1", "angstrom-1", "angstroms^-1", "a^-1",
                                           "a-1", "ang^-1", "ang-1", "inverseangstrom",
                                           "reciprocalangstrom", "angstrom**-1", "a**-1", NULL};
    static const char *const nm[] = {"1/nm", "1/nanometer", "1/nanometers", "1/nanometre",
                                     "nm^-1", "nm-1", "nanometer^-1", "nanometre^-1",
                                     "inversenanometer", "reciprocalnanometer", "nm**-1", NULL};
    for (int i = 0; angstrom[i]; i++)
        if (strcmp(k, angstrom[i]) == 0)
            return RSV_UNITS_ANGSTROM;
    for (int i = 0; nm[i]; i++)
        if (strcmp(k, nm[i]) == 0)
            return RSV_UNITS_NM;
    return RSV_UNITS_FILE;
}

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

static rsv_status check_options(rsv_dataset *ds)
{
    RSV__FAIL_IF(ds->options.batch_size == 0, &ds->err, RSV_ERR_ARGUMENT,
                 "BATCH_SIZE must be at least 1");
    RSV__FAIL_IF(ds->options.batch_size > ((size_t)1 << 34), &ds->err, RSV_ERR_ARGUMENT,
                 "BATCH_SIZE %zu is too large (at most 17179869184 samples)",
                 ds->options.batch_size);
    RSV__FAIL_IF(isnan(ds->options.threshold), &ds->err, RSV_ERR_ARGUMENT,
                 "FILTERING_THRESHOLD is not a number");
    RSV__FAIL_IF(ds->options.units < RSV_UNITS_FILE || ds->options.units > RSV_UNITS_NM, &ds->err,
                 RSV_ERR_ARGUMENT, "unknown units of Q (%d)", (int)ds->options.units);
    RSV__FAIL_IF(!memchr(ds->options.columns, '\0', sizeof ds->options.columns), &ds->err,
                 RSV_ERR_ARGUMENT, "the columns' choice is not a string");
    return rsv__columns_parse(ds->options.columns, &ds->columns, &ds->err);
}

rsv_status rsv_load_options_check(const rsv_load_options *options, char *error, size_t size)
{
    rsv_dataset probe = {0};
    probe.options = *options;
    const rsv_status st = check_options(&probe);
    if (error && size)
        snprintf(error, size, "%s", st == RSV_OK ? "" : probe.err.message);
    return st;
}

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

static rsv_status push_run(rsv_dataset *ds, int32_t frame, size_t start)
{
    if (ds->run_count == ds->run_capacity) {
        size_t cap = ds->run_capacity ? 2 * ds->run_capacity : 64;
        int32_t *f = realloc(ds->run_frame, cap * sizeof *f);
        if (f)
            ds->run_frame = f;
        size_t *s = realloc(ds->run_start, cap * sizeof *s);
        if (s)
            ds->run_start = s;
        RSV__FAIL_IF(!f || !s, &ds->err, RSV_ERR_NOMEM, "out of memory for frame indices");
        ds->run_capacity = cap;
    }
    ds->run_frame[ds->run_count] = frame;
    ds->run_start[ds->run_count] = start;
    ds->run_count++;
    return RSV_OK;
}

/* The bounds and intensity range of the kept samples, from scratch. */
static void update_ranges(rsv_dataset *ds)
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
static int below_threshold(double v, double threshold) { return value_is_finite(v) && v < threshold; }

size_t rsv__dataset_kept_bounds(const rsv_dataset *ds, size_t n, size_t stride, const double *qx,
                                const double *qy, const double *qz, const double *in,
                                double lo[3], double hi[3], size_t *nonfinite)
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

rsv_status rsv__dataset_append_batch(rsv_dataset *ds, size_t n, size_t stride,
                                     const double *qx, const double *qy, const double *qz,
                                     const double *in, const int32_t *frame)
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
        if (ds->frames_known && (ds->run_count == 0 || ds->run_frame[ds->run_count - 1] != frame[i]))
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
static void shrink_to_fit(rsv_dataset *ds)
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
    RSV__TRY(check_options(ds));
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
        RSV__FAIL_IF(!sample_is_finite(x[i], y[i], z[i], intensity[i]), &ds->err,
                     RSV_ERR_ARGUMENT, "rsv_dataset_share_f32: sample %zu is not finite", i);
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
    RSV__FAIL_IF(isnan(threshold), &ds->err, RSV_ERR_ARGUMENT, "rsv_dataset_copy: the threshold is NaN");
    size_t kept = 0;
    for (size_t i = 0; i < src->count; i++)
        kept += src->intensity[i] >= threshold;
    RSV__FAIL_IF(kept == 0, &ds->err, RSV_ERR_EMPTY, "no sample has I >= %g (of %zu in %s)",
                 threshold, src->count, src->source);
    RSV__TRY(reserve_samples(ds, kept));
    ds->run_count = 0;
    const int frames = rsv_dataset_has_frames(src);
    size_t k = 0;
    for (size_t i = 0; i < src->count; i++) {
        if (!(src->intensity[i] >= threshold))
            continue;
        ds->x[k] = src->x[i];
        ds->y[k] = src->y[i];
        ds->z[k] = src->z[i];
        ds->intensity[k] = src->intensity[i];
        const int32_t frame = frames ? rsv_dataset_frame(src, i) : 0;
        if (frames && (ds->run_count == 0 || ds->run_frame[ds->run_count - 1] != frame)) {
            const rsv_status st = push_run(ds, frame, k);
            if (st != RSV_OK) {
                ds->run_count = 0; /* empty again, as on any failure */
                return st;
            }
        }
        k++;
    }
    memcpy(ds->origin, src->origin, sizeof ds->origin);
    ds->origin_set = 1;
    ds->count = k;
    ds->frames_known = frames;
    update_ranges(ds);
    ds->options.threshold = threshold > src->options.threshold ? threshold : src->options.threshold;
    memcpy(ds->units, src->units, sizeof ds->units);
    memcpy(ds->source, src->source, sizeof ds->source);
    memset(&ds->report, 0, sizeof ds->report);
    ds->report.read = src->count;
    ds->report.kept = k;
    ds->report.dropped_threshold = src->count - k;
    return RSV_OK;
}

/* Text files by extension; everything else is tried as HDF5. */
static int has_text_extension(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return 0;
    static const char *const text_ext[] = {".csv", ".txt", ".xyz", ".dat", ".tsv"};
    for (size_t i = 0; i < sizeof text_ext / sizeof *text_ext; i++)
        if (strcasecmp(dot, text_ext[i]) == 0)
            return 1;
    return 0;
}

rsv_status rsv_dataset_load(rsv_dataset *ds, const char *path)
{
    rsv__error_clear(&ds->err);
    RSV__FAIL_IF(!path || !*path, &ds->err, RSV_ERR_ARGUMENT, "no input file named");
    RSV__TRY(check_options(ds));
    RSV__FAIL_IF(ds->borrowed, &ds->err, RSV_ERR_ARGUMENT,
                 "cannot load into a dataset that borrows the caller's arrays");

    /* "FILE.h5:/object" names an object, unless the whole string is an existing file. */
    char file[4096];
    const char *object = NULL;
    RSV__FAIL_IF(strlen(path) >= sizeof file, &ds->err, RSV_ERR_ARGUMENT,
                 "input path is too long (%zu characters)", strlen(path));
    strcpy(file, path);
    FILE *probe = fopen(path, "rb");
    if (probe) {
        fclose(probe);
    } else {
        char *sep = strstr(file, ":/");
        for (char *next = sep; next; next = strstr(next + 1, ":/"))
            sep = next;
        if (sep) {
            *sep = '\0';
            object = path + (sep - file) + 1;
        } else if ((sep = strrchr(file, ':')) && sep[1]) {
            /* "FILE.h5:entry/data": an object path without its leading '/' */
            *sep = '\0';
            struct stat whole;
            RSV__FAIL_IF(!has_text_extension(file) && stat(file, &whole) == 0 && S_ISREG(whole.st_mode),
                         &ds->err, RSV_ERR_ARGUMENT,
                         "%s: no such file; %s is one: an object in it is named from its root, "
                         "as %s:/%s",
                         path, file, file, sep + 1);
            *sep = ':';
        }
    }

    struct stat kind;
    if (stat(file, &kind) == 0) {
        RSV__FAIL_IF(S_ISDIR(kind.st_mode), &ds->err, RSV_ERR_ARGUMENT,
                     "%s: is a directory, not a data file: name a file in it (or give the "
                     "directory as DEFAULT_FOLDER in a config to read every data file in it)",
                     file);
        /* HDF5 seeks: a pipe or a device is read as text only */
        RSV__FAIL_IF(!S_ISREG(kind.st_mode) && (object || !has_text_extension(file)), &ds->err,
                     RSV_ERR_ARGUMENT, "%s: not a regular file (a %s): HDF5 input must be a file",
                     file, S_ISCHR(kind.st_mode) ? "character device" : S_ISFIFO(kind.st_mode) ? "pipe"
                                                 : S_ISBLK(kind.st_mode) ? "block device" : "socket");
    }

    rsv__dataset_mark mark;
    rsv__dataset_mark_take(ds, &mark);
    double t0 = rsv__now();
    rsv_status st;
    if (!object && has_text_extension(file))
        st = rsv__load_text(ds, file);
    else
        st = rsv__load_hdf5(ds, file, object);
    if (st == RSV_OK && ds->count == mark.count && ds->report.read > mark.report.read) {
        rsv_load_report r = ds->report;
        st = rsv__fail(&ds->err, RSV_ERR_EMPTY,
                       "%s: no sample left after filtering (read %llu: %llu below threshold %g, "
                       "%llu NaN/Inf)",
                       path, (unsigned long long)(r.read - mark.report.read),
                       (unsigned long long)(r.dropped_threshold - mark.report.dropped_threshold),
                       ds->options.threshold,
                       (unsigned long long)(r.dropped_nonfinite - mark.report.dropped_nonfinite));
    } else if (st == RSV_OK && ds->report.read == mark.report.read) {
        st = rsv__fail(&ds->err, RSV_ERR_EMPTY, "%s: the input holds no samples", path);
    }
    if (st != RSV_OK) {
        rsv__dataset_rollback(ds, &mark);
        return st;
    }
    ds->report.seconds += rsv__now() - t0;
    shrink_to_fit(ds);
    return RSV_OK;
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

/* Rebuilds bounds, intensity range and frame runs after samples were removed. */
rsv_status rsv__dataset_compact(rsv_dataset *ds, const unsigned char *drop)
{
    int32_t *frames = NULL;
    if (ds->frames_known) {
        frames = malloc(ds->count * sizeof *frames);
        RSV__FAIL_IF(!frames, &ds->err, RSV_ERR_NOMEM, "out of memory for frame indices");
        for (size_t i = 0; i < ds->count; i++)
            frames[i] = rsv_dataset_frame(ds, i);
    }
    size_t k = 0;
    ds->run_count = 0;
    for (size_t i = 0; i < ds->count; i++) {
        if (drop[i])
            continue;
        ds->x[k] = ds->x[i];
        ds->y[k] = ds->y[i];
        ds->z[k] = ds->z[i];
        ds->intensity[k] = ds->intensity[i];
        if (frames) {
            frames[k] = frames[i];
            if (ds->run_count == 0 || ds->run_frame[ds->run_count - 1] != frames[k]) {
                ds->run_frame[ds->run_count] = frames[k]; /* never more runs than before */
                ds->run_start[ds->run_count++] = k;
            }
        }
        k++;
    }
    free(frames);
    ds->count = k;
    update_ranges(ds);
    return RSV_OK;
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
    unsigned char *drop = malloc(ds->count);
    RSV__FAIL_IF(!drop, &ds->err, RSV_ERR_NOMEM, "out of memory for the threshold");
    for (size_t i = 0; i < ds->count; i++)
        drop[i] = ds->intensity[i] < threshold;
    rsv_status st = rsv__dataset_compact(ds, drop);
    free(drop);
    if (st == RSV_OK) {
        ds->report.dropped_threshold += removed;
        ds->report.kept -= removed;
        if (threshold > ds->options.threshold)
            ds->options.threshold = threshold;
    }
    return st;
}
