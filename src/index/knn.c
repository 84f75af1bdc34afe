/* knn.c — ring search: visit the cells at Chebyshev distance 0, 1, 2, ... from the query's
 * cell and stop once the k-th best is nearer than any cell of the next ring. */
#include <math.h>
#include <stdlib.h>

#include "knn.h"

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

static void scan_cell(const rsv__index *ix, size_t start, size_t end, const double q[3],
                      size_t self, int k, rsv__knn_accept accept, const void *ctx,
                      rsv__knn_result *out, int *found)
{
    for (size_t i = start; i < end; i++) {
        rsv__knn_result cand = {.index = ix->perm[i]};
        if (cand.index == self)
            continue;
        cand.off[0] = ix->x[i] - q[0];
        cand.off[1] = ix->y[i] - q[1];
        cand.off[2] = ix->z[i] - q[2];
        cand.dist2 = cand.off[0] * cand.off[0] + cand.off[1] * cand.off[1] +
                     cand.off[2] * cand.off[2];
        if ((*found < k || cand.dist2 < out[k - 1].dist2) &&
            (!accept || accept(ctx, cand.index, cand.off)))
            keep_best(out, found, k, &cand);
    }
}

int rsv__knn_query(const rsv__index *ix, const double q[3], size_t self, int k, double max_dist,
                   rsv__knn_accept accept, const void *ctx, rsv__knn_result *out)
{
    const rsv__cell_grid *g = &ix->grid;
    int64_t home[3], max_ring = 0;
    for (int a = 0; a < 3; a++) {
        home[a] = (int64_t)floor((q[a] - g->lo[a]) * g->inv_side[a]); /* as rsv__grid_axis */
        int64_t to_low = llabs(home[a]), to_high = llabs(g->dims[a] - 1 - home[a]);
        int64_t reach = to_low > to_high ? to_low : to_high;
        max_ring = reach > max_ring ? reach : max_ring;
    }
    if (max_dist / g->cell + 1 < (double)max_ring) /* cells of ring R are >= (R-1) cells away */
        max_ring = (int64_t)(max_dist / g->cell) + 1;
    int found = 0;
    for (int64_t ring = 0; ring <= max_ring; ring++) {
        for (int64_t dz = -ring; dz <= ring; dz++)
            for (int64_t dy = -ring; dy <= ring; dy++) {
                int edge = ring == 0 || dz == -ring || dz == ring || dy == -ring || dy == ring;
                for (int64_t dx = -ring; dx <= ring; dx += edge ? 1 : 2 * ring) {
                    size_t s, e;
                    if (rsv__grid_cell(g, home[0] + dx, home[1] + dy, home[2] + dz, &s, &e))
                        scan_cell(ix, s, e, q, self, k, accept, ctx, out, &found);
                }
            }
        if (found == k && out[k - 1].dist2 <= (double)ring * g->cell * (double)ring * g->cell)
            break;
    }
    while (found > 0 && out[found - 1].dist2 > max_dist * max_dist)
        found--;
    return found;
}
