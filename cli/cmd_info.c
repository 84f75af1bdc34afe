/* cmd_info.c — rsv info INPUT [--json]: what a file holds and how densely it is sampled. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "commands.h"
#include "options.h"
#include "rsv.h"

static const char *const info_help =
    "usage: rsv info INPUT [options]\n"
    "\n"
    "Reads INPUT (FILE.h5, FILE.h5:/path, or a .csv/.txt/.tsv/.xyz/.dat text file), filters it "
    "and\n"
    "reports samples read, kept and dropped, bounds, intensity statistics, the sample spacing\n"
    "within and between detector layers, a suggested radius and step, and the settings that\n"
    "render, slice, movie and serve choose from the data when they are not given (the\n"
    "background and a threshold above it, the spacing where the signal is, the radius, the\n"
    "transfer function's range and the signal's box: docs/suggest.md).\n"
    "\n"
    "  --json             print one JSON object instead of text\n"
    "  --threshold T      FILTERING_THRESHOLD: drop samples with I < T (default 0)\n"
    "  --batch-size N     BATCH_SIZE: samples read at a time (default 10000000)\n"
    "  --units U          the units of Q: 1/angstrom or 1/nm, whatever the file says (default:\n"
    "                     its NeXus 'units' attribute, 1/angstrom without one; 1/nm is\n"
    "                     converted to 1/angstrom)\n"
    "  --columns QX,QY,QZ,I  which columns are Qx, Qy, Qz and I: names (a text file's\n"
    "                     header, a group's datasets) or 0-based numbers (a text file's\n"
    "                     fields, an (N, M) dataset's columns); default: the names qx, qy,\n"
    "                     qz, intensity (or I, data, counts), else a text file's 4 fields\n"
    "  --threads N        threads for the spacing estimate (default: all cores)\n"
    "  --probes N         samples the spacing medians are taken over (default 4000)\n"
    "  --no-spacing       skip the spacing estimate and the chosen settings\n"
    "  -h, --help         this help\n";

typedef struct info_result {
    rsv_load_report load;
    double lo[3], hi[3];
    rsv_intensity_stats stats;
    rsv_spacing spacing;
    int have_spacing;
    rsv_suggestion sug; /* the settings chosen from the data (have_sug) */
    int have_sug;
    size_t memory;
} info_result;

static void print_text(const rsv_dataset *ds, const info_result *r)
{
    const rsv_load_report *L = &r->load;
    const char *units = rsv_dataset_units(ds);
    double mb = (double)L->bytes_read / 1e6;
    printf("input        %s\n", rsv_dataset_source(ds));
    printf("samples      read %llu, kept %llu, dropped %llu (below threshold %llu, NaN/Inf %llu)\n",
           (unsigned long long)L->read, (unsigned long long)L->kept,
           (unsigned long long)(L->read - L->kept), (unsigned long long)L->dropped_threshold,
           (unsigned long long)L->dropped_nonfinite);
    printf("load         %.3f s, %.1f MB read in %llu batches, %.0f MB/s\n", L->seconds, mb,
           (unsigned long long)L->batches, L->seconds > 0 ? mb / L->seconds : 0.0);
    printf("memory       %.1f MB for the kept samples (%.1f bytes a sample)\n",
           (double)r->memory / 1e6, L->kept ? (double)r->memory / (double)L->kept : 0.0);
    printf("frames       %s\n", rsv_dataset_has_frames(ds) ? "known" : "unknown");
    static const char axis[3] = {'x', 'y', 'z'};
    for (int a = 0; a < 3; a++)
        printf("Q%c           [%.6f, %.6f] %s (extent %.6f)\n", axis[a], r->lo[a], r->hi[a], units,
               r->hi[a] - r->lo[a]);
    printf("intensity    min %g, max %g, mean %g\n", r->stats.min, r->stats.max, r->stats.mean);
    printf("percentiles ");
    for (int p = 0; p < RSV_PERCENTILE_COUNT; p++)
        printf(" %g%%: %g%s", rsv_percentile_levels()[p], r->stats.percentile[p],
               p + 1 < RSV_PERCENTILE_COUNT ? "," : "\n");
    if (r->have_spacing) {
        const rsv_spacing *s = &r->spacing;
        printf("spacing      in-layer %.3g, between layers %.3g %s (%s, %zu probes)\n", s->in_layer,
               s->between_layer, units,
               s->method == RSV_SPACING_FRAMES ? "from frames" : "from the k-NN lattice",
               s->probes);
        printf("suggested    --radius %.3g --step %.3g (from samples spread over all; `chosen` "
               "measures where the signal is)\n",
               s->suggested_radius, s->suggested_step);
    }
    if (r->have_sug) {
        const rsv_suggestion *g = &r->sug;
        printf("background   %.4g +- %.3g counts (median and spread of %zu intensities",
               g->background, g->background_sigma, g->examined);
        if (g->frame_background[0] != g->frame_background[1])
            printf("; per frame %.4g to %.4g", g->frame_background[0], g->frame_background[1]);
        printf(")\n");
        printf("signal       %zu samples at or above %.4g (background + 3 sigma); spacing where it "
               "is brightest (I >= %.4g): in-layer %.3g, between layers %.3g %s\n",
               g->signal, g->threshold, g->bright, g->spacing.in_layer, g->spacing.between_layer,
               units);
        printf("signal box   [%.6g, %.6g] x [%.6g, %.6g] x [%.6g, %.6g] %s; features %.3g %s deep "
               "(%.3g steps)\n",
               g->lo[0], g->hi[0], g->lo[1], g->hi[1], g->lo[2], g->hi[2], units, g->feature_size,
               units, g->feature_steps);
        printf("chosen       --threshold %.4g --radius %.4g --step %.4g --tf-range %.4g,%.4g,%.3g "
               "(what render, slice, movie and serve use when not given; %.2f s)\n",
               g->threshold, g->radius, g->step, g->tf_low, g->tf_high, g->feature_steps,
               g->seconds);
    }
}

