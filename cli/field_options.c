/* field_options.c — shared options of probe, slice (and render). */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "field_options.h"
#include "options.h"

enum {
    OPT_RADIUS = 1000,
    OPT_INTERP,
    OPT_VARIOGRAM,
    OPT_KMAX,
    OPT_ANISO,
    OPT_INDEX,
    OPT_NEIGHBOURS,
    OPT_THRESHOLD,
    OPT_MEDIAN,
    OPT_MEDIAN_RADIUS,
    OPT_MEDIAN_SIGMA,
    OPT_THREADS,
    OPT_BATCH,
    OPT_CONFIG,
    OPT_UNITS,
    OPT_COLUMNS
};

const struct option field_longopts[] = {{"radius", required_argument, 0, OPT_RADIUS},
                                        {"interp", required_argument, 0, OPT_INTERP},
                                        {"variogram-radius", required_argument, 0, OPT_VARIOGRAM},
                                        {"kriging-max", required_argument, 0, OPT_KMAX},
                                        {"aniso", required_argument, 0, OPT_ANISO},
                                        {"index", required_argument, 0, OPT_INDEX},
                                        {"neighbours", required_argument, 0, OPT_NEIGHBOURS},
                                        {"threshold", required_argument, 0, OPT_THRESHOLD},
                                        {"median", no_argument, 0, OPT_MEDIAN},
                                        {"median-radius", required_argument, 0, OPT_MEDIAN_RADIUS},
                                        {"median-sigma", required_argument, 0, OPT_MEDIAN_SIGMA},
                                        {"threads", required_argument, 0, OPT_THREADS},
                                        {"batch-size", required_argument, 0, OPT_BATCH},
                                        {"config", required_argument, 0, OPT_CONFIG},
                                        {"units", required_argument, 0, OPT_UNITS},
                                        {"columns", required_argument, 0, OPT_COLUMNS},
                                        {0, 0, 0, 0}};

const char *const field_options_help =
    "Field estimate (docs/conventions.md §2-3):\n"
    "  --radius R             INTERPOLATION_RADIUS (default: chosen from the data, from the\n"
    "                         spacing where the signal is: rsv info's 'chosen')\n"
    "  --interp M             idw1 (default), idw2, idw:U (any power U > 0), kriging\n"
    "  --variogram-radius R   VARIOGRAM_RADIUS of kriging's 1 - exp(-h/R) (default: radius)\n"
    "  --kriging-max K        kriging uses the K nearest neighbours within r (default 64, <= 512)\n"
    "  --aniso a11,...,a33    ANISO_MATRIX, 9 numbers, symmetric positive definite\n"
    "  --index grid|octree    DATA_STRUCTURE (default grid)\n"
    "  --neighbours radius|leaf  NEIGHBOUR_MODE: within r (1, default) or the octree leaf (0)\n"
    "  --threshold T          FILTERING_THRESHOLD: drop samples with I < T (default: chosen\n"
    "                         from the data, 3 sigma above the background; 0 keeps all)\n"
    "  --median               MEDIAN_FILTERING on\n"
    "  --median-radius R      MEDIAN_RADIUS (default: the interpolation radius)\n"
    "  --median-sigma S       THRESHOLD_MEDIAN_FILTER (default 15)\n"
    "  --threads N            NUM_THREADS (default: all cores)\n"
    "  --batch-size N         BATCH_SIZE (default 10000000)\n"
    "  --units U              Q in 1/angstrom or 1/nm whatever the file says (default: its\n"
    "                         NeXus 'units', 1/angstrom without; 1/nm becomes 1/angstrom)\n"
    "  --columns QX,QY,QZ,I   which columns are Qx, Qy, Qz and I: names (a text file's header,\n"
    "                         a group's datasets) or 0-based numbers (a text file's fields, an\n"
    "                         (N, M) dataset's columns); default: the names qx, qy, qz,\n"
    "                         intensity (or I, data, counts), else a text file's 4 fields\n"
    "  --config FILE          a legacy config.txt, read first: flags override it\n";

void field_options_init(field_options *o)
{
    memset(o, 0, sizeof *o);
    rsv_settings_init(&o->s);
}

