/* lattice.h — a ray's points through the bounds (conventions §5): the slab test, the lattice
 * t0 + k step, and exact empty-space skipping over the macrocells (which cells are
 * provably transparent, where a jump lands, how many points it passes). RSV_HD. */
#ifndef RSV_RAY_LATTICE_H
#define RSV_RAY_LATTICE_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "../core/hd.h"
#include "camera.h"

/* Slab test against [lo, hi] of the ray o + t d, with inv[a] = 1 / d[a] (any value where
 * d[a] = 0): on a hit, *t0 = max(entry, 0) and *t1 = exit; returns 0 on a miss (or when the
 * box lies behind the eye). */
RSV_HD static inline int rsv__slab_inv(const double o[3], const double d[3], const double inv[3],
                                       const double lo[3], const double hi[3], double *t0,
                                       double *t1)
{
    double tn = -INFINITY, tf = INFINITY;
    for (int a = 0; a < 3; a++) {
        if (d[a] == 0) {
            if (o[a] < lo[a] || o[a] > hi[a])
                return 0;
            continue;
        }
        double ta = (lo[a] - o[a]) * inv[a], tb = (hi[a] - o[a]) * inv[a];
        if (ta > tb) {
            double t = ta;
            ta = tb;
            tb = t;
        }
        tn = ta > tn ? ta : tn;
        tf = tb < tf ? tb : tf;
    }
    if (tn < 0)
        tn = 0;
    if (!(tn <= tf))
        return 0;
    *t0 = tn;
    *t1 = tf;
    return 1;
}

/* A ray's lattice (conventions §5): points o + t d at t = t0 + k step, t <= t1, and what exact
 * skipping asks of it at every jump, computed once. */
typedef struct rsv__ray {
    double o[3], d[3], inv[3]; /* origin (the eye), unit direction, 1 / d */
    double t0, t1, step, inv_step;
    double k_cap; /* two points past the ray's end: floor((t1 - t0) / step) + 2 */
} rsv__ray;

/* The ray from the eye along the unit direction d through the bounds [lo, hi]; 0 if it misses
 * them. */
RSV_HD static inline int rsv__ray_begin_dir(const double d[3], const double eye[3],
                                            const double lo[3], const double hi[3], double step,
                                            rsv__ray *ray)
{
    for (int a = 0; a < 3; a++) {
        ray->d[a] = d[a];
        ray->o[a] = eye[a];
        ray->inv[a] = 1.0 / ray->d[a];
    }
    if (!rsv__slab_inv(ray->o, ray->d, ray->inv, lo, hi, &ray->t0, &ray->t1))
        return 0;
    ray->step = step;
    ray->inv_step = 1.0 / step;
    ray->k_cap = floor((ray->t1 - ray->t0) / step) + 2;
    return 1;
}

/* The same for pixel (i, j) of the camera. */
RSV_HD static inline int rsv__ray_begin(const rsv__camera *cam, int i, int j, const double lo[3],
                                        const double hi[3], double step, rsv__ray *ray)
{
    double d[3];
    rsv__ray_dir(cam, i, j, d);
    return rsv__ray_begin_dir(d, cam->eye, lo, hi, step, ray);
}

/* Macrocells of exact empty-space skipping: a coarse grid over the bounds; each cell keeps
 * the largest intensity of the samples within r of it (-1: none), from which a render
 * derives which cells are provably transparent for its transfer function and mode. */
typedef struct rsv__macrocells {
    double lo[3];    /* relative coordinates */
    double size;     /* cell side */
    double inv_size; /* 1 / size: a point's cell is found by a product (a rounding's
                        difference at a face is covered by the cells' dilation) */
    int dims[3];
    float *vmax;         /* dims[0] * dims[1] * dims[2] */
    unsigned char *skip; /* per render: 0 unless every estimate in the cell is transparent;
                            else the cell's reach h (1 .. RSV__SKIP_REACH): every cell
                            within h - 1 of it along each axis is skippable too */
    int coarse_dims[3];  /* blocks of RSV__COARSE^3 cells, skippable when all their cells are */
    int coarser_dims[3]; /* super-blocks of RSV__COARSER^3 blocks, likewise */
    unsigned char *coarse_skip; /* the blocks' flags, then the super-blocks' (rsv__coarse_count) */
    int live_lo[3], live_hi[3]; /* per render: the cell range that holds every cell not
                                   skippable (live_lo[0] > live_hi[0]: there is none) */
} rsv__macrocells;

