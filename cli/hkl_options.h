/* hkl_options.h — the options that put a command's coordinates in h, k, l: --ub or --cell
 * (with --orientation), Q = 2 pi UB h (docs/conventions.md). */
#ifndef RSV_CLI_HKL_OPTIONS_H
#define RSV_CLI_HKL_OPTIONS_H

#include <getopt.h>

typedef struct hkl_options {
    int ub_set, cell_set, u_set;
    double ub[9], cell[6], u[9];
} hkl_options;

/* Their getopt_long entries (codes 2000 to 2002), to merge into a command's own. */
#define HKL_LONGOPTS                                                                               \
    {"ub", required_argument, 0, 2000}, {"cell", required_argument, 0, 2001},                      \
    {                                                                                              \
        "orientation", required_argument, 0, 2002                                                  \
    }

/* Help lines for them. */
extern const char *const hkl_options_help;

/* Handles code c: 1 handled, 0 not ours, -1 a bad value (printed). */
int hkl_option(const char *cmd, int c, const char *arg, hkl_options *h);

/* The default branch of a command's option switch with the lattice's options: an hkl option,
 * else other_option's (field options). Returns 0 when handled, else the exit status. */
#include "field_options.h"
int hkl_or_other_option(const char *cmd, int c, int argc, char **argv, hkl_options *h,
                        field_options *fo);

/* Prints a command's help (print_command_help) with the lattice's options after it. */
int print_hkl_command_help(const char *head);

/* The UB matrix given (*have 1), or none (*have 0). Returns 0 or the exit status (printed). */
int hkl_resolve(const char *cmd, const hkl_options *h, double ub[9], int *have);

#endif