void chosen_add(field_options *o, const char *fmt, ...)
{
    const size_t used = strlen(o->chosen);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(o->chosen + used, sizeof o->chosen - used, fmt, ap);
    va_end(ap);
}

void chosen_print(const char *cmd, const field_options *o)
{
    if (!o->chosen[0])
        return;
    fprintf(stderr, "rsv %s: chose%s", cmd, o->chosen);
    if (o->have_sug) {
        const rsv_suggestion *g = &o->sug;
        fprintf(stderr, " (background %.4g +- %.3g counts; %zu samples above it; ", g->background,
                g->background_sigma, g->signal);
        if (g->parts & RSV_SUGGEST_SPACING)
            fprintf(stderr, "spacing %.3g in-layer, %.3g between layers where the signal is; ",
                    g->spacing.in_layer, g->spacing.between_layer);
        fprintf(stderr, "%.2f s)", g->seconds);
    }
    fputc('\n', stderr);
}

void warn_if_radius_small(const char *cmd, field_options *o, rsv_dataset *ds)
{
    rsv_spacing sp;
    if (!o->s.radius_set || rsv_dataset_count(ds) < 2 ||
        rsv_dataset_spacing(ds, 0, o->s.field.threads, &sp) != RSV_OK)
        return;
    if (o->s.field.radius < 0.5 * sp.in_layer)
        fprintf(stderr,
                "rsv %s: warning: the radius %g is below half the samples' spacing "
                "(%.3g in-layer, %.3g between layers): most points have no sample within r; "
                "--radius %.4g connects them\n",
                cmd, o->s.field.radius, sp.in_layer, sp.between_layer, sp.suggested_radius);
}

/* The settings not given, chosen from the data: the analysis, then the threshold (applied
 * to the loaded samples) and the radius. Returns 0 or 1 after printing why. */
static int choose_from_data(const char *cmd, const char *input, field_options *o, rsv_dataset *ds)
{
    if (o->s.threshold_set && o->s.radius_set && !o->defer_chosen)
        return 0; /* probe, slice: nothing left to choose */
    const size_t n = rsv_dataset_count(ds);
    /* the spacing (an O(N) measurement) only to choose the radius; the rest as used */
    const unsigned parts = o->needs | (o->s.radius_set ? 0 : RSV_SUGGEST_SPACING);
    if (n >= 2 &&
        rsv_dataset_suggest_parts(ds, o->s.field.threads, parts,
                                  o->s.radius_set ? o->s.field.radius : 0, &o->sug) == RSV_OK)
        o->have_sug = 1;
    else if (n >= 2 && !o->s.radius_set) {
        fprintf(stderr,
                "rsv %s: %s: choosing the settings from the data failed: %s; give "
                "--radius (and --threshold)\n",
                cmd, input, rsv_dataset_error(ds));
        return 1;
    }
    const rsv_suggestion *g = &o->sug;
    unsigned chosen;
    char why[200];
    if (rsv_settings_choose(&o->s, o->have_sug ? g : NULL, &chosen, why, sizeof why) != RSV_OK) {
        fprintf(stderr, "rsv %s: %s: %s, %zu sample(s) kept; give --radius\n", cmd, input, why,
                rsv_dataset_count(ds));
        return 1;
    }
    if (chosen & RSV_CHOSE_THRESHOLD) {
        if (rsv_dataset_threshold(ds, o->s.load.threshold) != RSV_OK) {
            fprintf(stderr, "rsv %s: %s\n", cmd, rsv_dataset_error(ds));
            return 1;
        }
        chosen_add(o, " --threshold %.4g", o->s.load.threshold);
    }
    if (chosen & RSV_CHOSE_RADIUS)
        chosen_add(o, " --radius %.4g", o->s.field.radius);
    return 0;
}

static int parse_interp(const char *cmd, const char *arg, rsv_field_params *p)
{
    char why[160];
    if (rsv_interp_parse(p, arg, why, sizeof why) == RSV_OK)
        return 0;
    fprintf(stderr, "rsv %s: --interp: %s\n", cmd, why);
    return -1;
}

