/* test_stats.c — intensity statistics against a sort-based reference (nearest rank), and
 * spacing estimates on lattices of known spacing, with and without frame indices. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rsv.h"

static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

static void check_percentiles(size_t n, int distinct)
{
    double *q = malloc(n * sizeof *q), *in = malloc(n * sizeof *in);
    float *sorted = malloc(n * sizeof *sorted);
    unsigned s = 12345;
    for (size_t i = 0; i < n; i++) {
        s = s * 1103515245u + 12345u;
        q[i] = (double)i;
        in[i] = distinct ? (double)(s % 100000) : (double)(s % 5); /* many ties */
        sorted[i] = (float)in[i];
    }
    qsort(sorted, n, sizeof *sorted, cmp_float);
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, n, q, q, q, in, NULL) == RSV_OK);
    rsv_intensity_stats st;
    CHECK(rsv_dataset_intensity_stats(ds, &st) == RSV_OK);
    double sum = 0;
    for (size_t i = 0; i < n; i++)
        sum += in[i];
    CHECK_NEAR(st.mean, sum / (double)n, 1e-9 * fabs(sum / (double)n));
    CHECK(st.min == sorted[0] && st.max == sorted[n - 1]);
    for (int p = 0; p < RSV_PERCENTILE_COUNT; p++) {
        size_t rank = (size_t)ceil(rsv_percentile_levels()[p] / 100.0 * (double)n);
        float want = sorted[rank ? rank - 1 : 0];
        CHECK_MSG(st.percentile[p] == want, "n=%zu p%g: %g vs %g", n, rsv_percentile_levels()[p],
                  st.percentile[p], want);
    }
    rsv_dataset_free(ds);
    free(q);
    free(in);
    free(sorted);
}

/* Layers z = k*b (frame k), each an a x a square lattice, slightly curved like an Ewald
 * patch. The estimate must find a and b. */
static void check_spacing(double a, double b, int with_frames)
{
    const int side = 60, layers = 12;
    size_t n = (size_t)side * side * layers, k = 0;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
    double *in = malloc(n * sizeof *in);
    int32_t *fr = malloc(n * sizeof *fr);
    for (int l = 0; l < layers; l++)
        for (int i = 0; i < side; i++)
            for (int j = 0; j < side; j++, k++) {
                x[k] = 3.0 + i * a;
                y[k] = -1.0 + j * a;
                double r2 = (i * a) * (i * a) + (j * a) * (j * a);
                z[k] = 2.0 + l * b + 0.01 * r2; /* curvature */
                in[k] = 1;
                fr[k] = l;
            }
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, n, x, y, z, in, with_frames ? fr : NULL) == RSV_OK);
    rsv_spacing sp;
    CHECK(rsv_dataset_spacing(ds, 2000, 0, &sp) == RSV_OK);
    CHECK(sp.method == (with_frames ? RSV_SPACING_FRAMES : RSV_SPACING_KNN));
    CHECK_MSG(fabs(sp.in_layer - a) < 0.02 * a, "a=%g b=%g frames=%d: in-layer %g", a, b,
              with_frames, sp.in_layer);
    CHECK_MSG(fabs(sp.between_layer - b) < 0.02 * b, "a=%g b=%g frames=%d: between %g", a, b,
              with_frames, sp.between_layer);
    CHECK(sp.suggested_radius >= 2 * sp.in_layer);
    CHECK(sp.suggested_radius >= 0.5 * sp.between_layer);
    CHECK_NEAR(sp.suggested_step, sp.suggested_radius / 2, 1e-15);
    rsv_dataset_free(ds);
    free(x);
    free(y);
    free(z);
    free(in);
    free(fr);
}

int main(void)
{
    check_percentiles(1, 1);
    check_percentiles(2, 1);
    check_percentiles(1000, 1);
    check_percentiles(100001, 1);
    check_percentiles(54321, 0);
    rsv_dataset *empty = rsv_dataset_create(NULL);
    rsv_intensity_stats st;
    rsv_spacing sp;
    CHECK(rsv_dataset_intensity_stats(empty, &st) == RSV_ERR_EMPTY);
    CHECK(rsv_dataset_spacing(empty, 0, 0, &sp) == RSV_ERR_EMPTY);
    rsv_dataset_free(empty);
    /* Layers farther apart than the pixels (film) and closer (a fine rocking scan). */
    check_spacing(1.8e-3, 2.7e-3, 1);
    check_spacing(1.8e-3, 2.7e-3, 0);
    check_spacing(5e-4, 2.2e-4, 1);
    check_spacing(5e-4, 2.2e-4, 0);
    return check_report("test_stats");
}
