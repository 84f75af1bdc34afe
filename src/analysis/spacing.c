/* spacing.c — the sample spacing within and between detector layers, and a suggested
 * interpolation radius and ray step (rsv info). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../core/big_alloc.h"
#include "../index/knn.h"
#include "../io/dataset.h"
#include "analysis.h"

#define LATTICE_NEIGHBOURS 16
#define SEARCH_CELLS 24      /* neighbours farther than this many cells do not count */
#define PILOT_CELLS 8        /* over chosen probes: in the pilot pass, this many */
#define CHOSEN_CELLS 12      /* and then this many (a layer spacing up to 24 in-layer ones) */
#define OFF_LINE_COS 0.8     /* |cos| to the first lattice vector below this: off its line */
#define OUT_OF_LAYER_COS 0.6 /* |cos| to the layer normal at least this: off the layer */

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Median of the finite entries (sorted in place); NAN if none. */
static double median_finite(double *v, size_t n)
{
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(v[i]))
            v[m++] = v[i];
    if (m == 0)
        return NAN;
    qsort(v, m, sizeof *v, compare_double);
    return m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
}

/* The i-th probe: a deterministic, well spread sample index. */
static size_t probe_index(size_t i, size_t probes, size_t n)
{
    if (probes >= n)
        return i;
    uint64_t h = (uint64_t)i * 0x9E3779B97F4A7C15ull;
    h ^= h >> 31;
    return (size_t)(((double)i + (double)(h % 1000) / 1000.0) * (double)n / (double)probes) % n;
}

typedef struct probe_filter {
    const int32_t *frame_of; /* frame of each sample (frames method) */
    const float *v;          /* intensities, and the least a sample of the next layer needs */
    double signal;
    int32_t frame;    /* the probe's frame */
    int same_frame;   /* 1: accept the probe's frame; 0: accept frame +-1 */
    double normal[3]; /* k-NN method: accept offsets along the layer normal */
} probe_filter;

static int accept_frame(const void *ctx, size_t index, const double off[3])
{
    (void)off;
    const probe_filter *f = ctx;
    int32_t fr = f->frame_of[index];
    return f->same_frame ? fr == f->frame
                         : (fr == f->frame - 1 || fr == f->frame + 1) && f->v[index] >= f->signal;
}

static int accept_out_of_layer(const void *ctx, size_t index, const double off[3])
{
    const probe_filter *f = ctx;
    if (!(f->v[index] >= f->signal))
        return 0;
    double d = sqrt(off[0] * off[0] + off[1] * off[1] + off[2] * off[2]);
    double c = off[0] * f->normal[0] + off[1] * f->normal[1] + off[2] * f->normal[2];
    return d > 0 && fabs(c) >= OUT_OF_LAYER_COS * d;
}

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Without frame indices the local sampling is read as a distorted lattice: the nearest
 * neighbour gives the first lattice vector, the nearest one off its line the second, the
 * nearest one off their plane the third. Detector pixels are square, so two of the three
 * spacings (the in-layer ones) are alike; the odd one out is the spacing between layers. */
static void lattice_spacing(const rsv__index *g, const double q[3], size_t self, double reach,
                            const float *v, double signal, double *in_layer, double *between)
{
    rsv__knn_result nb[LATTICE_NEIGHBOURS];
    int found = rsv__knn_query(g, q, self, LATTICE_NEIGHBOURS, reach, NULL, NULL, nb);
    *in_layer = *between = NAN;
    if (found < 1)
        return;
    const double s1 = sqrt(nb[0].dist2);
    *in_layer = *between = s1;
    if (s1 <= 0)
        return;
    double v1[3] = {nb[0].off[0] / s1, nb[0].off[1] / s1, nb[0].off[2] / s1};
    int second = -1;
    for (int i = 1; i < found && second < 0; i++)
        if (nb[i].dist2 > 0 && fabs(dot3(nb[i].off, v1)) < OFF_LINE_COS * sqrt(nb[i].dist2))
            second = i;
    if (second < 0)
        return; /* a line of samples: no layer structure to read */
    const double s2 = sqrt(nb[second].dist2);
    const double *v2 = nb[second].off;
    probe_filter f = {.v = v, .signal = signal};
    f.normal[0] = v1[1] * v2[2] - v1[2] * v2[1];
    f.normal[1] = v1[2] * v2[0] - v1[0] * v2[2];
    f.normal[2] = v1[0] * v2[1] - v1[1] * v2[0];
    double nn = sqrt(dot3(f.normal, f.normal));
    for (int a = 0; a < 3; a++)
        f.normal[a] /= nn;
    rsv__knn_result third;
    if (rsv__knn_query(g, q, self, 1, reach, accept_out_of_layer, &f, &third) != 1) {
        *in_layer = *between = s1; /* a single layer */
        return;
    }
    const double s3 = sqrt(third.dist2);
    if (s2 / s1 <= s3 / s2) { /* s1 ~ s2: they are the layer */
        *in_layer = s1;
        *between = s3;
    } else { /* s2 ~ s3: the nearest neighbour is in the next layer */
        *in_layer = s2;
        *between = s1;
    }
}

