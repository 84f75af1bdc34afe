/* composite.h — what a ray makes of its estimates (conventions §4, §6): the normalised value s,
 * the transfer function, the opacity of a step, DVR / MIP / sum compositing, early
 * termination, legacy skipping's strides, the ray's result and its 8-bit pixel, and the
 * per-ray counters. RSV_HD. A new TF form is a change here (rsv__tf_eval) and in tf.c,
 * which builds the control points. */
#ifndef RSV_RAY_COMPOSITE_H
#define RSV_RAY_COMPOSITE_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "../core/hd.h"

/* conventions §4: s = log(v) / log(I_max) for v > 1, else 0, clamped to [0, 1]. `inv_log_max` is
 * 1 / log(I_max), or 0 when I_max <= 1. */
RSV_HD static inline double rsv__normalised(double v, double inv_log_max)
{
    if (!(v > 1))
        return 0;
    double s = log(v) * inv_log_max;
    return s < 0 ? 0 : s > 1 ? 1 : s;
}

/* A piecewise-linear RGBA transfer function over s in [0, 1]: control points x[k]
 * (strictly increasing), rgba[k][4] in [0, 1]; constant beyond the end points. */
RSV_HD static inline void rsv__tf_eval(const double *x, const double (*rgba)[4], int n, double s,
                                       double out[4])
{
    if (s <= x[0] || n == 1) {
        for (int c = 0; c < 4; c++)
            out[c] = rgba[0][c];
        return;
    }
    if (s >= x[n - 1]) {
        for (int c = 0; c < 4; c++)
            out[c] = rgba[n - 1][c];
        return;
    }
    int lo = 0, hi = n - 1; /* x[lo] <= s < x[hi] */
    if (n <= 16) {          /* the usual few points: counted without a branch on s (x increases) */
        for (int k = 1; k < n - 1; k++)
            lo += x[k] <= s;
        hi = lo + 1;
    }
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (x[mid] <= s)
            lo = mid;
        else
            hi = mid;
    }
    double w = (s - x[lo]) / (x[hi] - x[lo]);
    for (int c = 0; c < 4; c++)
        out[c] = (1 - w) * rgba[lo][c] + w * rgba[hi][c];
}

/* conventions §4: the opacity of a step of length delta when alpha is that of a step d. */
RSV_HD static inline double rsv__alpha_for_step(double alpha, double delta_over_d)
{
    return 1.0 - pow(1.0 - alpha, delta_over_d);
}

/* conventions §6 DVR, front to back with associated colour. */
RSV_HD static inline void rsv__composite(double C[3], double *A, const double rgba[4], double alpha)
{
    const double t = (1.0 - *A) * alpha;
    C[0] += t * rgba[0];
    C[1] += t * rgba[1];
    C[2] += t * rgba[2];
    *A += t;
}

/* 8-bit channel of conventions §6: round(255 clamp(v)). */
RSV_HD static inline unsigned char rsv__to8(double v)
{
    v = v < 0 ? 0 : v > 1 ? 1 : v;
    return (unsigned char)(255.0 * v + 0.5);
}

/* The per-ray counters of rsv_render_stats, kept apart while threads (or GPU warps) cast
 * rays and summed after. */
typedef struct rsv__ray_counts {
    uint64_t rays, estimates, skipped, terminated, fallbacks, candidates, neighbours;
} rsv__ray_counts;

RSV_HD static inline void rsv__ray_counts_sum(rsv__ray_counts *to, const rsv__ray_counts *from)
{
    to->rays += from->rays;
    to->estimates += from->estimates;
    to->skipped += from->skipped;
    to->terminated += from->terminated;
    to->fallbacks += from->fallbacks;
    to->candidates += from->candidates;
    to->neighbours += from->neighbours;
}

/* How a render composites the points of its rays (conventions §4, §6): the mode (0 DVR, 1 MIP,
 * 2 sum: rsv_render_mode), legacy skipping's longer steps, early termination, the TF. */
typedef struct rsv__compositing {
    int mode, legacy;
    double opacity_threshold;
    double step_factor, step_limit; /* legacy: the growth and the longest step, in steps */
    int tf_n;
    const double *tf_x;
    const double (*tf_rgba)[4];
    double inv_log_max; /* conventions §4's 1 / log(I_max) (rsv__normalised) */
    double v_clear;     /* DVR: the estimates up to this are transparent (TF alpha 0 on
                           [0, s(v_clear)]), -1 if none is */
} rsv__compositing;

/* What a ray has gathered: DVR's associated colour C and opacity A, MIP's largest s, sum's
 * total, the lattice points passed (skipped ones included), legacy's current stride (the
 * last step, in steps). */
typedef struct rsv__ray_acc {
    double C[3], A, s_max, s_sum;
    uint64_t points;
    double stride;
} rsv__ray_acc;

