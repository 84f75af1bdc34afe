/* cmd_grid.c — rsv grid INPUT -o OUT (--shape NX,NY,NZ | --voxel D) [--bounds ...]: the field
 * at the voxel centres of a box, streamed to NeXus HDF5, .npy or .vti. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "commands.h"
#include "field_options.h"
#include "hkl_options.h"
#include "options.h"
#include "render_options.h"

static const char *const grid_help_head =
    "usage: rsv grid INPUT -o OUT (--shape NX,NY,NZ | --voxel D[,DY,DZ]) [--bounds X0,Y0,Z0,\n"
    "                X1,Y1,Z1] [options]\n"
    "\n"
    "The field (the same neighbours and interpolation as the images) at the centres of the\n"
    "voxels of a box: voxel (i, j, k) at lo + (i + 1/2, j + 1/2, k + 1/2) * (hi - lo) / shape,\n"
    "i along Qx. Voxels with no sample within r are NaN. Written slab by slab (memory: the\n"
    "index and ~64 MB, whatever the grid's size), on every core, atomically:\n"
    "  OUT.h5, .nxs, .hdf5  NeXus: /entry/data (NXdata), intensity float32 (NX, NY, NZ) with\n"
    "                       axes qx, qy, qz (voxel centres); chunked, gzip; the settings as\n"
    "                       attributes (silx view, h5py, napari read it)\n"
    "  OUT.npy              numpy: float32 (NX, NY, NZ), C order\n"
    "  OUT.vti              VTK ImageData for ParaView: point data \"intensity\"\n"
    "\n"
    "  --shape NX,NY,NZ       voxels along Qx, Qy, Qz (or one N for all three)\n"
    "  --voxel D[,DY,DZ]      the voxels' side instead (the box grows to a whole number of them)\n"
    "  --bounds X0,Y0,Z0,X1,Y1,Z1  the box (default: the kept samples' bounds)\n"
    "  --format nexus|npy|vti the output's format (default: from OUT's extension)\n"
    "  --force                allow more than 2^31 voxels (8.6 GB as float32)\n"
    "  --ub, --cell           (below) the grid in h, k, l: --bounds and --voxel in r.l.u., the\n"
    "                         axes h, k, l (the box of the samples' box by default)\n"
    "  -q, --quiet            no progress bar or summary\n"
    "  -o, --output FILE      the file to write\n"
    "  -h, --help             this help\n\n";

static const char *const format_names[] = {"auto", "nexus", "npy", "vti", NULL};

static double wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int show_progress(void *user, double fraction)
{
    double *t0 = user;
    fprintf(stderr, "\rrsv grid: %3.0f%% (%.1f s)", 100 * fraction, wall() - *t0);
    return 0;
}

/* --shape: N or NX,NY,NZ, each 1 to 2^31. */
static int parse_shape(const char *text, int64_t shape[3])
{
    double v[3];
    const int n = strchr(text, ',') ? 3 : 1; /* N, or NX,NY,NZ */
    if (opt_vec("grid", "--shape", text, n, v) != 0)
        return -1;
    if (n == 1)
        v[1] = v[2] = v[0];
    for (int a = 0; a < 3; a++) {
        if (!(v[a] >= 1 && v[a] <= 2147483648.0) || v[a] != floor(v[a])) {
            usage_error("grid", "--shape '%s': needs whole numbers from 1 to 2^31", text);
            return -1;
        }
        shape[a] = (int64_t)v[a];
    }
    return 0;
}

