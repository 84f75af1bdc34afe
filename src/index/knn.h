/* knn.h — k nearest neighbours by ring search over a grid index (internal). */
#ifndef RSV_KNN_H
#define RSV_KNN_H

#include "index.h"

/* A neighbour found by a query. `index` is the dataset's sample index. */
typedef struct rsv__knn_result {
    size_t index;
    double dist2;
    double off[3]; /* neighbour - query */
} rsv__knn_result;

/* Accepts candidate `index` (dataset order) at offset `off` from the query. */
typedef int (*rsv__knn_accept)(const void *ctx, size_t index, const double off[3]);

/* Finds up to k nearest accepted samples to q (excluding dataset index `self`, SIZE_MAX for
 * none) within max_dist (INFINITY: anywhere) into out[0..k), nearest first. The index must
 * be a grid of cubic cells (built with fine 0 or 1: its rings count cells of side g->cell).
 * Returns how many were found. */
int rsv__knn_query(const rsv__index *ix, const double q[3], size_t self, int k, double max_dist,
                   rsv__knn_accept accept, const void *ctx, rsv__knn_result *out);

#endif