RSV_HD static inline void rsv__ray_acc_init(rsv__ray_acc *a)
{
    a->C[0] = a->C[1] = a->C[2] = a->A = a->s_max = a->s_sum = 0;
    a->points = 0;
    a->stride = 1;
}

/* The lattice steps from a point estimated from nb neighbours to the next: 1, or legacy
 * skipping's longer strides while nothing is found. */
RSV_HD static inline double rsv__ray_next(const rsv__compositing *cm, rsv__ray_acc *a, uint32_t nb)
{
    if (!cm->legacy)
        return 1;
    a->stride = nb == 0 ? fmin(a->stride * cm->step_factor, cm->step_limit) : 1;
    return a->stride;
}

/* Adds the point of normalised value s, estimated from nb neighbours, to the ray. Returns
 * the lattice steps to the next point (legacy skipping: longer while nothing is found), or
 * 0 when the ray has become opaque enough to end (early termination). */
RSV_HD static inline double rsv__ray_add(const rsv__compositing *cm, rsv__ray_acc *a, double s,
                                         uint32_t nb)
{
    a->points++;
    if (cm->mode == 0) {
        double rgba[4];
        rsv__tf_eval(cm->tf_x, cm->tf_rgba, cm->tf_n, s, rgba);
        const double alpha = cm->legacy && a->stride != 1 ? rsv__alpha_for_step(rgba[3], a->stride)
                                                          : rgba[3];
        rsv__composite(a->C, &a->A, rgba, alpha);
        if (a->A >= cm->opacity_threshold)
            return 0;
    } else if (cm->mode == 1) {
        a->s_max = s > a->s_max ? s : a->s_max;
    } else {
        a->s_sum += s;
    }
    return rsv__ray_next(cm, a, nb);
}

/* rsv__ray_add for an estimate v (conventions §4's s computed here): a DVR point at or below
 * v_clear is transparent, which leaves C and A as they are, so neither s nor the TF is
 * evaluated for it; the ray's point count and legacy stride change as rsv__ray_add would. */
RSV_HD static inline double rsv__ray_add_value(const rsv__compositing *cm, rsv__ray_acc *a,
                                               double v, uint32_t nb)
{
    if (cm->mode != 0 || !(v <= cm->v_clear))
        return rsv__ray_add(cm, a, rsv__normalised(v, cm->inv_log_max), nb);
    a->points++;
    return rsv__ray_next(cm, a, nb);
}

/* A ray's result: DVR's C and A; MIP's / sum's TF colour of the ray's s and 1, or 0 (the
 * background shows) when no point of the ray had s > 0 (no sample within r, or none above
 * I = 1: what exact skipping passes over has s = 0, so skipping cannot change this) and, for
 * MIP, when the TF's opacity at the largest s is 0 (below the TF's visible range). */
RSV_HD static inline void rsv__ray_result(const rsv__compositing *cm, const rsv__ray_acc *a,
                                          double out[4])
{
    if (cm->mode == 0) {
        out[0] = a->C[0];
        out[1] = a->C[1];
        out[2] = a->C[2];
        out[3] = a->A;
        return;
    }
    const double s = cm->mode == 1 ? a->s_max : (a->points ? a->s_sum / (double)a->points : 0);
    rsv__tf_eval(cm->tf_x, cm->tf_rgba, cm->tf_n, s, out);
    const int seen = cm->mode == 1 ? a->s_max > 0 && out[3] > 0 : a->s_sum > 0;
    out[3] = seen ? 1 : 0;
}

/* conventions §6: the 8-bit pixel of a ray's result `res` (rsv__march's out). mode: 0 DVR, else MIP
 * or sum (rsv_render_mode values). */
RSV_HD static inline void rsv__store_pixel(int mode, int transparent, const double bg[3],
                                           const double res[4], unsigned char px[4])
{
    double rgb[3], alpha;
    if (mode != 0) { /* MIP / sum: the TF colour where the ray met the bounds */
        alpha = res[3];
        for (int c = 0; c < 3; c++)
            rgb[c] = alpha > 0 ? res[c] : (transparent ? 0 : bg[c]);
    } else if (transparent) { /* straight colour C / A with alpha A */
        alpha = res[3];
        for (int c = 0; c < 3; c++)
            rgb[c] = alpha > 0 ? res[c] / alpha : 0;
    } else {
        alpha = 1;
        for (int c = 0; c < 3; c++)
            rgb[c] = res[c] + (1 - res[3]) * bg[c];
    }
    px[0] = rsv__to8(rgb[0]);
    px[1] = rsv__to8(rgb[1]);
    px[2] = rsv__to8(rgb[2]);
    px[3] = transparent ? rsv__to8(alpha) : 255;
}

#endif
