/* index.c — building and querying the grid and octree indexes. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../core/big_alloc.h"
#include "index.h"
#include "walk.h"


/* ---- octree ------------------------------------------------------------------------------ */

#define OCTREE_LEAF_SIZE 8

static int new_children(rsv__octree *t)
{
    if (t->node_count + 8 > t->node_capacity) {
        size_t cap = t->node_capacity ? 2 * t->node_capacity : 1024;
        rsv__octree_node *p = realloc(t->nodes, cap * sizeof *p);
        if (!p)
            return -1;
        t->nodes = p;
        t->node_capacity = cap;
    }
    int first = (int)t->node_count;
    t->node_count += 8;
    return first;
}

typedef struct octree_build {
    rsv__octree *t;
    const float *x, *y, *z;
    uint32_t *perm, *tmp;
} octree_build;

/* Splits node `id` (holding perm[start .. start+count)) until leaves hold at most 8 samples
 * or the depth limit is reached. Children are stored in octant order, samples stably. */
static int build_node(octree_build *b, int id, size_t start, size_t count, int depth)
{
    rsv__octree *t = b->t;
    t->nodes[id].start = (uint32_t)start;
    t->nodes[id].count = (uint32_t)count;
    t->nodes[id].child = -1;
    if (count <= OCTREE_LEAF_SIZE || depth >= t->max_depth) {
        t->leaves++;
        t->depth = depth > t->depth ? depth : t->depth;
        return 0;
    }
    int first = new_children(t);
    if (first < 0)
        return -1;
    rsv__octree_node parent = t->nodes[id];
    t->nodes[id].child = first;
    size_t counts[8] = {0}, offs[8];
    for (size_t i = start; i < start + count; i++) {
        uint32_t s = b->perm[i];
        counts[rsv__octree_octant(&parent, b->x[s], b->y[s], b->z[s])]++;
    }
    offs[0] = start;
    for (int o = 1; o < 8; o++)
        offs[o] = offs[o - 1] + counts[o - 1];
    size_t fill[8];
    memcpy(fill, offs, sizeof fill);
    for (size_t i = start; i < start + count; i++) {
        uint32_t s = b->perm[i];
        b->tmp[fill[rsv__octree_octant(&parent, b->x[s], b->y[s], b->z[s])]++] = s;
    }
    memcpy(b->perm + start, b->tmp + start, count * sizeof *b->perm);
    for (int o = 0; o < 8; o++) {
        rsv__octree_node *c = &t->nodes[first + o];
        for (int a = 0; a < 3; a++) {
            float mid = rsv__octree_split(parent.lo[a], parent.hi[a]);
            int upper = (o >> a) & 1;
            c->lo[a] = upper ? mid : parent.lo[a];
            c->hi[a] = upper ? parent.hi[a] : mid;
        }
    }
    for (int o = 0; o < 8; o++)
        if (build_node(b, first + o, offs[o], counts[o], depth + 1) != 0)
            return -1;
    return 0;
}

/* h = floor(log2(R / r)) + 2 with R the smallest side of the box; flat sides (0) are
 * ignored, a single point gives depth 0; clamped to [0, 21]. */
static int octree_depth(const float lo[3], const float hi[3], double r)
{
    double side = INFINITY;
    for (int a = 0; a < 3; a++) {
        double s = (double)hi[a] - (double)lo[a];
        if (s > 0 && s < side)
            side = s;
    }
    if (!isfinite(side))
        return 0;
    double h = floor(log2(side / r)) + 2;
    return h < 0 ? 0 : h > RSV__OCTREE_MAX_DEPTH ? RSV__OCTREE_MAX_DEPTH : (int)h;
}

