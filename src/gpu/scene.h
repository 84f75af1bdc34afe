/* scene.h — one ray of the GPU backend, as plain data and RSV_HD functions (internal).
 *
 * A scene is everything a frame needs, flattened: the index (samples in index order, the
 * grid's hash table or the octree's nodes), the interpolator's settings, the macrocells of
 * exact skipping, the camera, the transfer function and the compositing settings. Its
 * pointers address device memory when the CUDA backend runs it and host memory when the
 * host runs it (scene.c), so the tests run on the CPU the code the GPU runs. The functions
 * follow rsv__march and rsv__estimate step by step: the same candidates in the same order,
 * the same exact test, weights, skipping lattice and compositing (render_math.h). Only
 * kriging's solve differs: a Cholesky factorisation of the covariance form in double
 * instead of LAPACK's symmetric indefinite solver (the same weights, up to rounding), with
 * at most RSV__GPU_KRIGING_MAX neighbours.
 *
 * Nothing here allocates, calls back or touches global state. */
#ifndef RSV_GPU_SCENE_H
#define RSV_GPU_SCENE_H

#include <stddef.h>
#include <stdint.h>

#include "../core/hd.h"
#include "../index/index.h"
#include "../interp/interp.h"
#include "../render/render_math.h"

/* The largest kriging neighbour cap the GPU serves: its per-thread system (the packed
 * Cholesky factor of 64 x 64 doubles) lives in local memory. */
#define RSV__GPU_KRIGING_MAX 64

typedef struct rsv__scene {
    rsv__index ix;     /* by value: x, y, z, v, grid.start/first/slot_key/slot_cell, octree.nodes */
    rsv__interp in;    /* in.ix is not used */
    rsv__macrocells mc;
    rsv__camera cam;
    double lo[3], hi[3]; /* the bounds, relative */
    double step, inv_log_max;
    int skip;            /* rsv_skip_method */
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

/* The nearest neighbours of a kriging point, ascending by (d2, index order): the same
 * selection as kriging.c's keep_nearest. */
typedef struct rsv__knn {
    int count;
    double d2[RSV__GPU_KRIGING_MAX];
    uint32_t idx[RSV__GPU_KRIGING_MAX];
} rsv__knn;

/* A point's accumulation over its candidates (IDW sums, and the nearest K for kriging). */
typedef struct rsv__scene_acc {
    const double *q;
    double sum_w, sum_wv, sum_zero;
    uint32_t count, zeros;
    float keep2;          /* the float pre-filter's bound */
    int test_radius;      /* 0 in leaf mode */
    uint64_t tested;
    rsv__knn *knn;        /* kriging: the nearest K; NULL for IDW */
    int k_max;
} rsv__scene_acc;

RSV_HD static inline void rsv__knn_insert(rsv__knn *k, int k_max, double d2, uint32_t idx)
{
    int pos = k->count;
    if (pos == k_max) { /* full: only a nearer one enters, dropping the farthest */
        if (!(d2 < k->d2[pos - 1] || (d2 == k->d2[pos - 1] && idx < k->idx[pos - 1])))
            return;
        pos--;
    } else {
        k->count++;
    }
    while (pos > 0 && (k->d2[pos - 1] > d2 || (k->d2[pos - 1] == d2 && k->idx[pos - 1] > idx))) {
        k->d2[pos] = k->d2[pos - 1];
        k->idx[pos] = k->idx[pos - 1];
        pos--;
    }
    k->d2[pos] = d2;
    k->idx[pos] = idx;
}

/* The candidates [start, end) of one block: the float pre-filter, the exact test of SPEC
 * §3, then IDW's sums or kriging's selection. */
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
        acc->count++;
        if (acc->knn) {
            rsv__knn_insert(acc->knn, acc->k_max, d2, (uint32_t)i);
            continue;
        }
        if (d2 == 0) {
            acc->zeros++;
            acc->sum_zero += ix->v[i];
            continue;
        }
        const double w = rsv__idw_weight(&sc->in, d2, dx, dy, dz);
        acc->sum_w += w;
        acc->sum_wv += w * ix->v[i];
    }
}

/* Every candidate block of q (paths: rsv__scene_paths), in the CPU index's order: the grid's cells of the query range
 * (k, j, i; a row at a time with the dense table), the octree's leaves overlapping the padded box (octant order), or in leaf mode
 * the leaf holding q. */
