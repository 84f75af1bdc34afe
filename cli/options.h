/* options.h — parsing of option values with messages that name the flag and the value. */
#ifndef RSV_CLI_OPTIONS_H
#define RSV_CLI_OPTIONS_H

#include <stddef.h>
#include <stdint.h>

#include "rsv.h"

#define EXIT_USAGE 2

/* Each returns 0 on success; on failure prints "rsv CMD: --flag: ..." and returns -1. */
/* One of the NULL-terminated names: 0 with its index in *out, or -1 after printing
 * "rsv CMD: FLAG: 'TEXT' is not a, b or c". */
int opt_choice(const char *cmd, const char *flag, const char *text, const char *const *names,
               int *out);
int opt_double(const char *cmd, const char *flag, const char *text, double lo, double hi,
               double *out);
int opt_int(const char *cmd, const char *flag, const char *text, long lo, long hi, int *out);
int opt_size(const char *cmd, const char *flag, const char *text, size_t lo, size_t hi,
             size_t *out);
int opt_u64(const char *cmd, const char *flag, const char *text, uint64_t *out);
/* "WxH" with both sides in [lo, hi]. */
int opt_wxh(const char *cmd, const char *flag, const char *text, int lo, int hi, int *w, int *h);

/* Prints "rsv CMD: message" and a pointer to --help; returns EXIT_USAGE. */
int usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* After the option loop: the one INPUT at argv[optind] into *input (NULL when absent and
 * not `required`). Returns 0 or the usage-error exit status. */
int command_input(const char *cmd, int argc, char **argv, int required, const char **input);

/* The name of the option getopt_long rejected (for its messages). */
const char *opt_rejected(int argc, char **argv);

#endif

/* The input file being read by cli_load (NULL when none): main()'s crash handler names it
 * (the HDF5 library does not survive some corrupted files). */
extern const char *volatile cli_input_in_progress;

/* rsv_dataset_load, with cli_input_in_progress set while it runs. */
rsv_status cli_load(rsv_dataset *ds, const char *input);

/* Before any work: 0 if a file can be made at `path` (its directory exists, is a directory
 * and is writable), else prints "rsv CMD: FLAG PATH: ..." and returns 1. */
int check_output(const char *cmd, const char *flag, const char *path);

/* --columns: which input columns are Qx, Qy, Qz, I (names or 0-based numbers), checked
 * and stored in load->columns; -1 (after a message) if they cannot be. */
int opt_columns(const char *cmd, const char *text, rsv_load_options *load);

/* --units NAME: 1/angstrom or 1/nm (any spelling rsv_q_units_parse knows) into *out. */
int opt_units(const char *cmd, const char *text, rsv_q_units *out);

/* "X,Y,Z" (commas or spaces). */
int opt_vec(const char *cmd, const char *flag, const char *text, int count, double *out);
