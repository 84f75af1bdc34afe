/* macrocells.c — the coarse grid of exact empty-space skipping: each cell's largest
 * intensity within r, which cells a render may skip, their blocks, live range and reach. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "macrocells.h"

#define MACROCELLS_MAX (1 << 22)

void rsv__macrocells_free(rsv__macrocells *mc)
{
    free(mc->vmax);
    free(mc->skip);
    free(mc->coarse_skip);
    memset(mc, 0, sizeof *mc);
}

/* The first sample of a grid index whose cell along z is at or above that of z = t (the
 * samples are in order of it): every sample at z >= t is at or after it, every one before
 * it below t. */
static size_t first_at_or_above(const rsv__index *ix, double t)
{
    const rsv__cell_grid *g = &ix->grid;
    if (!((t - g->lo[2]) * g->inv_side[2] < (double)g->dims[2]))
        return ix->n; /* above the grid */
    const int64_t k = rsv__grid_axis(g, 2, t);
    size_t lo = 0, hi = ix->n;
    while (lo < hi) {
        const size_t mid = lo + (hi - lo) / 2;
        if (rsv__grid_axis(&ix->grid, 2, ix->z[mid]) < k)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

rsv_status rsv__macrocells_build(rsv__macrocells *mc, rsv__error *err, const rsv__index *ix,
                                 const double lo[3], const double hi[3], double rad, double step)
{
    rsv__macrocells_free(mc);
    double extent[3], size = 2 * step > rad ? 2 * step : rad;
    for (int a = 0; a < 3; a++) {
        mc->lo[a] = lo[a] - rad;
        extent[a] = hi[a] - lo[a] + 2 * rad;
    }
    for (;;) {
        double cells = 1;
        for (int a = 0; a < 3; a++)
            cells *= floor(extent[a] / size) + 1;
        if (cells <= MACROCELLS_MAX)
            break;
        size *= 1.25;
    }
    mc->size = size;
    mc->inv_size = 1 / size;
    size_t total = 1;
    for (int a = 0; a < 3; a++) {
        mc->dims[a] = (int)floor(extent[a] / size) + 1;
        total *= (size_t)mc->dims[a];
    }
    mc->vmax = malloc(total * sizeof *mc->vmax);
    mc->skip = malloc(total);
    for (int a = 0; a < 3; a++) {
        mc->coarse_dims[a] = (mc->dims[a] + RSV__COARSE - 1) / RSV__COARSE;
        mc->coarser_dims[a] = (mc->coarse_dims[a] + RSV__COARSER - 1) / RSV__COARSER;
    }
    mc->coarse_skip = malloc(rsv__coarse_count(mc));
    RSV__FAIL_IF(!mc->vmax || !mc->skip || !mc->coarse_skip, err, RSV_ERR_NOMEM,
                 "out of memory for %zu macrocells", total);
    for (size_t c = 0; c < total; c++)
        mc->vmax[c] = -1;
    const double pad = rad * (1 + 1e-6);
    /* the rows of macrocells along z in chunks, each chunk's maxima from the samples that
     * reach it: with the grid, its samples are in order of their cell's k (a z slab), so a
     * chunk's are one run, found by bisection; each thread writes its own chunks' rows
     * alone (the same maxima as one thread's, in any order) */
    int chunks = 1;
#ifdef _OPENMP
    if (ix->kind == RSV_INDEX_GRID && ix->n >= 65536)
        chunks = 8 * omp_get_max_threads();
#endif
    chunks = chunks > mc->dims[2] ? mc->dims[2] : chunks;
#pragma omp parallel for schedule(dynamic, 1) if (chunks > 1)
    for (int ch = 0; ch < chunks; ch++) {
        const int z0 = (int)((long)mc->dims[2] * ch / chunks),
                  z1 = (int)((long)mc->dims[2] * (ch + 1) / chunks); /* rows [z0, z1) */
        size_t a = 0, b = ix->n;
        if (chunks > 1) {
            /* before a: z < the bottom of row z0 - pad; from b: z - pad above the top of
             * row z1 - 1 (b's cell may begin a grid cell's side below its bound) */
            a = first_at_or_above(ix, mc->lo[2] + z0 * size - pad - 1e-3 * size);
            b = first_at_or_above(ix, mc->lo[2] + z1 * size + pad + ix->grid.side[2]);
        }
        for (size_t i = a; i < b; i++) {
            const double p[3] = {ix->x[i], ix->y[i], ix->z[i]};
            int c0[3], c1[3];
            for (int ax = 0; ax < 3; ax++) { /* (a product: pad's 1e-6 r covers its rounding) */
                c0[ax] = (int)floor((p[ax] - pad - mc->lo[ax]) * mc->inv_size);
                c1[ax] = (int)floor((p[ax] + pad - mc->lo[ax]) * mc->inv_size);
                c0[ax] = c0[ax] < 0 ? 0 : c0[ax];
                c1[ax] = c1[ax] >= mc->dims[ax] ? mc->dims[ax] - 1 : c1[ax];
            }
            c0[2] = c0[2] < z0 ? z0 : c0[2];
            c1[2] = c1[2] >= z1 ? z1 - 1 : c1[2];
            const float v = ix->v[i];
            for (int z = c0[2]; z <= c1[2]; z++)
                for (int y = c0[1]; y <= c1[1]; y++) {
                    float *row = mc->vmax + ((size_t)z * (size_t)mc->dims[1] + (size_t)y) *
                                                (size_t)mc->dims[0];
                    for (int x = c0[0]; x <= c1[0]; x++)
                        row[x] = v > row[x] ? v : row[x];
                }
        }
    }
    return RSV_OK;
}

void rsv__macrocells_mark(rsv__macrocells *mc, double clear, int exact, int bounded)
{
    const size_t total = (size_t)mc->dims[0] * (size_t)mc->dims[1] * (size_t)mc->dims[2];
    for (size_t c = 0; c < total; c++) {
        /* an estimate is a weighted mean of intensities <= vmax, but computed, so it may
         * round a little above: the test takes vmax a little larger */
        const double v = mc->vmax[c];
        int skip = 0;
        if (exact && v < 0) /* no sample within r: every estimate is 0 */
            skip = clear >= 0;
        else if (exact && bounded)
            skip = v * (1 + 1e-12) <= clear;
        mc->skip[c] = (unsigned char)skip;
    }
    /* the live range: the box of the cells that are not skippable */
    for (int a = 0; a < 3; a++) {
        mc->live_lo[a] = mc->dims[a];
        mc->live_hi[a] = -1;
    }
    /* a block (super-block) is skippable when every cell in it is */
    const int *cd = mc->coarse_dims, *sd = mc->coarser_dims;
    unsigned char *super = mc->coarse_skip + rsv__coarse_blocks(mc);
    memset(mc->coarse_skip, 1, rsv__coarse_count(mc));
    for (int z = 0; z < mc->dims[2]; z++)
        for (int y = 0; y < mc->dims[1]; y++)
            for (int x = 0; x < mc->dims[0]; x++)
                if (!mc->skip[((size_t)z * (size_t)mc->dims[1] + (size_t)y) * (size_t)mc->dims[0] +
                              (size_t)x]) {
                    const int b[3] = {x / RSV__COARSE, y / RSV__COARSE, z / RSV__COARSE};
                    mc->coarse_skip[((size_t)b[2] * (size_t)cd[1] + (size_t)b[1]) * (size_t)cd[0] +
                                    (size_t)b[0]] = 0;
                    super[((size_t)(b[2] / RSV__COARSER) * (size_t)sd[1] +
                           (size_t)(b[1] / RSV__COARSER)) *
                              (size_t)sd[0] +
                          (size_t)(b[0] / RSV__COARSER)] = 0;
                    const int c[3] = {x, y, z};
                    for (int a = 0; a < 3; a++) {
                        mc->live_lo[a] = c[a] < mc->live_lo[a] ? c[a] : mc->live_lo[a];
                        mc->live_hi[a] = c[a] > mc->live_hi[a] ? c[a] : mc->live_hi[a];
                    }
                }
    /* each skippable cell's reach, so that a jump can leave the whole cube of skippable
     * cells around it; out of memory, the flags stay 1 (a cell at a time, as reach 1) */
    (void)rsv__skip_reach(mc->skip, mc->dims, RSV__SKIP_REACH);
}

/* One pass along an axis: dst = min over |d| < cap of max(|d|, src at d cells along the
 * axis), over the cells inside the grid. Lines of x are contiguous, so every inner loop
 * runs along x (the compiler vectorises the byte-wise min and max). */
static void reach_pass(const unsigned char *src, unsigned char *dst, const int dims[3], int axis,
                       int cap)
{
    const size_t X = (size_t)dims[0], Y = (size_t)dims[1], Z = (size_t)dims[2];
    for (size_t z = 0; z < Z; z++)
        for (size_t y = 0; y < Y; y++) {
            unsigned char *t = dst + (z * Y + y) * X;
            memset(t, cap, X);
            for (int d = -(cap - 1); d <= cap - 1; d++) {
                const unsigned char a = (unsigned char)(d < 0 ? -d : d);
                if (axis == 0) {
                    const unsigned char *s = src + (z * Y + y) * X;
                    const long lo = d < 0 ? -d : 0, hi = (long)X - (d > 0 ? d : 0);
                    for (long x = lo; x < hi; x++) {
                        const unsigned char v = s[x + d] > a ? s[x + d] : a;
                        t[x] = v < t[x] ? v : t[x];
                    }
                    continue;
                }
                const long yy = (long)y + (axis == 1 ? d : 0), zz = (long)z + (axis == 2 ? d : 0);
                if (yy < 0 || yy >= (long)Y || zz < 0 || zz >= (long)Z)
                    continue;
                const unsigned char *s = src + ((size_t)zz * Y + (size_t)yy) * X;
                for (size_t x = 0; x < X; x++) {
                    const unsigned char v = s[x] > a ? s[x] : a;
                    t[x] = v < t[x] ? v : t[x];
                }
            }
        }
}

int rsv__skip_reach(unsigned char *skip, const int dims[3], int cap)
{
    const size_t total = (size_t)dims[0] * (size_t)dims[1] * (size_t)dims[2];
    unsigned char *tmp = malloc(total);
    if (!tmp)
        return -1;
    for (size_t c = 0; c < total; c++)
        skip[c] = skip[c] ? (unsigned char)cap : 0;
    reach_pass(skip, tmp, dims, 0, cap);
    reach_pass(tmp, skip, dims, 1, cap);
    reach_pass(skip, tmp, dims, 2, cap);
    memcpy(skip, tmp, total);
    free(tmp);
    return 0;
}
