/* hkl.c — reciprocal-lattice units: UB from a cell (Busing & Levy 1967: B with a* along x and
 * b* in the x-y plane, 1/angstrom without 2 pi), and Q = 2 pi UB h both ways. xrayutilities'
 * Crystal.B is 2 pi B (tests/python/test_hkl.py). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "analysis.h"
#include "rsv.h"

static rsv_status say(char *error, size_t size, const char *text)
{
    if (error && size)
        snprintf(error, size, "%s", text);
    return RSV_ERR_ARGUMENT;
}

static double det3(const double m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
}

static void inverse3(const double m[9], double inv[9])
{
    const double d = det3(m);
    inv[0] = (m[4] * m[8] - m[5] * m[7]) / d;
    inv[1] = (m[2] * m[7] - m[1] * m[8]) / d;
    inv[2] = (m[1] * m[5] - m[2] * m[4]) / d;
    inv[3] = (m[5] * m[6] - m[3] * m[8]) / d;
    inv[4] = (m[0] * m[8] - m[2] * m[6]) / d;
    inv[5] = (m[2] * m[3] - m[0] * m[5]) / d;
    inv[6] = (m[3] * m[7] - m[4] * m[6]) / d;
    inv[7] = (m[1] * m[6] - m[0] * m[7]) / d;
    inv[8] = (m[0] * m[4] - m[1] * m[3]) / d;
}

rsv_status rsv_ub_check(const double ub[9], char *error, size_t size)
{
    double scale = 0;
    for (int k = 0; k < 9; k++) {
        if (!isfinite(ub[k]))
            return say(error, size, "the UB matrix must be 9 finite numbers");
        scale = fmax(scale, fabs(ub[k]));
    }
    if (!(fabs(det3(ub)) > 1e-12 * scale * scale * scale) || scale == 0)
        return say(error, size, "the UB matrix is singular: its rows do not span reciprocal space");
    return RSV_OK;
}

/* cos and sin of an angle in degrees, exact at the cells' usual 60, 90 and 120 (cos(pi / 2)
 * is 6e-17, which would put such noise in a UB's zeros) */
static double cos_deg(double x)
{
    return x == 90 ? 0 : x == 60 ? 0.5 : x == 120 ? -0.5 : cos(x * M_PI / 180);
}

static double sin_deg(double x)
{
    return x == 90 ? 1 : x == 60 || x == 120 ? sqrt(0.75) : sin(x * M_PI / 180);
}

/* A U copied from a diffractometer's output to 4 decimals is a rotation to about 1e-4: its
 * rows' dot products may be off the identity by this much, and it is taken as the rotation
 * nearest to it. */
#define U_ROUNDING 1e-3

/* The rotation nearest to m (its polar factor), m within U_ROUNDING of one: Newton's
 * iteration m <- (m + m^-T) / 2, quadratic from there (a rotation is its fixed point). */
static void nearest_rotation(double m[9])
{
    for (int it = 0; it < 8; it++) {
        double inv[9];
        inverse3(m, inv);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                m[3 * i + j] = 0.5 * (m[3 * i + j] + inv[3 * j + i]);
    }
}

