/* test_tf_lut.c — the table of DVR colours (src/render/tf_lut.c) against log and the TF
 * computed exactly (rsv__normalised, rsv__tf_eval):
 *  - the film example's TF and random TFs over I_max from 10 to 1e9: the largest error over
 *    dense intensities (log-uniform, the control points' intensities and their neighbours,
 *    the cells' ends, I_max's neighbours) stays within the table's bound, and the bound
 *    within 1/4096 (conventions §4 allows 1/1024);
 *  - a TF too steep for the finest cells, and I_max <= 1, get no table;
 *  - a table is kept while the TF and I_max are, and built again when either changes;
 *  - compositing with the table (rsv__ray_add_value_lut) against rsv__ray_add_value. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/render/tf_lut.h"
#include "check.h"

static double rnd(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return ((*s >> 8) & 0xFFFFFF) / 16777216.0;
}

static rsv__compositing comp_of(int n, const double *x, const double (*rgba)[4], double i_max)
{
    return (rsv__compositing){0, 0, 0.99, 2, 8, n, x, rgba, i_max > 1 ? 1 / log(i_max) : 0, -1};
}

/* The largest error of the table against the exact colour, over many intensities. */
static double worst_error(const rsv__tf_lut *L, const rsv__compositing *cm, double i_max,
                          unsigned seed)
{
    double worst = 0;
    const double lg = log(i_max);
    for (int k = 0; k < 200000 + 4 * cm->tf_n + 8; k++) {
        double v;
        if (k < 200000) /* log-uniform over (0.5, 2 I_max) */
            v = exp(log(0.5) + rnd(&seed) * (log(2 * i_max) - log(0.5)));
        else if (k < 200000 + 4 * cm->tf_n) { /* at a control point's intensity and near it */
            const int c = (k - 200000) / 4, w = (k - 200000) % 4;
            v = exp(cm->tf_x[c] * lg) * (w == 0   ? 1
                                         : w == 1 ? 1 + 1e-9
                                         : w == 2 ? 1 - 1e-9
                                                  : 1 + 1e-4);
        } else {
            const double at[8] = {1,
                                  nextafter(1, 2),
                                  1.5,
                                  2,
                                  i_max,
                                  nextafter(i_max, 0),
                                  i_max * (1 - 1e-7),
                                  i_max * 1.0001};
            v = at[k - 200000 - 4 * cm->tf_n];
        }
        double a[4], b[4];
        rsv__tf_lut_eval(L, v, a);
        rsv__tf_eval(cm->tf_x, cm->tf_rgba, cm->tf_n, rsv__normalised(v, cm->inv_log_max), b);
        for (int c = 0; c < 4; c++)
            worst = fmax(worst, fabs(a[c] - b[c]));
    }
    return worst;
}

static void film_tf(void)
{
    /* docs/examples/film-tf.txt, channels / 255 */
    const double x[7] = {0, 0.22, 0.35, 0.50, 0.65, 0.80, 1};
    const double p[7][4] = {{0, 0, 0, 0},        {20, 20, 120, 0},   {40, 80, 220, 6},
                            {60, 200, 200, 22},  {250, 230, 60, 60}, {255, 120, 20, 140},
                            {255, 255, 255, 230}};
    double rgba[7][4];
    for (int k = 0; k < 7; k++)
        for (int c = 0; c < 4; c++)
            rgba[k][c] = p[k][c] / 255;
    const double i_maxes[4] = {10, 1e3, 1.3e5, 1e9};
    for (int m = 0; m < 4; m++) {
        const rsv__compositing cm = comp_of(7, x, (const double(*)[4])rgba, i_maxes[m]);
        rsv__tf_lut L = {0};
        CHECK(rsv__tf_lut_prepare(&L, &cm) == 0);
        CHECK_MSG(L.ready, "I_max %g: no table", i_maxes[m]);
        if (L.ready) {
            const double e = worst_error(&L, &cm, i_maxes[m], 7u + (unsigned)m);
            printf("film TF, I_max %g: %d bits, %u cells, bound %.3g, largest error %.3g\n",
                   i_maxes[m], L.bits, L.cells, L.bound, e);
            CHECK_MSG(e <= L.bound && L.bound <= RSV__TF_LUT_MAX_ERROR, "error %g, bound %g", e,
                      L.bound);
            /* the bound is not slack by orders of magnitude (else a wrong bound would hide) */
            CHECK_MSG(e >= L.bound / 64, "error %g far below the bound %g", e, L.bound);
        }
        rsv__tf_lut_free(&L);
    }
}

static void random_tfs(void)
{
    unsigned seed = 12345;
    int ready = 0, cases = 0;
    for (int t = 0; t < 60; t++) {
        const int n = 2 + (int)(rnd(&seed) * 11);
        double x[16], rgba[16][4];
        for (int k = 0; k < n; k++)
            x[k] = (k + 0.9 * rnd(&seed)) / n; /* increasing */
        if (t % 3 == 0)
            x[0] = 0;
        for (int k = 0; k < n; k++)
            for (int c = 0; c < 4; c++)
                rgba[k][c] = rnd(&seed);
        const double i_max = exp(log(10) * (1 + 8 * rnd(&seed)));
        const rsv__compositing cm = comp_of(n, x, (const double(*)[4])rgba, i_max);
        rsv__tf_lut L = {0};
        CHECK(rsv__tf_lut_prepare(&L, &cm) == 0);
        cases++;
        if (L.ready) {
            ready++;
            const double e = worst_error(&L, &cm, i_max, seed);
            CHECK_MSG(e <= L.bound && L.bound <= RSV__TF_LUT_MAX_ERROR,
                      "TF %d (%d points, I_max %g, %d bits): error %g, bound %g", t, n, i_max,
                      L.bits, e, L.bound);
        }
        rsv__tf_lut_free(&L);
    }
    printf("random TFs: %d of %d with a table\n", ready, cases);
    CHECK(ready >= cases / 2);
}

