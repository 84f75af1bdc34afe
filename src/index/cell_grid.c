/* cell_grid.c — building the row-ordered grid. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cell_grid.h"

int rsv__radix_sort(uint64_t *keys, uint32_t *values, size_t n)
{
    uint64_t all = 0;
    for (size_t i = 0; i < n; i++)
        all |= keys[i];
    uint64_t *k2 = malloc(n * sizeof *k2);
    uint32_t *v2 = malloc(n * sizeof *v2);
    size_t *count = malloc(65536 * sizeof *count);
    if (!k2 || !v2 || !count) {
        free(k2);
        free(v2);
        free(count);
        return -1;
    }
    for (int shift = 0; shift < 64 && (all >> shift) != 0; shift += 16) {
        memset(count, 0, 65536 * sizeof *count);
        for (size_t i = 0; i < n; i++)
            count[(keys[i] >> shift) & 0xFFFF]++;
        size_t sum = 0;
        for (size_t b = 0; b < 65536; b++) {
            size_t c = count[b];
            count[b] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++) { /* stable: equal keys keep their order */
            size_t dst = count[(keys[i] >> shift) & 0xFFFF]++;
            k2[dst] = keys[i];
            v2[dst] = values[i];
        }
        memcpy(keys, k2, n * sizeof *keys);
        memcpy(values, v2, n * sizeof *values);
    }
    free(k2);
    free(v2);
    free(count);
    return 0;
}

/* The dense table's size limit: 4 bytes a cell, at most ~32 bytes a sample (or 4 MiB). */
static int dense_affordable(const int64_t dims[3], size_t n)
{
    const double cells = (double)dims[0] * (double)dims[1] * (double)dims[2];
    return cells < (double)UINT32_MAX && cells <= fmax(8.0 * (double)n, 1048576.0);
}

/* The grid's shape for cells of side `cell` (y, z) and cell / fine (x), the sides enlarged
 * together, as little as needed, where an axis would need more than 2^21 cells. */
static void grid_shape(rsv__cell_grid *g, const double lo[3], const double hi[3], double cell,
                       int fine)
{
    const double cells_max = (double)(RSV__GRID_AXIS_CELLS - 4);
    double need = 0; /* the smallest side (y, z) that keeps every axis within cells_max */
    for (int a = 0; a < 3; a++)
        need = fmax(need, (a == 0 ? fine : 1) * (hi[a] - lo[a]) / cells_max);
    if (!(cell > 0) || !(cell > need))
        cell = need > 0 ? need : 1.0;
    g->cell = cell;
    for (int a = 0; a < 3; a++) {
        g->side[a] = a == 0 ? cell / fine : cell;
        g->inv_side[a] = 1 / g->side[a];
        g->lo[a] = lo[a];
        g->dims[a] = (int64_t)floor((hi[a] - lo[a]) / g->side[a]) + 1;
    }
}

