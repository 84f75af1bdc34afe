/* field_options.h — the options every command that estimates the field shares: input
 * filtering, the median filter, the index and the interpolator. */
#ifndef RSV_CLI_FIELD_OPTIONS_H
#define RSV_CLI_FIELD_OPTIONS_H

#include <getopt.h>

#include "rsv.h"

typedef struct field_options {
    rsv_settings s;     /* config.txt first, then the flags */
    rsv_suggestion sug; /* the settings chosen from the data (have_sug) */
    int have_sug;
    char chosen[768];  /* what was chosen from the data, as the flags that set it */
    int defer_chosen;  /* 1: render commands print `chosen` once the view is resolved */
    unsigned needs;    /* what the command uses of the analysis beyond the threshold and the
                          radius (RSV_SUGGEST_FEATURES, _BOUNDS; render_needs sets it): the
                          spacing is measured only to choose a radius */
    char colormap[32]; /* the colormap spread over tf_range (LO, HI, STEPS), when one is */
    double tf_range[3];
} field_options;

/* The getopt_long entries, terminated by a zero entry; codes from 1000. */
extern const struct option field_longopts[];

/* Help lines for the shared options. */
extern const char *const field_options_help;

void field_options_init(field_options *o);

/* Handles getopt code c with optarg. Returns 1 if handled, 0 if not ours, -1 on a bad
 * value (message printed). */
int field_option(const char *cmd, int c, const char *arg, field_options *o);

/* Appends " --flag value" (printf-style) to o->chosen. */
void chosen_add(field_options *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Prints "rsv CMD: chose ..." (what was chosen from the data), if anything was. */
void chosen_print(const char *cmd, const field_options *o);

/* After a render (or any use of the field) in which most estimates found no sample within
 * the radius the user gave: measures the samples' spacing and, if the radius is below half
 * of it, prints the radius that would connect them. */
void warn_if_radius_small(const char *cmd, field_options *o, rsv_dataset *ds);

/* Loads INPUT, applies the median filter and builds the field. Settings not given are chosen
 * from the data (rsv_dataset_suggest): the threshold (applied), the radius. On failure prints one line
 * and returns 1 (the exit status); *ds and *field are NULL then. */
int field_open(const char *cmd, const char *input, field_options *o, rsv_dataset **ds,
               rsv_field **field);

/* field_open over several inputs, appended in order. */
int field_open_many(const char *cmd, const char *const *inputs, size_t count, field_options *o,
                    rsv_dataset **ds, rsv_field **field);

/* What scan_option does with each occurrence of its option: 0, or the exit status after
 * printing why. */
typedef int (*option_use)(const char *cmd, const char *arg, void *ctx);

/* Before the flags are parsed: calls use(cmd, arg, ctx) for each occurrence of the option
 * with getopt code `code` in argv (getopt's own scan of a copy; getopt reset after), so
 * that flags parsed later win over what it set. Returns 0 or the first nonzero from use. */
int scan_option(const char *cmd, int argc, char **argv, const char *shortopts,
                const struct option *longopts, int code, option_use use, void *ctx);

/* Reads `--config FILE` (if argv has it) into o before the flags are parsed, so flags win;
 * shortopts and longopts are those of the command's own getopt_long pass.
 * Returns 0, or the exit status after printing the error. */
int field_config_from_argv(const char *cmd, int argc, char **argv, const char *shortopts,
                           const struct option *longopts, field_options *o);

/* Loads the input: INPUT, or DEFAULT_FOLDER (a file, or a directory whose data files are
 * loaded in name order) when input is NULL. */
int field_open_input(const char *cmd, const char *input, field_options *o, rsv_dataset **ds,
                     rsv_field **field);

/* Concatenates option tables (a command's own + field_longopts) into out (max entries). */
void merge_longopts(const struct option *own, struct option *out, int max);

#endif
