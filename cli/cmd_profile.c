/* cmd_profile.c — rsv profile INPUT --from X,Y,Z --to X,Y,Z [--n N] [-o OUT.csv] [--png OUT.png]
 * [--json]: the field along a line. */
#include <cjson/cJSON.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "field_options.h"
#include "hkl_options.h"
#include "options.h"
#include "render_options.h"

static const char *const profile_help_head =
    "usage: rsv profile INPUT --from X,Y,Z --to X,Y,Z [--n N] [-o OUT.csv] [--png OUT.png]\n"
    "                   [--json] [options]\n"
    "\n"
    "The field at N points evenly along the line from FROM to TO (both included): a CSV of\n"
    "s,qx,qy,qz,value,neighbours (s the distance from FROM, in the data's units) and a plot of\n"
    "the value against s on a log axis (points with no sample within r are gaps).\n"
    "\n"
    "  --from X,Y,Z, --to X,Y,Z   the line's ends (required)\n"
    "  --n N                  points (default 256; 2 to 1000000)\n"
    "  -o, --output FILE      the CSV to write\n"
    "  --png FILE             the plot to write\n"
    "  --json                 print the profile as JSON (s, q, value, neighbours arrays)\n"
    "  --ub, --cell           (below) --from and --to in h, k, l; the CSV adds h,k,l columns\n"
    "  -h, --help             this help\n\n";

int cmd_profile(int argc, char **argv)
{
    static const struct option own[] = {{"from", required_argument, 0, 'F'},
                                        {"to", required_argument, 0, 'T'},
                                        {"n", required_argument, 0, 'n'},
                                        {"output", required_argument, 0, 'o'},
                                        {"png", required_argument, 0, 'P'},
                                        {"json", no_argument, 0, 'j'},
                                        {"help", no_argument, 0, 'h'},
                                        HKL_LONGOPTS,
                                        {0, 0, 0, 0}};
    static const char shortopts[] = "o:h";
    hkl_options hk = {0};
    struct option longopts[96];
    field_options fo;
    double from[3], to[3];
    int have_from = 0, have_to = 0, n = 256, json = 0, c;
    const char *out = NULL, *png = NULL;
    int rc = command_begin("profile", shortopts, argc, argv, own, longopts, 96, &fo, NULL);
    if (rc != 0)
        return rc;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        switch (c) {
        case 'F':
            if (opt_vec("profile", "--from", optarg, 3, from))
                return EXIT_USAGE;
            have_from = 1;
            break;
        case 'T':
            if (opt_vec("profile", "--to", optarg, 3, to))
                return EXIT_USAGE;
            have_to = 1;
            break;
        case 'n':
            if (opt_int("profile", "--n", optarg, 2, RSV_PROFILE_MAX_POINTS, &n))
                return EXIT_USAGE;
            break;
        case 'o': out = optarg; break;
        case 'P': png = optarg; break;
        case 'j': json = 1; break;
        case 'h': return print_hkl_command_help(profile_help_head, 0);
        default: {
            const int rc_opt = hkl_or_other_option("profile", c, argc, argv, &hk, &fo, NULL);
            if (rc_opt)
                return rc_opt;
        }
        }
    }
    const char *input;
    if ((rc = command_input("profile", argc, argv, 1, &input)) != 0)
        return rc;
    if (!have_from || !have_to)
        return usage_error("profile", "--from X,Y,Z and --to X,Y,Z are required");
    if (from[0] == to[0] && from[1] == to[1] && from[2] == to[2])
        return usage_error("profile", "--from and --to are the same point: the line has no "
                                      "length");
    if (!out && !png && !json)
        return usage_error("profile", "nothing to write: give -o OUT.csv, --png OUT.png or --json");
    if ((out && check_output("profile", "-o", out)) ||
        (png && check_output("profile", "--png", png)))
        return 1;
    double ub[9], qfrom[3], qto[3];
    int have_ub = 0;
    if ((rc = hkl_resolve("profile", &hk, ub, &have_ub)) != 0)
        return rc;
    if (have_ub) { /* the ends given in h, k, l */
        rsv_hkl_to_q(ub, from, qfrom);
        rsv_hkl_to_q(ub, to, qto);
    } else {
        memcpy(qfrom, from, sizeof qfrom);
        memcpy(qto, to, sizeof qto);
    }
    rsv_dataset *ds;
    rsv_field *f;
    rc = field_open("profile", input, &fo, &ds, &f);
    if (rc != 0)
        return rc;
    double *s = malloc((size_t)n * sizeof *s), *v = malloc((size_t)n * sizeof *v);
    uint32_t *nb = malloc((size_t)n * sizeof *nb);
    rsv_status st = s && v && nb ? rsv_field_profile(f, qfrom, qto, n, s, v, nb) : RSV_ERR_NOMEM;
    if (st == RSV_OK && out)
        st = rsv_field_profile_csv(f, qfrom, qto, n, s, v, nb, have_ub ? ub : NULL, out);
    if (st == RSV_OK && png)
        st = rsv_field_profile_png(f, qfrom, qto, n, s, v, nb, have_ub ? ub : NULL, png);
    if (st == RSV_OK && json) {
        cJSON *o = cJSON_CreateObject(), *q = cJSON_AddArrayToObject(o, "q");
        cJSON_AddItemToObject(o, "from", cJSON_CreateDoubleArray(from, 3));
        cJSON_AddItemToObject(o, "to", cJSON_CreateDoubleArray(to, 3));
        cJSON_AddItemToObject(o, "s", cJSON_CreateDoubleArray(s, n));
        cJSON *vals = cJSON_AddArrayToObject(o, "value"),
              *cnt = cJSON_AddArrayToObject(o, "neighbours");
        for (int i = 0; i < n; i++) {
            const double t = (double)i / (double)(n - 1);
            const double p[3] = {qfrom[0] + t * (qto[0] - qfrom[0]),
                                 qfrom[1] + t * (qto[1] - qfrom[1]),
                                 qfrom[2] + t * (qto[2] - qfrom[2])};
            cJSON_AddItemToArray(q, cJSON_CreateDoubleArray(p, 3));
            cJSON_AddItemToArray(vals, nb[i] ? cJSON_CreateNumber(v[i]) : cJSON_CreateNull());
            cJSON_AddItemToArray(cnt, cJSON_CreateNumber(nb[i]));
        }
        char *text = cJSON_PrintUnformatted(o);
        cJSON_Delete(o);
        if (text)
            puts(text);
        else
            st = RSV_ERR_NOMEM;
        cJSON_free(text);
    }
    if (st != RSV_OK) {
        fprintf(stderr, "rsv profile: %s\n",
                st == RSV_ERR_NOMEM ? "out of memory" : rsv_field_error(f));
        rc = st == RSV_ERR_ARGUMENT ? EXIT_USAGE : 1;
    } else if (!json) {
        int empty = 0;
        for (int i = 0; i < n; i++)
            empty += nb[i] == 0;
        printf("wrote %s%s%s (%d points, %d without a sample within r)\n", out ? out : "",
               out && png ? " and " : "", png ? png : "", n, empty);
    }
    free(s);
    free(v);
    free(nb);
    rsv_field_free(f);
    rsv_dataset_free(ds);
    return rc;
}
