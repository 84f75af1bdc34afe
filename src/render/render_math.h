/* render_math.h — the per-point math of rendering (SPEC §4-§6): camera rays, the slab
 * test, the normalised value, the transfer function and compositing. Small static inline
 * functions compiled by the C compiler and, for the GPU backend, by nvcc (RSV_HD), so the
 * CPU tests check what the GPU runs. No allocation, no global state. */
#ifndef RSV_RENDER_MATH_H
#define RSV_RENDER_MATH_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "../core/hd.h"

typedef struct rsv__camera {
    double eye[3];
    double f[3], u[3], r[3]; /* forward, up, right: orthonormal */
    double tan_half;         /* tan(theta / 2) */
    double aspect;           /* W / H */
    int width, height;
} rsv__camera;

RSV_HD static inline double rsv__dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

RSV_HD static inline int rsv__normalize(double v[3])
{
    /* scaled by the largest component first, so that 1e200-long vectors do not overflow */
    if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]))
        return 0;
    double m = fabs(v[0]) > fabs(v[1]) ? fabs(v[0]) : fabs(v[1]);
    m = fabs(v[2]) > m ? fabs(v[2]) : m;
    if (!(m > 0))
        return 0;
    v[0] /= m;
    v[1] /= m;
    v[2] /= m;
    double n = sqrt(rsv__dot(v, v));
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
    return 1;
}

/* SPEC §5: u = normalize(z - (z.f) f), or with +y when f is parallel to z; r = f x u.
 * Returns 0 if forward is zero or not finite. */
RSV_HD static inline int rsv__camera_init(rsv__camera *c, const double eye[3],
                                          const double forward[3], double fov_deg, int width,
                                          int height)
{
    for (int a = 0; a < 3; a++) {
        c->eye[a] = eye[a];
        c->f[a] = forward[a];
    }
    if (!rsv__normalize(c->f))
        return 0;
    double up[3] = {0, 0, 1};
    double k = rsv__dot(up, c->f);
    double u[3] = {up[0] - k * c->f[0], up[1] - k * c->f[1], up[2] - k * c->f[2]};
    if (sqrt(rsv__dot(u, u)) < 1e-9) { /* forward along z: use +y */
        double y[3] = {0, 1, 0};
        k = rsv__dot(y, c->f);
        u[0] = y[0] - k * c->f[0];
        u[1] = y[1] - k * c->f[1];
        u[2] = y[2] - k * c->f[2];
    }
    rsv__normalize(u);
    for (int a = 0; a < 3; a++)
        c->u[a] = u[a];
    c->r[0] = c->f[1] * u[2] - c->f[2] * u[1];
    c->r[1] = c->f[2] * u[0] - c->f[0] * u[2];
    c->r[2] = c->f[0] * u[1] - c->f[1] * u[0];
    c->tan_half = tan(0.5 * fov_deg * M_PI / 180.0);
    c->width = width;
    c->height = height;
    c->aspect = (double)width / (double)height;
    return 1;
}

/* SPEC §5: the unit direction of pixel (i, j), i from the left, j from the top. */
RSV_HD static inline void rsv__ray_dir(const rsv__camera *c, int i, int j, double d[3])
{
    const double x = (2.0 * (i + 0.5) / c->width - 1.0) * c->aspect;
    const double y = 1.0 - 2.0 * (j + 0.5) / c->height;
    for (int a = 0; a < 3; a++)
        d[a] = c->f[a] + c->tan_half * (x * c->r[a] + y * c->u[a]);
    rsv__normalize(d);
}

/* The ray mask's tiles (ray_mask.h): RSV__MASK_TILE pixels a side, live[] row-major with
 * tiles_x a row. 1 if the ray of pixel (i, j) may meet a cell that is not skippable (every
 * ray may when live is NULL). */
#define RSV__MASK_TILE 8
RSV_HD static inline int rsv__mask_live(const unsigned char *live, int tiles_x, int i, int j)
{
    return !live || live[(size_t)(j / RSV__MASK_TILE) * (size_t)tiles_x + (size_t)(i / RSV__MASK_TILE)];
}

/* The inverse of rsv__ray_dir: the (fractional) pixel coordinates (*pi, *pj) whose ray passes
 * through p, which lies strictly in front of the eye; returns 0 if it does not. */
RSV_HD static inline int rsv__camera_project(const rsv__camera *c, const double p[3], double *pi,
                                             double *pj)
{
    const double v[3] = {p[0] - c->eye[0], p[1] - c->eye[1], p[2] - c->eye[2]};
    const double z = rsv__dot(v, c->f);
    if (!(z > 0))
        return 0;
    const double x = rsv__dot(v, c->r) / (z * c->tan_half), y = rsv__dot(v, c->u) / (z * c->tan_half);
    *pi = (x / c->aspect + 1.0) * 0.5 * c->width - 0.5;
    *pj = (1.0 - y) * 0.5 * c->height - 0.5;
    return 1;
}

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

/* A ray's lattice (SPEC §5): points o + t d at t = t0 + k step, t <= t1, and what exact
 * skipping asks of it at every jump, computed once. */
typedef struct rsv__ray {
    double o[3], d[3], inv[3]; /* origin (the eye), unit direction, 1 / d */
    double t0, t1, step, inv_step;
    double k_cap; /* two points past the ray's end: floor((t1 - t0) / step) + 2 */
} rsv__ray;

/* The ray from the eye along the unit direction d through the bounds [lo, hi]; 0 if it misses
 * them. */
RSV_HD static inline int rsv__ray_begin_dir(const double d[3], const double eye[3], const double lo[3],
                                            const double hi[3], double step, rsv__ray *ray)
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

