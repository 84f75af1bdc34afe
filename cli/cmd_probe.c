/* cmd_probe.c — rsv probe INPUT --points PTS.csv: the field estimate at given points. */
#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "field_options.h"
#include "options.h"
#include "render_options.h"

static const char *const probe_help_head =
    "usage: rsv probe INPUT --points PTS.csv [options]\n"
    "\n"
    "Prints the field estimate (docs/conventions.md §3, raw intensity) at each point of\n"
    "PTS.csv (3 numbers a line, x y z, separated by commas or whitespace; '#' comments) as\n"
    "x,y,z,value,neighbours.\n"
    "\n"
    "  --points FILE          the points (required)\n"
    "  -h, --help             this help\n\n";

#define POINT_LINE_MAX 4096

/* Reads the points; on failure prints one line naming the file and line, returns -1. */
static int read_points(const char *path, double **out, size_t *count)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "rsv probe: %s: cannot open: %s\n", path, strerror(errno));
        return -1;
    }
    char line[POINT_LINE_MAX + 2];
    size_t n = 0, cap = 0, line_no = 0;
    double *pts = NULL;
    int rc = 0, header_allowed = 1;
    while (rc == 0 && fgets(line, sizeof line, f)) {
        line_no++;
        size_t len = strlen(line);
        if (len > POINT_LINE_MAX) {
            fprintf(stderr, "rsv probe: %s: line %zu: longer than %d characters\n", path, line_no,
                    POINT_LINE_MAX);
            rc = -1;
            break;
        }
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        double v[3];
        int got = 0;
        char *p = line, *end;
        while (rc == 0) {
            while (*p == ',' || *p == ';' || isspace((unsigned char)*p))
                p++;
            if (!*p)
                break;
            if (got == 3) {
                fprintf(stderr, "rsv probe: %s: line %zu: expected 3 numbers (x y z), found more\n",
                        path, line_no);
                rc = -1;
                break;
            }
            v[got] = strtod(p, &end);
            if (end == p || (*end && *end != ',' && *end != ';' && !isspace((unsigned char)*end))) {
                if (header_allowed && got == 0 && n == 0)
                    break; /* a header line of names */
                fprintf(stderr, "rsv probe: %s: line %zu: not a number near '%.20s'\n", path,
                        line_no, p);
                rc = -1;
                break;
            }
            got++;
            p = end;
        }
        if (rc != 0)
            break;
        if (got == 0) {
            header_allowed = header_allowed && n == 0;
            continue;
        }
        header_allowed = 0;
        if (got != 3) {
            fprintf(stderr, "rsv probe: %s: line %zu: expected 3 numbers (x y z), found %d\n", path,
                    line_no, got);
            rc = -1;
            break;
        }
        if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2])) {
            fprintf(stderr, "rsv probe: %s: line %zu: the point is not finite\n", path, line_no);
            rc = -1;
            break;
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 1024;
            double *np = realloc(pts, 3 * cap * sizeof *np);
            if (!np) {
                fprintf(stderr, "rsv probe: %s: out of memory at line %zu\n", path, line_no);
                rc = -1;
                break;
            }
            pts = np;
        }
        memcpy(pts + 3 * n, v, sizeof v);
        n++;
    }
    fclose(f);
    if (rc == 0 && n == 0) {
        fprintf(stderr, "rsv probe: %s: no points in the file\n", path);
        rc = -1;
    }
    if (rc != 0) {
        free(pts);
        return -1;
    }
    *out = pts;
    *count = n;
    return 0;
}

int cmd_probe(int argc, char **argv)
{
    static const struct option own[] = {{"points", required_argument, 0, 'p'},
                                        {"help", no_argument, 0, 'h'},
                                        {0, 0, 0, 0}};
    static const char shortopts[] = "h";
    struct option longopts[96];
    field_options fo;
    const char *points = NULL;
    int c;
    int rc = command_begin("probe", shortopts, argc, argv, own, longopts, 96, &fo, NULL);
    if (rc != 0)
        return rc;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        if (c == 'p') {
            points = optarg;
        } else if (c == 'h') {
            return print_command_help(probe_help_head, 0);
        } else {
            int rc_opt = other_option("probe", c, argc, argv, &fo, NULL);
            if (rc_opt)
                return rc_opt;
        }
    }
    const char *input;
    if ((rc = command_input("probe", argc, argv, 1, &input)) != 0)
        return rc;
    if (!points)
        return usage_error("probe", "--points PTS.csv is required");
    double *xyz;
    size_t n;
    if (read_points(points, &xyz, &n) != 0)
        return 1;
    rsv_dataset *ds;
    rsv_field *f;
    rc = field_open("probe", input, &fo, &ds, &f);
    if (rc != 0) {
        free(xyz);
        return rc;
    }
    double *values = malloc(n * sizeof *values);
    uint32_t *counts = malloc(n * sizeof *counts);
    if (!values || !counts) {
        fprintf(stderr, "rsv probe: out of memory for %zu points\n", n);
        rc = 1;
    } else if (rsv_field_probe(f, n, xyz, values, counts) != RSV_OK) {
        fprintf(stderr, "rsv probe: %s\n", rsv_field_error(f));
        rc = 1;
    } else {
        for (size_t i = 0; i < n; i++)
            printf("%.9g,%.9g,%.9g,%.9g,%u\n", xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2],
                   values[i], counts[i]);
        rsv_field_stats fs;
        rsv_field_stats_get(f, &fs);
        if (fs.fallbacks)
            fprintf(stderr, "rsv probe: %llu singular kriging systems: IDW used there\n",
                    (unsigned long long)fs.fallbacks);
    }
    free(values);
    free(counts);
    free(xyz);
    rsv_field_free(f);
    rsv_dataset_free(ds);
    return rc;
}
