/* bench_neighbours.c — neighbour queries per second for the grid and the octree (issue #3).
 * Usage: bench_neighbours FILE.h5 [RADIUS] [THRESHOLD]
 * Builds both indexes for the same radius, then times (median of 5 runs) IDW estimates at
 * 200,000 points spread like the data (samples moved by up to r), with 1 and all threads,
 * and the exact neighbour-set listing at 20,000 points on one thread. Prints one table and
 * the grid/octree ratios. Public API only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rsv.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median5(double *t)
{
    qsort(t, 5, sizeof *t, cmp);
    return t[2];
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: bench_neighbours FILE.h5 [RADIUS] [THRESHOLD]\n");
        return 2;
    }
    rsv_load_options lo;
    rsv_load_options_init(&lo);
    lo.threshold = argc > 3 ? atof(argv[3]) : 0;
    rsv_dataset *ds = rsv_dataset_create(&lo);
    if (rsv_dataset_load(ds, argv[1]) != RSV_OK) {
        fprintf(stderr, "%s\n", rsv_dataset_error(ds));
        return 1;
    }
    rsv_spacing sp;
    rsv_dataset_spacing(ds, 0, 0, &sp);
    double r = argc > 2 ? atof(argv[2]) : 2 * sp.in_layer;
    size_t n = rsv_dataset_count(ds);
    printf("%s: %zu samples (threshold %g); in-layer spacing %.3g, r = %.4g\n", argv[1], n,
           lo.threshold, sp.in_layer, r);

    enum { NQ = 200000, NL = 20000 };
    double *pts = malloc(3 * NQ * sizeof *pts), *values = malloc(NQ * sizeof *values);
    uint32_t *counts = malloc(NQ * sizeof *counts);
    size_t *list = malloc(n * sizeof *list);
    const float *x, *y, *z;
    double origin[3];
    rsv_dataset_columns(ds, &x, &y, &z, NULL);
    rsv_dataset_origin(ds, origin);
    unsigned long long s = 12345;
    for (int i = 0; i < NQ; i++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        size_t k = (size_t)(s >> 33) % n;
        for (int a = 0; a < 3; a++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            double jitter = ((double)(s >> 11) * 0x1.0p-53 - 0.5) * 2 * r;
            pts[3 * i + a] = origin[a] + (a == 0 ? x[k] : a == 1 ? y[k] : z[k]) + jitter;
        }
    }
    double qps[2][2], lps[2], build[2];
    size_t memory[2];
    double mean_nb[2];
    for (int kind = 0; kind < 2; kind++) {
        rsv_field_params p;
        rsv_field_params_init(&p);
        p.index = (rsv_index_kind)kind;
        p.radius = r;
        rsv_field *f = rsv_field_create();
        double t[5];
        for (int rep = 0; rep < 5; rep++) {
            double t0 = now();
            if (rsv_field_build(f, ds, &p) != RSV_OK) {
                fprintf(stderr, "%s\n", rsv_field_error(f));
                return 1;
            }
            t[rep] = now() - t0;
        }
        build[kind] = median5(t);
        rsv_field_stats st;
        rsv_field_stats_get(f, &st);
        memory[kind] = st.memory;
        for (int th = 0; th < 2; th++) {
            p.threads = th == 0 ? 1 : 0;
            rsv_field_build(f, ds, &p);
            for (int rep = 0; rep < 5; rep++) {
                double t0 = now();
                rsv_field_probe(f, NQ, pts, values, counts);
                t[rep] = now() - t0;
            }
            qps[kind][th] = NQ / median5(t);
        }
        double sum = 0;
        for (int i = 0; i < NQ; i++)
            sum += counts[i];
        mean_nb[kind] = sum / NQ;
        for (int rep = 0; rep < 5; rep++) {
            double t0 = now();
            for (int i = 0; i < NL; i++)
                rsv_field_neighbours(f, pts + 3 * i, list, n);
            t[rep] = now() - t0;
        }
        lps[kind] = NL / median5(t);
        rsv_field_free(f);
    }
    printf("%-8s %10s %10s %14s %14s %14s %10s\n", "index", "build s", "memory MB", "IDW q/s 1 thr",
           "IDW q/s all", "sets/s 1 thr", "mean nbrs");
    const char *names[2] = {"grid", "octree"};
    for (int k = 0; k < 2; k++)
        printf("%-8s %10.3f %10.1f %14.0f %14.0f %14.0f %10.1f\n", names[k], build[k],
               (double)memory[k] / 1e6, qps[k][0], qps[k][1], lps[k], mean_nb[k]);
    printf("grid/octree: IDW %.2fx (1 thread), %.2fx (all); sets %.2fx; build %.2fx\n",
           qps[0][0] / qps[1][0], qps[0][1] / qps[1][1], lps[0] / lps[1], build[1] / build[0]);
    printf("all threads / 1 thread: grid %.2fx, octree %.2fx\n", qps[0][1] / qps[0][0],
           qps[1][1] / qps[1][0]);
    free(pts);
    free(values);
    free(counts);
    free(list);
    rsv_dataset_free(ds);
    return 0;
}
