/* cell_grid.h — a sparse uniform grid over samples: samples sorted by the Morton key of
 * their cell, each occupied cell a contiguous run, occupied cells found through a hash
 * table. Memory follows the samples (about 44 bytes an occupied cell), not the box.
 * Shared by the radius index and the k-NN queries (internal). */
#ifndef RSV_CELL_GRID_H
#define RSV_CELL_GRID_H

#include <stddef.h>
#include <stdint.h>

#include "../core/error_internal.h"
#include "../core/hd.h"

#define RSV__GRID_AXIS_BITS 21
#define RSV__GRID_AXIS_CELLS ((int64_t)1 << RSV__GRID_AXIS_BITS)
#define RSV__NO_CELL UINT32_MAX

typedef struct rsv__cell_grid {
    double lo[3];      /* corner of cell (0,0,0) */
    double cell;       /* cell side */
    int64_t dims[3];   /* cells along each axis */
    size_t n;          /* samples */
    size_t cells;      /* occupied cells */
    uint64_t *keys;    /* Morton key of each occupied cell, ascending */
    size_t *start;     /* samples of cell c: [start[c], start[c+1]) in grid order */
    uint32_t *order;   /* grid order -> caller's sample index */
    uint64_t *slot_key; /* hash table of cells: packed (i, j, k) + 1 (0 = empty) */
    uint32_t *slot_cell;
    size_t slot_mask;
    int slot_shift;    /* 64 - log2(slots): Fibonacci hashing keeps the product's top bits */
} rsv__cell_grid;

/* Builds the grid over n points with cells of side `cell` (enlarged if the box would need
 * more than 2^21 cells an axis). */
rsv_status rsv__grid_build(rsv__cell_grid *g, rsv__error *err, size_t n, const float *x,
                           const float *y, const float *z, double cell);
void rsv__grid_free(rsv__cell_grid *g);
size_t rsv__grid_memory(const rsv__cell_grid *g);

/* The cell coordinate of v along axis a, clamped into the grid. */
RSV_HD static inline int64_t rsv__grid_axis(const rsv__cell_grid *g, int a, double v)
{
    double c = (v - g->lo[a]) / g->cell;
    if (c < 0)
        return 0;
    if (c >= (double)g->dims[a])
        return g->dims[a] - 1;
    return (int64_t)c;
}

/* The Morton key of cell (i, j, k). */
uint64_t rsv__morton(int64_t i, int64_t j, int64_t k);

/* Cell coordinates packed 21 bits each: the hash key (cheaper than the Morton key, which
 * only orders the samples). */
RSV_HD static inline uint64_t rsv__grid_pack(int64_t i, int64_t j, int64_t k)
{
    return (uint64_t)i | (uint64_t)j << RSV__GRID_AXIS_BITS | (uint64_t)k << (2 * RSV__GRID_AXIS_BITS);
}

/* The occupied cell with coordinates (i, j, k), or RSV__NO_CELL. */
RSV_HD static inline uint32_t rsv__grid_find(const rsv__cell_grid *g, int64_t i, int64_t j, int64_t k)
{
    if (i < 0 || j < 0 || k < 0 || i >= g->dims[0] || j >= g->dims[1] || k >= g->dims[2])
        return RSV__NO_CELL;
    const uint64_t key = rsv__grid_pack(i, j, k) + 1;
    size_t s = (size_t)((key * 0x9E3779B97F4A7C15ull) >> g->slot_shift);
    for (;;) {
        if (g->slot_key[s] == key)
            return g->slot_cell[s];
        if (g->slot_key[s] == 0)
            return RSV__NO_CELL;
        s = (s + 1) & g->slot_mask;
    }
}

/* Sorts (key, value) pairs by key (LSD radix). Returns 0, or -1 if out of memory. */
int rsv__radix_sort(uint64_t *keys, uint32_t *values, size_t n);

#endif