RSV_HD static inline void rsv__scene_candidates(const rsv__scene *sc, int paths, rsv__scene_acc *acc)
{
    const rsv__index *ix = &sc->ix;
    const double *q = acc->q;
    if (!(paths & RSV__SCENE_TREE)) {
        const rsv__cell_grid *g = &ix->grid;
        int64_t lo[3], hi[3];
        if (!rsv__grid_query_range(g, q, sc->in.r, lo, hi))
            return;
        for (int64_t k = lo[2]; k <= hi[2]; k++)
            for (int64_t j = lo[1]; j <= hi[1]; j++) {
                if (g->first) { /* the row's cells: one block */
                    size_t start, end;
                    rsv__grid_row(g, lo[0], hi[0], j, k, &start, &end);
                    rsv__scene_block(sc, acc, start, end);
                    continue;
                }
                for (int64_t i = lo[0]; i <= hi[0]; i++) {
                    const uint32_t c = rsv__grid_find(g, i, j, k);
                    if (c != RSV__NO_CELL)
                        rsv__scene_block(sc, acc, g->start[c], g->start[c + 1]);
                }
            }
        return;
    }
    if (sc->in.leaf_mode) {
        const float qf[3] = {(float)q[0], (float)q[1], (float)q[2]};
        const rsv__octree_node *nd = &ix->octree.nodes[0];
        for (int a = 0; a < 3; a++)
            if (qf[a] < nd->lo[a] || qf[a] > nd->hi[a])
                return;
        while (nd->child >= 0)
            nd = &ix->octree.nodes[nd->child + rsv__octree_octant(nd, qf[0], qf[1], qf[2])];
        rsv__scene_block(sc, acc, nd->start, (size_t)nd->start + nd->count);
        return;
    }
    const double rp = rsv__padded(sc->in.r);
    const double lo[3] = {q[0] - rp, q[1] - rp, q[2] - rp}, hi[3] = {q[0] + rp, q[1] + rp, q[2] + rp};
    int32_t stack[RSV__OCTREE_STACK];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const rsv__octree_node *nd = &ix->octree.nodes[stack[--top]];
        if (nd->count == 0 || nd->lo[0] > hi[0] || nd->hi[0] < lo[0] || nd->lo[1] > hi[1] ||
            nd->hi[1] < lo[1] || nd->lo[2] > hi[2] || nd->hi[2] < lo[2])
            continue;
        if (nd->child < 0) {
            rsv__scene_block(sc, acc, nd->start, (size_t)nd->start + nd->count);
            continue;
        }
        for (int o = 7; o >= 0; o--)
            stack[top++] = nd->child + o;
    }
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
    acc->sum_w = acc->sum_wv = acc->sum_zero = 0;
    acc->count = acc->zeros = 0;
    acc->test_radius = !sc->in.leaf_mode;
    acc->keep2 = acc->test_radius ? rsv__prefilter_bound(sc->in.r, sc->ix.coord_max, q) : 0;
    acc->tested = 0;
    acc->knn = knn;
    acc->k_max = sc->in.kriging_max;
    if (knn)
        knn->count = 0;
}

RSV_HD static inline double rsv__scene_idw_result(const rsv__scene_acc *acc)
{
    if (acc->zeros)
        return acc->sum_zero / acc->zeros;
    return acc->count ? acc->sum_wv / acc->sum_w : 0.0;
}

/* Solves the ordinary kriging system of the kept neighbours in covariance form: with
 * C = 1 - gamma (positive definite for the exponential model), C x = c0 and C y = 1, then
 * lambda = x - mu y with mu = (1.x - 1) / 1.y, which are the weights of SPEC §3's system
 * [Gamma 1; 1^T 0]. Returns 0 when C is singular (duplicate positions) or the value is not
 * finite: the caller uses IDW over the same neighbours, as the CPU does. */
