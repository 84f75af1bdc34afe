/* hkl_options.c — --ub, --cell and --orientation (hkl_options.h). */
#include <stdio.h>
#include <string.h>

#include "hkl_options.h"
#include "options.h"
#include "render_options.h"
#include "rsv.h"

const char *const hkl_options_help =
    "Reciprocal-lattice units (Q = 2 pi UB h; coordinates given and written in h, k, l):\n"
    "  --ub a11,...,a33       the UB matrix, row-major (1/angstrom, without the 2 pi)\n"
    "  --cell a,b,c,al,be,ga  or the cell (angstrom, degrees): UB = U B, B Busing & Levy's\n"
    "  --orientation u11,...,u33  U, a rotation (default: the identity)\n";

int hkl_option(const char *cmd, int c, const char *arg, hkl_options *h)
{
    switch (c) {
    case 3000: h->ub_set = 1; return opt_vec(cmd, "--ub", arg, 9, h->ub) ? -1 : 1;
    case 3001: h->cell_set = 1; return opt_vec(cmd, "--cell", arg, 6, h->cell) ? -1 : 1;
    case 3002: h->u_set = 1; return opt_vec(cmd, "--orientation", arg, 9, h->u) ? -1 : 1;
    default: return 0;
    }
}

int hkl_resolve(const char *cmd, const hkl_options *h, double ub[9], int *have)
{
    char why[200];
    *have = 0;
    if (h->ub_set && h->cell_set)
        return usage_error(cmd, "--ub and --cell both set the lattice: give one");
    if (h->u_set && !h->cell_set)
        return usage_error(cmd, "--orientation goes with --cell (a --ub holds its own)");
    if (h->ub_set) {
        if (rsv_ub_check(h->ub, why, sizeof why) != RSV_OK)
            return usage_error(cmd, "--ub: %s", why);
        memcpy(ub, h->ub, 9 * sizeof *ub);
    } else if (h->cell_set) {
        /* the cell alone first, so that an error names the option at fault */
        if (rsv_ub_from_cell(h->cell, NULL, ub, why, sizeof why) != RSV_OK)
            return usage_error(cmd, "--cell: %s", why);
        if (h->u_set && rsv_ub_from_cell(h->cell, h->u, ub, why, sizeof why) != RSV_OK)
            return usage_error(cmd, "--orientation: %s", why);
    } else {
        return 0;
    }
    *have = 1;
    return 0;
}

int hkl_or_other_option(const char *cmd, int c, int argc, char **argv, hkl_options *h,
                        field_options *fo, render_options *ro)
{
    const int hr = hkl_option(cmd, c, optarg, h);
    if (hr < 0)
        return EXIT_USAGE;
    return hr > 0 ? 0 : other_option(cmd, c, argc, argv, fo, ro);
}

int hkl_resolve_annotation(const char *cmd, const hkl_options *h, int annotate, double ub[9],
                           int *have)
{
    const int rc = hkl_resolve(cmd, h, ub, have);
    if (rc == 0 && *have && !annotate)
        return usage_error(cmd, "--ub and --cell name the axes of --annotate's box in h, k, l: "
                                "add --annotate");
    return rc;
}

int print_hkl_command_help(const char *head, int with_render)
{
    const int rc = print_command_help(head, with_render);
    fputs(hkl_options_help, stdout);
    return rc;
}
