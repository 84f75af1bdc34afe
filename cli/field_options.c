/* field_options.c — shared options of probe, slice (and render). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "field_options.h"
#include "options.h"

enum {
    OPT_RADIUS = 1000, OPT_INTERP, OPT_VARIOGRAM, OPT_KMAX, OPT_ANISO, OPT_INDEX,
    OPT_NEIGHBOURS, OPT_THRESHOLD, OPT_MEDIAN, OPT_MEDIAN_RADIUS, OPT_MEDIAN_SIGMA,
    OPT_THREADS, OPT_BATCH
};

const struct option field_longopts[] = {
    {"radius", required_argument, 0, OPT_RADIUS},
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
    {0, 0, 0, 0}};

const char *const field_options_help =
    "Field estimate (SPEC §2-3):\n"
    "  --radius R             INTERPOLATION_RADIUS (default: the suggestion of rsv info)\n"
    "  --interp M             idw1 (default), idw2, idw:U (any power U > 0), kriging\n"
    "  --variogram-radius R   VARIOGRAM_RADIUS of kriging's 1 - exp(-h/R) (default: radius)\n"
    "  --kriging-max K        kriging uses the K nearest neighbours within r (default 64)\n"
    "  --aniso a11,...,a33    ANISO_MATRIX, 9 numbers, symmetric positive definite\n"
    "  --index grid|octree    DATA_STRUCTURE (default grid)\n"
    "  --neighbours radius|leaf  NEIGHBOUR_MODE: within r (1, default) or the octree leaf (0)\n"
    "  --threshold T          FILTERING_THRESHOLD: drop samples with I < T (default 0)\n"
    "  --median               MEDIAN_FILTERING on\n"
    "  --median-radius R      MEDIAN_RADIUS (default: the interpolation radius)\n"
    "  --median-sigma S       THRESHOLD_MEDIAN_FILTER (default 15)\n"
    "  --threads N            NUM_THREADS (default: all cores)\n"
    "  --batch-size N         BATCH_SIZE (default 10000000)\n";

void field_options_init(field_options *o)
{
    memset(o, 0, sizeof *o);
    rsv_load_options_init(&o->load);
    rsv_field_params_init(&o->field);
    o->median_sigma = 15;
}

static int parse_interp(const char *cmd, const char *arg, rsv_field_params *p)
{
    if (strcmp(arg, "idw1") == 0 || strcmp(arg, "idw") == 0) {
        p->method = RSV_INTERP_IDW;
        p->power = 1;
    } else if (strcmp(arg, "idw2") == 0) {
        p->method = RSV_INTERP_IDW;
        p->power = 2;
    } else if (strncmp(arg, "idw:", 4) == 0) {
        p->method = RSV_INTERP_IDW;
        return opt_double(cmd, "--interp idw:U", arg + 4, 1e-6, 64, &p->power);
    } else if (strcmp(arg, "kriging") == 0) {
        p->method = RSV_INTERP_KRIGING;
    } else {
        fprintf(stderr, "rsv %s: --interp: '%s' is not idw1, idw2, idw:U or kriging\n", cmd, arg);
        return -1;
    }
    return 0;
}

int field_option(const char *cmd, int c, const char *arg, field_options *o)
{
    const double big = 1e300;
    int rc = 0;
    switch (c) {
    case OPT_RADIUS:
        rc = opt_double(cmd, "--radius", arg, 1e-300, big, &o->field.radius);
        o->radius_set = 1;
        break;
    case OPT_INTERP: rc = parse_interp(cmd, arg, &o->field); break;
    case OPT_VARIOGRAM:
        rc = opt_double(cmd, "--variogram-radius", arg, 1e-300, big, &o->field.variogram_radius);
        break;
    case OPT_KMAX: rc = opt_int(cmd, "--kriging-max", arg, 1, 4096, &o->field.kriging_max); break;
    case OPT_ANISO: rc = opt_vec(cmd, "--aniso", arg, 9, o->field.aniso); break;
    case OPT_INDEX:
        if (strcmp(arg, "grid") == 0)
            o->field.index = RSV_INDEX_GRID;
        else if (strcmp(arg, "octree") == 0)
            o->field.index = RSV_INDEX_OCTREE;
        else {
            fprintf(stderr, "rsv %s: --index: '%s' is not grid or octree\n", cmd, arg);
            rc = -1;
        }
        break;
    case OPT_NEIGHBOURS:
        if (strcmp(arg, "radius") == 0)
            o->field.leaf_mode = 0;
        else if (strcmp(arg, "leaf") == 0)
            o->field.leaf_mode = 1;
        else {
            fprintf(stderr, "rsv %s: --neighbours: '%s' is not radius or leaf\n", cmd, arg);
            rc = -1;
        }
        break;
    case OPT_THRESHOLD:
        rc = opt_double(cmd, "--threshold", arg, -INFINITY, INFINITY, &o->load.threshold);
        break;
    case OPT_MEDIAN: o->median = 1; break;
    case OPT_MEDIAN_RADIUS:
        rc = opt_double(cmd, "--median-radius", arg, 1e-300, big, &o->median_radius);
        o->median = 1;
        break;
    case OPT_MEDIAN_SIGMA:
        rc = opt_double(cmd, "--median-sigma", arg, 0, big, &o->median_sigma);
        o->median = 1;
        break;
    case OPT_THREADS: rc = opt_int(cmd, "--threads", arg, 1, 4096, &o->field.threads); break;
    case OPT_BATCH:
        rc = opt_size(cmd, "--batch-size", arg, 1, (size_t)1 << 34, &o->load.batch_size);
        break;
    default: return 0;
    }
    return rc == 0 ? 1 : -1;
}

int field_open(const char *cmd, const char *input, field_options *o, rsv_dataset **ds_out,
               rsv_field **field_out)
{
    *ds_out = NULL;
    *field_out = NULL;
    rsv_dataset *ds = rsv_dataset_create(&o->load);
    rsv_field *f = rsv_field_create();
    if (!ds || !f) {
        fprintf(stderr, "rsv %s: out of memory\n", cmd);
        rsv_dataset_free(ds);
        rsv_field_free(f);
        return 1;
    }
    rsv_status st = rsv_dataset_load(ds, input);
    if (st == RSV_OK && !o->radius_set) {
        rsv_spacing sp;
        if (rsv_dataset_count(ds) >= 2 &&
            rsv_dataset_spacing(ds, 0, o->field.threads, &sp) == RSV_OK && sp.suggested_radius > 0) {
            o->field.radius = sp.suggested_radius;
            fprintf(stderr, "rsv %s: no --radius given: using %.4g (in-layer spacing %.3g, "
                            "between layers %.3g)\n",
                    cmd, o->field.radius, sp.in_layer, sp.between_layer);
        } else {
            fprintf(stderr, "rsv %s: %s: cannot estimate a radius from %zu sample(s); give "
                            "--radius\n",
                    cmd, input, rsv_dataset_count(ds));
            rsv_dataset_free(ds);
            rsv_field_free(f);
            return 1;
        }
    }
    if (st == RSV_OK && o->median) {
        double r = o->median_radius > 0 ? o->median_radius : o->field.radius;
        st = rsv_dataset_median_filter(ds, r, o->median_sigma, o->field.threads);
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
    st = rsv_field_build(f, ds, &o->field);
    if (st != RSV_OK) {
        fprintf(stderr, "rsv %s: %s\n", cmd, rsv_field_error(f));
        rsv_dataset_free(ds);
        rsv_field_free(f);
        return st == RSV_ERR_ARGUMENT ? EXIT_USAGE : 1;
    }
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
