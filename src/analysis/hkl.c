/* hkl.c — reciprocal-lattice units: UB from a cell (Busing & Levy 1967: B with a* along x and
 * b* in the x-y plane, 1/angstrom without 2 pi), and Q = 2 pi UB h both ways. xrayutilities'
 * Crystal.B is 2 pi B (tests/python/test_hkl.py). */
#include <math.h>
#include <stdio.h>
#include <string.h>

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
    const double d = M_PI / 180, a = cell[0], b = cell[1], c = cell[2];
    const double ca = cos(cell[3] * d), cb = cos(cell[4] * d), cg = cos(cell[5] * d);
    const double sa = sin(cell[3] * d), sb = sin(cell[4] * d), sg = sin(cell[5] * d);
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
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double dot = 0;
                for (int k = 0; k < 3; k++)
                    dot += U[3 * i + k] * U[3 * j + k];
                if (!(fabs(dot - (i == j)) < 1e-6))
                    return say(error, size,
                               "the orientation U must be a rotation (orthonormal "
                               "rows)");
            }
        if (!(det3(U) > 0))
            return say(error, size, "the orientation U must be a rotation (determinant +1)");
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
