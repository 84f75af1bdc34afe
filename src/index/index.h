/* index.h — the spatial index behind every field estimate (internal).
 *
 * An index is built for a radius r over a dataset's samples, which it copies in its own
 * order (cell by cell, or leaf by leaf) so that every candidate block is contiguous: a query
 * hands the caller blocks [start, start+count) of ix->x/y/z/v that may hold samples within
 * r of the point (a superset), and the caller applies the exact test rsv__dist2(). Two
 * implementations: a sparse uniform grid (the default) and the legacy octree.
 * Coordinates are float32 relative to the dataset's origin. Queries are read-only and may
 * run from any number of threads at once. */
#ifndef RSV_INDEX_H
#define RSV_INDEX_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "../core/error.h"
#include "cell_grid.h"

#define RSV__OCTREE_MAX_DEPTH 21
/* The traversal stack of an octree query: 8 children a level pending at most. */
#define RSV__OCTREE_STACK (8 * (RSV__OCTREE_MAX_DEPTH + 2))

typedef struct rsv__octree_node {
    float lo[3], hi[3];
    int32_t child; /* first of 8 consecutive children, or -1 for a leaf */
    uint32_t start, count;
} rsv__octree_node;

typedef struct rsv__octree {
    rsv__octree_node *nodes;
    size_t node_count, node_capacity;
    int max_depth; /* h = floor(log2(R / r)) + 2 */
    int depth;     /* deepest leaf */
    size_t leaves;
} rsv__octree;

typedef struct rsv__index {
    rsv_index_kind kind;
    double radius;
    size_t n;
    float *x, *y, *z, *v; /* samples in index order */
    uint32_t *perm;       /* index order -> dataset order */
    double coord_max;     /* the largest |coordinate| of the samples (for float bounds) */
    rsv__cell_grid grid;  /* RSV_INDEX_GRID */
    rsv__octree octree;   /* RSV_INDEX_OCTREE */
} rsv__index;

/* Builds an index of `kind` for radius r (> 0) over n samples. For the grid, `cell` > 0
 * overrides the cell side (k-NN queries use their own) and `fine` is rsv__grid_build's: 0
 * cubic cells found by the hash alone (enough for k-NN queries), 1 cubic cells with the
 * dense table where it is small, > 1 cells that much narrower along x. */
rsv_status rsv__index_build(rsv__index *ix, rsv__error *err, rsv_index_kind kind, size_t n,
                            const float *x, const float *y, const float *z, const float *v,
                            double r, double cell, int fine);
void rsv__index_free(rsv__index *ix);
size_t rsv__index_memory(const rsv__index *ix);

/* Called for each block of candidates. */
typedef void (*rsv__visit)(void *ctx, size_t start, size_t count);

/* The candidate blocks of the last grid query, kept per thread: consecutive points of a ray
 * usually need the same cells, and then the hash lookups are skipped. */
#define RSV__BLOCK_CACHE 27
typedef struct rsv__block_cache {
    const struct rsv__index *ix;
    int64_t lo[3], hi[3];
    int count; /* -1: empty */
    size_t start[RSV__BLOCK_CACHE], end[RSV__BLOCK_CACHE];
} rsv__block_cache;

/* Visits every block that may hold a sample within r of q (relative coordinates). */
void rsv__index_candidates(const rsv__index *ix, const double q[3], double r, rsv__visit visit,
                           void *ctx);

/* The same through a cache (may be NULL): for the grid, a query needing the same cell range
 * as the cache's last one reuses its blocks. */
void rsv__index_candidates_cached(const rsv__index *ix, const double q[3], double r,
                                  rsv__block_cache *cache, rsv__visit visit, void *ctx);

/* 1 if any sample lies within r of the axis-aligned box [lo, hi] (relative coordinates):
 * distance from the sample to the nearest point of the box < r. Exact; stops at the first
 * sample found. Empty-space skipping asks this of its macrocells. */
int rsv__index_box_occupied(const rsv__index *ix, const double lo[3], const double hi[3], double r);

/* Octree leaf mode (NEIGHBOUR_MODE = 0): the block of the leaf containing q. Returns 0 when
 * q is outside the root or the index is not an octree. */
int rsv__index_leaf(const rsv__index *ix, const double q[3], size_t *start, size_t *count);

/* The squared distance of conventions §3's neighbour test |p - q| < r, in double from the stored
 * float32 sample: every index and every reference in the tests use this one definition. */
RSV_HD static inline double rsv__dist2(float px, float py, float pz, const double q[3])
{
    const double dx = (double)px - q[0], dy = (double)py - q[1], dz = (double)pz - q[2];
    return dx * dx + dy * dy + dz * dz;
}

/* Candidate boxes are padded so float rounding in the exact test can never lose a sample. */
RSV_HD static inline double rsv__padded(double r) { return r * (1 + 1e-5) + 1e-30; }

/* The octree's split plane between lo and hi, and the octant of a point in a node. */
RSV_HD static inline float rsv__octree_split(float lo, float hi) { return 0.5f * (lo + hi); }

RSV_HD static inline int rsv__octree_octant(const rsv__octree_node *nd, float x, float y, float z)
{
    return (x >= rsv__octree_split(nd->lo[0], nd->hi[0])) |
           (y >= rsv__octree_split(nd->lo[1], nd->hi[1])) << 1 |
           (z >= rsv__octree_split(nd->lo[2], nd->hi[2])) << 2;
}

/* The cells overlapping the box [qlo, qhi], clamped to the grid; 0 if it misses the grid. */
RSV_HD static inline int rsv__grid_cell_range(const rsv__cell_grid *g, const double qlo[3],
                                              const double qhi[3], int64_t lo[3], int64_t hi[3])
{
    /* the cell coordinates' floors, by truncation where they are >= 0 (no floor call: it is
     * a long sequence without SSE4.1); a negative one only ever clamps to 0 or misses */
    for (int a = 0; a < 3; a++) {
        const double l = (qlo[a] - g->lo[a]) * g->inv_side[a],
                     h = (qhi[a] - g->lo[a]) * g->inv_side[a];
        if (!(h >= 0) || !(l < (double)g->dims[a])) /* (a NaN misses) */
            return 0;
        lo[a] = l < 0 ? 0 : (int64_t)l;
        hi[a] = h >= (double)g->dims[a] ? g->dims[a] - 1 : (int64_t)h;
    }
    return 1;
}

/* The cells of the range around q, for a query of radius r; 0 if it misses the grid. */
RSV_HD static inline int rsv__grid_query_range(const rsv__cell_grid *g, const double q[3], double r,
                                               int64_t lo[3], int64_t hi[3])
{
    const double rp = rsv__padded(r);
    const double qlo[3] = {q[0] - rp, q[1] - rp, q[2] - rp},
                 qhi[3] = {q[0] + rp, q[1] + rp, q[2] + rp};
    return rsv__grid_cell_range(g, qlo, qhi, lo, hi);
}

#endif