static int print_json(rsv_dataset *ds, const info_result *r)
{
    char *text = rsv_dataset_info_json(ds, &r->stats, r->have_spacing ? &r->spacing : NULL,
                                       r->have_sug ? &r->sug : NULL);
    if (!text) {
        fprintf(stderr, "rsv info: out of memory writing JSON\n");
        return 1;
    }
    puts(text);
    free(text);
    return 0;
}

int cmd_info(int argc, char **argv)
{
    static const struct option longopts[] = {{"json", no_argument, 0, 'j'},
                                             {"threshold", required_argument, 0, 't'},
                                             {"batch-size", required_argument, 0, 'b'},
                                             {"threads", required_argument, 0, 'n'},
                                             {"probes", required_argument, 0, 'p'},
                                             {"no-spacing", no_argument, 0, 's'},
                                             {"help", no_argument, 0, 'h'},
                                             {"units", required_argument, 0, 'u'},
                                             {"columns", required_argument, 0, 'c'},
                                             {0, 0, 0, 0}};
    rsv_load_options lo;
    rsv_load_options_init(&lo);
    int json = 0, threads = 0, spacing = 1;
    size_t probes = 0;
    int c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (c) {
        case 'j': json = 1; break;
        case 't':
            if (opt_double("info", "--threshold", optarg, -INFINITY, INFINITY, &lo.threshold))
                return EXIT_USAGE;
            break;
        case 'b':
            if (opt_size("info", "--batch-size", optarg, 1, (size_t)1 << 34, &lo.batch_size))
                return EXIT_USAGE;
            break;
        case 'n':
            if (opt_int("info", "--threads", optarg, 1, 4096, &threads))
                return EXIT_USAGE;
            break;
        case 'p':
            if (opt_size("info", "--probes", optarg, 1, 10000000, &probes))
                return EXIT_USAGE;
            break;
        case 's': spacing = 0; break;
        case 'c':
            if (opt_columns("info", optarg, &lo))
                return EXIT_USAGE;
            break;
        case 'u':
            if (opt_units("info", optarg, &lo.units))
                return EXIT_USAGE;
            break;
        case 'h': fputs(info_help, stdout); return 0;
        default:
            return usage_error("info", "unknown or incomplete option '%s'",
                               opt_rejected(argc, argv));
        }
    }
    const char *input;
    int bad = command_input("info", argc, argv, 1, &input);
    if (bad)
        return bad;

    rsv_dataset *ds = rsv_dataset_create(&lo);
    if (!ds) {
        fprintf(stderr, "rsv info: out of memory\n");
        return 1;
    }
    info_result r = {0};
    rsv_status st = cli_load(ds, input);
    if (st == RSV_OK)
        st = rsv_dataset_intensity_stats(ds, &r.stats);
    if (st == RSV_OK && spacing && rsv_dataset_count(ds) >= 2) {
        st = rsv_dataset_spacing(ds, probes, threads, &r.spacing);
        r.have_spacing = st == RSV_OK;
        if (st == RSV_OK) {
            st = rsv_dataset_suggest(ds, threads, &r.sug);
            r.have_sug = st == RSV_OK;
        }
    }
    int rc = 0;
    if (st != RSV_OK) {
        fprintf(stderr, "rsv info: %s\n", rsv_dataset_error(ds));
        rc = 1;
    } else {
        rsv_dataset_report(ds, &r.load);
        rsv_dataset_bounds(ds, r.lo, r.hi);
        r.memory = rsv_dataset_memory(ds);
        if (json)
            rc = print_json(ds, &r);
        else
            print_text(ds, &r);
    }
    rsv_dataset_free(ds);
    return rc;
}
