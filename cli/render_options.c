/* render_options.c — camera, step, mode, skipping and transfer-function flags. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "options.h"
#include "render_options.h"
#include "view_file.h"

enum {
    OPT_SIZE = 2000,
    OPT_EYE,
    OPT_FORWARD,
    OPT_LOOK_AT,
    OPT_FOV,
    OPT_STEP,
    OPT_MODE,
    OPT_OPACITY,
    OPT_SKIP,
    OPT_STEP_FACTOR,
    OPT_STEP_LIMIT,
    OPT_BACKGROUND,
    OPT_TRANSPARENT,
    OPT_TF,
    OPT_COLORMAP,
    OPT_DEVICE,
    OPT_TF_RANGE,
    OPT_VIEW
};

static const struct option render_longopts[] = {
    {"size", required_argument, 0, OPT_SIZE},
    {"eye", required_argument, 0, OPT_EYE},
    {"forward", required_argument, 0, OPT_FORWARD},
    {"look-at", required_argument, 0, OPT_LOOK_AT},
    {"fov", required_argument, 0, OPT_FOV},
    {"step", required_argument, 0, OPT_STEP},
    {"mode", required_argument, 0, OPT_MODE},
    {"opacity-threshold", required_argument, 0, OPT_OPACITY},
    {"skip", required_argument, 0, OPT_SKIP},
    {"step-factor", required_argument, 0, OPT_STEP_FACTOR},
    {"step-limit", required_argument, 0, OPT_STEP_LIMIT},
    {"background", required_argument, 0, OPT_BACKGROUND},
    {"transparent", no_argument, 0, OPT_TRANSPARENT},
    {"tf", required_argument, 0, OPT_TF},
    {"colormap", required_argument, 0, OPT_COLORMAP},
    {"device", required_argument, 0, OPT_DEVICE},
    {"tf-range", required_argument, 0, OPT_TF_RANGE},
    {"view", required_argument, 0, OPT_VIEW},
    {0, 0, 0, 0}};

const char *const render_options_help =
    "Image and camera (docs/conventions.md §4-§6):\n"
    "  --size WxH|N           RESOLUTION, 1 to 16384 a side (N: N x N; default 512x512)\n"
    "  --eye X,Y,Z            EYE_INITIAL (default: outside the bounds along (1,-0.8,0.5))\n"
    "  --forward X,Y,Z        FORWARD_INITIAL (default: towards the centre of the bounds)\n"
    "  --look-at X,Y,Z        forward = look-at - eye\n"
    "  --fov DEG              full vertical field of view, (0, 180) (default 30)\n"
    "  --step D               STEP_SIZE (default: radius / 2)\n"
    "  --mode dvr|mip|sum     compositing (default dvr)\n"
    "  --opacity-threshold A  early ray termination (default 0.99; 1 disables)\n"
    "  --skip exact|legacy|none  empty-space skipping: exact (default, same image), legacy\n"
    "                         (STEP_FACTOR / STEP_LIMIT; approximate), none\n"
    "  --step-factor F        legacy: step growth while nothing is found (default 2)\n"
    "  --step-limit L         legacy: the longest step, in steps (default 8)\n"
    "  --background R,G,B     in [0, 1] (or 0-255) (default black)\n"
    "  --transparent          RGBA with alpha = accumulated opacity\n"
    "  --tf FILE              color.txt: 'x r g b a' lines, or legacy 'r g b a' lines\n"
    "  --colormap NAME        " HELP_COLORMAPS "\n"
    "  --tf-range LO,HI[,STEPS]  the colormap spans intensities LO to HI (counts, log scale);\n"
    "                         u from 0 at LO to 1 at HI, a step's opacity 1 - (1 - sqrt "
    "u)^(1/STEPS):\n"
    "                         STEPS steps of value u gather opacity sqrt u (default STEPS 1; all\n"
    "                         three chosen from the data when neither --tf nor --tf-range is\n"
    "                         given: from the top of the background to the maximum, STEPS the\n"
    "                         signal's mean feature depth in steps)\n"
    "  --view FILE            the view of a PNG that rsv wrote (its rsv:view chunk) or of the\n"
    "                         viewer's saved JSON: camera, size, field and TF; flags override it\n"
    "  --device auto|cpu|cuda where rays are cast: auto (default) uses an NVIDIA GPU when one\n"
    "                         is found and says so, else the CPU; cuda fails without one\n";

void render_options_init(render_options *o) { memset(o, 0, sizeof *o); }

void merge_render_longopts(const struct option *own, struct option *out, int max)
{
    struct option tmp[96];
    int n = 0;
    for (const struct option *p = own; p->name && n < 95; p++)
        tmp[n++] = *p;
    for (const struct option *p = render_longopts; p->name && n < 95; p++)
        tmp[n++] = *p;
    memset(&tmp[n], 0, sizeof tmp[n]);
    merge_longopts(tmp, out, max);
}

int render_option(const char *cmd, int c, const char *arg, field_options *fo, render_options *ro)
{
    rsv_settings *s = &fo->s;
    rsv_render_params *p = &s->render;
    int rc = 0;
    switch (c) {
    case OPT_SIZE:
        rc = opt_wxh(cmd, "--size", arg, 1, RSV_MAX_IMAGE_SIDE, &p->width, &p->height);
        s->resolution_set = 1;
        break;
    case OPT_EYE:
        rc = opt_vec(cmd, "--eye", arg, 3, p->eye);
        s->eye_set = 1;
        ro->eye_flag = 1;
        break;
    case OPT_FORWARD:
        rc = opt_vec(cmd, "--forward", arg, 3, p->forward);
        if (rc == 0 && p->forward[0] == 0 && p->forward[1] == 0 && p->forward[2] == 0) {
            fprintf(stderr,
                    "rsv %s: --forward %s: the forward vector is zero: the camera looks "
                    "nowhere\n",
                    cmd, arg);
            rc = -1;
        }
        s->forward_set = 1;
        ro->forward_flag = 1;
        break;
    case OPT_LOOK_AT:
        rc = opt_vec(cmd, "--look-at", arg, 3, ro->look_at);
        ro->look_at_set = 1;
        break;
    case OPT_FOV: {
        double fov;
        rc = opt_double(cmd, "--fov", arg, -INFINITY, INFINITY, &fov);
        if (rc == 0 && !(fov > 0 && fov < 180)) {
            fprintf(stderr, "rsv %s: --fov: %s is outside (0, 180) degrees\n", cmd, arg);
            rc = -1;
        }
        if (rc == 0)
            p->fov_deg = fov;
        break;
    }
    case OPT_STEP: rc = opt_double(cmd, "--step", arg, 1e-300, 1e300, &p->step); break;
    case OPT_MODE: {
        int mode = 0;
        if ((rc = opt_choice(cmd, "--mode", arg, rsv_render_mode_names(), &mode)) == 0)
            p->mode = (rsv_render_mode)mode;
        break;
    }
    case OPT_OPACITY:
        rc = opt_double(cmd, "--opacity-threshold", arg, 1e-9, 1, &p->opacity_threshold);
        break;
    case OPT_SKIP: {
        int skip = 0;
        if ((rc = opt_choice(cmd, "--skip", arg, rsv_skip_method_names(), &skip)) == 0)
            p->skip = (rsv_skip_method)skip;
        break;
    }
    case OPT_STEP_FACTOR:
        rc = opt_double(cmd, "--step-factor", arg, 1, 1e6, &p->step_factor);
        break;
    case OPT_STEP_LIMIT: rc = opt_double(cmd, "--step-limit", arg, 1, 1e6, &p->step_limit); break;
    case OPT_BACKGROUND: {
        double bg[3];
        rc = opt_vec(cmd, "--background", arg, 3, bg);
        int bytes = 0;
        for (int k = 0; rc == 0 && k < 3; k++) {
            if (bg[k] < 0 || bg[k] > 255) {
                fprintf(stderr, "rsv %s: --background: %s: channels must be in [0, 1] or 0-255\n",
                        cmd, arg);
                return -1;
            }
            bytes |= bg[k] > 1;
        }
        for (int k = 0; rc == 0 && k < 3; k++)
            p->background[k] = bytes ? bg[k] / 255 : bg[k];
        break;
    }
    case OPT_TRANSPARENT: p->transparent = 1; break;
    case OPT_TF: ro->tf_path = arg; break;
    case OPT_COLORMAP: ro->colormap = arg; break;
    case OPT_VIEW: break; /* read before the flags by command_begin() */
    case OPT_TF_RANGE: {
        const char *c1 = strchr(arg, ',');
        ro->tf_range[2] = 1;
        rc = opt_vec(cmd, "--tf-range", arg, c1 && strchr(c1 + 1, ',') ? 3 : 2, ro->tf_range);
        if (rc == 0 && !(ro->tf_range[0] >= 0 && ro->tf_range[0] < ro->tf_range[1] &&
                         ro->tf_range[2] >= 1 && ro->tf_range[2] <= 1e6)) {
            fprintf(stderr,
                    "rsv %s: --tf-range %s: needs 0 <= LO < HI (counts) and 1 <= STEPS "
                    "<= 1e6\n",
                    cmd, arg);
            rc = -1;
        }
        ro->tf_range_set = 1;
        break;
    }
    case OPT_DEVICE:
        if (strcmp(arg, "auto") == 0)
            p->device = RSV_DEVICE_AUTO;
        else if (strcmp(arg, "cpu") == 0)
            p->device = RSV_DEVICE_CPU;
        else if (strcmp(arg, "cuda") == 0)
            p->device = RSV_DEVICE_CUDA;
        else {
            fprintf(stderr, "rsv %s: --device: '%s' is not auto, cpu or cuda\n", cmd, arg);
            rc = -1;
        }
        break;
    default: return field_option(cmd, c, arg, fo);
    }
    return rc == 0 ? 1 : -1;
}

