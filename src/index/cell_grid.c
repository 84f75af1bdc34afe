/* cell_grid.c — building the sparse Morton-ordered grid. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cell_grid.h"

/* Spreads the low 21 bits of v to every third bit. */
static uint64_t spread3(uint64_t v)
{
    v &= 0x1FFFFF;
    v = (v | v << 32) & 0x1F00000000FFFFull;
    v = (v | v << 16) & 0x1F0000FF0000FFull;
    v = (v | v << 8) & 0x100F00F00F00F00Full;
    v = (v | v << 4) & 0x10C30C30C30C30C3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
}

uint64_t rsv__morton(int64_t i, int64_t j, int64_t k)
{
    return spread3((uint64_t)i) | spread3((uint64_t)j) << 1 | spread3((uint64_t)k) << 2;
}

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

rsv_status rsv__grid_build(rsv__cell_grid *g, rsv__error *err, size_t n, const float *x,
                           const float *y, const float *z, double cell)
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
    double extent = 0;
    for (int a = 0; a < 3; a++)
        extent = hi[a] - lo[a] > extent ? hi[a] - lo[a] : extent;
    const double cells_max = (double)(RSV__GRID_AXIS_CELLS - 4);
    if (!(cell > 0) || extent / cell >= cells_max)
        cell = extent > 0 ? extent / cells_max : 1.0;
    g->cell = cell;
    g->n = n;
    for (int a = 0; a < 3; a++) {
        g->lo[a] = lo[a];
        g->dims[a] = (int64_t)floor((hi[a] - lo[a]) / cell) + 1;
    }
    uint64_t *keys = malloc(n * sizeof *keys);
    g->order = malloc(n * sizeof *g->order);
    if (!keys || !g->order)
        goto nomem;
    for (size_t i = 0; i < n; i++) {
        keys[i] = rsv__morton(rsv__grid_axis(g, 0, x[i]), rsv__grid_axis(g, 1, y[i]),
                              rsv__grid_axis(g, 2, z[i]));
        g->order[i] = (uint32_t)i;
    }
    if (rsv__radix_sort(keys, g->order, n) != 0)
        goto nomem;
    size_t cells = 0;
    for (size_t i = 0; i < n; i++)
        cells += i == 0 || keys[i] != keys[i - 1];
    g->cells = cells;
    g->keys = malloc(cells * sizeof *g->keys);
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
    if (!g->keys || !g->start || !g->slot_key || !g->slot_cell)
        goto nomem;
    size_t c = 0;
    for (size_t i = 0; i < n; i++)
        if (i == 0 || keys[i] != keys[i - 1]) {
            g->keys[c] = keys[i];
            g->start[c++] = i;
        }
    g->start[cells] = n;
    for (size_t cc = 0; cc < cells; cc++) {
        const uint32_t first = g->order[g->start[cc]]; /* any sample of the cell names it */
        const uint64_t key = rsv__grid_pack(rsv__grid_axis(g, 0, x[first]), rsv__grid_axis(g, 1, y[first]),
                                            rsv__grid_axis(g, 2, z[first])) + 1;
        size_t s = (size_t)((key * 0x9E3779B97F4A7C15ull) >> g->slot_shift);
        while (g->slot_key[s] != 0)
            s = (s + 1) & g->slot_mask;
        g->slot_key[s] = key;
        g->slot_cell[s] = (uint32_t)cc;
    }
    free(keys);
    return RSV_OK;
nomem:
    free(keys);
    rsv__grid_free(g);
    return rsv__fail(err, RSV_ERR_NOMEM, "out of memory for a spatial grid of %zu samples", n);
}

void rsv__grid_free(rsv__cell_grid *g)
{
    free(g->keys);
    free(g->start);
    free(g->order);
    free(g->slot_key);
    free(g->slot_cell);
    memset(g, 0, sizeof *g);
}

size_t rsv__grid_memory(const rsv__cell_grid *g)
{
    return g->cells * (sizeof *g->keys + sizeof *g->start) + g->n * sizeof *g->order +
           (g->slot_mask + 1) * (sizeof *g->slot_key + sizeof *g->slot_cell);
}