static rsv_status build_octree(rsv__index *ix, rsv__error *err, const float *x, const float *y,
                               const float *z, const double lo[3], const double hi[3])
{
    rsv__octree *t = &ix->octree;
    uint32_t *tmp = malloc(ix->n * sizeof *tmp);
    t->nodes = malloc(1024 * sizeof *t->nodes);
    if (!tmp || !t->nodes) {
        free(tmp);
        return rsv__fail(err, RSV_ERR_NOMEM, "out of memory for an octree");
    }
    t->node_capacity = 1024;
    t->node_count = 1;
    rsv__octree_node *root = &t->nodes[0];
    for (int a = 0; a < 3; a++) { /* the samples' bounds, floats themselves */
        root->lo[a] = (float)lo[a];
        root->hi[a] = (float)hi[a];
    }
    t->max_depth = octree_depth(root->lo, root->hi, ix->radius);
    for (size_t i = 0; i < ix->n; i++)
        ix->perm[i] = (uint32_t)i;
    octree_build b = {t, x, y, z, ix->perm, tmp};
    int rc = build_node(&b, 0, 0, ix->n, 0);
    free(tmp);
    RSV__FAIL_IF(rc != 0, err, RSV_ERR_NOMEM, "out of memory for an octree of %zu samples", ix->n);
    return RSV_OK;
}

static void octree_candidates(const rsv__index *ix, const double q[3], double r, rsv__visit visit,
                              void *ctx)
{
    rsv__octree_walk w;
    rsv__octree_walk_query(&w, ix->octree.nodes, q, r);
    size_t start, count;
    while (rsv__octree_walk_next(&w, &start, &count))
        visit(ctx, start, count);
}

int rsv__index_leaf(const rsv__index *ix, const double q[3], size_t *start, size_t *count)
{
    if (ix->kind != RSV_INDEX_OCTREE || ix->n == 0)
        return 0;
    const rsv__octree_node *nd = rsv__octree_leaf_of(ix->octree.nodes, q);
    if (!nd)
        return 0;
    *start = nd->start;
    *count = nd->count;
    return 1;
}

/* ---- grid -------------------------------------------------------------------------------- */

typedef struct block_merge {
    rsv__visit visit;
    void *ctx;
    size_t start, end;
} block_merge;

/* Joins blocks that follow each other in memory into one visit. */
static void merge_block(block_merge *m, size_t start, size_t end)
{
    if (start == m->end) {
        m->end = end;
        return;
    }
    if (m->end > m->start)
        m->visit(m->ctx, m->start, m->end - m->start);
    m->start = start;
    m->end = end;
}

/* Visits the samples of the cells of a range in the grid walk's order (walk.h),
 * neighbouring blocks merged. Stops once *stop (may be NULL) is set. */
static void visit_range(const rsv__cell_grid *g, const int64_t lo[3], const int64_t hi[3],
                        rsv__visit visit, void *ctx, const int *stop)
{
    block_merge m = {visit, ctx, 0, 0};
    rsv__grid_walk w;
    rsv__grid_walk_init(&w, g, lo, hi);
    size_t start, end;
    while (!(stop && *stop) && rsv__grid_walk_next(&w, &start, &end))
        if (end > start)
            merge_block(&m, start, end);
    if (m.end > m.start && !(stop && *stop))
        visit(ctx, m.start, m.end - m.start);
}

static void grid_candidates(const rsv__index *ix, const double q[3], double r, rsv__visit visit,
                            void *ctx)
{
    int64_t lo[3], hi[3];
    if (rsv__grid_query_range(&ix->grid, q, r, lo, hi))
        visit_range(&ix->grid, lo, hi, visit, ctx, NULL);
}

/* ---- common ------------------------------------------------------------------------------ */

/* The bounds of the samples, on every core. */
static void bounds_of(size_t n, const float *const c3[3], double lo[3], double hi[3])
{
    for (int a = 0; a < 3; a++) {
        const float *c = c3[a];
        float l = INFINITY, h = -INFINITY;
#pragma omp parallel for reduction(min : l) reduction(max : h) if (n >= 65536)
        for (size_t i = 0; i < n; i++) {
            l = c[i] < l ? c[i] : l;
            h = c[i] > h ? c[i] : h;
        }
        lo[a] = l;
        hi[a] = h;
    }
}