typedef struct view_target {
    field_options *fo;
    render_options *ro;
} view_target;

static int apply_view(const char *cmd, const char *path, void *ctx)
{
    view_target *t = ctx;
    return view_file_apply(cmd, path, t->fo, t->ro);
}

int command_begin(const char *cmd, const char *shortopts, int argc, char **argv,
                  const struct option *own, struct option *longopts, int max, field_options *fo,
                  render_options *ro)
{
    if (ro)
        merge_render_longopts(own, longopts, max);
    else
        merge_longopts(own, longopts, max);
    field_options_init(fo);
    fo->defer_chosen = ro != NULL;
    if (ro)
        render_options_init(ro);
    opterr = 0;
    int rc = field_config_from_argv(cmd, argc, argv, shortopts, longopts, fo);
    view_target t = {fo, ro}; /* --view FILE: over the config, before the flags */
    if (rc == 0 && ro)
        rc = scan_option(cmd, argc, argv, shortopts, longopts, OPT_VIEW, apply_view, &t);
    return rc; /* leaves optind = 0 */
}

int other_option(const char *cmd, int c, int argc, char **argv, field_options *fo,
                 render_options *ro)
{
    int r = ro ? render_option(cmd, c, optarg, fo, ro) : field_option(cmd, c, optarg, fo);
    if (r < 0)
        return EXIT_USAGE;
    if (r == 0)
        return usage_error(cmd, "unknown or incomplete option '%s'", opt_rejected(argc, argv));
    return 0;
}

