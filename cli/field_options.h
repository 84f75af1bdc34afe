/* field_options.h — the options every command that estimates the field shares: input
 * filtering, the median filter, the index and the interpolator. */
#ifndef RSV_CLI_FIELD_OPTIONS_H
#define RSV_CLI_FIELD_OPTIONS_H

#include <getopt.h>

#include "rsv.h"

typedef struct field_options {
    rsv_load_options load;
    rsv_field_params field;
    int radius_set;
    int median;
    double median_radius; /* 0: the interpolation radius */
    double median_sigma;
} field_options;

/* The getopt_long entries, terminated by a zero entry; codes from 1000. */
extern const struct option field_longopts[];

/* Help lines for the shared options. */
extern const char *const field_options_help;

void field_options_init(field_options *o);

/* Handles getopt code c with optarg. Returns 1 if handled, 0 if not ours, -1 on a bad
 * value (message printed). */
int field_option(const char *cmd, int c, const char *arg, field_options *o);

/* Loads INPUT, applies the median filter and builds the field. On failure prints one line
 * and returns 1 (the exit status); *ds and *field are NULL then. */
int field_open(const char *cmd, const char *input, field_options *o, rsv_dataset **ds,
               rsv_field **field);

/* Concatenates option tables (a command's own + field_longopts) into out (max entries). */
void merge_longopts(const struct option *own, struct option *out, int max);

#endif
