/* field.c — rsv_field: an index plus an interpolator over a dataset's samples. */
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../io/dataset.h"
#include "field.h"

#define RSV__FIELD_ROW_FINE 4 /* the grid cells' narrowing along x */

void rsv_field_params_init(rsv_field_params *p)
{
    memset(p, 0, sizeof *p);
    p->index = RSV_INDEX_GRID;
    p->method = RSV_INTERP_IDW;
    p->power = 1;
    p->aniso[0] = p->aniso[4] = p->aniso[8] = 1;
    p->kriging_max = 64;
}

rsv_field *rsv_field_create(void)
{
    rsv_field *f = calloc(1, sizeof(rsv_field));
    if (f && pthread_mutex_init(&f->device.lock, NULL) != 0) {
        free(f);
        return NULL;
    }
    return f;
}

/* The device's copy is of the index: it goes when the index does. */
static void drop_device_copy(rsv_field *f)
{
    rsv__device_copy *d = &f->device;
    pthread_mutex_lock(&d->lock);
    if (d->data)
        d->free_data(d->data);
    d->data = NULL;
    d->status = RSV_OK;
    pthread_mutex_unlock(&d->lock);
}

void rsv_field_free(rsv_field *f)
{
    if (!f)
        return;
    drop_device_copy(f);
    pthread_mutex_destroy(&f->device.lock);
    rsv__index_free(&f->ix);
    free(f);
}

const char *rsv_field_error(const rsv_field *f) { return f ? f->err.message : "no field"; }

rsv_status rsv_field_params_check(const rsv_field_params *p, char *error, size_t size)
{
    rsv__error err;
    rsv__error_clear(&err);
    rsv__interp in;
    const rsv_status st = rsv__interp_init(&in, &err, NULL, p);
    if (error && size)
        snprintf(error, size, "%s", st == RSV_OK ? "" : err.message);
    return st;
}

rsv_status rsv_field_build(rsv_field *f, const rsv_dataset *ds, const rsv_field_params *p)
{
    rsv__error_clear(&f->err);
    double t0 = rsv__now();
    rsv__interp probe_in;
    RSV__TRY(rsv__interp_init(&probe_in, &f->err, NULL, p)); /* validate before building */
    RSV__FAIL_IF(ds->count == 0, &f->err, RSV_ERR_EMPTY, "the dataset holds no samples");
    drop_device_copy(f);
    rsv__index_free(&f->ix);
    f->built = 0;
    /* Grid cells of side 2r across, r / 2 along x (where the dense table allows): a query
     * then reads 2 x 2 rows of cells, each one contiguous block. Cells of 2r test more
     * candidates than cells of r, but the time follows the blocks, not the candidates
     * (bench/RESULTS.md, issue #6). */
    RSV__TRY(rsv__index_build(&f->ix, &f->err, p->index, ds->count, ds->x, ds->y, ds->z,
                              ds->intensity, p->radius, 2 * p->radius, RSV__FIELD_ROW_FINE));
    RSV__TRY(rsv__interp_init(&f->in, &f->err, &f->ix, p));
    f->params = *p;
    memcpy(f->origin, ds->origin, sizeof f->origin);
    memcpy(f->lo, ds->lo, sizeof f->lo);
    memcpy(f->hi, ds->hi, sizeof f->hi);
    f->i_max = ds->i_max;
    /* Figures label Q in the file's units; the usual spellings of inverse angstrom are
     * written as the symbol. */
    static const char *const inverse_angstrom[] = {"1/angstrom",  "1/Angstrom", "1/A",  "1/Å",
                                                   "angstrom^-1", "A^-1",       "Å^-1", "Å⁻¹"};
    snprintf(f->units, sizeof f->units, "%s", ds->units);
    for (size_t i = 0; i < sizeof inverse_angstrom / sizeof *inverse_angstrom; i++)
        if (strcmp(ds->units, inverse_angstrom[i]) == 0)
            snprintf(f->units, sizeof f->units, "Å⁻¹");
    static atomic_uint_fast64_t builds = 0;
    f->id = atomic_fetch_add(&builds, 1) + 1;
    f->built = 1;
    f->estimates = f->fallbacks = 0;
    f->build_seconds = rsv__now() - t0;
    return RSV_OK;
}