/* The samples the index is built over: the dataset's, or (for probes chosen in one part of
 * it) those near the probes, numbered anew (frame_of in that numbering). */
typedef struct spacing_set {
    const float *x, *y, *z, *v;
    const int32_t *frame_of; /* NULL: frames unknown */
    size_t n;
    double reach;  /* neighbours farther than this do not count */
    double signal; /* the next layer's samples count from this intensity (-inf: all) */
} spacing_set;

/* Nearest-neighbour distances of probe s (in the set's numbering): within its layer and to
 * the next layer. */
static void probe_spacing(const rsv__index *g, const spacing_set *set, size_t s, double *in_layer,
                          double *between)
{
    const double q[3] = {set->x[s], set->y[s], set->z[s]};
    if (!set->frame_of) {
        lattice_spacing(g, q, s, set->reach, set->v, set->signal, in_layer, between);
        return;
    }
    probe_filter f = {.frame_of = set->frame_of,
                      .v = set->v,
                      .signal = set->signal,
                      .frame = set->frame_of[s]};
    rsv__knn_result nb;
    *in_layer = *between = NAN;
    f.same_frame = 1;
    if (rsv__knn_query(g, q, s, 1, set->reach, accept_frame, &f, &nb) == 1)
        *in_layer = sqrt(nb.dist2);
    f.same_frame = 0;
    if (rsv__knn_query(g, q, s, 1, set->reach, accept_frame, &f, &nb) == 1)
        *between = sqrt(nb.dist2);
}

/* An open-addressing set of coarse cells (keys never 0). */
typedef struct cell_set {
    uint64_t *key;
    size_t mask;
} cell_set;

static uint64_t cell_key(const float *x, const float *y, const float *z, size_t i, double side)
{
    const double c[3] = {floor(x[i] / side), floor(y[i] / side), floor(z[i] / side)};
    uint64_t k = 1;
    for (int a = 0; a < 3; a++) { /* 21 bits an axis, offset to stay positive; cells beyond
                                     2^20 from the origin share the edge cell (more samples
                                     kept, never fewer) */
        const double u = c[a] < -(1 << 20) + 1  ? 1
                         : c[a] > (1 << 20) - 2 ? (1 << 21) - 2
                                                : c[a] + (1 << 20);
        k = k << 21 | (uint64_t)u;
    }
    return k;
}

static size_t cell_slot(const cell_set *h, uint64_t k)
{
    uint64_t x = k * 0x9E3779B97F4A7C15ull;
    size_t i = (size_t)(x >> 17) & h->mask;
    while (h->key[i] && h->key[i] != k)
        i = (i + 1) & h->mask;
    return i;
}

/* The samples within `reach` (per axis) of a probe: those in a coarse cell of side reach
 * next to a probe's. Fills *set (owning x, y, z, frame_of) and moves probes[] into the new
 * numbering. */
