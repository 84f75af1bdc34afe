/* grid.c — the field at the voxel centres of a box (rsv_field_grid, and the slabs that
 * rsv_field_grid_write streams): the grid's geometry and checks, and the estimates, a slab of
 * rows at a time, through rsv_field_probe (so a voxel equals a probe at its centre). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "grid.h"

#define SLAB_VOXELS ((int64_t)1 << 20) /* voxels a slab holds: ~40 MiB of working memory */

void rsv_grid_params_init(rsv_grid_params *p)
{
    memset(p, 0, sizeof *p);
    for (int a = 0; a < 3; a++) {
        p->hi[a] = 1;
        p->shape[a] = 1;
    }
}

static rsv_status say(char *error, size_t size, const char *text)
{
    if (error && size)
        snprintf(error, size, "%s", text);
    return RSV_ERR_ARGUMENT;
}

rsv_status rsv_grid_params_check(const rsv_grid_params *p, char *error, size_t size)
{
    static const char axis[3] = {'x', 'y', 'z'};
    char why[200];
    double voxels = 1;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(p->lo[a]) || !isfinite(p->hi[a]) || !(p->lo[a] < p->hi[a])) {
            snprintf(why, sizeof why, "the box's %s range [%g, %g] is not finite low < high",
                     p->hkl ? (const char *[]){"h", "k", "l"}[a]
                            : (const char *[]){"Qx", "Qy", "Qz"}[a],
                     p->lo[a], p->hi[a]);
            return say(error, size, why);
        }
        if (p->shape[a] < 1) {
            snprintf(why, sizeof why, "the grid's shape along axis %c is %lld: needs >= 1", axis[a],
                     (long long)p->shape[a]);
            return say(error, size, why);
        }
        voxels *= (double)p->shape[a];
    }
    if (voxels > (double)RSV_GRID_MAX_VOXELS && !p->force) {
        snprintf(why, sizeof why,
                 "%lld x %lld x %lld = %.4g voxels is over 2^31 (%.3g GB as float32): give "
                 "force (--force) to make it anyway",
                 (long long)p->shape[0], (long long)p->shape[1], (long long)p->shape[2], voxels,
                 4e-9 * voxels);
        return say(error, size, why);
    }
    if (voxels > 9e18)
        return say(error, size, "the grid has more voxels than can be counted");
    if (p->hkl)
        return rsv_ub_check(p->ub, error, size);
    return RSV_OK;
}

rsv_status rsv_grid_params_from_voxel(rsv_grid_params *p, const double voxel[3], char *error,
                                      size_t size)
{
    for (int a = 0; a < 3; a++) {
        if (!(voxel[a] > 0) || !isfinite(voxel[a]))
            return say(error, size, "the voxel size must be finite and > 0");
        if (!isfinite(p->lo[a]) || !isfinite(p->hi[a]) || !(p->lo[a] < p->hi[a]))
            return say(error, size, "the box must be finite with low < high");
        const double n = ceil((p->hi[a] - p->lo[a]) / voxel[a] * (1 - 1e-12));
        if (!(n < 9e15))
            return say(error, size, "the voxel is too small for the box");
        p->shape[a] = n < 1 ? 1 : (int64_t)n;
        p->hi[a] = p->lo[a] + (double)p->shape[a] * voxel[a];
    }
    return RSV_OK;
}

void rsv_grid_params_fit(rsv_grid_params *p, const double lo[3], const double hi[3], double pad)
{
    for (int a = 0; a < 3; a++) {
        const int flat = !(hi[a] > lo[a]);
        p->lo[a] = flat ? lo[a] - pad : lo[a];
        p->hi[a] = flat ? hi[a] + pad : hi[a];
    }
    if (!p->hkl)
        return;
    double hlo[3] = {INFINITY, INFINITY, INFINITY}, hhi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int corner = 0; corner < 8; corner++) {
        double q[3], h[3];
        for (int a = 0; a < 3; a++)
            q[a] = corner >> a & 1 ? p->hi[a] : p->lo[a];
        rsv_q_to_hkl(p->ub, q, h);
        for (int a = 0; a < 3; a++) {
            hlo[a] = fmin(hlo[a], h[a]);
            hhi[a] = fmax(hhi[a], h[a]);
        }
    }
    memcpy(p->lo, hlo, sizeof hlo);
    memcpy(p->hi, hhi, sizeof hhi);
}

double rsv_grid_centre(const rsv_grid_params *p, int axis, int64_t i)
{
    return p->lo[axis] + ((double)i + 0.5) * (p->hi[axis] - p->lo[axis]) / (double)p->shape[axis];
}

