/* tf_lut.h — a DVR estimate's colour from a table instead of log and the TF (conventions §4 allows
 * a lookup table whose error stays below 1/1024 of full scale).
 *
 * The table is indexed by the single-precision bits of the estimate v: its exponent and the
 * top `bits` bits of its mantissa name a cell [v_a, v_b) (v_b / v_a <= 1 + 2^-bits), and the
 * colour is interpolated linearly in v between the cell's ends, where it is TF(s(v)) exactly
 * (s = log v / log I_max clamped to [0, 1], conventions §4). The build bounds the error over every v
 * (the TF's kinks within a cell, the curvature of log within one, the roundings) and picks
 * the fewest bits that keep the bound within RSV__TF_LUT_MAX_ERROR; a TF too steep for 12 bits
 * gets no table (the caller computes log and the TF as before). */
#ifndef RSV_TF_LUT_H
#define RSV_TF_LUT_H

#include <stdint.h>
#include <string.h>

#include "../ray/composite.h"

#define RSV__TF_LUT_MAX_ERROR (1.0 / 4096) /* a quarter of conventions §4's 1/1024 */
#define RSV__TF_LUT_MIN_BITS 6
#define RSV__TF_LUT_MAX_BITS 12

typedef struct rsv__tf_lut {
    int ready; /* 1: built for the compositing below; 0: none (too steep, or not built) */
    int bits;  /* the mantissa bits of a cell */
    uint32_t key_one, cells; /* the key (bits >> (23 - bits)) of v = 1; the cells from it */
    float inv_cell;          /* 1 / 2^(23 - bits): a cell's remaining mantissa as a fraction */
    double v_top;            /* I_max: at and above it, s = 1 */
    double rgba_zero[4], rgba_top[4]; /* TF(0) (v <= 1) and TF(1) */
    float (*rgba)[4];                 /* cells + 1 entries: the colour at each cell's lower end */
    size_t cap;
    double bound; /* the error bound of the table, in channel units ([0, 1]) */
    /* what it was built for (rsv__tf_lut_prepare compares) */
    int tf_n;
    double inv_log_max;
    double *tf_key; /* tf_n x, then tf_n rgba */
    size_t key_cap;
} rsv__tf_lut;

/* Makes L the table of cm's TF and I_max (DVR) unless it already is. Returns -1 out of
 * memory (L->ready 0), else 0; L->ready says whether a table within the bound exists. */
int rsv__tf_lut_prepare(rsv__tf_lut *L, const rsv__compositing *cm);

void rsv__tf_lut_free(rsv__tf_lut *L);

/* The colour of estimate v from a ready table: TF(s(v)) within L->bound in each channel. */
static inline void rsv__tf_lut_eval(const rsv__tf_lut *L, double v, double out[4])
{
    if (!(v > 1) || !(v < L->v_top)) {
        memcpy(out, v > 1 ? L->rgba_top : L->rgba_zero, 4 * sizeof *out);
        return;
    }
    const float f = (float)v; /* in [1, I_max] */
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    const int shift = 23 - L->bits;
    uint32_t c = (u >> shift) - L->key_one;
    c = c < L->cells ? c : L->cells - 1; /* (never taken: v < I_max rounds to at most
                                            float(I_max), in the last cell; kept as a guard) */
    const float w = (float)(u & ((1u << shift) - 1)) * L->inv_cell;
    const float *a = L->rgba[c], *b = L->rgba[c + 1];
    for (int k = 0; k < 4; k++)
        out[k] = a[k] + w * (b[k] - a[k]);
}

/* rsv__ray_add_value for a DVR render without legacy skipping, the colour from the table:
 * returns 0 when the ray has become opaque enough to end, else 1. */
static inline int rsv__ray_add_value_lut(const rsv__compositing *cm, const rsv__tf_lut *L,
                                         rsv__ray_acc *a, double v)
{
    a->points++;
    if (v <= cm->v_clear)
        return 1; /* transparent: C and A stay */
    double rgba[4];
    rsv__tf_lut_eval(L, v, rgba);
    rsv__composite(a->C, &a->A, rgba, rgba[3]);
    return !(a->A >= cm->opacity_threshold);
}

#endif