static rsv_status near_probes(const rsv_dataset *ds, const int32_t *frame_of, size_t *probes,
                              size_t n_probes, double reach, spacing_set *set, rsv__error *err)
{
    cell_set h = {0};
    size_t slots = 64;
    while (slots < 4 * 27 * n_probes)
        slots *= 2;
    h.key = calloc(slots, sizeof *h.key);
    RSV__FAIL_IF(!h.key, err, RSV_ERR_NOMEM, "out of memory for %zu cells", slots);
    h.mask = slots - 1;
    for (size_t p = 0; p < n_probes; p++) {
        const uint64_t k = cell_key(ds->x, ds->y, ds->z, probes[p], reach);
        for (int dx = -1; dx <= 1; dx++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dz = -1; dz <= 1; dz++) {
                    const uint64_t nk = k + ((uint64_t)(int64_t)dx << 42) +
                                        ((uint64_t)(int64_t)dy << 21) + (uint64_t)(int64_t)dz;
                    h.key[cell_slot(&h, nk)] = nk;
                }
    }
    size_t m = 0;
    unsigned char *in = malloc(ds->count ? ds->count : 1);
    if (!in) {
        free(h.key);
        return rsv__fail(err, RSV_ERR_NOMEM, "out of memory for %zu samples", ds->count);
    }
    const long count = (long)ds->count;
#pragma omp parallel for schedule(static) reduction(+ : m) if (count >= 65536)
    for (long i = 0; i < count; i++) {
        const uint64_t k = cell_key(ds->x, ds->y, ds->z, (size_t)i, reach);
        in[i] = h.key[cell_slot(&h, k)] == k;
        m += in[i];
    }
    free(h.key);
    float *x = rsv__alloc_big(m * sizeof *x), *y = rsv__alloc_big(m * sizeof *y),
          *z = rsv__alloc_big(m * sizeof *z), *v = rsv__alloc_big(m * sizeof *v);
    int32_t *fr = frame_of ? rsv__alloc_big(m * sizeof *fr) : NULL;
    if (!x || !y || !z || !v || (frame_of && !fr)) {
        free(x), free(y), free(z), free(v), free(fr), free(in);
        return rsv__fail(err, RSV_ERR_NOMEM, "out of memory for %zu samples", m);
    }
    for (size_t i = 0, k = 0, p = 0; i < ds->count; i++) {
        if (!in[i])
            continue;
        x[k] = ds->x[i], y[k] = ds->y[i], z[k] = ds->z[i], v[k] = ds->intensity[i];
        if (fr)
            fr[k] = frame_of[i];
        while (p < n_probes && probes[p] == i) /* probes are ascending */
            probes[p++] = k;
        k++;
    }
    free(in);
    *set = (spacing_set){x, y, z, v, fr, m, reach, set->signal};
    return RSV_OK;
}

static void set_free(spacing_set *set, const rsv_dataset *ds)
{
    if (set->x != ds->x) {
        free((void *)set->x);
        free((void *)set->y);
        free((void *)set->z);
        free((void *)set->v);
        free((void *)set->frame_of);
    }
}

/* A first guess of the cell side: the mean spacing if the samples filled the box. */
static double initial_cell(const rsv_dataset *ds)
{
    double volume = 1, extent = 0;
    int flat = 0;
    for (int a = 0; a < 3; a++) {
        double e = ds->hi[a] - ds->lo[a];
        extent = e > extent ? e : extent;
        if (e > 0)
            volume *= e;
        else
            flat++;
    }
    if (extent <= 0)
        return 1.0;
    double dim = 3 - flat;
    return pow(volume / (double)ds->count, 1.0 / dim);
}

/* The radius and step of a measured spacing: every point between two layers should see a
 * sample (the farthest point is half a layer away and half an in-layer diagonal aside);
 * 20 % margin and at least 2 in-layer spacings. */
static void suggest_radius(rsv_spacing *out)
{
    const double a = out->in_layer;
    if (!isfinite(out->between_layer))
        out->between_layer = a;
    const double b = out->between_layer;
    const double cover = 1.2 * sqrt(0.25 * b * b + 0.5 * a * a);
    out->suggested_radius = 2 * a > cover ? 2 * a : cover;
    out->suggested_step = out->suggested_radius / 2;
}

