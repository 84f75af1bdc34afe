/* camera.h — the pinhole camera of conventions §5: its frame (forward, up, right), each pixel's
 * ray direction and its inverse (a point's pixel), and the ray mask's tiles. RSV_HD: the
 * CPU, the image-order lists and the GPU compute every ray with these functions. */
#ifndef RSV_RAY_CAMERA_H
#define RSV_RAY_CAMERA_H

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

/* conventions §5: u = normalize(z - (z.f) f), or with +y when f is parallel to z; r = f x u.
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

/* conventions §5: the unit direction of pixel (i, j), i from the left, j from the top. */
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
    return !live ||
           live[(size_t)(j / RSV__MASK_TILE) * (size_t)tiles_x + (size_t)(i / RSV__MASK_TILE)];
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
    const double x = rsv__dot(v, c->r) / (z * c->tan_half),
                 y = rsv__dot(v, c->u) / (z * c->tan_half);
    *pi = (x / c->aspect + 1.0) * 0.5 * c->width - 0.5;
    *pj = (1.0 - y) * 0.5 * c->height - 0.5;
    return 1;
}

#endif