int field_option(const char *cmd, int c, const char *arg, field_options *o)
{
    const double big = 1e300;
    int rc = 0;
    switch (c) {
    case OPT_RADIUS:
        rc = opt_double(cmd, "--radius", arg, 1e-300, big, &o->s.field.radius);
        o->s.radius_set = 1;
        break;
    case OPT_INTERP: rc = parse_interp(cmd, arg, &o->s.field); break;
    case OPT_VARIOGRAM:
        rc = opt_double(cmd, "--variogram-radius", arg, 1e-300, big, &o->s.field.variogram_radius);
        break;
    case OPT_KMAX:
        rc = opt_int(cmd, "--kriging-max", arg, 1, RSV_KRIGING_MAX, &o->s.field.kriging_max);
        break;
    case OPT_ANISO: rc = opt_vec(cmd, "--aniso", arg, 9, o->s.field.aniso); break;
    case OPT_INDEX:
        if (strcmp(arg, "grid") == 0)
            o->s.field.index = RSV_INDEX_GRID;
        else if (strcmp(arg, "octree") == 0)
            o->s.field.index = RSV_INDEX_OCTREE;
        else {
            fprintf(stderr, "rsv %s: --index: '%s' is not grid or octree\n", cmd, arg);
            rc = -1;
        }
        break;
    case OPT_NEIGHBOURS:
        if (strcmp(arg, "radius") == 0)
            o->s.field.leaf_mode = 0;
        else if (strcmp(arg, "leaf") == 0)
            o->s.field.leaf_mode = 1;
        else {
            fprintf(stderr, "rsv %s: --neighbours: '%s' is not radius or leaf\n", cmd, arg);
            rc = -1;
        }
        break;
    case OPT_THRESHOLD:
        rc = opt_double(cmd, "--threshold", arg, -INFINITY, INFINITY, &o->s.load.threshold);
        o->s.threshold_set = 1;
        break;
    case OPT_MEDIAN: o->s.median = 1; break;
    case OPT_MEDIAN_RADIUS:
        rc = opt_double(cmd, "--median-radius", arg, 1e-300, big, &o->s.median_radius);
        o->s.median = 1;
        break;
    case OPT_MEDIAN_SIGMA:
        rc = opt_double(cmd, "--median-sigma", arg, 0, big, &o->s.median_sigma);
        o->s.median = 1;
        break;
    case OPT_THREADS:
        rc = opt_int(cmd, "--threads", arg, 1, 4096, &o->s.field.threads);
        o->s.render.threads = o->s.field.threads;
        break;
    case OPT_BATCH:
        rc = opt_size(cmd, "--batch-size", arg, 1, (size_t)1 << 34, &o->s.load.batch_size);
        break;
    case OPT_CONFIG: break; /* read before the flags by field_config_from_argv() */
    case OPT_UNITS: rc = opt_units(cmd, arg, &o->s.load.units); break;
    case OPT_COLUMNS: rc = opt_columns(cmd, arg, &o->s.load); break;
    default: return 0;
    }
    return rc == 0 ? 1 : -1;
}

int field_open(const char *cmd, const char *input, field_options *o, rsv_dataset **ds_out,
               rsv_field **field_out)
{
    return field_open_many(cmd, &input, 1, o, ds_out, field_out);
}

/* The mean number of samples within r of 16 samples spread over the data, counted on at
 * most ~2^16 of them and scaled up: ~10^6 distances whatever the data's size (a warning
 * should not cost the set-up time, issue #24); at the warning's 50,000 neighbours a point
 * counts >= 50000 / stride of them in the subsample, a few per cent off at worst. */
static double mean_neighbours(const rsv_dataset *ds, double r)
{
    const size_t n = rsv_dataset_count(ds);
    if (n == 0)
        return 0;
    const float *x, *y, *z, *in;
    rsv_dataset_columns(ds, &x, &y, &z, &in);
    const size_t most = (size_t)1 << 16;
    const size_t stride = n > most ? (n + most - 1) / most : 1;
    const double r2 = r * r;
    double total = 0;
    for (int k = 0; k < 16; k++) {
        const size_t p = (size_t)k * n / 16 + n / 32;
        size_t within = 0;
        for (size_t j = 0; j < n; j += stride) {
            const double dx = x[j] - x[p], dy = y[j] - y[p], dz = z[j] - z[p];
            within += dx * dx + dy * dy + dz * dz <= r2;
        }
        total += (double)within * (double)stride;
    }
    return total / 16;
}

