/* knn_grid.c — sparse uniform grid with ring search for k nearest neighbours. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "knn_grid.h"

#define AXIS_BITS 21
#define AXIS_MAX ((int64_t)1 << AXIS_BITS)

static uint64_t cell_key(int64_t i, int64_t j, int64_t k)
{
    return (uint64_t)i | ((uint64_t)j << AXIS_BITS) | ((uint64_t)k << (2 * AXIS_BITS));
}

static int64_t axis_cell(double v, double lo, double cell, int64_t dim)
{
    int64_t c = (int64_t)floor((v - lo) / cell);
    return c < 0 ? 0 : c >= dim ? dim - 1 : c;
}

/* LSD radix sort of (key, index) pairs by key, 16 bits a pass. */
static int radix_sort(uint64_t *keys, uint32_t *vals, size_t n)
{
    uint64_t *k2 = malloc(n * sizeof *k2);
    uint32_t *v2 = malloc(n * sizeof *v2);
    size_t *count = malloc(65536 * sizeof *count);
    if (!k2 || !v2 || !count) {
        free(k2);
        free(v2);
        free(count);
        return -1;
    }
    for (int shift = 0; shift < 64; shift += 16) {
        uint64_t any = 0;
        for (size_t i = 0; i < n; i++)
            any |= keys[i] >> shift;
        if ((any & 0xFFFF) == 0 && (any >> 16) == 0)
            break;
        memset(count, 0, 65536 * sizeof *count);
        for (size_t i = 0; i < n; i++)
            count[(keys[i] >> shift) & 0xFFFF]++;
        size_t sum = 0;
        for (size_t b = 0; b < 65536; b++) {
            size_t c = count[b];
            count[b] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++) {
            size_t dst = count[(keys[i] >> shift) & 0xFFFF]++;
            k2[dst] = keys[i];
            v2[dst] = vals[i];
        }
        memcpy(keys, k2, n * sizeof *keys);
        memcpy(vals, v2, n * sizeof *vals);
    }
    free(k2);
    free(v2);
    free(count);
    return 0;
}

rsv_status rsv__knn_build(rsv__knn_grid *g, rsv__error *err, size_t n, const float *x,
                          const float *y, const float *z, double cell)
{
    memset(g, 0, sizeof *g);
    RSV__FAIL_IF(n == 0 || n > UINT32_MAX, err, RSV_ERR_ARGUMENT,
                 "neighbour grid: %zu samples (1 to 4294967295 supported)", n);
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
    if (!(cell > 0) || extent / cell >= (double)(AXIS_MAX - 2))
        cell = extent > 0 ? extent / (double)(AXIS_MAX - 2) : 1.0;
    g->cell = cell;
    g->n = n;
    for (int a = 0; a < 3; a++) {
        g->lo[a] = lo[a];
        g->dims[a] = (int64_t)floor((hi[a] - lo[a]) / cell) + 1;
    }
    uint64_t *keys = malloc(n * sizeof *keys);
    g->order = malloc(n * sizeof *g->order);
    g->p = malloc(3 * n * sizeof *g->p);
    if (!keys || !g->order || !g->p) {
        free(keys);
        rsv__knn_free(g);
        return rsv__fail(err, RSV_ERR_NOMEM, "out of memory for a neighbour grid of %zu samples", n);
    }
    for (size_t i = 0; i < n; i++) {
        keys[i] = cell_key(axis_cell(x[i], lo[0], cell, g->dims[0]),
                           axis_cell(y[i], lo[1], cell, g->dims[1]),
                           axis_cell(z[i], lo[2], cell, g->dims[2]));
        g->order[i] = (uint32_t)i;
    }
    if (radix_sort(keys, g->order, n) != 0) {
        free(keys);
        rsv__knn_free(g);
        return rsv__fail(err, RSV_ERR_NOMEM, "out of memory sorting %zu samples", n);
    }
    size_t cells = 0;
    for (size_t i = 0; i < n; i++)
        if (i == 0 || keys[i] != keys[i - 1])
            keys[cells++] = keys[i];
    size_t *start = malloc((cells + 1) * sizeof *start);
    uint64_t *unique = realloc(keys, cells * sizeof *keys);
    if (!start || !unique) {
        free(start);
        free(unique ? unique : keys);
        rsv__knn_free(g);
        return rsv__fail(err, RSV_ERR_NOMEM, "out of memory for a neighbour grid of %zu samples", n);
    }
    g->keys = unique;
    g->start = start;
    g->cells = cells;
    size_t c = 0;
    for (size_t i = 0; i < n; i++) {
        size_t s = g->order[i];
        uint64_t key = cell_key(axis_cell(x[s], lo[0], cell, g->dims[0]),
                                axis_cell(y[s], lo[1], cell, g->dims[1]),
                                axis_cell(z[s], lo[2], cell, g->dims[2]));
        if (i == 0 || key != g->keys[c])
            start[c = (i == 0 ? 0 : c + 1)] = i;
        g->p[3 * i] = x[s];
        g->p[3 * i + 1] = y[s];
        g->p[3 * i + 2] = z[s];
    }
    start[cells] = n;
    return RSV_OK;
}