#define RSV__SKIP_REACH 8 /* the largest reach kept */
#define RSV__COARSE 4     /* cells a side of a block */
#define RSV__COARSER 4    /* blocks a side of a super-block */

/* The entries of coarse_skip: the blocks, then the super-blocks (the first index of which is
 * the blocks' count). */
RSV_HD static inline size_t rsv__coarse_blocks(const rsv__macrocells *mc)
{
    return (size_t)mc->coarse_dims[0] * (size_t)mc->coarse_dims[1] * (size_t)mc->coarse_dims[2];
}
RSV_HD static inline size_t rsv__coarse_count(const rsv__macrocells *mc)
{
    return rsv__coarse_blocks(mc) +
           (size_t)mc->coarser_dims[0] * (size_t)mc->coarser_dims[1] * (size_t)mc->coarser_dims[2];
}

/* The macrocell holding q (its coordinates in c), or -1 outside the grid. */
RSV_HD static inline long rsv__macrocell_of(const rsv__macrocells *mc, const double q[3], int c[3])
{
    for (int a = 0; a < 3; a++) {
        const double v = (q[a] - mc->lo[a]) * mc->inv_size;
        if (!(v >= 0) || v >= mc->dims[a])
            return -1;
        c[a] = (int)v; /* v >= 0: truncation is floor (and cheaper without SSE4.1) */
    }
    return ((long)c[2] * mc->dims[1] + c[1]) * mc->dims[0] + c[0];
}

/* The ray parameter where it leaves the box of `cells` macrocells a side whose first cell
 * has coordinates c0. */
RSV_HD static inline double rsv__block_exit(const rsv__macrocells *mc, const int c0[3], int cells,
                                            const rsv__ray *ray)
{
    double lo[3], hi[3], t0, t1;
    for (int a = 0; a < 3; a++) {
        lo[a] = mc->lo[a] + c0[a] * mc->size;
        hi[a] = lo[a] + cells * mc->size;
    }
    return rsv__slab_inv(ray->o, ray->d, ray->inv, lo, hi, &t0, &t1) ? t1 : -INFINITY;
}

/* For a point q (ray parameter t) in a cell c outside the live range, which holds every cell
 * that is not skippable: the parameter where the ray enters that range's box, or INFINITY
 * if it does not meet the box again. The ray to the box's entry is in
 * skippable cells (a rounding's worth across the box's face is covered by the cells'
 * dilation, as at every cell's exit). */
RSV_HD static inline double rsv__live_entry(const rsv__macrocells *mc, const rsv__ray *ray,
                                            double t)
{
    double lo[3], hi[3], tin, tout;
    if (mc->live_lo[0] > mc->live_hi[0])
        return INFINITY;
    for (int a = 0; a < 3; a++) {
        lo[a] = mc->lo[a] + mc->live_lo[a] * mc->size;
        hi[a] = mc->lo[a] + (mc->live_hi[a] + 1) * mc->size;
    }
    if (rsv__slab_inv(ray->o, ray->d, ray->inv, lo, hi, &tin, &tout) && tout >= t)
        return tin; /* ahead (or, rounding, at t: the caller still moves one point on) */
    return INFINITY;
}

/* If q (ray parameter t) lies in provably transparent space, the ray
 * parameter where that space ends (the live range's entry when q is outside it, the cube
 * of the cell's reach when that is more than the cell, a super-block or a block when all
 * of it is transparent, else the cell); -INFINITY otherwise. */
