/* scene.h — one ray of the GPU backend, as plain data and RSV_HD functions (internal).
 *
 * A scene is everything a frame needs, flattened: the index (samples in index order, the
 * grid's hash table or the octree's nodes), the interpolator's settings, the macrocells of
 * exact skipping, the camera, the transfer function and the compositing settings. Its
 * pointers address device memory when the CUDA backend runs it and host memory when the
 * host runs it (scene.c), so the tests run on the CPU the code the GPU runs. The functions
 * follow rsv__march and rsv__estimate step by step: the same candidates in the same order,
 * the same exact test, weights, skipping lattice and compositing (src/ray/), and kriging's
 * system and solve (estimate.h: the covariance form, a Cholesky factorisation in double),
 * with at most RSV__GPU_KRIGING_MAX neighbours kept by insertion (the CPU sorts: the same
 * K) and exp() one at a time (the CPU takes libmvec's two at a time: a few ulp apart).
 *
 * Nothing here allocates, calls back or touches global state. */
#ifndef RSV_GPU_SCENE_H
#define RSV_GPU_SCENE_H

#include <stddef.h>
#include <stdint.h>

#include "../core/hd.h"
#include "../index/index.h"
#include "../index/walk.h"
#include "../interp/estimate.h"
#include "../ray/walk.h"

typedef struct rsv__scene {
    rsv__index ix;  /* by value: x, y, z, v, grid.start/first/slot_key/slot_cell, octree.nodes */
    rsv__interp in; /* in.ix is not used */
    rsv__macrocells mc;
    rsv__camera cam;
    double lo[3], hi[3]; /* the bounds, relative */
    double step, inv_log_max;
    int skip;              /* rsv_skip_method */
    rsv__compositing comp; /* its tf_x, tf_rgba: tf_n entries */
    double background[3];
    int transparent;
    const unsigned char *mask; /* the ray mask's live tiles (rsv__mask_live; NULL: all live) */
    int mask_tiles_x;
} rsv__scene;

/* The code paths of a scene, as constants the GPU's kernels are compiled for (so that a
 * kernel carries no memory of the paths it does not take): kriging, and the octree (with
 * or without leaf mode) instead of the grid. */
#define RSV__SCENE_KRIGING 1
#define RSV__SCENE_TREE 2

/* A point's accumulation over its candidates (IDW's sums, or kriging's nearest K). */
typedef struct rsv__scene_acc {
    const double *q;
    rsv__idw_sums sums;
    uint32_t count;  /* the candidates within r (kriging's, before the cap) */
    float keep2;     /* the float pre-filter's bound */
    int test_radius; /* 0 in leaf mode */
    uint64_t tested;
    rsv__knn *knn; /* kriging: the nearest K; NULL for IDW */
    int k_max;
} rsv__scene_acc;

/* The candidates [start, end) of one block: the float pre-filter, the exact test of
 * conventions §3, then IDW's sums or kriging's selection. */
RSV_HD static inline void rsv__scene_block(const rsv__scene *sc, rsv__scene_acc *acc, size_t start,
                                           size_t end)
{
    const rsv__index *ix = &sc->ix;
    const double *q = acc->q;
    const float qx = (float)q[0], qy = (float)q[1], qz = (float)q[2];
    acc->tested += end - start;
    for (size_t i = start; i < end; i++) {
        if (acc->test_radius) {
            const float fx = ix->x[i] - qx, fy = ix->y[i] - qy, fz = ix->z[i] - qz;
            if (!(fx * fx + fy * fy + fz * fz < acc->keep2))
                continue;
        }
        const double dx = (double)ix->x[i] - q[0], dy = (double)ix->y[i] - q[1],
                     dz = (double)ix->z[i] - q[2];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (acc->test_radius && !(d2 < sc->in.r2))
            continue;
        if (acc->knn) {
            acc->count++;
            rsv__knn_insert(acc->knn, acc->k_max, d2, (uint32_t)i);
            continue;
        }
        rsv__idw_add(&sc->in, &acc->sums, d2, dx, dy, dz, ix->v[i]);
    }
}

/* Every candidate block of q (paths: rsv__scene_paths), in the CPU index's order: the grid's cells of the query range
 * (k, j, i; a row at a time with the dense table), the octree's leaves overlapping the padded box (octant order), or in leaf mode
 * the leaf holding q. */