RSV_HD static inline int rsv__scene_krige(const rsv__scene *sc, const rsv__knn *k, const double q[3],
                                          double *value)
{
    const int m = k->count;
    const rsv__index *ix = &sc->ix;
    double L[RSV__GPU_KRIGING_MAX * (RSV__GPU_KRIGING_MAX + 1) / 2]; /* packed lower, by rows */
    double x[RSV__GPU_KRIGING_MAX], y[RSV__GPU_KRIGING_MAX];
    for (int i = 0; i < m; i++) {
        const uint32_t a = k->idx[i];
        const double pa[3] = {ix->x[a], ix->y[a], ix->z[a]};
        for (int j = 0; j < i; j++) {
            const uint32_t b = k->idx[j];
            L[i * (i + 1) / 2 + j] = rsv__covariance(&sc->in, pa[0] - (double)ix->x[b],
                                                     pa[1] - (double)ix->y[b],
                                                     pa[2] - (double)ix->z[b]);
        }
        L[i * (i + 1) / 2 + i] = 1;
        x[i] = rsv__covariance(&sc->in, pa[0] - q[0], pa[1] - q[1], pa[2] - q[2]);
        y[i] = 1;
    }
    for (int i = 0; i < m; i++) { /* Cholesky, row by row: L L^T = C */
        double *li = &L[i * (i + 1) / 2];
        for (int j = 0; j <= i; j++) {
            const double *lj = &L[j * (j + 1) / 2];
            double s = li[j];
            for (int t = 0; t < j; t++)
                s -= li[t] * lj[t];
            if (j < i) {
                li[j] = s / lj[j];
            } else {
                if (!(s > 1e-12)) /* the diagonal is 1: a pivot this small is a singular C */
                    return 0;
                li[i] = sqrt(s);
            }
        }
    }
    for (int i = 0; i < m; i++) { /* forward: L u = b, both right-hand sides */
        const double *li = &L[i * (i + 1) / 2];
        double sx = x[i], sy = y[i];
        for (int t = 0; t < i; t++) {
            sx -= li[t] * x[t];
            sy -= li[t] * y[t];
        }
        x[i] = sx / li[i];
        y[i] = sy / li[i];
    }
    for (int i = m - 1; i >= 0; i--) { /* backward: L^T w = u */
        double sx = x[i], sy = y[i];
        for (int t = i + 1; t < m; t++) {
            sx -= L[t * (t + 1) / 2 + i] * x[t];
            sy -= L[t * (t + 1) / 2 + i] * y[t];
        }
        x[i] = sx / L[i * (i + 1) / 2 + i];
        y[i] = sy / L[i * (i + 1) / 2 + i];
    }
    double sum_x = 0, sum_y = 0;
    for (int i = 0; i < m; i++) {
        sum_x += x[i];
        sum_y += y[i];
    }
    if (!(sum_y != 0))
        return 0;
    const double mu = (sum_x - 1) / sum_y;
    double v = 0;
    for (int i = 0; i < m; i++)
        v += (x[i] - mu * y[i]) * ix->v[k->idx[i]];
    if (!isfinite(v))
        return 0;
    *value = v;
    return 1;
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
        cnt->neighbours += acc.count;
        *nb = acc.count;
        return rsv__scene_idw_result(&acc);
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
    rsv__scene_acc idw; /* IDW over the kept neighbours */
    rsv__scene_acc_init(sc, &idw, q, NULL);
    for (int i = 0; i < knn.count; i++) {
        const uint32_t s = knn.idx[i];
        idw.count++;
        if (knn.d2[i] == 0) {
            idw.zeros++;
            idw.sum_zero += sc->ix.v[s];
            continue;
        }
        const double w = rsv__idw_weight(&sc->in, knn.d2[i], (double)sc->ix.x[s] - q[0],
                                         (double)sc->ix.y[s] - q[1], (double)sc->ix.z[s] - q[2]);
        idw.sum_w += w;
        idw.sum_wv += w * sc->ix.v[s];
    }
    return rsv__scene_idw_result(&idw);
}

/* Marches the ray of pixel (i, j) as rsv__march does (without a trace): out gets DVR's
 * associated colour and opacity, or MIP's / sum's TF colour and 1 (0 on a miss). */
RSV_HD static inline void rsv__scene_march(const rsv__scene *sc, int paths, int i, int j,
                                           double out[4], rsv__ray_counts *cnt)
{
    rsv__ray ray;
    out[0] = out[1] = out[2] = out[3] = 0;
    cnt->rays++;
    if (!rsv__ray_begin(&sc->cam, i, j, sc->lo, sc->hi, sc->step, &ray))
        return;
    const double step = ray.step, t0 = ray.t0, t1 = ray.t1, *eye = ray.o, *d = ray.d;
    const int exact = sc->skip == RSV_SKIP_EXACT;
    rsv__ray_acc acc;
    rsv__ray_acc_init(&acc);
    if (exact && !rsv__mask_live(sc->mask, sc->mask_tiles_x, i, j)) {
        rsv__ray_pass_all(&ray, &acc, &cnt->skipped);
        rsv__ray_result(&sc->comp, &acc, out);
        return;
    }
    double k = 0;
    for (;;) {
        const double t = t0 + k * step;
        if (!(t <= t1))
            break;
        const double q[3] = {eye[0] + t * d[0], eye[1] + t * d[1], eye[2] + t * d[2]};
        if (exact && rsv__ray_skip(&sc->mc, q, &ray, &k, &acc, &cnt->skipped))
            continue;
        uint32_t nb = 0;
        const double v = rsv__scene_estimate(sc, paths, q, &nb, cnt);
        cnt->estimates++;
        const double steps = rsv__ray_add_value(&sc->comp, &acc, v, nb);
        if (steps == 0) {
            cnt->terminated++;
            break;
        }
        k += steps;
    }
    rsv__ray_result(&sc->comp, &acc, out);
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