/* A radius so wide that every estimate tests (nearly) all samples works, but slowly: say so. */
static void warn_wide_radius(const char *cmd, const char *what, const rsv_dataset *ds, double r)
{
    const double m = mean_neighbours(ds, r);
    if (m >= 50000)
        fprintf(stderr,
                "rsv %s: warning: %s %g holds ~%.3g samples around each point (%zu in all): "
                "every estimate tests them all, which is slow; `rsv info` suggests a radius "
                "from the sample spacing\n",
                cmd, what, r, m, rsv_dataset_count(ds));
}

int field_open_many(const char *cmd, const char *const *inputs, size_t count, field_options *o,
                    rsv_dataset **ds_out, rsv_field **field_out)
{
    const char *input = inputs[0];
    *ds_out = NULL;
    *field_out = NULL;
    /* the field's settings checked before the data is read (the radius, when it is to be
     * estimated from the data, stands in as 1) */
    rsv_field_params early = o->s.field;
    if (!o->s.radius_set)
        early.radius = 1;
    char why[400];
    if (rsv_field_params_check(&early, why, sizeof why) != RSV_OK)
        return usage_error(cmd, "%s", why);
    rsv_dataset *ds = rsv_dataset_create(&o->s.load);
    rsv_field *f = rsv_field_create();
    if (!ds || !f) {
        fprintf(stderr, "rsv %s: out of memory\n", cmd);
        rsv_dataset_free(ds);
        rsv_field_free(f);
        return 1;
    }
    rsv_status st = RSV_OK;
    for (size_t i = 0; i < count && st == RSV_OK; i++)
        st = cli_load(ds, inputs[i]);
    if (st == RSV_OK && choose_from_data(cmd, input, o, ds) != 0) {
        rsv_dataset_free(ds);
        rsv_field_free(f);
        return 1;
    }
    if (st == RSV_OK && o->s.median) {
        double r = o->s.median_radius > 0 ? o->s.median_radius : o->s.field.radius;
        warn_wide_radius(cmd, "the median radius", ds, r);
        st = rsv_dataset_median_filter(ds, r, o->s.median_sigma, o->s.field.threads);
        if (st == RSV_OK) {
            rsv_load_report rep;
            rsv_dataset_report(ds, &rep);
            fprintf(stderr, "rsv %s: the median filter dropped %llu of %llu samples\n", cmd,
                    (unsigned long long)rep.dropped_median,
                    (unsigned long long)(rep.dropped_median + rsv_dataset_count(ds)));
        }
        if (st == RSV_OK && rsv_dataset_count(ds) == 0) {
            fprintf(stderr, "rsv %s: %s: the median filter removed every sample\n", cmd, input);
            rsv_dataset_free(ds);
            rsv_field_free(f);
            return 1;
        }
    }
    if (st != RSV_OK) {
        fprintf(stderr, "rsv %s: %s\n", cmd, rsv_dataset_error(ds));
        rsv_dataset_free(ds);
        rsv_field_free(f);
        return 1;
    }
    if (o->s.field.radius > 0 && isfinite(o->s.field.radius))
        warn_wide_radius(cmd, "the radius", ds, o->s.field.radius);
    st = rsv_field_build(f, ds, &o->s.field);
    if (st != RSV_OK) {
        fprintf(stderr, "rsv %s: %s\n", cmd, rsv_field_error(f));
        rsv_dataset_free(ds);
        rsv_field_free(f);
        return st == RSV_ERR_ARGUMENT ? EXIT_USAGE : 1;
    }
    if (!o->defer_chosen)
        chosen_print(cmd, o);
    *ds_out = ds;
    *field_out = f;
    return 0;
}

void merge_longopts(const struct option *own, struct option *out, int max)
{
    int n = 0;
    for (const struct option *p = own; p->name && n < max - 1; p++)
        out[n++] = *p;
    for (const struct option *p = field_longopts; p->name && n < max - 1; p++)
        out[n++] = *p;
    memset(&out[n], 0, sizeof out[n]);
}

