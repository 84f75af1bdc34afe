/* cmd_slice.c — rsv slice INPUT --origin --u --v --size WxH -o slice.png [--csv slice.csv]. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "field_options.h"
#include "hkl_options.h"
#include "options.h"
#include "render_options.h"

static const char *const slice_help_head =
    "usage: rsv slice INPUT --origin X,Y,Z --u X,Y,Z --v X,Y,Z [--size WxH] -o slice.png\n"
    "                 [--csv slice.csv] [options]\n"
    "\n"
    "The field on the plane patch origin + i u/W + j v/H (i < W, j < H), drawn with a\n"
    "log-scaled colormap (s = log I / log I_max), a colour bar in counts and axes in the\n"
    "data's units; v points up. Points with no sample within r are grey.\n"
    "\n"
    "  --origin X,Y,Z         a corner of the patch (default: the lower corner of the\n"
    "                         bounds' mid-plane in z)\n"
    "  --u X,Y,Z, --v X,Y,Z   its edges (default: the bounds' x and y extents)\n"
    "  --size WxH|N           points along u and v (at most 16384); N or none (512): the longer\n"
    "                         of u and v gets N points, the other as many as keep the pixels\n"
    "                         square\n"
    "  --colormap NAME        " HELP_COLORMAPS "\n"
    "  -o, --output FILE      the PNG to write (written atomically)\n"
    "  --csv FILE             also write i,j,x,y,z,value,neighbours\n"
    "  --ub, --cell           (below) --origin, --u and --v in h, k, l; by default the plane\n"
    "                         through the middle in l of the smallest h, k, l box around the\n"
    "                         samples (their own h, k, l), u along h, v along k; axes in\n"
    "                         r.l.u.; the CSV adds h,k,l\n"
    "  -h, --help             this help\n\n";

/* The plane's u and v where not given: along x and along y, across the bounds [lo, hi]. */
static void default_axes(rsv_slice_params *sp, int have_u, int have_v, const double lo[3],
                         const double hi[3])
{
    for (int a = 0; a < 3; a++) {
        if (!have_u)
            sp->u[a] = a == 0 ? hi[0] - lo[0] : 0;
        if (!have_v)
            sp->v[a] = a == 1 ? hi[1] - lo[1] : 0;
    }
}

/* Points along u and v in the ratio of their lengths, the longer side keeping its count. */
static void square_pixels(rsv_slice_params *sp)
{
    const double lu = sqrt(sp->u[0] * sp->u[0] + sp->u[1] * sp->u[1] + sp->u[2] * sp->u[2]);
    const double lv = sqrt(sp->v[0] * sp->v[0] + sp->v[1] * sp->v[1] + sp->v[2] * sp->v[2]);
    const int side = sp->width > sp->height ? sp->width : sp->height;
    if (!(lu > 0 && lv > 0))
        return;
    const long w = lround(side * fmin(1, lu / lv)), h = lround(side * fmin(1, lv / lu));
    sp->width = w < 1 ? 1 : (int)w;
    sp->height = h < 1 ? 1 : (int)h;
}

/* No point of the slice has a sample within r: with a radius below the samples' spacing
 * that is the radius (an error, with the radius that would connect them), else the plane
 * misses the samples (a warning). Returns the exit status. */