RSV_HD static inline void rsv__scene_candidates(const rsv__scene *sc, int paths,
                                                rsv__scene_acc *acc)
{
    const rsv__index *ix = &sc->ix;
    const double *q = acc->q;
    size_t start, end;
    if (!(paths & RSV__SCENE_TREE)) {
        int64_t lo[3], hi[3];
        if (!rsv__grid_query_range(&ix->grid, q, sc->in.r, lo, hi))
            return;
        rsv__grid_walk w;
        rsv__grid_walk_init(&w, &ix->grid, lo, hi);
        while (rsv__grid_walk_next(&w, &start, &end))
            rsv__scene_block(sc, acc, start, end);
        return;
    }
    if (sc->in.leaf_mode) {
        const rsv__octree_node *nd = rsv__octree_leaf_of(ix->octree.nodes, q);
        if (nd)
            rsv__scene_block(sc, acc, nd->start, (size_t)nd->start + nd->count);
        return;
    }
    rsv__octree_walk w;
    rsv__octree_walk_query(&w, ix->octree.nodes, q, sc->in.r);
    size_t count;
    while (rsv__octree_walk_next(&w, &start, &count))
        rsv__scene_block(sc, acc, start, start + count);
}

/* The paths a scene takes (RSV__SCENE_*). */
RSV_HD static inline int rsv__scene_paths(const rsv__scene *sc)
{
    return (sc->in.method == RSV_INTERP_KRIGING ? RSV__SCENE_KRIGING : 0) |
           (sc->ix.kind == RSV_INDEX_OCTREE ? RSV__SCENE_TREE : 0);
}

RSV_HD static inline void rsv__scene_acc_init(const rsv__scene *sc, rsv__scene_acc *acc,
                                              const double q[3], rsv__knn *knn)
{
    acc->q = q;
    acc->sums = (rsv__idw_sums){0, 0, 0, 0, 0};
    acc->count = 0;
    acc->test_radius = !sc->in.leaf_mode;
    acc->keep2 = acc->test_radius ? rsv__prefilter_bound(sc->in.r, sc->ix.coord_max, q) : 0;
    acc->tested = 0;
    acc->knn = knn;
    acc->k_max = sc->in.kriging_max;
    if (knn)
        knn->count = 0;
}

/* Kriging's estimate from the kept neighbours (estimate.h's system in covariance form and
 * its solve); 0 when the system is singular or the value not finite. */
RSV_HD static inline int rsv__scene_krige(const rsv__scene *sc, const rsv__knn *k,
                                          const double q[3], double *value)
{
    const int m = k->count;
    const rsv__index *ix = &sc->ix;
    double L[RSV__GPU_KRIGING_MAX * (RSV__GPU_KRIGING_MAX + 1) / 2]; /* packed lower, by rows */
    double x[RSV__GPU_KRIGING_MAX], y[RSV__GPU_KRIGING_MAX];
    double px[RSV__GPU_KRIGING_MAX], py[RSV__GPU_KRIGING_MAX], pz[RSV__GPU_KRIGING_MAX],
        v[RSV__GPU_KRIGING_MAX];
    for (int i = 0; i < m; i++) {
        px[i] = ix->x[k->idx[i]];
        py[i] = ix->y[k->idx[i]];
        pz[i] = ix->z[k->idx[i]];
        v[i] = ix->v[k->idx[i]];
    }
    rsv__kriging_system(&sc->in, m, px, py, pz, q, L, x);
    return rsv__kriging_solve_covariance(m, L, x, y, v, value);
}

/* The estimate at q (relative coordinates), as rsv__estimate: *nb the neighbours used,
 * counters in *cnt. paths is rsv__scene_paths(sc), a constant in the GPU's kernels. */