int scan_option(const char *cmd, int argc, char **argv, const char *shortopts,
                const struct option *longopts, int code, option_use use, void *ctx)
{
    /* getopt's own scan, so that what the flags' pass reads as the option (an unambiguous
     * abbreviation such as --conf, or --config=FILE) is what is used here; what it rejects
     * (a missing argument, an ambiguous abbreviation) that pass reports */
    char **copy = malloc(((size_t)argc + 1) * sizeof *copy); /* getopt permutes what it scans */
    if (!copy) {
        fprintf(stderr, "rsv %s: out of memory\n", cmd);
        return 1;
    }
    memcpy(copy, argv, ((size_t)argc + 1) * sizeof *copy);
    const int saved_opterr = opterr;
    opterr = 0;
    optind = 0; /* glibc: 0 re-initialises getopt completely */
    int c, rc = 0;
    while (rc == 0 && (c = getopt_long(argc, copy, shortopts, longopts, NULL)) != -1)
        if (c == code)
            rc = use(cmd, optarg, ctx);
    opterr = saved_opterr;
    optind = 0;
    free(copy);
    return rc;
}

static int read_config(const char *cmd, const char *path, void *ctx)
{
    field_options *o = ctx;
    char why[1024];
    rsv_status st = rsv_settings_read_config(&o->s, path, why, sizeof why);
    if (st == RSV_OK)
        return 0;
    fprintf(stderr, "rsv %s: %s\n", cmd, why);
    return st == RSV_ERR_FORMAT ? EXIT_USAGE : 1;
}

int field_config_from_argv(const char *cmd, int argc, char **argv, const char *shortopts,
                           const struct option *longopts, field_options *o)
{
    return scan_option(cmd, argc, argv, shortopts, longopts, OPT_CONFIG, read_config, o);
}

static int is_data_file(const char *name)
{
    static const char *const ext[] = {".h5",  ".hdf5", ".nxs", ".csv",
                                      ".txt", ".xyz",  ".dat", ".tsv"};
    const char *dot = strrchr(name, '.');
    for (size_t i = 0; dot && i < sizeof ext / sizeof *ext; i++)
        if (strcasecmp(dot, ext[i]) == 0)
            return 1;
    return 0;
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int field_open_input(const char *cmd, const char *input, field_options *o, rsv_dataset **ds,
                     rsv_field **field)
{
    if (input)
        return field_open(cmd, input, o, ds, field);
    const char *folder = o->s.default_folder;
    if (!folder[0])
        return usage_error(cmd, "no INPUT named (and no DEFAULT_FOLDER in a --config file)");
    struct stat st;
    if (stat(folder, &st) != 0) {
        fprintf(stderr, "rsv %s: DEFAULT_FOLDER %s: %s\n", cmd, folder, strerror(errno));
        return 1;
    }
    if (!S_ISDIR(st.st_mode))
        return field_open(cmd, folder, o, ds, field);
    DIR *dir = opendir(folder);
    if (!dir) {
        fprintf(stderr, "rsv %s: DEFAULT_FOLDER %s: %s\n", cmd, folder, strerror(errno));
        return 1;
    }
    char **names = NULL;
    size_t n = 0, cap = 0;
    for (struct dirent *e; (e = readdir(dir));) {
        if (e->d_name[0] == '.' || !is_data_file(e->d_name))
            continue;
        if (n == cap) {
            cap = cap ? 2 * cap : 16;
            char **p = realloc(names, cap * sizeof *p);
            if (!p)
                break;
            names = p;
        }
        size_t len = strlen(folder) + strlen(e->d_name) + 2;
        names[n] = malloc(len);
        if (!names[n])
            break;
        snprintf(names[n], len, "%s/%s", folder, e->d_name);
        n++;
    }
    closedir(dir);
    int rc;
    if (n == 0) {
        fprintf(stderr, "rsv %s: DEFAULT_FOLDER %s holds no data files (.h5, .csv, .txt, ...)\n",
                cmd, folder);
        rc = 1;
    } else {
        qsort(names, n, sizeof *names, compare_names);
        rc = field_open_many(cmd, (const char *const *)names, n, o, ds, field);
    }
    for (size_t i = 0; i < n; i++)
        free(names[i]);
    free(names);
    return rc;
}