rsv_status rsv__index_build(rsv__index *ix, rsv__error *err, rsv_index_kind kind, size_t n,
                            const float *x, const float *y, const float *z, const float *v,
                            double r, double cell, int fine)
{
    memset(ix, 0, sizeof *ix);
    RSV__FAIL_IF(!(r > 0) || !isfinite(r), err, RSV_ERR_ARGUMENT,
                 "the index radius must be a positive number (got %g)", r);
    RSV__FAIL_IF(n == 0 || n >= UINT32_MAX, err, RSV_ERR_EMPTY,
                 "cannot index %zu samples (1 to 4294967294)", n);
    RSV__FAIL_IF(kind != RSV_INDEX_GRID && kind != RSV_INDEX_OCTREE, err, RSV_ERR_ARGUMENT,
                 "unknown index kind %d", (int)kind);
    ix->kind = kind;
    ix->radius = r;
    ix->n = n;
    double lo[3], hi[3];
    bounds_of(n, (const float *const[3]){x, y, z}, lo, hi);
    for (int a = 0; a < 3; a++) /* the largest |coordinate|: that of a bound */
        ix->coord_max = fmax(ix->coord_max, fmax(fabs(lo[a]), fabs(hi[a])));
    ix->x = rsv__alloc_big(n * sizeof *ix->x);
    ix->y = rsv__alloc_big(n * sizeof *ix->y);
    ix->z = rsv__alloc_big(n * sizeof *ix->z);
    ix->v = rsv__alloc_big(n * sizeof *ix->v);
    rsv_status st = RSV_OK;
    if (!ix->x || !ix->y || !ix->z || !ix->v)
        st = rsv__fail(err, RSV_ERR_NOMEM, "out of memory copying %zu samples into the index", n);
    else if (kind == RSV_INDEX_GRID) { /* the grid writes the copy as it sorts */
        float *const out[4] = {ix->x, ix->y, ix->z, ix->v};
        st = rsv__grid_build(&ix->grid, err, n, x, y, z, v, lo, hi, cell > 0 ? cell : r, fine, out);
        if (st == RSV_OK)
            ix->perm = ix->grid.order; /* shared: freed with the grid */
    } else {
        ix->perm = malloc(n * sizeof *ix->perm);
        st = ix->perm ? build_octree(ix, err, x, y, z, lo, hi)
                      : rsv__fail(err, RSV_ERR_NOMEM, "out of memory for an octree");
        if (st == RSV_OK) /* the copy in leaf order */
            for (size_t i = 0; i < n; i++) {
                const uint32_t s = ix->perm[i];
                ix->x[i] = x[s];
                ix->y[i] = y[s];
                ix->z[i] = z[s];
                ix->v[i] = v ? v[s] : 0.0f;
            }
    }
    if (st != RSV_OK) {
        rsv__index_free(ix);
        return st;
    }
    return RSV_OK;
}

void rsv__index_free(rsv__index *ix)
{
    if (ix->kind == RSV_INDEX_OCTREE)
        free(ix->perm);
    rsv__grid_free(&ix->grid);
    free(ix->octree.nodes);
    free(ix->x);
    free(ix->y);
    free(ix->z);
    free(ix->v);
    memset(ix, 0, sizeof *ix);
}

size_t rsv__index_memory(const rsv__index *ix)
{
    size_t bytes = ix->n * 4 * sizeof(float);
    if (ix->kind == RSV_INDEX_GRID)
        bytes += rsv__grid_memory(&ix->grid);
    else
        bytes += ix->n * sizeof *ix->perm + ix->octree.node_count * sizeof(rsv__octree_node);
    return bytes;
}

void rsv__index_candidates(const rsv__index *ix, const double q[3], double r, rsv__visit visit,
                           void *ctx)
{
    if (ix->kind == RSV_INDEX_GRID)
        grid_candidates(ix, q, r, visit, ctx);
    else
        octree_candidates(ix, q, r, visit, ctx);
}

/* ---- box queries ------------------------------------------------------------------------- */