void print_help(const char *text)
{
    const char *at;
    while ((at = strstr(text, HELP_COLORMAPS)) != NULL) {
        fwrite(text, 1, (size_t)(at - text), stdout);
        for (int i = 0; i < rsv_colormap_count(); i++)
            printf("%s%s%s", i ? ", " : "", rsv_colormap_name(i),
                   strcmp(rsv_colormap_name(i), DEFAULT_COLORMAP) == 0 ? " (default)" : "");
        text = at + strlen(HELP_COLORMAPS);
    }
    fputs(text, stdout);
}

int print_command_help(const char *head, int with_render)
{
    print_help(head);
    if (with_render)
        print_help(render_options_help);
    print_help(field_options_help);
    return 0;
}

rsv_tf *render_tf(const char *cmd, const field_options *fo, const render_options *ro, int *rc)
{
    /* two flags for one setting: refused, rather than one silently ignored */
    const char *clash = ro->forward_flag && ro->look_at_set
                            ? "--forward and --look-at both set the view direction"
                        : ro->tf_path && ro->colormap
                            ? "--tf and --colormap both set the transfer function"
                        : ro->tf_path && ro->tf_range_set
                            ? "--tf and --tf-range both set the transfer function"
                            : NULL;
    if (clash) {
        *rc = usage_error(cmd, "%s: give one", clash);
        return NULL;
    }
    rsv_tf *tf = rsv_tf_create();
    if (!tf) {
        fprintf(stderr, "rsv %s: out of memory\n", cmd);
        *rc = 1;
        return NULL;
    }
    rsv_status st = RSV_OK;
    if (ro->tf_path)
        st = rsv_tf_load(tf, ro->tf_path, fo->s.color_bands);
    else if (ro->colormap)
        st = rsv_tf_set_colormap(tf, ro->colormap);
    else if (ro->view_tf_n)
        st = rsv_tf_set_points(tf, ro->view_tf_n, ro->view_tf_x,
                               (const double(*)[4])ro->view_tf_rgba);
    if (st != RSV_OK) {
        fprintf(stderr, "rsv %s: %s\n", cmd, rsv_tf_error(tf));
        *rc = st == RSV_ERR_IO ? 1 : EXIT_USAGE;
        rsv_tf_free(tf);
        return NULL;
    }
    return tf;
}