rsv_status rsv__grid_run(rsv_field *f, const rsv_grid_params *p, rsv__grid_order order,
                         rsv__grid_sink sink, void *ctx, rsv_progress_fn progress, void *user)
{
    char why[300];
    RSV__FAIL_IF(rsv_grid_params_check(p, why, sizeof why) != RSV_OK, &f->err, RSV_ERR_ARGUMENT,
                 "%s", why);
    RSV__FAIL_IF(!f->built, &f->err, RSV_ERR_ARGUMENT, "the field is not built");
    const int64_t n_in = p->shape[order.inner], n_mid = p->shape[order.middle];
    const int64_t rows = p->shape[order.outer] * n_mid;
    const int64_t per = SLAB_VOXELS / n_in > 0 ? SLAB_VOXELS / n_in : 1; /* rows a slab */
    const size_t cap = (size_t)((per < rows ? per : rows) * n_in);
    double *xyz = malloc(cap * 3 * sizeof *xyz), *val = malloc(cap * sizeof *val);
    uint32_t *nb = malloc(cap * sizeof *nb);
    float *out = malloc(cap * sizeof *out);
    double *centre[3] = {NULL, NULL, NULL};
    for (int a = 0; a < 3; a++) {
        centre[a] = malloc((size_t)p->shape[a] * sizeof *centre[a]);
        for (int64_t i = 0; centre[a] && i < p->shape[a]; i++)
            centre[a][i] = rsv_grid_centre(p, a, i);
    }
    rsv_status st = RSV_OK;
    if (!xyz || !val || !nb || !out || !centre[0] || !centre[1] || !centre[2])
        st = rsv__fail(&f->err, RSV_ERR_NOMEM, "out of memory for a slab of %zu voxels", cap);
    for (int64_t r0 = 0; st == RSV_OK && r0 < rows; r0 += per) {
        const int64_t r1 = r0 + per < rows ? r0 + per : rows;
        const size_t v = (size_t)((r1 - r0) * n_in);
        const int threads = f->params.threads > 0 ? f->params.threads : omp_get_max_threads();
#pragma omp parallel for num_threads(threads) schedule(static)
        for (int64_t r = r0; r < r1; r++) { /* the centres of the slab's voxels */
            int64_t idx[3];
            idx[order.outer] = r / n_mid;
            idx[order.middle] = r % n_mid;
            double *x = xyz + 3 * (size_t)((r - r0) * n_in);
            for (int64_t t = 0; t < n_in; t++, x += 3) {
                idx[order.inner] = t;
                const double c[3] = {centre[0][idx[0]], centre[1][idx[1]], centre[2][idx[2]]};
                if (p->hkl)
                    rsv_hkl_to_q(p->ub, c, x); /* the voxel's centre in Q */
                else
                    memcpy(x, c, sizeof c);
            }
        }
        st = rsv_field_probe(f, v, xyz, val, nb);
        if (st == RSV_OK)
            for (size_t i = 0; i < v; i++)
                out[i] = nb[i] ? (float)val[i] : NAN;
        if (st == RSV_OK)
            st = sink(ctx, &f->err, r0, r1, out);
        if (st == RSV_OK && progress && progress(user, (double)r1 / (double)rows))
            st = rsv__fail(&f->err, RSV_ERR_CANCELLED, "the grid was cancelled");
    }
    free(xyz);
    free(val);
    free(nb);
    free(out);
    for (int a = 0; a < 3; a++)
        free(centre[a]);
    return st;
}

typedef struct memory_sink {
    int64_t row; /* voxels a row */
    float *dst;
} memory_sink;

static rsv_status to_memory(void *ctx, rsv__error *err, int64_t r0, int64_t r1, const float *values)
{
    (void)err;
    const memory_sink *m = ctx;
    memcpy(m->dst + r0 * m->row, values, (size_t)((r1 - r0) * m->row) * sizeof *values);
    return RSV_OK;
}

rsv_status rsv_field_grid(rsv_field *f, const rsv_grid_params *p, float *values,
                          rsv_progress_fn progress, void *user)
{
    rsv__error_clear(&f->err);
    RSV__FAIL_IF(!values, &f->err, RSV_ERR_ARGUMENT, "rsv_field_grid: NULL values");
    const rsv__grid_order c_order = {0, 1, 2};
    memory_sink m = {p->shape[2], values};
    return rsv__grid_run(f, p, c_order, to_memory, &m, progress, user);
}

/* ---- the integral over a region ----------------------------------------------------------- */

typedef struct integral_sink {
    const rsv_grid_params *p;
    const rsv_roi *roi;
    double sum;
    uint64_t voxels, empty;
} integral_sink;

static rsv_status to_integral(void *ctx, rsv__error *err, int64_t r0, int64_t r1,
                              const float *values)
{
    (void)err;
    integral_sink *s = ctx;
    const rsv_grid_params *p = s->p;
    const double r2 = s->roi->radius * s->roi->radius;
    for (int64_t r = r0; r < r1; r++) {
        const int64_t i = r / p->shape[1], j = r % p->shape[1];
        const double x = rsv_grid_centre(p, 0, i), y = rsv_grid_centre(p, 1, j);
        for (int64_t k = 0; k < p->shape[2]; k++) {
            const float v = values[(r - r0) * p->shape[2] + k];
            if (s->roi->sphere) {
                const double z = rsv_grid_centre(p, 2, k), *c = s->roi->centre;
                if ((x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]) >
                    r2)
                    continue;
            }
            s->voxels++;
            if (isnan(v))
                s->empty++;
            else
                s->sum += v;
        }
    }
    return RSV_OK;
}

rsv_status rsv_field_roi_integral(rsv_field *f, const rsv_roi *roi, const int64_t shape[3],
                                  double *integral, uint64_t *voxels, uint64_t *empty)
{
    rsv__error_clear(&f->err);
    char why[300];
    RSV__FAIL_IF(rsv_roi_check(roi, why, sizeof why) != RSV_OK, &f->err, RSV_ERR_ARGUMENT, "%s",
                 why);
    rsv_grid_params p;
    rsv_grid_params_init(&p);
    for (int a = 0; a < 3; a++) {
        p.lo[a] = roi->sphere ? roi->centre[a] - roi->radius : roi->lo[a];
        p.hi[a] = roi->sphere ? roi->centre[a] + roi->radius : roi->hi[a];
        p.shape[a] = shape[a];
    }
    integral_sink s = {&p, roi, 0, 0, 0};
    RSV__TRY(rsv__grid_run(f, &p, (rsv__grid_order){0, 1, 2}, to_integral, &s, NULL, NULL));
    double volume = 1;
    for (int a = 0; a < 3; a++)
        volume *= (p.hi[a] - p.lo[a]) / (double)p.shape[a];
    *integral = s.sum * volume;
    if (voxels)
        *voxels = s.voxels;
    if (empty)
        *empty = s.empty;
    return RSV_OK;
}