static int explain_empty(field_options *fo, rsv_dataset *ds, const char *out,
                         const rsv_grid_params *hkl_box)
{
    rsv_spacing sp = fo->sug.spacing; /* the analysis's, or measured now */
    const int measured = fo->have_sug && (fo->sug.parts & RSV_SUGGEST_SPACING);
    const int have = measured || (rsv_dataset_count(ds) >= 2 &&
                                  rsv_dataset_spacing(ds, 0, fo->s.field.threads, &sp) == RSV_OK);
    const double r = fo->s.field.radius;
    if (have && r < sp.in_layer) {
        fprintf(stderr,
                "rsv slice: no sample lies within r = %g of any point of the slice (the "
                "samples' spacing is %.3g in-layer, %.3g between layers): try --radius "
                "%.4g; %s not written\n",
                r, sp.in_layer, sp.between_layer, measured ? fo->sug.radius : sp.suggested_radius,
                out);
        return 1;
    }
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    fprintf(stderr,
            "rsv slice: warning: no sample lies within r = %g of any point of the slice: "
            "does the plane miss the samples' box [%g, %g] x [%g, %g] x [%g, %g]",
            r, lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
    if (hkl_box) /* (in the plane's own units too) */
        fprintf(stderr, " (h, k, l within [%.4g, %.4g] x [%.4g, %.4g] x [%.4g, %.4g])",
                hkl_box->lo[0], hkl_box->hi[0], hkl_box->lo[1], hkl_box->hi[1], hkl_box->lo[2],
                hkl_box->hi[2]);
    fputs("?\n", stderr);
    return 0;
}

int cmd_slice(int argc, char **argv)
{
    static const struct option own[] = {{"origin", required_argument, 0, 'O'},
                                        {"u", required_argument, 0, 'U'},
                                        {"v", required_argument, 0, 'V'},
                                        {"size", required_argument, 0, 's'},
                                        {"colormap", required_argument, 0, 'c'},
                                        {"output", required_argument, 0, 'o'},
                                        {"csv", required_argument, 0, 'C'},
                                        {"help", no_argument, 0, 'h'},
                                        HKL_LONGOPTS,
                                        {0, 0, 0, 0}};
    static const char shortopts[] = "o:h";
    struct option longopts[96];
    field_options fo;
    hkl_options hk = {0};
    rsv_slice_params sp;
    rsv_slice_params_init(&sp);
    sp.width = sp.height = 512;
    const char *out = NULL, *csv = NULL;
    int have_origin = 0, have_u = 0, have_v = 0, both_sides = 0, c;
    int rc = command_begin("slice", shortopts, argc, argv, own, longopts, 96, &fo, NULL);
    if (rc != 0)
        return rc;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        switch (c) {
        case 'O':
            if (opt_vec("slice", "--origin", optarg, 3, sp.origin))
                return EXIT_USAGE;
            have_origin = 1;
            break;
        case 'U':
            if (opt_vec("slice", "--u", optarg, 3, sp.u))
                return EXIT_USAGE;
            have_u = 1;
            break;
        case 'V':
            if (opt_vec("slice", "--v", optarg, 3, sp.v))
                return EXIT_USAGE;
            have_v = 1;
            break;
        case 's':
            if (opt_wxh("slice", "--size", optarg, 1, 16384, &sp.width, &sp.height))
                return EXIT_USAGE;
            both_sides = strchr(optarg, 'x') || strchr(optarg, 'X');
            break;
        case 'c': sp.colormap = optarg; break;
        case 'o': out = optarg; break;
        case 'C': csv = optarg; break;
        case 'h': return print_hkl_command_help(slice_help_head, 0);
        default: {
            const int rc_opt = hkl_or_other_option("slice", c, argc, argv, &hk, &fo, NULL);
            if (rc_opt)
                return rc_opt;
        }
        }
    }
    const char *input;
    if ((rc = command_input("slice", argc, argv, 1, &input)) != 0)
        return rc;
    if (!out)
        return usage_error("slice", "-o slice.png is required");
    if (check_output("slice", "-o", out) || (csv && check_output("slice", "--csv", csv)))
        return 1;
    if ((rc = hkl_resolve("slice", &hk, sp.ub, &sp.hkl)) != 0)
        return rc;
    /* the plane's parameters checked before the load (u and v not given come from the
     * bounds: here, a unit box stands in for them) */
    rsv_slice_params early = sp;
    default_axes(&early, have_u, have_v, (const double[3]){0, 0, 0}, (const double[3]){1, 1, 1});
    char why[256];
    if (rsv_slice_params_check(&early, why, sizeof why) != RSV_OK) /* (less its "slice: ") */
        return usage_error("slice", "%s%s", strncmp(why, "slice: ", 7) == 0 ? why + 7 : why,
                           have_u && have_v ? ""
                           : have_u         ? " (v not given: it runs along y, the bounds' extent)"
                           : have_v         ? " (u not given: it runs along x, the bounds' extent)"
                                            : "");
    rsv_dataset *ds;
    rsv_field *f;
    rc = field_open("slice", input, &fo, &ds, &f);
    if (rc != 0)
        return rc;
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    rsv_grid_params box;
    if (sp.hkl) { /* the defaults from the smallest box in h, k, l around the samples */
        rsv_grid_params_init(&box);
        box.hkl = 1;
        memcpy(box.ub, sp.ub, sizeof box.ub);
        rsv_dataset_hkl_bounds(ds, sp.ub, box.lo, box.hi);
        for (int a = 0; a < 3; a++) { /* a flat axis (one layer): widened by the radius's reach */
            double reach = 0;
            for (int j = 0; j < 3; j++) { /* |row a of (2 pi UB)^-1|: h per 1/angstrom */
                const double e[3] = {j == 0, j == 1, j == 2};
                double h[3];
                rsv_q_to_hkl(sp.ub, e, h);
                reach += h[a] * h[a];
            }
            if (!(box.hi[a] > box.lo[a])) {
                box.lo[a] -= fo.s.field.radius * sqrt(reach);
                box.hi[a] += fo.s.field.radius * sqrt(reach);
            }
        }
        memcpy(lo, box.lo, sizeof lo);
        memcpy(hi, box.hi, sizeof hi);
    }
    if (!have_origin)
        for (int a = 0; a < 3; a++)
            sp.origin[a] = a < 2 ? lo[a] : 0.5 * (lo[a] + hi[a]);
    default_axes(&sp, have_u, have_v, lo, hi);
    if (!both_sides) /* square pixels: the longer side keeps the size, the other follows */
        square_pixels(&sp);
    const size_t n = (size_t)sp.width * (size_t)sp.height;
    double *values = malloc(n * sizeof *values);
    uint32_t *counts = malloc(n * sizeof *counts);
    rsv_status st = RSV_ERR_NOMEM;
    size_t empty = 0;
    if (values && counts) {
        st = rsv_field_slice(f, &sp, values, counts);
        for (size_t i = 0; st == RSV_OK && i < n; i++)
            empty += counts[i] == 0;
        if (st == RSV_OK && empty == n) /* a grey image: say why, and what would fill it */
            rc = explain_empty(&fo, ds, out, sp.hkl ? &box : NULL);
        if (st == RSV_OK && rc == 0)
            st = rsv_field_slice_png(f, &sp, values, counts, out);
        if (st == RSV_OK && rc == 0 && csv)
            st = rsv_field_slice_csv(f, &sp, values, counts, csv);
    }
    if (st != RSV_OK) {
        fprintf(stderr, "rsv slice: %s\n",
                st == RSV_ERR_NOMEM && (!values || !counts) ? "out of memory for the slice"
                                                            : rsv_field_error(f));
        rc = st == RSV_ERR_ARGUMENT ? EXIT_USAGE : 1;
    } else if (rc == 0) {
        printf("wrote %s (%dx%d points, %.1f%% without a sample within r)%s%s\n", out, sp.width,
               sp.height, 100.0 * (double)empty / (double)n, csv ? " and " : "", csv ? csv : "");
    }
    free(values);
    free(counts);
    rsv_field_free(f);
    rsv_dataset_free(ds);
    return rc;
}