void rsv__knn_free(rsv__knn_grid *g)
{
    free(g->keys);
    free(g->start);
    free(g->order);
    free(g->p);
    memset(g, 0, sizeof *g);
}

/* Index of the occupied cell with `key`, or SIZE_MAX. */
static size_t find_cell(const rsv__knn_grid *g, uint64_t key)
{
    size_t lo = 0, hi = g->cells;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (g->keys[mid] < key)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < g->cells && g->keys[lo] == key ? lo : SIZE_MAX;
}

/* Inserts a candidate into the sorted best list of at most k entries. */
static void keep_best(rsv__knn_result *out, int *found, int k, const rsv__knn_result *cand)
{
    if (*found == k && cand->dist2 >= out[k - 1].dist2)
        return;
    int pos = *found < k ? (*found)++ : k - 1;
    while (pos > 0 && out[pos - 1].dist2 > cand->dist2) {
        out[pos] = out[pos - 1];
        pos--;
    }
    out[pos] = *cand;
}

static void scan_cell(const rsv__knn_grid *g, size_t c, const double q[3], size_t self, int k,
                      rsv__knn_accept accept, const void *ctx, rsv__knn_result *out, int *found)
{
    for (size_t i = g->start[c]; i < g->start[c + 1]; i++) {
        rsv__knn_result cand = {.index = g->order[i]};
        if (cand.index == self)
            continue;
        for (int a = 0; a < 3; a++)
            cand.off[a] = g->p[3 * i + a] - q[a];
        cand.dist2 = cand.off[0] * cand.off[0] + cand.off[1] * cand.off[1] + cand.off[2] * cand.off[2];
        if ((*found < k || cand.dist2 < out[k - 1].dist2) && (!accept || accept(ctx, cand.index, cand.off)))
            keep_best(out, found, k, &cand);
    }
}

int rsv__knn_query(const rsv__knn_grid *g, const double q[3], size_t self, int k,
                   double max_dist, rsv__knn_accept accept, const void *ctx,
                   rsv__knn_result *out)
{
    int64_t home[3];
    for (int a = 0; a < 3; a++)
        home[a] = (int64_t)floor((q[a] - g->lo[a]) / g->cell);
    int64_t max_ring = 0;
    for (int a = 0; a < 3; a++) {
        int64_t to_low = home[a] < 0 ? -home[a] : home[a];
        int64_t to_high = g->dims[a] - 1 - home[a];
        to_high = to_high < 0 ? -to_high : to_high;
        int64_t reach = to_low > to_high ? to_low : to_high;
        max_ring = reach > max_ring ? reach : max_ring;
    }
    /* Cells of ring R are at least (R - 1) * cell away. */
    if (max_dist / g->cell + 1 < (double)max_ring)
        max_ring = (int64_t)(max_dist / g->cell) + 1;
    int found = 0;
    for (int64_t ring = 0; ring <= max_ring; ring++) {
        for (int64_t dz = -ring; dz <= ring; dz++)
            for (int64_t dy = -ring; dy <= ring; dy++) {
                int64_t cz = home[2] + dz, cy = home[1] + dy;
                if (cz < 0 || cz >= g->dims[2] || cy < 0 || cy >= g->dims[1])
                    continue;
                int edge = dz == -ring || dz == ring || dy == -ring || dy == ring;
                for (int64_t dx = -ring; dx <= ring; dx += (edge || ring == 0) ? 1 : 2 * ring) {
                    int64_t cx = home[0] + dx;
                    if (cx < 0 || cx >= g->dims[0])
                        continue;
                    size_t c = find_cell(g, cell_key(cx, cy, cz));
                    if (c != SIZE_MAX)
                        scan_cell(g, c, q, self, k, accept, ctx, out, &found);
                }
            }
        /* Cells of the next ring are at least ring * cell away. */
        if (found == k && out[k - 1].dist2 <= (double)ring * g->cell * (double)ring * g->cell)
            break;
    }
    while (found > 0 && out[found - 1].dist2 > max_dist * max_dist)
        found--;
    return found;
}
