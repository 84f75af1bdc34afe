/* tf_lut.c — the table of a DVR estimate's colour (tf_lut.h). */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../../include/rsv.h"
#include "tf_lut.h"

static uint32_t float_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static float bits_float(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* The bound on the table's error with cells of `bits` mantissa bits, for the TF of cm over
 * s in [0, 1] (L = log I_max). In a cell the table interpolates linearly in v between exact
 * ends, so per channel it errs by at most
 *  - the kinks of TF(s) within the cell: their slope changes summed, times a quarter of the
 *    cell's width in s (the chord of a piecewise-linear function), a little more because s
 *    is not quite linear in v across the cell;
 *  - the curvature of s = log v / L within a segment: |slope| (v_b - v_a)^2 / (8 L v_a^2);
 *  - v rounded to single precision to find its cell, and the table's own single-precision
 *    entries and arithmetic. */
static double bound_for(const rsv__compositing *cm, int bits, double L)
{
    const int n = cm->tf_n;
    const double ws = log1p(ldexp(1.0, -bits)) / L; /* a cell's largest width in s */
    const double q = ldexp(1.0, -bits);
    double worst = 0;
    for (int c = 0; c < 4; c++) {
        /* the slope changes at the control points and at s = 1 (where s stops rising), in
         * order of s, over (0, 1] */
        double kx[RSV_TF_MAX_POINTS + 1], kd[RSV_TF_MAX_POINTS + 1], steepest = 0;
        int m = 0;
        for (int k = 0; k < n; k++) {
            const double left = k > 0 ? (cm->tf_rgba[k][c] - cm->tf_rgba[k - 1][c]) /
                                            (cm->tf_x[k] - cm->tf_x[k - 1])
                                      : 0;
            const double right = k + 1 < n ? (cm->tf_rgba[k + 1][c] - cm->tf_rgba[k][c]) /
                                                 (cm->tf_x[k + 1] - cm->tf_x[k])
                                           : 0;
            steepest = fmax(steepest, fabs(right));
            if (cm->tf_x[k] > 0 && cm->tf_x[k] < 1) {
                kx[m] = cm->tf_x[k];
                kd[m++] = fabs(right - left);
            }
        }
        /* the slope just below s = 1 (zero where the TF ends before it) */
        double at_one = 0;
        for (int k = 0; k + 1 < n; k++)
            if (cm->tf_x[k] < 1 && cm->tf_x[k + 1] >= 1)
                at_one = (cm->tf_rgba[k + 1][c] - cm->tf_rgba[k][c]) /
                         (cm->tf_x[k + 1] - cm->tf_x[k]);
        kx[m] = 1;
        kd[m++] = fabs(at_one);
        /* the most slope change within any window of one cell's width */
        double most = 0;
        for (int a = 0; a < m; a++) {
            double sum = 0;
            for (int b = a; b < m && kx[b] <= kx[a] + ws; b++)
                sum += kd[b];
            most = fmax(most, sum);
        }
        const double e = (1 + q) * most * ws / 4 + steepest * (q * q / 8 + ldexp(1.0, -24)) / L;
        worst = fmax(worst, e);
    }
    if (!isfinite(worst))
        return INFINITY;
    return worst + 1e-6;
}

/* 1 if L was built for cm's TF and I_max. */
static int built_for(const rsv__tf_lut *L, const rsv__compositing *cm)
{
    if (L->tf_n != cm->tf_n || L->inv_log_max != cm->inv_log_max || !L->tf_key)
        return 0;
    const size_t n = (size_t)cm->tf_n;
    return memcmp(L->tf_key, cm->tf_x, n * sizeof *cm->tf_x) == 0 &&
           memcmp(L->tf_key + n, cm->tf_rgba, n * sizeof *cm->tf_rgba) == 0;
}

int rsv__tf_lut_prepare(rsv__tf_lut *L, const rsv__compositing *cm)
{
    if (built_for(L, cm))
        return 0;
    L->ready = 0;
    L->tf_n = 0;
    const size_t n = (size_t)cm->tf_n;
    if (L->key_cap < 5 * n) {
        double *k = realloc(L->tf_key, 5 * n * sizeof *k);
        if (!k)
            return -1;
        L->tf_key = k;
        L->key_cap = 5 * n;
    }
    memcpy(L->tf_key, cm->tf_x, n * sizeof *cm->tf_x);
    memcpy(L->tf_key + n, cm->tf_rgba, n * sizeof *cm->tf_rgba);
    L->tf_n = cm->tf_n;
    L->inv_log_max = cm->inv_log_max;
    if (!(cm->inv_log_max > 0) || cm->tf_n < 1)
        return 0; /* s = 0 everywhere: the exact path is as cheap */
    const double Lg = 1 / cm->inv_log_max, top = exp(Lg);
    if (!(top < FLT_MAX) || !(top > 1))
        return 0;
    int bits = RSV__TF_LUT_MIN_BITS;
    double bound = bound_for(cm, bits, Lg);
    while (bound > RSV__TF_LUT_MAX_ERROR && bits < RSV__TF_LUT_MAX_BITS)
        bound = bound_for(cm, ++bits, Lg);
    if (!(bound <= RSV__TF_LUT_MAX_ERROR))
        return 0; /* too steep: log and the TF */
    const int shift = 23 - bits;
    const uint32_t one = float_bits(1.0f) >> shift, last = float_bits((float)top) >> shift;
    const size_t cells = (size_t)(last - one) + 1;
    if (cells > ((size_t)1 << 22))
        return 0;
    if (L->cap < cells + 1) {
        float(*t)[4] = realloc(L->rgba, (cells + 1) * sizeof *t);
        if (!t) {
            L->tf_n = 0; /* (not built: tried again at the next render) */
            return -1;
        }
        L->rgba = t;
        L->cap = cells + 1;
    }
    for (size_t i = 0; i <= cells; i++) {
        const double v = bits_float((one + (uint32_t)i) << shift),
                     s = rsv__normalised(v, cm->inv_log_max);
        double rgba[4];
        rsv__tf_eval(cm->tf_x, cm->tf_rgba, cm->tf_n, s, rgba);
        for (int c = 0; c < 4; c++)
            L->rgba[i][c] = (float)rgba[c];
    }
    rsv__tf_eval(cm->tf_x, cm->tf_rgba, cm->tf_n, 0, L->rgba_zero);
    rsv__tf_eval(cm->tf_x, cm->tf_rgba, cm->tf_n, 1, L->rgba_top);
    L->bits = bits;
    L->key_one = one;
    L->cells = (uint32_t)cells;
    L->inv_cell = 1.0f / (float)(1u << shift);
    L->v_top = top;
    L->bound = bound;
    L->ready = 1;
    return 0;
}

void rsv__tf_lut_free(rsv__tf_lut *L)
{
    free(L->rgba);
    free(L->tf_key);
    memset(L, 0, sizeof *L);
}