rsv_status rsv_field_probe(rsv_field *f, size_t n, const double *xyz, double *values,
                           uint32_t *neighbours)
{
    RSV__FAIL_IF(!f->built, &f->err, RSV_ERR_ARGUMENT, "rsv_field_probe: the field is not built");
    RSV__FAIL_IF(n > 0 && (!xyz || !values), &f->err, RSV_ERR_ARGUMENT,
                 "rsv_field_probe: NULL points or values");
    const int threads = f->params.threads;
    uint64_t fallbacks = 0;
#pragma omp parallel num_threads(threads > 0 ? threads : omp_get_max_threads()) \
    reduction(+ : fallbacks)
    {
        rsv__scratch s = {0};
#pragma omp for schedule(dynamic, 64)
        for (long i = 0; i < (long)n; i++) {
            const double q[3] = {xyz[3 * i] - f->origin[0], xyz[3 * i + 1] - f->origin[1],
                                 xyz[3 * i + 2] - f->origin[2]};
            uint32_t count = 0;
            int fb = 0;
            values[i] = rsv__estimate(&f->in, &s, q, &count, &fb);
            fallbacks += (uint64_t)fb;
            if (neighbours)
                neighbours[i] = count;
        }
        rsv__scratch_free(&s);
    }
    f->estimates += n;
    f->fallbacks += fallbacks;
    return RSV_OK;
}

typedef struct list_acc {
    const rsv_field *f;
    const double *q;
    size_t *out;
    size_t capacity, count;
} list_acc;

static void list_visit(void *ctx, size_t start, size_t count)
{
    list_acc *l = ctx;
    const rsv__index *ix = &l->f->ix;
    for (size_t i = start; i < start + count; i++) {
        if (!l->f->params.leaf_mode &&
            !(rsv__dist2(ix->x[i], ix->y[i], ix->z[i], l->q) < l->f->in.r2))
            continue;
        if (l->count < l->capacity)
            l->out[l->count] = ix->perm[i];
        l->count++;
    }
}

static int compare_size(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return x < y ? -1 : x > y;
}

size_t rsv_field_neighbours(const rsv_field *f, const double xyz[3], size_t *out, size_t capacity)
{
    if (!f->built)
        return 0;
    const double q[3] = {xyz[0] - f->origin[0], xyz[1] - f->origin[1], xyz[2] - f->origin[2]};
    list_acc l = {f, q, out, capacity, 0};
    if (f->params.leaf_mode) {
        size_t start, count;
        if (rsv__index_leaf(&f->ix, q, &start, &count))
            list_visit(&l, start, count);
    } else {
        rsv__index_candidates(&f->ix, q, f->params.radius, list_visit, &l);
    }
    qsort(out, l.count < capacity ? l.count : capacity, sizeof *out, compare_size);
    return l.count;
}

void rsv_field_stats_get(const rsv_field *f, rsv_field_stats *info)
{
    memset(info, 0, sizeof *info);
    info->index = f->params.index;
    info->samples = f->ix.n;
    info->memory = f->built ? rsv__index_memory(&f->ix) : 0;
    info->build_seconds = f->build_seconds;
    info->cells = f->ix.kind == RSV_INDEX_GRID ? f->ix.grid.cells : f->ix.octree.leaves;
    info->depth = f->ix.octree.depth;
    info->max_depth = f->ix.octree.max_depth;
    info->estimates = f->estimates;
    info->fallbacks = f->fallbacks;
}

void rsv_field_describe(const rsv_field *f, char *buf, size_t size)
{
    const rsv_field_params *p = &f->params;
    char method[48];
    if (p->method == RSV_INTERP_KRIGING)
        snprintf(method, sizeof method, "kriging (R %.3g, K %d)",
                 p->variogram_radius > 0 ? p->variogram_radius : p->radius, p->kriging_max);
    else if (p->power == 1 || p->power == 2)
        snprintf(method, sizeof method, "idw%g", p->power);
    else
        snprintf(method, sizeof method, "idw:%g", p->power);
    int aniso = memcmp(p->aniso, (double[9]){1, 0, 0, 0, 1, 0, 0, 0, 1}, sizeof p->aniso) != 0;
    snprintf(buf, size, "%s, r %.3g %s, %s index%s%s", method, p->radius, f->units,
             p->index == RSV_INDEX_GRID ? "grid" : "octree",
             p->leaf_mode ? ", leaf neighbours" : "", aniso ? ", anisotropic" : "");
}
