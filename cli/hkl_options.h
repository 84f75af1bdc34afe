/* hkl_options.h — the options that put a command's coordinates in h, k, l: --ub or --cell
 * (with --orientation), Q = 2 pi UB h (docs/conventions.md). */
#ifndef RSV_CLI_HKL_OPTIONS_H
#define RSV_CLI_HKL_OPTIONS_H

#include <getopt.h>

typedef struct hkl_options {
    int ub_set, cell_set, u_set;
    double ub[9], cell[6], u[9];
} hkl_options;

/* Their getopt_long entries (codes 3000 to 3002: the field options have the 1000s, the
 * render options the 2000s), to merge into a command's own. */
#define HKL_LONGOPTS                                                                               \
    {"ub", required_argument, 0, 3000}, {"cell", required_argument, 0, 3001},                      \
    {                                                                                              \
        "orientation", required_argument, 0, 3002                                                  \
    }

/* Help lines for them. */
extern const char *const hkl_options_help;

/* Handles code c: 1 handled, 0 not ours, -1 a bad value (printed). */
int hkl_option(const char *cmd, int c, const char *arg, hkl_options *h);

/* The default branch of a command's option switch with the lattice's options: an hkl option,
 * else other_option's (field options; render options when ro is not NULL). Returns 0 when
 * handled, else the exit status. */
#include "field_options.h"
#include "render_options.h"
int hkl_or_other_option(const char *cmd, int c, int argc, char **argv, hkl_options *h,
                        field_options *fo, render_options *ro);

/* Prints a command's help (print_command_help, with_render as there) with the lattice's
 * options after it. */
int print_hkl_command_help(const char *head, int with_render);

/* The UB matrix given (*have 1), or none (*have 0). Returns 0 or the exit status (printed). */
int hkl_resolve(const char *cmd, const hkl_options *h, double ub[9], int *have);

/* hkl_resolve for render and movie, where the lattice names --annotate's axes: a lattice
 * without --annotate is a usage error. */
int hkl_resolve_annotation(const char *cmd, const hkl_options *h, int annotate, double ub[9],
                           int *have);

#endif