/* Without --tf, the colormap over the range of --tf-range or of the analysis (the user's
 * threshold, when given, is where the range starts). */
static int resolve_tf(const char *cmd, const rsv_dataset *ds, rsv_tf *tf, field_options *fo,
                      const render_options *ro)
{
    double imin, imax, lo, hi, steps;
    rsv_dataset_intensity_range(ds, &imin, &imax);
    if (ro->view_i_max > 0 && fabs(ro->view_i_max - imax) > 1e-6 * imax)
        fprintf(stderr,
                "rsv %s: warning: the --view was made on data with I_max %g, this data's "
                "is %g: the same TF shows other colours\n",
                cmd, ro->view_i_max, imax);
    const int flags = ro->tf_range_set || ro->colormap; /* a colormap asked for on this line */
    if (ro->tf_path || (!flags && ro->view_tf_n && !ro->view_tf_range_set))
        return 0; /* a TF file, or the --view's points */
    if (ro->tf_range_set) {
        lo = ro->tf_range[0];
        hi = ro->tf_range[1];
        steps = ro->tf_range[2];
    } else if (ro->view_tf_range_set) {
        lo = ro->view_tf_range[0];
        hi = ro->view_tf_range[1];
        steps = ro->view_tf_range[2];
    } else if (fo->have_sug) {
        double range[3];
        rsv_suggestion_tf_range(&fo->sug, fo->s.threshold_set ? fo->s.load.threshold : 0,
                                rsv_render_step(fo->s.render.step, fo->s.field.radius), range);
        lo = range[0];
        hi = range[1];
        steps = range[2];
    } else {
        return 0;
    }
    const char *name = ro->colormap           ? ro->colormap
                       : ro->view_colormap[0] ? ro->view_colormap
                                              : DEFAULT_COLORMAP;
    const rsv_status st = rsv_tf_set_colormap_counts(tf, name, lo, hi, steps, imax);
    if (st == RSV_ERR_EMPTY && !ro->tf_range_set && !ro->view_tf_range_set)
        return 0; /* nothing stands above the background: the colormap as it is */
    if (st != RSV_OK) {
        fprintf(stderr, "rsv %s: %s%s\n", cmd,
                st != RSV_ERR_EMPTY ? ""
                : ro->tf_range_set  ? "--tf-range "
                                    : "--view's tf_range ",
                rsv_tf_error(tf));
        return EXIT_USAGE;
    }
    if (!ro->tf_range_set && !ro->view_tf_range_set)
        chosen_add(fo, " --tf-range %.4g,%.4g,%.3g", lo, hi, steps);
    fo->tf_range[0] = lo;
    fo->tf_range[1] = hi;
    fo->tf_range[2] = steps;
    snprintf(fo->colormap, sizeof fo->colormap, "%s", name);
    return 0;
}