RSV_HD static inline double rsv__skippable_until(const rsv__macrocells *mc, const double q[3],
                                                 const rsv__ray *ray, double t)
{
    int c[3];
    long cell = rsv__macrocell_of(mc, q, c);
    if (cell < 0 || !mc->skip[cell])
        return -INFINITY;
    for (int a = 0; a < 3; a++)
        if (c[a] < mc->live_lo[a] || c[a] > mc->live_hi[a])
            return rsv__live_entry(mc, ray, t);
    const int h = mc->skip[cell];
    if (h >= 2) { /* the cube of side 2h - 1 around the cell is skippable */
        const int c0[3] = {c[0] - (h - 1), c[1] - (h - 1), c[2] - (h - 1)};
        return rsv__block_exit(mc, c0, 2 * h - 1, ray);
    }
    const int b[3] = {c[0] / RSV__COARSE, c[1] / RSV__COARSE, c[2] / RSV__COARSE};
    const int sb[3] = {b[0] / RSV__COARSER, b[1] / RSV__COARSER, b[2] / RSV__COARSER};
    const size_t super = rsv__coarse_blocks(mc) +
                         ((size_t)sb[2] * (size_t)mc->coarser_dims[1] + (size_t)sb[1]) *
                             (size_t)mc->coarser_dims[0] +
                         (size_t)sb[0];
    if (mc->coarse_skip[super]) {
        const int side = RSV__COARSE * RSV__COARSER;
        const int c0[3] = {sb[0] * side, sb[1] * side, sb[2] * side};
        return rsv__block_exit(mc, c0, side, ray);
    }
    const size_t block = ((size_t)b[2] * (size_t)mc->coarse_dims[1] + (size_t)b[1]) *
                             (size_t)mc->coarse_dims[0] +
                         (size_t)b[0];
    if (mc->coarse_skip[block]) {
        const int c0[3] = {b[0] * RSV__COARSE, b[1] * RSV__COARSE, b[2] * RSV__COARSE};
        return rsv__block_exit(mc, c0, RSV__COARSE, ray);
    }
    return rsv__block_exit(mc, c, 1, ray);
}

/* The end of a run of lattice points from k (t = t0 + k step) to before k_next: the first
 * index past those of them that lie on the ray (t <= t1), looked for from two points past
 * the ray's end (k_cap, a whole step beyond any rounding) at most. rsv__ray_end(ray, 0,
 * INFINITY) is the number of the ray's points. */
RSV_HD static inline double rsv__ray_end(const rsv__ray *ray, double k, double k_next)
{
    double k_end = k_next < ray->k_cap ? k_next : ray->k_cap;
    while (k_end > k && !(ray->t0 + (k_end - 1) * ray->step <= ray->t1))
        k_end -= 1;
    return k_end;
}

/* Exact skipping's jump: from lattice point k (t = t0 + k step), the first lattice point at
 * or beyond texit (the exit of a transparent cell or block). *skipped gets the number of
 * points passed over that lie on the ray (t <= t1). */
RSV_HD static inline double rsv__skip_to(const rsv__ray *ray, double k, double texit,
                                         uint64_t *skipped)
{
    const double t0 = ray->t0, t1 = ray->t1;
    /* a rounding off the quotient (texit - t0) / step: at worst a point on the exit face
     * itself is passed over, and the closed cell (dilated by r) holds it */
    const double x = (texit - t0) * ray->inv_step;
    double k_next;
    if (texit > t1) {
        k_next = INFINITY;
    } else if (
        x >= 0 &&
        x < 4503599627370496.0 /* 2^52 */) { /* ceil by truncation (no SSE4.1 in the baseline) */
        k_next = (double)(int64_t)x;
        k_next += k_next < x;
    } else {
        k_next = ceil(x);
    }
    if (k_next <= k)
        k_next = k + 1;
    *skipped = (uint64_t)(rsv__ray_end(ray, k, k_next) - k);
    return k_next;
}

#endif