rsv_status rsv__grid_build(rsv__cell_grid *g, rsv__error *err, size_t n, const float *x,
                           const float *y, const float *z, double cell, int fine)
{
    memset(g, 0, sizeof *g);
    RSV__FAIL_IF(n == 0 || n >= UINT32_MAX, err, RSV_ERR_ARGUMENT,
                 "spatial grid: %zu samples (1 to 4294967294 supported)", n);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    const float *c3[3] = {x, y, z};
    for (int a = 0; a < 3; a++)
        for (size_t i = 0; i < n; i++) {
            lo[a] = c3[a][i] < lo[a] ? c3[a][i] : lo[a];
            hi[a] = c3[a][i] > hi[a] ? c3[a][i] : hi[a];
        }
    const int dense = fine >= 1; /* fine 0: cubic cells and the hash alone (k-NN grids) */
    grid_shape(g, lo, hi, cell, dense ? fine : 1);
    if (fine > 1 && !dense_affordable(g->dims, n)) /* narrow cells only with the dense table */
        grid_shape(g, lo, hi, cell, 1);
    g->n = n;
    uint64_t *keys = malloc(n * sizeof *keys);
    g->order = malloc(n * sizeof *g->order);
    if (!keys || !g->order)
        goto nomem;
    for (size_t i = 0; i < n; i++) {
        keys[i] = rsv__grid_pack(rsv__grid_axis(g, 0, x[i]), rsv__grid_axis(g, 1, y[i]),
                                 rsv__grid_axis(g, 2, z[i]));
        g->order[i] = (uint32_t)i;
    }
    if (rsv__radix_sort(keys, g->order, n) != 0) /* stable: a cell keeps the caller's order */
        goto nomem;
    size_t cells = 0;
    for (size_t i = 0; i < n; i++)
        cells += i == 0 || keys[i] != keys[i - 1];
    g->cells = cells;
    g->start = malloc((cells + 1) * sizeof *g->start);
    size_t slots = 16;
    int bits = 4;
    while (slots < 2 * cells) {
        slots *= 2;
        bits++;
    }
    g->slot_mask = slots - 1;
    g->slot_shift = 64 - bits;
    g->slot_key = calloc(slots, sizeof *g->slot_key);
    g->slot_cell = malloc(slots * sizeof *g->slot_cell);
    if (!g->start || !g->slot_key || !g->slot_cell)
        goto nomem;
    if (dense && dense_affordable(g->dims, n)) {
        const size_t total = (size_t)g->dims[0] * (size_t)g->dims[1] * (size_t)g->dims[2];
        g->first = malloc((total + 1) * sizeof *g->first);
        if (!g->first)
            goto nomem;
        /* first[l]: the samples before cell l (its first sample when it holds any) */
        size_t l = 0;
        for (size_t i = 0; i < n; i++) {
            const uint64_t key = keys[i];
            const size_t cell_l = rsv__grid_linear(g, (int64_t)(key & (RSV__GRID_AXIS_CELLS - 1)),
                                                   (int64_t)(key >> RSV__GRID_AXIS_BITS &
                                                             (RSV__GRID_AXIS_CELLS - 1)),
                                                   (int64_t)(key >> (2 * RSV__GRID_AXIS_BITS)));
            while (l <= cell_l)
                g->first[l++] = (uint32_t)i;
        }
        while (l <= total)
            g->first[l++] = (uint32_t)n;
    }
    size_t c = 0;
    for (size_t i = 0; i < n; i++)
        if (i == 0 || keys[i] != keys[i - 1]) {
            const uint64_t key = keys[i] + 1;
            size_t s = (size_t)((key * 0x9E3779B97F4A7C15ull) >> g->slot_shift);
            while (g->slot_key[s] != 0)
                s = (s + 1) & g->slot_mask;
            g->slot_key[s] = key;
            g->slot_cell[s] = (uint32_t)c;
            g->start[c++] = i;
        }
    g->start[cells] = n;
    free(keys);
    return RSV_OK;
nomem:
    free(keys);
    rsv__grid_free(g);
    return rsv__fail(err, RSV_ERR_NOMEM, "out of memory for a spatial grid of %zu samples", n);
}

void rsv__grid_free(rsv__cell_grid *g)
{
    free(g->start);
    free(g->first);
    free(g->order);
    free(g->slot_key);
    free(g->slot_cell);
    memset(g, 0, sizeof *g);
}

size_t rsv__grid_memory(const rsv__cell_grid *g)
{
    const size_t dense = g->first
                             ? ((size_t)g->dims[0] * (size_t)g->dims[1] * (size_t)g->dims[2] + 1)
                             : 0;
    return (g->cells + 1) * sizeof *g->start + dense * sizeof *g->first + g->n * sizeof *g->order +
           (g->slot_mask + 1) * (sizeof *g->slot_key + sizeof *g->slot_cell);
}
