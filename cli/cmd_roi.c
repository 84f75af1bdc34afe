/* cmd_roi.c — rsv roi INPUT (--box X0,Y0,Z0,X1,Y1,Z1 | --sphere X,Y,Z,R) [--shape N] [--json]:
 * the samples inside a region and the field's integral over it. */
#include <cjson/cJSON.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "field_options.h"
#include "options.h"
#include "render_options.h"

static const char *const roi_help_head =
    "usage: rsv roi INPUT (--box X0,Y0,Z0,X1,Y1,Z1 | --sphere X,Y,Z,R) [--shape N] [--json]\n"
    "               [options]\n"
    "\n"
    "The kept samples inside a region (a box, or a ball): how many, the sum, mean and largest\n"
    "of their intensities; and the field's integral over it: the field at the centres of a\n"
    "grid of N x N x N voxels over the region's box (a ball: those whose centres lie in it),\n"
    "summed, times a voxel's volume (counts x units^3; voxels with no sample within r left\n"
    "out, and counted).\n"
    "\n"
    "  --box X0,Y0,Z0,X1,Y1,Z1    a box (inclusive)\n"
    "  --sphere X,Y,Z,R       a ball\n"
    "  --shape N[,NY,NZ]      the integral's grid (default 64)\n"
    "  --json                 print one JSON object\n"
    "  -h, --help             this help\n\n";

int cmd_roi(int argc, char **argv)
{
    static const struct option own[] = {{"box", required_argument, 0, 'B'},
                                        {"sphere", required_argument, 0, 'S'},
                                        {"shape", required_argument, 0, 'N'},
                                        {"json", no_argument, 0, 'j'},
                                        {"help", no_argument, 0, 'h'},
                                        {0, 0, 0, 0}};
    static const char shortopts[] = "h";
    struct option longopts[96];
    field_options fo;
    rsv_roi roi;
    memset(&roi, 0, sizeof roi);
    int have_box = 0, have_sphere = 0, json = 0, c;
    int64_t shape[3] = {64, 64, 64};
    int rc = command_begin("roi", shortopts, argc, argv, own, longopts, 96, &fo, NULL);
    if (rc != 0)
        return rc;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        double v[6];
        switch (c) {
        case 'B':
            if (opt_vec("roi", "--box", optarg, 6, v))
                return EXIT_USAGE;
            memcpy(roi.lo, v, sizeof roi.lo);
            memcpy(roi.hi, v + 3, sizeof roi.hi);
            have_box = 1;
            break;
        case 'S':
            if (opt_vec("roi", "--sphere", optarg, 4, v))
                return EXIT_USAGE;
            memcpy(roi.centre, v, sizeof roi.centre);
            roi.radius = v[3];
            have_sphere = 1;
            break;
        case 'N': {
            const int three = strchr(optarg, ',') != NULL;
            if (opt_vec("roi", "--shape", optarg, three ? 3 : 1, v))
                return EXIT_USAGE;
            for (int a = 0; a < 3; a++) {
                const double x = v[three ? a : 0];
                if (!(x >= 1 && x <= 4096) || x != floor(x))
                    return usage_error("roi", "--shape '%s': needs whole numbers from 1 to 4096",
                                       optarg);
                shape[a] = (int64_t)x;
            }
            break;
        }
        case 'j': json = 1; break;
        case 'h': return print_command_help(roi_help_head, 0);
        default: {
            int rc_opt = other_option("roi", c, argc, argv, &fo, NULL);
            if (rc_opt)
                return rc_opt;
        }
        }
    }
    const char *input;
    if ((rc = command_input("roi", argc, argv, 1, &input)) != 0)
        return rc;
    if (have_box == have_sphere)
        return usage_error("roi", "give --box X0,Y0,Z0,X1,Y1,Z1 or --sphere X,Y,Z,R (one of them)");
    roi.sphere = have_sphere;
    char why[200];
    if (rsv_roi_check(&roi, why, sizeof why) != RSV_OK)
        return usage_error("roi", "%s %s", have_box ? "--box:" : "--sphere:", why);
    rsv_dataset *ds;
    rsv_field *f;
    rc = field_open("roi", input, &fo, &ds, &f);
    if (rc != 0)
        return rc;
    rsv_roi_stats st;
    double integral = 0;
    uint64_t voxels = 0, empty = 0;
    rsv_status s = rsv_dataset_roi(ds, &roi, &st);
    if (s == RSV_OK)
        s = rsv_field_roi_integral(f, &roi, shape, &integral, &voxels, &empty);
    if (s != RSV_OK) {
        fprintf(stderr, "rsv roi: %s\n",
                rsv_field_error(f)[0] ? rsv_field_error(f) : rsv_dataset_error(ds));
        rc = s == RSV_ERR_ARGUMENT ? EXIT_USAGE : 1;
    } else if (json) {
        cJSON *o = cJSON_CreateObject();
        cJSON *r = cJSON_AddObjectToObject(o, "region");
        cJSON_AddStringToObject(r, "kind", roi.sphere ? "sphere" : "box");
        if (roi.sphere) {
            cJSON_AddItemToObject(r, "centre", cJSON_CreateDoubleArray(roi.centre, 3));
            cJSON_AddNumberToObject(r, "radius", roi.radius);
        } else {
            cJSON_AddItemToObject(r, "lo", cJSON_CreateDoubleArray(roi.lo, 3));
            cJSON_AddItemToObject(r, "hi", cJSON_CreateDoubleArray(roi.hi, 3));
        }
        cJSON *sm = cJSON_AddObjectToObject(o, "samples");
        cJSON_AddNumberToObject(sm, "count", (double)st.count);
        cJSON_AddNumberToObject(sm, "sum", st.sum);
        cJSON_AddNumberToObject(sm, "mean", st.mean);
        cJSON_AddNumberToObject(sm, "max", st.max);
        cJSON *fi = cJSON_AddObjectToObject(o, "field");
        cJSON_AddNumberToObject(fi, "integral", integral);
        cJSON_AddNumberToObject(fi, "voxels", (double)voxels);
        cJSON_AddNumberToObject(fi, "empty_voxels", (double)empty);
        cJSON_AddItemToObject(fi, "shape",
                              cJSON_CreateDoubleArray((const double[3]){(double)shape[0],
                                                                        (double)shape[1],
                                                                        (double)shape[2]},
                                                      3));
        cJSON_AddNumberToObject(o, "threshold", fo.s.load.threshold);
        cJSON_AddNumberToObject(o, "radius", fo.s.field.radius);
        char *text = cJSON_Print(o);
        cJSON_Delete(o);
        if (text)
            puts(text);
        cJSON_free(text);
    } else {
        printf("samples   %llu inside, sum %.10g, mean %.6g, max %.6g counts (threshold %g)\n",
               (unsigned long long)st.count, st.sum, st.mean, st.max, fo.s.load.threshold);
        printf("field     integral %.10g counts x %s^3 over %llu voxels (%lld x %lld x %lld grid; "
               "%llu with no sample within r = %g)\n",
               integral, "(1/A)", (unsigned long long)voxels, (long long)shape[0],
               (long long)shape[1], (long long)shape[2], (unsigned long long)empty,
               fo.s.field.radius);
    }
    rsv_field_free(f);
    rsv_dataset_free(ds);
    return rc;
}
