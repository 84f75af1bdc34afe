/* cell_grid.c — building the row-ordered grid (the sort by cell: cell_sort.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../core/big_alloc.h"
#include "../core/share.h"
#include "cell_grid.h"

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

/* The hash of the occupied cells and each one's first sample (grids without the dense
 * table: the k-NN queries' and those of boxes too large for it). */
static int fill_hash(rsv__cell_grid *g, const uint64_t *sorted, size_t n)
{
    size_t slots = 16;
    int bits = 4;
    while (slots < 2 * g->cells) {
        slots *= 2;
        bits++;
    }
    g->slot_mask = slots - 1;
    g->slot_shift = 64 - bits;
    g->start = malloc((g->cells + 1) * sizeof *g->start);
    g->slot_key = calloc(slots, sizeof *g->slot_key);
    g->slot_cell = malloc(slots * sizeof *g->slot_cell);
    if (!g->start || !g->slot_key || !g->slot_cell)
        return -1;
    size_t c = 0;
    for (size_t i = 0; i < n; i++)
        if (i == 0 || sorted[i] != sorted[i - 1]) {
            const uint64_t key = sorted[i] + 1;
            size_t s = (size_t)((key * 0x9E3779B97F4A7C15ull) >> g->slot_shift);
            while (g->slot_key[s] != 0)
                s = (s + 1) & g->slot_mask;
            g->slot_key[s] = key;
            g->slot_cell[s] = (uint32_t)c;
            g->start[c++] = i;
        }
    g->start[g->cells] = n;
    return 0;
}

/* Sample i copied to place d of the grid order (v NULL: intensity 0). */
static void copy_sample(const float *const in[4], float *const out[4], size_t i, size_t d)
{
    out[0][d] = in[0][i];
    out[1][d] = in[1][i];
    out[2][d] = in[2][i];
    out[3][d] = in[3] ? in[3][i] : 0.0f;
}

/* The dense table's grid: a counting sort by cell straight into the outputs. Each thread
 * counts its contiguous share of the samples per cell; the counts' prefix over (cell,
 * thread) is each thread's place in each cell (equal cells keep the caller's order) and
 * thread 0's is first[]; each thread then writes its share. Two passes over the samples,
 * nothing sorted twice, no copy after. The threads' counts take threads x cells x 4 bytes:
 * as many threads as keep them within 2 x 4 bytes a sample; one thread alone (a table of
 * more cells than a quarter of the samples) counts in first[] itself. */
static int build_dense(rsv__cell_grid *g, size_t n, const float *const in[4], float *const out[4])
{
    const size_t total = rsv__grid_box_cells(g);
    int threads = 1;
#ifdef _OPENMP
    if (n >= 65536) {
        threads = omp_get_max_threads();
        const size_t afford = 2 * n / (total + 1);
        threads = (size_t)threads > afford ? (afford ? (int)afford : 1) : threads;
    }
#endif
    uint32_t *key = rsv__alloc_big(n * sizeof *key);
    g->first = rsv__calloc_big(total + 1, sizeof *g->first);
    /* one thread counts into first[] itself (no second table of as many cells) */
    uint32_t *count = threads == 1 ? g->first
                                   : rsv__calloc_big((size_t)threads * total, sizeof *count);
    if (!key || !count || !g->first) {
        free(key);
        if (count != g->first)
            free(count);
        return -1;
    }
    size_t cells = 0;
#pragma omp parallel num_threads(threads)
    {
        size_t a, b;
        const int t = rsv__thread_share(n, threads, &a, &b);
        uint32_t *c = count + (size_t)t * total;
        for (size_t i = a; i < b; i++) {
            const uint32_t l = (uint32_t)rsv__grid_linear(g, rsv__grid_axis(g, 0, in[0][i]),
                                                          rsv__grid_axis(g, 1, in[1][i]),
                                                          rsv__grid_axis(g, 2, in[2][i]));
            key[i] = l;
            c[l]++;
        }
#pragma omp barrier
#pragma omp single
        {
            uint32_t sum = 0;
            for (size_t l = 0; l < total; l++) {
                if (threads > 1)
                    g->first[l] = sum;
                const uint32_t before = sum;
                for (int u = 0; u < threads; u++) {
                    const uint32_t k = count[(size_t)u * total + l];
                    count[(size_t)u * total + l] = sum;
                    sum += k;
                }
                cells += sum != before;
            }
            g->first[total] = sum;
        }
        for (size_t i = a; i < b; i++) {
            const uint32_t d = c[key[i]]++;
            g->order[d] = (uint32_t)i;
            copy_sample(in, out, i, d);
        }
    }
    g->cells = cells;
    free(key);
    if (threads == 1) { /* each cell's count moved to its end: its start is one cell on */
        memmove(g->first + 1, g->first, total * sizeof *g->first);
        g->first[0] = 0;
    } else
        free(count);
    return 0;
}

