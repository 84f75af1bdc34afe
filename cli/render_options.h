/* render_options.h — the options of rsv render and rsv movie (camera, step, mode, skipping,
 * transfer function, output), on top of the field options. */
#ifndef RSV_CLI_RENDER_OPTIONS_H
#define RSV_CLI_RENDER_OPTIONS_H

#include "field_options.h"

typedef struct render_options {
    const char *tf_path;
    const char *colormap;
    double look_at[3];
    int look_at_set;
    double tf_range[3]; /* --tf-range LO,HI[,STEPS] in counts (tf_range_set; STEPS 1
                                   when not given) */
    int tf_range_set;
    /* --view FILE: its transfer function (points, or a colormap over a range) and the I_max
       of the data it was made on */
    int view_tf_n;
    double view_tf_x[RSV_TF_MAX_POINTS], view_tf_rgba[RSV_TF_MAX_POINTS][4];
    double view_tf_range[3];
    int view_tf_range_set;
    char view_colormap[32];
    double view_i_max;
    int eye_flag, forward_flag; /* --eye, --forward given (a config's EYE_INITIAL and
                                   FORWARD_INITIAL are not: flags win over them) */
} render_options;

extern const char *const render_options_help;

/* The colormap without --colormap (one of rsv_colormap_name()'s). */
#define DEFAULT_COLORMAP "viridis"
/* In help text, stands for the library's colormaps, "viridis (default), magma, ...":
 * print_help() writes them, so that the help never lists its own copy. */
#define HELP_COLORMAPS "@colormaps@"

/* Prints help text with HELP_COLORMAPS expanded. */
void print_help(const char *text);

void render_options_init(render_options *o);

/* own + the render options + the field options into out (max entries). */
void merge_render_longopts(const struct option *own, struct option *out, int max);

/* Handles a render or field option. 1 handled, 0 not ours, -1 bad value (printed). */
int render_option(const char *cmd, int c, const char *arg, field_options *fo, render_options *ro);

/* The start of every command that estimates the field: the option table (own, then the
 * render options when ro is not NULL, then the field options) into longopts (max entries),
 * the settings initialised, `--config FILE` read first so that flags override it, getopt
 * reset. shortopts: the command's getopt_long option string. Returns 0 or the exit status
 * (message printed). */
int command_begin(const char *cmd, const char *shortopts, int argc, char **argv,
                  const struct option *own, struct option *longopts, int max, field_options *fo,
                  render_options *ro);

/* The default branch of a command's option switch: a render option (ro not NULL) or a field
 * option. Returns 0 when handled, else the exit status after printing why. */
int other_option(const char *cmd, int c, int argc, char **argv, field_options *fo,
                 render_options *ro);

/* Prints a command's help: its own lines, then the render (ro) and field options. */
int print_command_help(const char *head, int with_render);

/* The transfer function of --tf / --colormap; NULL with *rc set (message printed), also
 * when two flags set one thing (--tf and --colormap, --forward and --look-at). */
rsv_tf *render_tf(const char *cmd, const field_options *fo, const render_options *ro, int *rc);

/* What of the data's analysis the view uses (fo->needs), once the flags are parsed: the
 * signal's bounds where the camera is not given in full (always with camera_always: a movie's
 * orbit centre), the features' size where the TF's range is chosen from the data. */
void render_needs(field_options *fo, const render_options *ro, int camera_always);

/* Resolves the view: the camera of the flags and config (eye, forward or look-at; for what
 * is not given the default of conventions §5 over the signal's bounds of the analysis, or over the
 * data's bounds without one) into the render settings, camera_set; and, without --tf, the
 * colormap's range (--tf-range, else the analysis's) into tf. Prints what was chosen from
 * the data. Returns 0 or the exit status (message printed). */
int resolve_camera(const char *cmd, const rsv_dataset *ds, rsv_tf *tf, field_options *fo,
                   const render_options *ro);

/* resolve_camera, then sets the renderer up. Returns 0 or the exit status (message
 * printed). */
int render_setup(const char *cmd, rsv_renderer *r, const rsv_dataset *ds, rsv_field *f, rsv_tf *tf,
                 field_options *fo, const render_options *ro);

/* Prints the "device: ..." line of a set-up renderer: the GPU, or the CPU and why. */
void print_device(const rsv_renderer *r);

#endif