rsv_status rsv__spacing_at(rsv_dataset *ds, const size_t *chosen, size_t probes, double signal,
                           int threads, rsv_spacing *out)
{
    RSV__FAIL_IF(ds->count < 2, &ds->err, RSV_ERR_EMPTY,
                 "spacing needs at least 2 samples (the dataset has %zu)", ds->count);
    if (probes == 0)
        probes = chosen ? 1 : 4000;
    if (!chosen && probes > ds->count)
        probes = ds->count;
#ifdef _OPENMP
    if (threads > 0)
        omp_set_num_threads(threads);
#else
    (void)threads;
#endif
    int32_t *frame_of = NULL;
    if (rsv_dataset_has_frames(ds)) {
        frame_of = rsv__alloc_big(ds->count * sizeof *frame_of);
        RSV__FAIL_IF(!frame_of, &ds->err, RSV_ERR_NOMEM, "out of memory for frame indices");
#pragma omp parallel for schedule(dynamic, 64)
        for (size_t r = 0; r < ds->run_count; r++) {
            size_t end = r + 1 < ds->run_count ? ds->run_start[r + 1] : ds->count;
            for (size_t i = ds->run_start[r]; i < end; i++)
                frame_of[i] = ds->run_frame[r];
        }
    }
    double *in_layer = malloc(probes * sizeof *in_layer);
    double *between = malloc(probes * sizeof *between);
    size_t *at = chosen ? malloc(probes * sizeof *at)
                        : NULL; /* the probes in the set's numbering */
    rsv__index g;
    rsv_status st = RSV_OK;
    if (!in_layer || !between || (chosen && !at))
        st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "out of memory for %zu probes", probes);
    /* Two passes: a pilot on a coarse grid measures the spacing, then the grid is rebuilt
     * with cells of about twice that, so a query visits few samples. Probes chosen in a part
     * of the data need only the samples within a query's reach of them. */
    double cell = initial_cell(ds);
    for (int pass = 0; pass < 2 && st == RSV_OK; pass++) {
        const long n_probe = pass == 0 ? (long)(probes < 200 ? probes : 200) : (long)probes;
        spacing_set set = {
            ds->x, ds->y, ds->z, ds->intensity, frame_of, ds->count, cell * SEARCH_CELLS, signal};
        if (chosen) { /* the pilot needs the nearest neighbours only: a shorter reach */
            for (long i = 0; i < n_probe; i++)
                at[i] = chosen[(size_t)i * probes / (size_t)n_probe];
            st = near_probes(ds, frame_of, at, (size_t)n_probe,
                             cell * (pass == 0 ? PILOT_CELLS : CHOSEN_CELLS), &set, &ds->err);
            if (st != RSV_OK)
                break;
        }
        /* cubic cells, with the dense table where it is small (its counting sort is the
         * fastest set-up) */
        st = rsv__index_build(&g, &ds->err, RSV_INDEX_GRID, set.n, set.x, set.y, set.z, NULL, cell,
                              cell, 1);
        if (st != RSV_OK) {
            set_free(&set, ds);
            break;
        }
#pragma omp parallel for schedule(dynamic, 16)
        for (long i = 0; i < n_probe; i++) {
            size_t s = chosen ? at[i] : probe_index((size_t)i, (size_t)n_probe, ds->count);
            probe_spacing(&g, &set, s, &in_layer[i], &between[i]);
        }
        rsv__index_free(&g);
        set_free(&set, ds);
        if (pass == 0) {
            double pilot = median_finite(in_layer, (size_t)n_probe);
            if (isfinite(pilot) && pilot > 0)
                cell = 2 * pilot;
        } else {
            out->in_layer = median_finite(in_layer, probes);
            out->between_layer = median_finite(between, probes);
        }
    }
    free(at);
    const int by_frames = frame_of != NULL;
    free(in_layer);
    free(between);
    free(frame_of);
    RSV__TRY(st);
    out->method = by_frames ? RSV_SPACING_FRAMES : RSV_SPACING_KNN;
    out->probes = probes;
    suggest_radius(out);
    return RSV_OK;
}

rsv_status rsv_dataset_spacing(rsv_dataset *ds, size_t probes, int threads, rsv_spacing *out)
{
    rsv__error_clear(&ds->err);
    return rsv__spacing_at(ds, NULL, probes, -INFINITY, threads, out);
}