/* The hash's grid: the sort by cell (cell_sort.c), then the copy in that order. */
static int build_hashed(rsv__cell_grid *g, size_t n, const float *const in[4], float *const out[4])
{
    const size_t total = rsv__grid_box_cells(g);
    uint64_t *keys = rsv__alloc_big(n * sizeof *keys), *sorted = rsv__alloc_big(n * sizeof *sorted);
    int rc = -1;
    if (!keys || !sorted)
        goto done;
#pragma omp parallel for schedule(static) if (n >= 65536)
    for (size_t i = 0; i < n; i++)
        keys[i] = rsv__grid_linear(g, rsv__grid_axis(g, 0, in[0][i]),
                                   rsv__grid_axis(g, 1, in[1][i]), rsv__grid_axis(g, 2, in[2][i]));
    if (rsv__cell_sort(keys, n, (uint64_t)total - 1, sorted, g->order) != 0) /* stable */
        goto done;
    free(keys);
    keys = NULL;
    size_t cells = 0;
    const uint32_t *from = g->order;
#pragma omp parallel for schedule(static) reduction(+ : cells) if (n >= 65536)
    for (size_t d = 0; d < n; d++) {
        cells += d == 0 || sorted[d] != sorted[d - 1];
        copy_sample(in, out, from[d], d);
    }
    g->cells = cells;
    rc = fill_hash(g, sorted, n);
done:
    free(keys);
    free(sorted);
    return rc;
}

rsv_status rsv__grid_build(rsv__cell_grid *g, rsv__error *err, size_t n, const float *x,
                           const float *y, const float *z, const float *v, const double lo[3],
                           const double hi[3], double cell, int fine, float *const out[4])
{
    memset(g, 0, sizeof *g);
    RSV__FAIL_IF(n == 0 || n >= UINT32_MAX, err, RSV_ERR_ARGUMENT,
                 "spatial grid: %zu samples (1 to 4294967294 supported)", n);
    const float *const in[4] = {x, y, z, v};
    const int dense = fine >= 1; /* fine 0: cubic cells and the hash alone (k-NN grids) */
    grid_shape(g, lo, hi, cell, dense ? fine : 1);
    if (fine > 1 && !dense_affordable(g->dims, n)) /* narrow cells only with the dense table */
        grid_shape(g, lo, hi, cell, 1);
    g->n = n;
    g->order = rsv__alloc_big(n * sizeof *g->order);
    if (g->order && (dense && dense_affordable(g->dims, n) ? build_dense(g, n, in, out)
                                                           : build_hashed(g, n, in, out)) == 0)
        return RSV_OK;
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
    const size_t dense = g->first ? (rsv__grid_box_cells(g) + 1) : 0;
    const size_t hash = g->slot_key ? g->slot_mask + 1 : 0, starts = g->start ? g->cells + 1 : 0;
    return starts * sizeof *g->start + dense * sizeof *g->first + g->n * sizeof *g->order +
           hash * (sizeof *g->slot_key + sizeof *g->slot_cell);
}
