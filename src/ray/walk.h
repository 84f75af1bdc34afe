/* walk.h — the ray stepper every marching path takes (the CPU's rsv__march, the GPU's
 * kernels): entry, lattice, exact skipping's jumps and their counts, compositing, early
 * termination. RSV_HD. The image-order lists (render/lists/) use the same lattice and
 * compositing with their own order of points. */
#ifndef RSV_RAY_WALK_H
#define RSV_RAY_WALK_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "../core/hd.h"
#include "composite.h"
#include "lattice.h"

/* n lattice points passed over by exact skipping: counted in the ray's points (sum's mean
 * takes them) and in *skipped. */
RSV_HD static inline void rsv__ray_pass(rsv__ray_acc *acc, uint64_t *skipped, uint64_t n)
{
    *skipped += n;
    acc->points += n;
}

/* A ray the ray mask has not live (rsv__mask_live) passes skippable cells only: every one of
 * its points is passed over, the count its jumps would add up to. */
RSV_HD static inline void rsv__ray_pass_all(const rsv__ray *ray, rsv__ray_acc *acc,
                                            uint64_t *skipped)
{
    rsv__ray_pass(acc, skipped, (uint64_t)rsv__ray_end(ray, 0, INFINITY));
}

/* Exact skipping at the ray's lattice point k (position q): when q lies in provably
 * transparent space, moves k to the first lattice point beyond it, counts the points
 * passed over (they lie in that space, up to rounding, which the cells' dilation by r
 * covers: each has alpha 0 in DVR, s = 0 otherwise) in the ray's points and *skipped, and
 * returns 1; else 0. */
RSV_HD RSV_HOT static inline int rsv__ray_skip(const rsv__macrocells *mc, const double q[3],
                                               const rsv__ray *ray, double *k, rsv__ray_acc *acc,
                                               uint64_t *skipped)
{
    const double texit = rsv__skippable_until(mc, q, ray, ray->t0 + *k * ray->step);
    if (!(texit > -INFINITY))
        return 0;
    uint64_t n;
    *k = rsv__skip_to(ray, *k, texit, &n);
    rsv__ray_pass(acc, skipped, n);
    return 1;
}

/* ---- the ray stepper ----------------------------------------------------------------------
 * One ray's march, as every path that marches takes it (the CPU's rsv__march, the GPU's
 * kernels): its entry into the bounds, the lattice t0 + k step, exact skipping's jumps, the
 * compositing of each estimate, early termination. The estimate itself is the caller's:
 *
 *     rsv__walk w;
 *     if (rsv__walk_begin(&w, ...))
 *         for (int s; (s = rsv__walk_next(&w, mc, exact, cnt)) != RSV__WALK_END;)
 *             if (s == RSV__WALK_POINT && !rsv__walk_add(&w, cm, estimate(w.q), nb, cnt))
 *                 break;
 *     rsv__ray_result(cm, &w.acc, out);   (out 0 on a miss: the caller's background)
 */
typedef struct rsv__walk {
    rsv__ray ray;
    rsv__ray_acc acc;
    double k;       /* the lattice index of the current point (fractional for legacy) */
    double t, q[3]; /* the current point, after rsv__walk_next gave RSV__WALK_POINT */
    int live;       /* 0 once the ray has ended */
} rsv__walk;

enum { RSV__WALK_END = 0, RSV__WALK_SKIPPED = 1, RSV__WALK_POINT = 2 };

/* Begins the ray of pixel (i, j); returns 0 if it misses the bounds. With exact skipping, a
 * ray the ray mask has not live passes skippable cells only: all its points are passed over
 * at once and the walk has ended (it returns 1: the ray has a result). */
RSV_HD RSV_HOT static inline int rsv__walk_begin(rsv__walk *w, const rsv__camera *cam, int i, int j,
                                                 const double lo[3], const double hi[3],
                                                 double step, int exact, const unsigned char *mask,
                                                 int mask_tiles_x, rsv__ray_counts *cnt)
{
    cnt->rays++;
    rsv__ray_acc_init(&w->acc);
    w->k = 0;
    w->live = rsv__ray_begin(cam, i, j, lo, hi, step, &w->ray);
    if (w->live && exact && !rsv__mask_live(mask, mask_tiles_x, i, j)) {
        rsv__ray_pass_all(&w->ray, &w->acc, &cnt->skipped);
        w->live = 0;
        return 1;
    }
    return w->live;
}

/* The walk's next move: RSV__WALK_END past the ray's end (or once it has ended),
 * RSV__WALK_SKIPPED after a jump over provably transparent space (exact skipping), or
 * RSV__WALK_POINT with the point to estimate in w->t, w->q. */
RSV_HD RSV_HOT static inline int rsv__walk_next(rsv__walk *w, const rsv__macrocells *mc, int exact,
                                                rsv__ray_counts *cnt)
{
    const rsv__ray *ray = &w->ray;
    const double t = ray->t0 + w->k * ray->step;
    if (!w->live || !(t <= ray->t1)) {
        w->live = 0;
        return RSV__WALK_END;
    }
    w->t = t;
    w->q[0] = ray->o[0] + t * ray->d[0];
    w->q[1] = ray->o[1] + t * ray->d[1];
    w->q[2] = ray->o[2] + t * ray->d[2];
    if (exact && rsv__ray_skip(mc, w->q, ray, &w->k, &w->acc, &cnt->skipped))
        return RSV__WALK_SKIPPED;
    return RSV__WALK_POINT;
}

/* Composites the estimate v (from nb neighbours) of the current point and moves to the next;
 * returns 0 when the ray has become opaque enough to end (early termination). */
RSV_HD RSV_HOT static inline int rsv__walk_add(rsv__walk *w, const rsv__compositing *cm, double v,
                                               uint32_t nb, rsv__ray_counts *cnt)
{
    cnt->estimates++;
    const double steps = rsv__ray_add_value(cm, &w->acc, v, nb);
    if (steps == 0) {
        cnt->terminated++;
        w->live = 0;
        return 0;
    }
    w->k += steps;
    return 1;
}

#endif
