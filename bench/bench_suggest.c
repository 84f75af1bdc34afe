/* bench_suggest.c — what choosing the settings from the data costs (issue #20), beside what
 * the radius suggestion it replaces cost (rsv_dataset_spacing over probes spread over every
 * sample), alternating the two, 3 rounds; medians printed with their ratio.
 * Usage: bench_suggest FILE.h5 [THRESHOLD] */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "rsv.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double median3(double a, double b, double c)
{
    return a > b ? (b > c ? b : a > c ? c : a) : (a > c ? a : b > c ? c : b);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: bench_suggest FILE.h5 [THRESHOLD]\n");
        return 2;
    }
    rsv_load_options o;
    rsv_load_options_init(&o);
    if (argc > 2)
        o.threshold = strtod(argv[2], NULL);
    rsv_dataset *ds = rsv_dataset_create(&o);
    const double t0 = now();
    if (!ds || rsv_dataset_load(ds, argv[1]) != RSV_OK) {
        fprintf(stderr, "bench_suggest: %s\n", ds ? rsv_dataset_error(ds) : "out of memory");
        return 1;
    }
    const double load = now() - t0;
    double old_s[3], new_s[3];
    rsv_spacing sp;
    rsv_suggestion sg;
    for (int k = 0; k < 3; k++) {
        double a = now();
        if (rsv_dataset_spacing(ds, 0, 0, &sp) != RSV_OK)
            return fprintf(stderr, "bench_suggest: %s\n", rsv_dataset_error(ds)), 1;
        old_s[k] = now() - a;
        a = now();
        if (rsv_dataset_suggest(ds, 0, &sg) != RSV_OK)
            return fprintf(stderr, "bench_suggest: %s\n", rsv_dataset_error(ds)), 1;
        new_s[k] = now() - a;
    }
    const double mo = median3(old_s[0], old_s[1], old_s[2]), mn = median3(new_s[0], new_s[1], new_s[2]);
    printf("%s: %zu samples, loaded in %.2f s\n", argv[1], rsv_dataset_count(ds), load);
    printf("radius suggestion (rsv_dataset_spacing, every sample): median %.3f s (%.3f %.3f %.3f), radius %.4g\n",
           mo, old_s[0], old_s[1], old_s[2], sp.suggested_radius);
    printf("settings chosen (rsv_dataset_suggest):                 median %.3f s (%.3f %.3f %.3f), radius %.4g, "
           "threshold %.4g (%zu signal samples)\n", mn, new_s[0], new_s[1], new_s[2], sg.radius,
           sg.threshold, sg.signal);
    printf("ratio suggest / spacing: %.2f\n", mn / mo);
    rsv_dataset_free(ds);
    return 0;
}
