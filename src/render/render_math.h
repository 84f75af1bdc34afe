/* render_math.h — the per-point math of rendering (SPEC §4-§6): camera rays, the slab
 * test, the normalised value, the transfer function and compositing. Small static inline
 * functions compiled by the C compiler and, for the GPU backend, by nvcc (RSV_HD), so the
 * CPU tests check what the GPU runs. No allocation, no global state. */
#ifndef RSV_RENDER_MATH_H
#define RSV_RENDER_MATH_H

#include <math.h>

#ifdef __CUDACC__
#define RSV_HD __host__ __device__
#else
#define RSV_HD
#endif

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

/* Slab test against [lo, hi]: on a hit, *t0 = max(entry, 0) and *t1 = exit; returns 0 on
 * a miss (or when the box lies behind the eye). */
RSV_HD static inline int rsv__slab(const double o[3], const double d[3], const double lo[3],
                                   const double hi[3], double *t0, double *t1)
{
    double tn = -INFINITY, tf = INFINITY;
    for (int a = 0; a < 3; a++) {
        if (d[a] == 0) {
            if (o[a] < lo[a] || o[a] > hi[a])
                return 0;
            continue;
        }
        double inv = 1.0 / d[a];
        double ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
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

/* 8-bit channel of SPEC §6: round(255 clamp(v)). */
RSV_HD static inline unsigned char rsv__to8(double v)
{
    v = v < 0 ? 0 : v > 1 ? 1 : v;
    return (unsigned char)(255.0 * v + 0.5);
}

#endif