void render_needs(field_options *fo, const render_options *ro, int camera_always)
{
    const rsv_settings *s = &fo->s;
    fo->needs = 0;
    if (camera_always || !(s->eye_set && (s->forward_set || ro->look_at_set)))
        fo->needs |= RSV_SUGGEST_BOUNDS; /* resolve_camera frames the signal */
    /* resolve_tf's choice: the TF's points given, or its range, else the analysis's */
    const int points = ro->tf_path || (!ro->colormap && !ro->tf_range_set && ro->view_tf_n &&
                                       !ro->view_tf_range_set);
    if (!points && !ro->tf_range_set && !ro->view_tf_range_set)
        fo->needs |= RSV_SUGGEST_FEATURES;
}

int resolve_camera(const char *cmd, const rsv_dataset *ds, rsv_tf *tf, field_options *fo,
                   const render_options *ro)
{
    int rc = tf ? resolve_tf(cmd, ds, tf, fo, ro) : 0;
    if (rc != 0)
        return rc;
    rsv_settings *s = &fo->s;
    rsv_render_params *p = &s->render;
    if (!s->eye_set && !s->forward_set && !ro->look_at_set && !fo->have_sug) {
        chosen_print(cmd, fo);
        return 0; /* the renderer's default camera */
    }
    /* what was not given comes from the default camera of conventions §5 over the signal */
    double eye[3], fwd[3], lo[3], hi[3];
    if (fo->have_sug) {
        memcpy(lo, fo->sug.lo, sizeof lo);
        memcpy(hi, fo->sug.hi, sizeof hi);
    } else {
        rsv_dataset_bounds(ds, lo, hi);
    }
    char why[200];
    if (rsv_camera_resolve(lo, hi, p->fov_deg, p->width, p->height, s->eye_set ? p->eye : NULL,
                           s->forward_set && !ro->look_at_set ? p->forward : NULL,
                           ro->look_at_set ? ro->look_at : NULL, eye, fwd, why,
                           sizeof why) != RSV_OK) {
        if (ro->look_at_set)
            fprintf(stderr, "rsv %s: --look-at: %s\n", cmd, why);
        else
            fprintf(stderr, "rsv %s: %s\n", cmd, why);
        return EXIT_USAGE;
    }
    if (!s->eye_set && !s->forward_set && !ro->look_at_set)
        chosen_add(fo, " --eye %.5g,%.5g,%.5g --look-at %.5g,%.5g,%.5g", eye[0], eye[1], eye[2],
                   0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]));
    memcpy(p->eye, eye, sizeof eye);
    memcpy(p->forward, fwd, sizeof fwd);
    p->camera_set = 1;
    chosen_print(cmd, fo);
    return 0;
}

int render_setup(const char *cmd, rsv_renderer *r, const rsv_dataset *ds, rsv_field *f, rsv_tf *tf,
                 field_options *fo, const render_options *ro)
{
    if (!r) {
        fprintf(stderr, "rsv %s: out of memory\n", cmd);
        return 1;
    }
    int rc = resolve_camera(cmd, ds, tf, fo, ro);
    if (rc != 0)
        return rc;
    rsv_status st = rsv_renderer_setup(r, f, tf, &fo->s.render);
    if (st == RSV_OK)
        st = rsv_renderer_note_inputs(r, ds, &fo->s, fo->colormap[0] ? fo->colormap : NULL,
                                      fo->tf_range);
    if (st != RSV_OK) {
        fprintf(stderr, "rsv %s: %s\n", cmd, rsv_renderer_error(r));
        return st == RSV_ERR_ARGUMENT ? EXIT_USAGE : 1;
    }
    return 0;
}

void print_device(const rsv_renderer *r)
{
    rsv_device_info d;
    rsv_renderer_device_info(r, &d);
    if (d.device == RSV_DEVICE_CUDA)
        printf("device: GPU %s (samples and index uploaded once: %.1f MB in %.3f s)\n", d.name,
               (double)d.upload_bytes / 1e6, d.upload_seconds);
    else if (d.note[0])
        printf("device: CPU (auto: %s)\n", d.note);
    else
        printf("device: CPU\n");
}
