/* walk.h — the visit of an index's candidate blocks, in one place for every path: the CPU's
 * queries (index.c) and the GPU's kernels (gpu/scene.h) step through the same blocks in the
 * same order with these RSV_HD iterators (no callback: a GPU thread cannot afford one).
 *
 *   the grid:   the cells of a range, k then j then i (a row's cells as one block with the
 *               dense table, else each occupied cell's block);
 *   the octree: the leaves overlapping a box, in octant (memory) order;
 *   leaf mode:  the leaf holding a point. */
#ifndef RSV_INDEX_WALK_H
#define RSV_INDEX_WALK_H

#include "index.h"

/* ---- the grid ---------------------------------------------------------------------------- */

typedef struct rsv__grid_walk {
    const rsv__cell_grid *g;
    int64_t lo[3], hi[3];
    int64_t i, j, k; /* the next cell (the next row with the dense table) */
} rsv__grid_walk;

/* The walk over the cells [lo, hi] (rsv__grid_cell_range's). */
RSV_HD static inline void rsv__grid_walk_init(rsv__grid_walk *w, const rsv__cell_grid *g,
                                              const int64_t lo[3], const int64_t hi[3])
{
    w->g = g;
    for (int a = 0; a < 3; a++) {
        w->lo[a] = lo[a];
        w->hi[a] = hi[a];
    }
    w->i = lo[0];
    w->j = lo[1];
    w->k = lo[2];
}

/* The next block [*start, *end) (with the dense table, a row's, which may be empty);
 * 0 when the range is done. */
RSV_HD RSV_HOT static inline int rsv__grid_walk_next(rsv__grid_walk *w, size_t *start, size_t *end)
{
    const rsv__cell_grid *g = w->g;
    if (g->first) { /* the dense table: a row's cells are one block */
        if (w->k > w->hi[2])
            return 0;
        rsv__grid_row(g, w->lo[0], w->hi[0], w->j, w->k, start, end);
        if (++w->j > w->hi[1]) {
            w->j = w->lo[1];
            w->k++;
        }
        return 1;
    }
    while (w->k <= w->hi[2]) { /* the hash: each occupied cell's block */
        const int found = rsv__grid_cell(g, w->i, w->j, w->k, start, end);
        if (++w->i > w->hi[0]) {
            w->i = w->lo[0];
            if (++w->j > w->hi[1]) {
                w->j = w->lo[1];
                w->k++;
            }
        }
        if (found)
            return 1;
    }
    return 0;
}

/* ---- the octree -------------------------------------------------------------------------- */

typedef struct rsv__octree_walk {
    const rsv__octree_node *nodes;
    double lo[3], hi[3];
    int32_t stack[RSV__OCTREE_STACK];
    int top;
} rsv__octree_walk;

/* The walk over the leaves that overlap the box [lo, hi]. */
RSV_HD static inline void rsv__octree_walk_init(rsv__octree_walk *w, const rsv__octree_node *nodes,
                                                const double lo[3], const double hi[3])
{
    w->nodes = nodes;
    for (int a = 0; a < 3; a++) {
        w->lo[a] = lo[a];
        w->hi[a] = hi[a];
    }
    w->top = 0;
    w->stack[w->top++] = 0;
}

/* The walk over the leaves that may hold a sample within r of q (the padded cube). */
RSV_HD static inline void rsv__octree_walk_query(rsv__octree_walk *w, const rsv__octree_node *nodes,
                                                 const double q[3], double r)
{
    const double rp = rsv__padded(r);
    const double lo[3] = {q[0] - rp, q[1] - rp, q[2] - rp},
                 hi[3] = {q[0] + rp, q[1] + rp, q[2] + rp};
    rsv__octree_walk_init(w, nodes, lo, hi);
}

/* The next leaf's block [*start, *start + *count) (not empty); 0 when the walk is done. */
RSV_HD RSV_HOT static inline int rsv__octree_walk_next(rsv__octree_walk *w, size_t *start,
                                                       size_t *count)
{
    while (w->top > 0) {
        const rsv__octree_node *nd = &w->nodes[w->stack[--w->top]];
        if (nd->count == 0 || nd->lo[0] > w->hi[0] || nd->hi[0] < w->lo[0] ||
            nd->lo[1] > w->hi[1] || nd->hi[1] < w->lo[1] || nd->lo[2] > w->hi[2] ||
            nd->hi[2] < w->lo[2])
            continue;
        if (nd->child < 0) {
            *start = nd->start;
            *count = nd->count;
            return 1;
        }
        for (int o = 7; o >= 0; o--) /* pushed in reverse: visited in octant (memory) order */
            w->stack[w->top++] = nd->child + o;
    }
    return 0;
}

/* Leaf mode (NEIGHBOUR_MODE = 0): the leaf holding q (compared in float, as the octree was
 * built), or NULL when q lies outside the root. */
RSV_HD static inline const rsv__octree_node *rsv__octree_leaf_of(const rsv__octree_node *nodes,
                                                                 const double q[3])
{
    const float qf[3] = {(float)q[0], (float)q[1], (float)q[2]};
    const rsv__octree_node *nd = &nodes[0];
    for (int a = 0; a < 3; a++)
        if (qf[a] < nd->lo[a] || qf[a] > nd->hi[a])
            return NULL;
    while (nd->child >= 0)
        nd = &nodes[nd->child + rsv__octree_octant(nd, qf[0], qf[1], qf[2])];
    return nd;
}

#endif