static void declined(void)
{
    /* a step of 1 over 1e-7 in s: no cell is fine enough */
    const double x[4] = {0, 0.5, 0.5 + 1e-7, 1};
    const double rgba[4][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}, {1, 1, 1, 1}, {1, 1, 1, 1}};
    rsv__compositing cm = comp_of(4, x, rgba, 1e5);
    rsv__tf_lut L = {0};
    CHECK(rsv__tf_lut_prepare(&L, &cm) == 0 && !L.ready);
    cm = comp_of(4, x, rgba, 1); /* I_max <= 1: s = 0 everywhere */
    CHECK(rsv__tf_lut_prepare(&L, &cm) == 0 && !L.ready);
    rsv__tf_lut_free(&L);
}

static void kept_and_rebuilt(void)
{
    const double x[3] = {0, 0.5, 1};
    double rgba[3][4] = {{0, 0, 0, 0}, {0.2, 0.4, 0.6, 0.1}, {1, 1, 1, 0.8}};
    rsv__compositing cm = comp_of(3, x, (const double(*)[4])rgba, 1e4);
    rsv__tf_lut L = {0};
    CHECK(rsv__tf_lut_prepare(&L, &cm) == 0 && L.ready);
    L.rgba[L.cells / 2][0] = -7; /* a mark: gone only if the table is built again */
    CHECK(rsv__tf_lut_prepare(&L, &cm) == 0 && L.ready && L.rgba[L.cells / 2][0] == -7);
    rgba[1][0] = 0.3; /* a new TF (the same arrays) */
    CHECK(rsv__tf_lut_prepare(&L, &cm) == 0 && L.ready && L.rgba[L.cells / 2][0] != -7);
    CHECK(worst_error(&L, &cm, 1e4, 3) <= L.bound);
    L.rgba[L.cells / 2][0] = -7;
    cm = comp_of(3, x, (const double(*)[4])rgba, 2e4); /* a new I_max */
    CHECK(rsv__tf_lut_prepare(&L, &cm) == 0 && L.ready && L.rgba[L.cells / 2][0] != -7);
    CHECK(worst_error(&L, &cm, 2e4, 4) <= L.bound);
    rsv__tf_lut_free(&L);
}

/* A ray of values composited with the table and exactly: each point's colour within the
 * bound, so C and A within twice the bound times the points composited (front to back: a
 * step's colour error, and its opacity's through 1 - A), the same points, the same
 * termination but where the exact A lies within that error of the threshold. The values
 * include the special ones (NaN, infinities, v <= 1, v at the clear value and I_max). */
static void compositing(void)
{
    const double x[4] = {0, 0.3, 0.6, 1};
    const double rgba[4][4] = {{0, 0, 0, 0}, {0, 0, 0.5, 0}, {0.5, 1, 0, 0.05}, {1, 1, 1, 0.6}};
    rsv__compositing cm = comp_of(4, x, rgba, 1e5);
    cm.v_clear = exp(0.3 * log(1e5)); /* TF alpha 0 up to s = 0.3 */
    rsv__tf_lut L = {0};
    CHECK(rsv__tf_lut_prepare(&L, &cm) == 0 && L.ready);
    unsigned seed = 99;
    for (int ray = 0; ray < 200; ray++) {
        rsv__ray_acc a, b;
        rsv__ray_acc_init(&a);
        rsv__ray_acc_init(&b);
        int n = 0, shown = 0, ea = 0, eb = 0;
        const double special[8] = {
            NAN, INFINITY, -INFINITY, 0.5, 1, cm.v_clear, nextafter(cm.v_clear, 2e5), 1e5};
        for (; n < 400 && !ea && !eb; n++) {
            const double v = n % 9 == 8 ? special[(n / 9) % 8] : exp(rnd(&seed) * log(2e5));
            double c1[4], c2[4];
            rsv__tf_lut_eval(&L, v, c1);
            rsv__tf_eval(cm.tf_x, cm.tf_rgba, cm.tf_n, rsv__normalised(v, cm.inv_log_max), c2);
            for (int c = 0; c < 4; c++)
                CHECK_MSG(fabs(c1[c] - c2[c]) <= L.bound, "v %g: channel %d %g, exactly %g", v, c,
                          c1[c], c2[c]);
            shown += !(v <= cm.v_clear);
            const double before = a.A;
            ea = rsv__ray_add_value_lut(&cm, &L, &a, v) == 0;
            eb = rsv__ray_add_value(&cm, &b, v, 1) == 0;
            if (v <= cm.v_clear) /* exactly transparent: nothing composited */
                CHECK(a.A == before);
        }
        const double tol = 2 * shown * L.bound;
        CHECK(a.points == b.points && a.points == (uint64_t)n);
        CHECK_MSG(ea == eb || fabs(b.A - cm.opacity_threshold) <= tol,
                  "ended %d, exactly %d (A %g)", ea, eb, b.A);
        for (int c = 0; c < 3; c++)
            CHECK_NEAR(a.C[c], b.C[c], tol);
        CHECK_NEAR(a.A, b.A, tol);
    }
    rsv__tf_lut_free(&L);
}

int main(void)
{
    film_tf();
    random_tfs();
    declined();
    kept_and_rebuilt();
    compositing();
    return check_report("test_tf_lut");
}