RSV_HD static inline double rsv__scene_estimate(const rsv__scene *sc, int paths, const double q[3],
                                                uint32_t *nb, rsv__ray_counts *cnt)
{
    rsv__scene_acc acc;
    if (!(paths & RSV__SCENE_KRIGING)) {
        rsv__scene_acc_init(sc, &acc, q, NULL);
        rsv__scene_candidates(sc, paths, &acc);
        cnt->candidates += acc.tested;
        cnt->neighbours += acc.sums.count;
        *nb = acc.sums.count;
        return rsv__idw_value(&acc.sums);
    }
    rsv__knn knn;
    rsv__scene_acc_init(sc, &acc, q, &knn);
    rsv__scene_candidates(sc, paths, &acc);
    cnt->candidates += acc.tested;
    cnt->neighbours += acc.count;
    *nb = (uint32_t)knn.count;
    if (acc.count == 0)
        return 0.0;
    if (acc.count == 1)
        return sc->ix.v[knn.idx[0]];
    double value;
    if (rsv__scene_krige(sc, &knn, q, &value))
        return value;
    cnt->fallbacks++;
    rsv__idw_sums idw = {0, 0, 0, 0, 0}; /* IDW over the kept neighbours */
    for (int i = 0; i < knn.count; i++) {
        const uint32_t s = knn.idx[i];
        rsv__idw_add(&sc->in, &idw, knn.d2[i], (double)sc->ix.x[s] - q[0],
                     (double)sc->ix.y[s] - q[1], (double)sc->ix.z[s] - q[2], sc->ix.v[s]);
    }
    return rsv__idw_value(&idw);
}

/* Marches the ray of pixel (i, j) as rsv__march does (without a trace): out gets DVR's
 * associated colour and opacity, or MIP's / sum's TF colour and 1 (0 on a miss). */
RSV_HD static inline void rsv__scene_march(const rsv__scene *sc, int paths, int i, int j,
                                           double out[4], rsv__ray_counts *cnt)
{
    out[0] = out[1] = out[2] = out[3] = 0;
    const int exact = sc->skip == RSV_SKIP_EXACT;
    rsv__walk w;
    if (!rsv__walk_begin(&w, &sc->cam, i, j, sc->lo, sc->hi, sc->step, exact, sc->mask,
                         sc->mask_tiles_x, cnt))
        return;
    for (int s; (s = rsv__walk_next(&w, &sc->mc, exact, cnt)) != RSV__WALK_END;) {
        if (s != RSV__WALK_POINT)
            continue;
        uint32_t nb = 0;
        const double v = rsv__scene_estimate(sc, paths, w.q, &nb, cnt);
        if (!rsv__walk_add(&w, &sc->comp, v, nb, cnt))
            break;
    }
    rsv__ray_result(&sc->comp, &w.acc, out);
}

/* The pixel (i, j) of a scene, as the CPU renderer stores it (paths: rsv__scene_paths). */
RSV_HD static inline void rsv__scene_pixel(const rsv__scene *sc, int paths, int i, int j,
                                           unsigned char px[4], rsv__ray_counts *cnt)
{
    double res[4];
    rsv__scene_march(sc, paths, i, j, res, cnt);
    rsv__store_pixel(sc->comp.mode, sc->transparent, sc->background, res, px);
}

/* The pixels of a progressive level of `stride` (every stride-th column and row; the
 * coarser level's pixels excepted when skip_coarser), numbered n = 0 .. rsv__level_count - 1
 * in tiles of 8 x 4 level pixels, so that a warp of 32 GPU threads casts 32 neighbouring
 * rays (through the same cells) rather than a row's. Returns 0 for an n that names no pixel
 * to cast: beyond the image in a border tile, or one of the coarser level. */
#define RSV__TILE_W 8
#define RSV__TILE_H 4

RSV_HD static inline long rsv__level_count(int width, int height, int stride)
{
    const long cols = (width + stride - 1) / stride, rows = (height + stride - 1) / stride;
    return ((cols + RSV__TILE_W - 1) / RSV__TILE_W) * ((rows + RSV__TILE_H - 1) / RSV__TILE_H) *
           (RSV__TILE_W * RSV__TILE_H);
}

RSV_HD static inline int rsv__level_pixel(int width, int height, int stride, int skip_coarser,
                                          long n, int *i, int *j)
{
    const long cols = (width + stride - 1) / stride, rows = (height + stride - 1) / stride;
    const long tiles_x = (cols + RSV__TILE_W - 1) / RSV__TILE_W;
    const long tile = n / (RSV__TILE_W * RSV__TILE_H), in = n % (RSV__TILE_W * RSV__TILE_H);
    const long c = (tile % tiles_x) * RSV__TILE_W + in % RSV__TILE_W;
    const long r = (tile / tiles_x) * RSV__TILE_H + in / RSV__TILE_W;
    if (c >= cols || r >= rows)
        return 0;
    *i = (int)c * stride;
    *j = (int)r * stride;
    return !(skip_coarser && *i % (2 * stride) == 0 && *j % (2 * stride) == 0);
}

#endif
