/* cell_grid.h — a uniform grid over samples: samples sorted by their cell in row order
 * (k, then j, then i), so that each occupied cell is a contiguous run and so is each row of
 * cells along x; where the box's cells are few enough for the samples, a dense table of
 * each cell's first sample (a row of cells is then one block from two loads), else a hash
 * table of the occupied cells. Cells may be narrower along x than along y
 * and z: a row costs the same whatever its cells, and narrower cells hold fewer candidates.
 * Shared by the radius index and the k-NN queries (which need cubic cells) (internal). */
#ifndef RSV_CELL_GRID_H
#define RSV_CELL_GRID_H

#include <stddef.h>
#include <stdint.h>

#include "../core/error.h"
#include "../core/hd.h"

#define RSV__GRID_AXIS_BITS 21
#define RSV__GRID_AXIS_CELLS ((int64_t)1 << RSV__GRID_AXIS_BITS)
#define RSV__NO_CELL UINT32_MAX

typedef struct rsv__cell_grid {
    double lo[3];       /* corner of cell (0,0,0) */
    double cell;        /* cell side along y and z */
    double side[3];     /* cell side along each axis (x: cell / fine) */
    double inv_side[3]; /* 1 / side: every cell coordinate, of a sample or of a query's
                           bounds, is (v - lo) * inv_side, one monotone function for both */
    int64_t dims[3];    /* cells along each axis */
    size_t n;           /* samples */
    size_t cells;       /* occupied cells */
    size_t *start;      /* without the dense table: the samples of occupied cell c are
                           [start[c], start[c+1]) in grid order (NULL with it) */
    uint32_t *first;    /* dense (NULL where too large): the samples of cell (i, j, k) are
                          [first[l], first[l + 1]) with l = rsv__grid_linear(g, i, j, k) */
    uint32_t *order;    /* grid order -> caller's sample index */
    uint64_t *slot_key; /* without the dense table, a hash of the occupied cells: their
                           rsv__grid_linear + 1 (0 = empty); NULL with it */
    uint32_t *slot_cell;
    size_t slot_mask;
    int slot_shift; /* 64 - log2(slots): Fibonacci hashing keeps the product's top bits */
} rsv__cell_grid;

/* Builds the grid over n points within the bounds [lo, hi] (theirs), with cells of side
 * `cell`, narrowed along x by the factor `fine` >= 1 where the dense table stays small (all
 * sides enlarged, as little as needed, if the box would need more than 2^21 cells an axis).
 * fine = 0: cubic cells found through the hash alone (the k-NN queries need nothing else).
 * Writes the samples in grid order to out[0..3] (x, y, z, v; v NULL: intensities 0), n
 * floats each, on every core. */
rsv_status rsv__grid_build(rsv__cell_grid *g, rsv__error *err, size_t n, const float *x,
                           const float *y, const float *z, const float *v, const double lo[3],
                           const double hi[3], double cell, int fine, float *const out[4]);
void rsv__grid_free(rsv__cell_grid *g);
size_t rsv__grid_memory(const rsv__cell_grid *g);

/* The cell coordinate of v along axis a, clamped into the grid. */
RSV_HD static inline int64_t rsv__grid_axis(const rsv__cell_grid *g, int a, double v)
{
    double c = (v - g->lo[a]) * g->inv_side[a];
    if (!(c >= 0)) /* (a NaN, from 0 times an infinite 1/side, too) */
        return 0;
    if (c >= (double)g->dims[a])
        return g->dims[a] - 1;
    return (int64_t)c;
}

/* The cell (i, j, k)'s number in row order (k, then j, then i): the samples' sort key, the
 * hash's key (+ 1) and, with the dense table, its index. */
RSV_HD static inline size_t rsv__grid_linear(const rsv__cell_grid *g, int64_t i, int64_t j,
                                             int64_t k)
{
    return ((size_t)k * (size_t)g->dims[1] + (size_t)j) * (size_t)g->dims[0] + (size_t)i;
}

/* The cells of the grid's box, occupied or not (the dense table has one entry more). */
RSV_HD static inline size_t rsv__grid_box_cells(const rsv__cell_grid *g)
{
    return (size_t)g->dims[0] * (size_t)g->dims[1] * (size_t)g->dims[2];
}

/* The occupied cell with coordinates (i, j, k), or RSV__NO_CELL (grids without the dense
 * table). */
RSV_HD static inline uint32_t rsv__grid_find(const rsv__cell_grid *g, int64_t i, int64_t j,
                                             int64_t k)
{
    if (i < 0 || j < 0 || k < 0 || i >= g->dims[0] || j >= g->dims[1] || k >= g->dims[2])
        return RSV__NO_CELL;
    const uint64_t key = (uint64_t)rsv__grid_linear(g, i, j, k) + 1;
    size_t s = (size_t)((key * 0x9E3779B97F4A7C15ull) >> g->slot_shift);
    for (;;) {
        if (g->slot_key[s] == key)
            return g->slot_cell[s];
        if (g->slot_key[s] == 0)
            return RSV__NO_CELL;
        s = (s + 1) & g->slot_mask;
    }
}

/* The samples [*start, *end) of cell (i, j, k), through the dense table or the hash; 0 if
 * it is outside the grid or holds none. */
RSV_HD static inline int rsv__grid_cell(const rsv__cell_grid *g, int64_t i, int64_t j, int64_t k,
                                        size_t *start, size_t *end)
{
    if (i < 0 || j < 0 || k < 0 || i >= g->dims[0] || j >= g->dims[1] || k >= g->dims[2])
        return 0;
    if (g->first) {
        const size_t l = rsv__grid_linear(g, i, j, k);
        *start = g->first[l];
        *end = g->first[l + 1];
        return *end > *start;
    }
    const uint32_t c = rsv__grid_find(g, i, j, k);
    if (c == RSV__NO_CELL)
        return 0;
    *start = g->start[c];
    *end = g->start[c + 1];
    return 1;
}

/* The samples [*start, *end) of the cells i0..i1 of row (j, k), in grid order: one block
 * (empty cells hold none). Needs the dense table. */
RSV_HD static inline void rsv__grid_row(const rsv__cell_grid *g, int64_t i0, int64_t i1, int64_t j,
                                        int64_t k, size_t *start, size_t *end)
{
    const size_t l = rsv__grid_linear(g, 0, j, k);
    *start = g->first[l + (size_t)i0];
    *end = g->first[l + (size_t)i1 + 1];
}

/* The stable sort of n keys in [0, key_max] (cell_sort.c, on every core): sorted[] the keys
 * in order, order[] where each came from. Returns 0, or -1 if out of memory. */
int rsv__cell_sort(const uint64_t *keys, size_t n, uint64_t key_max, uint64_t *sorted,
                   uint32_t *order);

#endif