int cmd_grid(int argc, char **argv)
{
    static const struct option own[] = {{"output", required_argument, 0, 'o'},
                                        {"shape", required_argument, 0, 'S'},
                                        {"voxel", required_argument, 0, 'X'},
                                        {"bounds", required_argument, 0, 'B'},
                                        {"format", required_argument, 0, 'F'},
                                        {"force", no_argument, 0, 'f'},
                                        {"quiet", no_argument, 0, 'q'},
                                        {"help", no_argument, 0, 'h'},
                                        HKL_LONGOPTS,
                                        {0, 0, 0, 0}};
    static const char shortopts[] = "o:qh";
    hkl_options hk = {0};
    struct option longopts[96];
    field_options fo;
    rsv_grid_params gp;
    rsv_grid_params_init(&gp);
    const char *out = NULL;
    int have_shape = 0, have_voxel = 0, have_bounds = 0, quiet = 0, format = 0, c;
    double voxel[3], bounds[6];
    int rc = command_begin("grid", shortopts, argc, argv, own, longopts, 96, &fo, NULL);
    if (rc != 0)
        return rc;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        switch (c) {
        case 'o': out = optarg; break;
        case 'S':
            if (parse_shape(optarg, gp.shape))
                return EXIT_USAGE;
            have_shape = 1;
            break;
        case 'X':
            if (opt_vec("grid", "--voxel", optarg, strchr(optarg, ',') ? 3 : 1, voxel) != 0)
                return EXIT_USAGE;
            if (!strchr(optarg, ','))
                voxel[1] = voxel[2] = voxel[0];
            for (int a = 0; a < 3; a++)
                if (!(voxel[a] > 0) || !isfinite(voxel[a]))
                    return usage_error("grid", "--voxel '%s': the side must be finite and > 0",
                                       optarg);
            have_voxel = 1;
            break;
        case 'B':
            if (opt_vec("grid", "--bounds", optarg, 6, bounds))
                return EXIT_USAGE;
            for (int a = 0; a < 3; a++)
                if (!(bounds[a] < bounds[a + 3]) || !isfinite(bounds[a]) ||
                    !isfinite(bounds[a + 3]))
                    return usage_error("grid",
                                       "--bounds '%s': needs X0,Y0,Z0,X1,Y1,Z1 with each low "
                                       "< high, finite",
                                       optarg);
            have_bounds = 1;
            break;
        case 'F':
            if (opt_choice("grid", "--format", optarg, format_names, &format))
                return EXIT_USAGE;
            break;
        case 'f': gp.force = 1; break;
        case 'q': quiet = 1; break;
        case 'h': return print_hkl_command_help(grid_help_head, 0);
        default: {
            const int rc_opt = hkl_or_other_option("grid", c, argc, argv, &hk, &fo, NULL);
            if (rc_opt)
                return rc_opt;
        }
        }
    }
    const char *input;
    if ((rc = command_input("grid", argc, argv, 1, &input)) != 0)
        return rc;
    if (!out)
        return usage_error("grid", "-o OUT (.h5, .npy or .vti) is required");
    if (have_shape == have_voxel)
        return usage_error("grid", "give --shape NX,NY,NZ or --voxel D (one of them)");
    if (check_output("grid", "-o", out))
        return 1;
    int hkl = 0;
    if ((rc = hkl_resolve("grid", &hk, gp.ub, &hkl)) != 0)
        return rc;
    gp.hkl = hkl;
    char why[300];
    if (have_shape) { /* the shape checked before the load (a unit box stands in) */
        rsv_grid_params early = gp;
        if (rsv_grid_params_check(&early, why, sizeof why) != RSV_OK)
            return usage_error("grid", "%s", why);
    }
    rsv_dataset *ds;
    rsv_field *f;
    rc = field_open("grid", input, &fo, &ds, &f);
    if (rc != 0)
        return rc;
    if (have_bounds) {
        memcpy(gp.lo, bounds, sizeof gp.lo);
        memcpy(gp.hi, bounds + 3, sizeof gp.hi);
    } else {
        double lo[3], hi[3];
        rsv_dataset_bounds(ds, lo, hi);
        rsv_grid_params_fit(&gp, lo, hi, fo.s.field.radius);
    }
    rsv_status st = RSV_OK;
    if (have_voxel && rsv_grid_params_from_voxel(&gp, voxel, why, sizeof why) != RSV_OK)
        st = RSV_ERR_ARGUMENT;
    if (st == RSV_OK && rsv_grid_params_check(&gp, why, sizeof why) != RSV_OK)
        st = RSV_ERR_ARGUMENT;
    if (st != RSV_OK) {
        fprintf(stderr, "rsv grid: %s\n", why);
        rsv_field_free(f);
        rsv_dataset_free(ds);
        return EXIT_USAGE;
    }
    char note[600], interp[64];
    rsv_interp_format(&fo.s.field, interp, sizeof interp);
    snprintf(note, sizeof note,
             "{\"threshold\": %.17g, \"radius\": %.17g, \"interp\": \"%s\", \"input\": \"%s\"}",
             fo.s.load.threshold, fo.s.field.radius, interp,
             strchr(input, '"') || strchr(input, '\\') ? "?" : input);
    double t0 = wall();
    const int bar = !quiet && isatty(STDERR_FILENO);
    st = rsv_field_grid_write(f, &gp, (rsv_grid_format)format, out, note,
                              bar ? show_progress : NULL, &t0);
    if (bar)
        fputc('\n', stderr);
    if (st != RSV_OK) {
        fprintf(stderr, "rsv grid: %s\n", rsv_field_error(f));
        rc = st == RSV_ERR_ARGUMENT ? EXIT_USAGE : 1;
    } else if (!quiet) {
        const double n = (double)gp.shape[0] * (double)gp.shape[1] * (double)gp.shape[2];
        printf("wrote %s: %lld x %lld x %lld voxels over [%g, %g] x [%g, %g] x [%g, %g] in "
               "%.2f s (%.3g voxels/s)\n",
               out, (long long)gp.shape[0], (long long)gp.shape[1], (long long)gp.shape[2],
               gp.lo[0], gp.hi[0], gp.lo[1], gp.hi[1], gp.lo[2], gp.hi[2], wall() - t0,
               n / (wall() - t0));
    }
    rsv_field_free(f);
    rsv_dataset_free(ds);
    return rc;
}