/* SPEC §4: s = log(v) / log(I_max) for v > 1, else 0, clamped to [0, 1]. `inv_log_max` is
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
    if (n <= 16) { /* the usual few points: counted without a branch on s (x increases) */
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

/* SPEC §4: the opacity of a step of length delta when alpha is that of a step d. */
RSV_HD static inline double rsv__alpha_for_step(double alpha, double delta_over_d)
{
    return 1.0 - pow(1.0 - alpha, delta_over_d);
}

/* SPEC §6 DVR, front to back with associated colour. */
RSV_HD static inline void rsv__composite(double C[3], double *A, const double rgba[4], double alpha)
{
    const double t = (1.0 - *A) * alpha;
    C[0] += t * rgba[0];
    C[1] += t * rgba[1];
    C[2] += t * rgba[2];
    *A += t;
}

/* Macrocells of exact empty-space skipping: a coarse grid over the bounds; each cell keeps
 * the largest intensity of the samples within r of it (-1: none), from which a render
 * derives which cells are provably transparent for its transfer function and mode. */
typedef struct rsv__macrocells {
    double lo[3];   /* relative coordinates */
    double size;    /* cell side */
    double inv_size; /* 1 / size: a point's cell is found by a product (a rounding's
                        difference at a face is covered by the cells' dilation) */
    int dims[3];
    float *vmax;    /* dims[0] * dims[1] * dims[2] */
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
#define RSV__COARSE 4  /* cells a side of a block */
#define RSV__COARSER 4 /* blocks a side of a super-block */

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
RSV_HD static inline double rsv__live_entry(const rsv__macrocells *mc, const rsv__ray *ray, double t)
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
                             (size_t)mc->coarser_dims[0] + (size_t)sb[0];
    if (mc->coarse_skip[super]) {
        const int side = RSV__COARSE * RSV__COARSER;
        const int c0[3] = {sb[0] * side, sb[1] * side, sb[2] * side};
        return rsv__block_exit(mc, c0, side, ray);
    }
    const size_t block = ((size_t)b[2] * (size_t)mc->coarse_dims[1] + (size_t)b[1]) *
                             (size_t)mc->coarse_dims[0] + (size_t)b[0];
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
    } else if (x >= 0 && x < 4503599627370496.0 /* 2^52 */) { /* ceil by truncation (no SSE4.1 in the baseline) */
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

/* 8-bit channel of SPEC §6: round(255 clamp(v)). */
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

/* How a render composites the points of its rays (SPEC §4, §6): the mode (0 DVR, 1 MIP,
 * 2 sum: rsv_render_mode), legacy skipping's longer steps, early termination, the TF. */
typedef struct rsv__compositing {
    int mode, legacy;
    double opacity_threshold;
    double step_factor, step_limit; /* legacy: the growth and the longest step, in steps */
    int tf_n;
    const double *tf_x;
    const double (*tf_rgba)[4];
    double inv_log_max; /* SPEC §4's 1 / log(I_max) (rsv__normalised) */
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

/* rsv__ray_add for an estimate v (SPEC §4's s computed here): a DVR point at or below
 * v_clear is transparent, which leaves C and A as they are, so neither s nor the TF is
 * evaluated for it; the ray's point count and legacy stride change as rsv__ray_add would. */
RSV_HD static inline double rsv__ray_add_value(const rsv__compositing *cm, rsv__ray_acc *a, double v,
                                               uint32_t nb)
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

/* n lattice points passed over by exact skipping: counted in the ray's points (sum's mean
 * takes them) and in *skipped. */
RSV_HD static inline void rsv__ray_pass(rsv__ray_acc *acc, uint64_t *skipped, uint64_t n)
{
    *skipped += n;
    acc->points += n;
}

/* A ray the ray mask has not live (rsv__mask_live) passes skippable cells only: every one of
 * its points is passed over, the count its jumps would add up to. */
RSV_HD static inline void rsv__ray_pass_all(const rsv__ray *ray, rsv__ray_acc *acc, uint64_t *skipped)
{
    rsv__ray_pass(acc, skipped, (uint64_t)rsv__ray_end(ray, 0, INFINITY));
}

/* Exact skipping at the ray's lattice point k (position q): when q lies in provably
 * transparent space, moves k to the first lattice point beyond it, counts the points
 * passed over (they lie in that space, up to rounding, which the cells' dilation by r
 * covers: each has alpha 0 in DVR, s = 0 otherwise) in the ray's points and *skipped, and
 * returns 1; else 0. */
RSV_HD static inline int rsv__ray_skip(const rsv__macrocells *mc, const double q[3], const rsv__ray *ray,
                                       double *k, rsv__ray_acc *acc, uint64_t *skipped)
{
    const double texit = rsv__skippable_until(mc, q, ray, ray->t0 + *k * ray->step);
    if (!(texit > -INFINITY))
        return 0;
    uint64_t n;
    *k = rsv__skip_to(ray, *k, texit, &n);
    rsv__ray_pass(acc, skipped, n);
    return 1;
}

/* SPEC §6: the 8-bit pixel of a ray's result `res` (rsv__march's out). mode: 0 DVR, else MIP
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
RSV_HD static inline int rsv__walk_begin(rsv__walk *w, const rsv__camera *cam, int i, int j,
                                         const double lo[3], const double hi[3], double step, int exact,
                                         const unsigned char *mask, int mask_tiles_x, rsv__ray_counts *cnt)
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
RSV_HD static inline int rsv__walk_next(rsv__walk *w, const rsv__macrocells *mc, int exact,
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
RSV_HD static inline int rsv__walk_add(rsv__walk *w, const rsv__compositing *cm, double v, uint32_t nb,
                                       rsv__ray_counts *cnt)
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