typedef struct box_acc {
    const rsv__index *ix;
    const double *lo, *hi;
    double r2;
    int found;
} box_acc;

/* Squared distance from sample i to the box. */
static double box_dist2(const rsv__index *ix, size_t i, const double lo[3], const double hi[3])
{
    const double p[3] = {ix->x[i], ix->y[i], ix->z[i]};
    double d2 = 0;
    for (int a = 0; a < 3; a++) {
        double d = p[a] < lo[a] ? lo[a] - p[a] : p[a] > hi[a] ? p[a] - hi[a] : 0;
        d2 += d * d;
    }
    return d2;
}

static void box_visit(void *ctx, size_t start, size_t count)
{
    box_acc *b = ctx;
    for (size_t i = start; i < start + count && !b->found; i++)
        b->found = box_dist2(b->ix, i, b->lo, b->hi) < b->r2;
}

int rsv__index_box_occupied(const rsv__index *ix, const double lo[3], const double hi[3], double r)
{
    box_acc b = {ix, lo, hi, r * r, 0};
    const double rp = rsv__padded(r);
    if (ix->kind == RSV_INDEX_GRID) {
        const rsv__cell_grid *g = &ix->grid;
        int64_t c0[3], c1[3];
        const double blo[3] = {lo[0] - rp, lo[1] - rp, lo[2] - rp},
                     bhi[3] = {hi[0] + rp, hi[1] + rp, hi[2] + rp};
        if (!rsv__grid_cell_range(g, blo, bhi, c0, c1))
            return 0;
        visit_range(g, c0, c1, box_visit, &b, &b.found);
        return b.found;
    }
    const double qlo[3] = {lo[0] - rp, lo[1] - rp, lo[2] - rp},
                 qhi[3] = {hi[0] + rp, hi[1] + rp, hi[2] + rp};
    rsv__octree_walk w;
    rsv__octree_walk_init(&w, ix->octree.nodes, qlo, qhi);
    size_t start, count;
    while (!b.found && rsv__octree_walk_next(&w, &start, &count))
        box_visit(&b, start, count);
    return b.found;
}

/* Collects the merged blocks of a grid query into the cache instead of visiting them. */
typedef struct cache_fill {
    rsv__block_cache *cache;
    int overflow;
} cache_fill;

static void fill_visit(void *ctx, size_t start, size_t count)
{
    cache_fill *f = ctx;
    if (f->cache->count >= RSV__BLOCK_CACHE) {
        f->overflow = 1;
        return;
    }
    f->cache->start[f->cache->count] = start;
    f->cache->end[f->cache->count] = start + count;
    f->cache->count++;
}

void rsv__index_candidates_cached(const rsv__index *ix, const double q[3], double r,
                                  rsv__block_cache *cache, rsv__visit visit, void *ctx)
{
    if (!cache || ix->kind != RSV_INDEX_GRID) {
        rsv__index_candidates(ix, q, r, visit, ctx);
        return;
    }
    int64_t lo[3], hi[3];
    if (!rsv__grid_query_range(&ix->grid, q, r, lo, hi))
        return; /* the sphere misses the grid */
    int same = cache->ix == ix && cache->count >= 0;
    for (int a = 0; a < 3 && same; a++)
        same = cache->lo[a] == lo[a] && cache->hi[a] == hi[a];
    if (!same) {
        cache->ix = ix;
        cache->count = 0;
        memcpy(cache->lo, lo, sizeof lo);
        memcpy(cache->hi, hi, sizeof hi);
        cache_fill f = {cache, 0};
        visit_range(&ix->grid, lo, hi, fill_visit, &f, NULL);
        if (f.overflow) { /* more blocks than the cache holds: no caching for this range */
            cache->count = -1;
            visit_range(&ix->grid, lo, hi, visit, ctx, NULL);
            return;
        }
    }
    for (int b = 0; b < cache->count; b++)
        visit(ctx, cache->start[b], cache->end[b] - cache->start[b]);
}
