/* knn_grid.h — k-nearest-neighbour queries over a dataset's samples on a sparse uniform
 * grid (cells sorted by key; only occupied cells stored). Used for spacing statistics
 * (internal). */
#ifndef RSV_KNN_GRID_H
#define RSV_KNN_GRID_H

#include <stddef.h>
#include <stdint.h>

#include "../core/error_internal.h"

typedef struct rsv__knn_grid {
    double cell;          /* cell side */
    double lo[3];         /* grid corner (relative coordinates) */
    size_t n;             /* samples */
    size_t cells;         /* occupied cells */
    uint64_t *keys;       /* key of each occupied cell, ascending */
    size_t *start;        /* samples of cell c: order[start[c] .. start[c+1]) */
    uint32_t *order;      /* sample indices sorted by cell */
    float *p;             /* xyz of order[i], interleaved (for locality) */
    int64_t dims[3];
} rsv__knn_grid;

/* Accepts candidate `index` at offset `off` (candidate - query) for a query. */
typedef int (*rsv__knn_accept)(const void *ctx, size_t index, const double off[3]);

/* Builds the grid over n points (x, y, z) with the given cell side. */
rsv_status rsv__knn_build(rsv__knn_grid *g, rsv__error *err, size_t n, const float *x,
                          const float *y, const float *z, double cell);
void rsv__knn_free(rsv__knn_grid *g);

/* The nearest neighbours found by a query, nearest first. */
typedef struct rsv__knn_result {
    size_t index;
    double dist2;
    double off[3]; /* neighbour - query */
} rsv__knn_result;

/* Finds up to k nearest accepted points to q (excluding index `self`, may be SIZE_MAX)
 * within `max_dist` (INFINITY: anywhere) into out[0..k). Returns how many were found. */
int rsv__knn_query(const rsv__knn_grid *g, const double q[3], size_t self, int k,
                   double max_dist, rsv__knn_accept accept, const void *ctx,
                   rsv__knn_result *out);

#endif