rsv_status rsv_ub_from_cell(const double cell[6], const double *u, double ub[9], char *error,
                            size_t size)
{
    for (int k = 0; k < 6; k++)
        if (!isfinite(cell[k]))
            return say(error, size, "the cell needs 6 finite numbers a,b,c,alpha,beta,gamma");
    if (!(cell[0] > 0 && cell[1] > 0 && cell[2] > 0))
        return say(error, size, "the cell's lengths a, b, c must be > 0 (angstrom)");
    for (int k = 3; k < 6; k++)
        if (!(cell[k] > 0 && cell[k] < 180))
            return say(error, size, "the cell's angles must be in (0, 180) degrees");
    const double a = cell[0], b = cell[1], c = cell[2];
    const double ca = cos_deg(cell[3]), cb = cos_deg(cell[4]), cg = cos_deg(cell[5]);
    const double sa = sin_deg(cell[3]), sb = sin_deg(cell[4]), sg = sin_deg(cell[5]);
    const double v2 = 1 - ca * ca - cb * cb - cg * cg + 2 * ca * cb * cg; /* (V / abc)^2 */
    if (!(v2 > 1e-12))
        return say(error, size, "the cell's angles close no cell (its volume is 0)");
    const double vol = a * b * c * sqrt(v2);
    /* the reciprocal cell (without 2 pi) */
    const double as = b * c * sa / vol, bs = a * c * sb / vol, cs = a * b * sg / vol;
    const double cbs = (ca * cg - cb) / (sa * sg), cgs = (ca * cb - cg) / (sa * sb);
    const double sbs = sqrt(1 - cbs * cbs), sgs = sqrt(1 - cgs * cgs);
    const double B[9] = {as, bs * cgs, cs * cbs,       /* Busing & Levy (1967), eq. 3 */
                         0,  bs * sgs, -cs * sbs * ca, /* (-c* sin beta* cos alpha) */
                         0,  0,        1 / c};
    double U[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (u) {
        memcpy(U, u, sizeof U);
        double off = 0; /* how far U U^T is from the identity */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double dot = 0;
                for (int k = 0; k < 3; k++)
                    dot += U[3 * i + k] * U[3 * j + k];
                off = fmax(off, fabs(dot - (i == j)));
            }
        if (!(off <= U_ROUNDING)) {
            char why[200];
            snprintf(why, sizeof why,
                     "the orientation U must be a rotation: its rows' dot products are %.2g off "
                     "the identity (up to %g, U as printed to 4 decimals, is taken as the "
                     "nearest rotation)",
                     off, U_ROUNDING);
            return say(error, size, why);
        }
        if (!(det3(U) > 0))
            return say(error, size,
                       "the orientation U must be a rotation (determinant +1, not a "
                       "reflection)");
        nearest_rotation(U);
    }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double s = 0;
            for (int k = 0; k < 3; k++)
                s += U[3 * i + k] * B[3 * k + j];
            ub[3 * i + j] = s;
        }
    return RSV_OK;
}

void rsv_hkl_to_q(const double ub[9], const double h[3], double q[3])
{
    for (int i = 0; i < 3; i++)
        q[i] = 2 * M_PI * (ub[3 * i] * h[0] + ub[3 * i + 1] * h[1] + ub[3 * i + 2] * h[2]);
}

void rsv_q_to_hkl(const double ub[9], const double q[3], double h[3])
{
    double inv[9];
    inverse3(ub, inv);
    for (int i = 0; i < 3; i++)
        h[i] = (inv[3 * i] * q[0] + inv[3 * i + 1] * q[1] + inv[3 * i + 2] * q[2]) / (2 * M_PI);
}

void rsv__hkl_bounds(const double ub[9], const double origin[3], size_t n, const float *x,
                     const float *y, const float *z, double lo[3], double hi[3])
{
    double m[9], o[3]; /* h = m q_relative + o: (2 pi UB)^-1 and the origin's h, k, l */
    inverse3(ub, m);
    for (int k = 0; k < 9; k++)
        m[k] /= 2 * M_PI;
    rsv_q_to_hkl(ub, origin, o);
    double l0 = INFINITY, l1 = INFINITY, l2 = INFINITY, h0 = -INFINITY, h1 = -INFINITY,
           h2 = -INFINITY;
#pragma omp parallel for reduction(min : l0, l1, l2) reduction(max : h0, h1, h2) if (n >= 65536)
    for (size_t i = 0; i < n; i++) {
        const double p[3] = {x[i], y[i], z[i]};
        const double a = m[0] * p[0] + m[1] * p[1] + m[2] * p[2],
                     b = m[3] * p[0] + m[4] * p[1] + m[5] * p[2],
                     c = m[6] * p[0] + m[7] * p[1] + m[8] * p[2];
        l0 = a < l0 ? a : l0, h0 = a > h0 ? a : h0;
        l1 = b < l1 ? b : l1, h1 = b > h1 ? b : h1;
        l2 = c < l2 ? c : l2, h2 = c > h2 ? c : h2;
    }
    const double l[3] = {l0, l1, l2}, h[3] = {h0, h1, h2};
    for (int a = 0; a < 3; a++) {
        lo[a] = n ? l[a] + o[a] : 0;
        hi[a] = n ? h[a] + o[a] : 0;
    }
}

void rsv_dataset_hkl_bounds(const rsv_dataset *ds, const double ub[9], double lo[3], double hi[3])
{
    const float *x, *y, *z;
    double origin[3];
    rsv_dataset_columns(ds, &x, &y, &z, NULL);
    rsv_dataset_origin(ds, origin);
    rsv__hkl_bounds(ub, origin, rsv_dataset_count(ds), x, y, z, lo, hi);
}
