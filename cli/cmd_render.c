/* cmd_render.c — rsv render [INPUT] -o OUT.png: one image of the samples (conventions §5-§8). */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "commands.h"
#include "field_options.h"
#include "hkl_options.h"
#include "options.h"
#include "render_options.h"

static const char *const render_help_head =
    "usage: rsv render [INPUT] -o OUT.png [options]\n"
    "\n"
    "Ray casts the samples (docs/conventions.md §5-§6) and writes a PNG (atomically).\n"
    "Without INPUT, the DEFAULT_FOLDER of --config is read.\n"
    "\n"
    "  -o, --output FILE      the PNG to write\n"
    "  --annotate             draw the bounding box with ticks in 1/angstrom, a colour bar in\n"
    "                         counts and the settings (GRID_SPACING, GRID_BASE from --config);\n"
    "                         with --ub or --cell (below) the box in h, k, l, ticks in r.l.u.\n"
    "  --trace-ray I,J        write the ray dump of pixel I,J (t,x,y,z,value,s,r,g,b,a)\n"
    "  --trace-file FILE      where the ray dump goes (default OUT.png.ray-I-J.csv)\n"
    "  --repeat N             benchmark: after one warm-up render, render N more times, each\n"
    "                         as a new view (the camera set again), and print the median and\n"
    "                         fastest (and on a GPU the kernels' time)\n"
    "  --timings              print where the time went: load, analysis, index, renderer\n"
    "                         set-up (skipping's macrocells), rays, PNG, and the whole\n"
    "  --quiet                no progress bar\n"
    "  -h, --help             this help\n\n";

typedef struct progress_state {
    double start;
    int shown;
} progress_state;

static double wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int show_progress(void *user, double fraction)
{
    progress_state *p = user;
    double el = wall() - p->start;
    if (el < 0.3 && fraction < 1)
        return 0;
    int bar = (int)(fraction * 30);
    double eta = fraction > 0 ? el * (1 - fraction) / fraction : 0;
    fprintf(stderr, "\rrendering %3.0f%% [%-30.*s] %5.1f s, ETA %5.1f s", 100 * fraction, bar,
            "==============================", el, eta);
    p->shown = 1;
    return 0;
}

static int compare_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* --repeat: n more renders of the same image (the first render was the warm-up), each as a
 * new view: the camera is set again, so what a view computes once (the ray mask, the
 * lists' samples) is timed too. Prints the median and the fastest of the wall time and, on
 * a GPU, of the kernels' time. */
static rsv_status repeat_renders(rsv_renderer *r, uint8_t *rgba, int n, int quiet)
{
    double *wall_s = malloc(2 * (size_t)n * sizeof *wall_s);
    if (!wall_s)
        return RSV_ERR_NOMEM;
    double *kernel_s = wall_s + n;
    rsv_status s = RSV_OK;
    double eye[3], forward[3], fov;
    rsv_renderer_camera(r, eye, forward, &fov);
    for (int k = 0; k < n && s == RSV_OK; k++) {
        rsv_render_stats st;
        s = rsv_renderer_set_camera(r, eye, forward, fov);
        if (s == RSV_OK)
            s = rsv_renderer_render(r, rgba, &st, NULL, NULL);
        wall_s[k] = st.seconds;
        kernel_s[k] = st.device_seconds;
    }
    if (s == RSV_OK && !quiet) {
        qsort(wall_s, (size_t)n, sizeof *wall_s, compare_double);
        qsort(kernel_s, (size_t)n, sizeof *kernel_s, compare_double);
        const double med = n % 2 ? wall_s[n / 2] : 0.5 * (wall_s[n / 2 - 1] + wall_s[n / 2]);
        printf("repeat: %d renders after a warm-up: median %.2f ms, fastest %.2f ms, %.1f "
               "frames/s",
               n, 1e3 * med, 1e3 * wall_s[0], med > 0 ? 1 / med : 0.0);
        if (kernel_s[n - 1] > 0) {
            const double kmed = n % 2 ? kernel_s[n / 2]
                                      : 0.5 * (kernel_s[n / 2 - 1] + kernel_s[n / 2]);
            printf("; kernels median %.2f ms, fastest %.2f ms (CUDA events)", 1e3 * kmed,
                   1e3 * kernel_s[0]);
        }
        printf("\n");
    }
    free(wall_s);
    return s;
}

/* --timings: the whole command's parts. The load, the analysis and the index report their
 * own times; "other" is what the field's opening spent besides them (the wide-radius check,
 * the threshold chosen after the load). */
static void print_timings(const rsv_dataset *ds, const rsv_field *f, const field_options *fo,
                          double open_s, double setup_s, double rays_s, double png_s,
                          double whole_s)
{
    rsv_load_report rep;
    rsv_field_stats fs;
    rsv_dataset_report(ds, &rep);
    rsv_field_stats_get(f, &fs);
    const double analysis_s = fo->have_sug ? fo->sug.seconds : 0;
    printf("timings: load %.3f s, analysis %.3f s, index %.3f s, other %.3f s, renderer set-up "
           "%.3f s, rays %.3f s, PNG %.3f s; whole %.3f s (%zu samples)\n",
           rep.seconds, analysis_s, fs.build_seconds,
           fmax(0, open_s - rep.seconds - analysis_s - fs.build_seconds), setup_s, rays_s, png_s,
           whole_s, fs.samples);
}

int cmd_render(int argc, char **argv)
{
    static const struct option own[] = {{"output", required_argument, 0, 'o'},
                                        {"annotate", no_argument, 0, 'A'},
                                        {"trace-ray", required_argument, 0, 'T'},
                                        {"trace-file", required_argument, 0, 'F'},
                                        {"quiet", no_argument, 0, 'q'},
                                        {"help", no_argument, 0, 'h'},
                                        {"repeat", required_argument, 0, 'R'},
                                        {"timings", no_argument, 0, 'M'},
                                        HKL_LONGOPTS,
                                        {0, 0, 0, 0}};
    static const char shortopts[] = "o:h";
    struct option longopts[96];
    field_options fo;
    render_options ro;
    hkl_options hk = {0};
    const char *out = NULL, *trace_file = NULL;
    int annotate = 0, quiet = 0, trace = 0, ti = 0, tj = 0, repeat = 0, timings = 0, c;
    const double t_start = wall();
    int rc = command_begin("render", shortopts, argc, argv, own, longopts, 96, &fo, &ro);
    if (rc != 0)
        return rc;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        switch (c) {
        case 'o': out = optarg; break;
        case 'A': annotate = 1; break;
        case 'q': quiet = 1; break;
        case 'M': timings = 1; break;
        case 'F': trace_file = optarg; break;
        case 'R':
            if (opt_int("render", "--repeat", optarg, 1, 1000, &repeat))
                return EXIT_USAGE;
            break;
        case 'T': {
            double v[2];
            if (opt_vec("render", "--trace-ray", optarg, 2, v))
                return EXIT_USAGE;
            if (v[0] != floor(v[0]) || v[1] != floor(v[1]) || v[0] < 0 || v[1] < 0 || v[0] > 1e6 ||
                v[1] > 1e6)
                return usage_error("render", "--trace-ray: '%s' is not a pixel I,J", optarg);
            ti = (int)v[0];
            tj = (int)v[1];
            trace = 1;
            break;
        }
        case 'h': return print_hkl_command_help(render_help_head, 1);
        default: {
            const int rc_opt = hkl_or_other_option("render", c, argc, argv, &hk, &fo, &ro);
            if (rc_opt)
                return rc_opt;
        }
        }
    }
    const char *input;
    if ((rc = command_input("render", argc, argv, 0, &input)) != 0)
        return rc;
    if (!out)
        return usage_error("render", "-o OUT.png is required");
    if (check_output("render", "-o", out) ||
        (trace_file && check_output("render", "--trace-file", trace_file)))
        return 1;
    if (trace && (ti >= fo.s.render.width || tj >= fo.s.render.height)) /* before the data loads */
        return usage_error("render", "--trace-ray: pixel %d,%d is outside the %dx%d image", ti, tj,
                           fo.s.render.width, fo.s.render.height);
    if (annotate && fo.s.render.transparent)
        return usage_error("render", "--annotate draws its axes and colour bar on the background: "
                                     "it cannot be --transparent");
    double ub[9];
    int have_ub = 0;
    if ((rc = hkl_resolve_annotation("render", &hk, annotate, ub, &have_ub)) != 0)
        return rc;
    rsv_tf *tf = render_tf("render", &fo, &ro, &rc);
    if (!tf)
        return rc;
    render_needs(&fo, &ro, 0);
    rsv_dataset *ds;
    rsv_field *f;
    rc = field_open_input("render", input, &fo, &ds, &f);
    if (rc != 0) {
        rsv_tf_free(tf);
        return rc;
    }
    const double t_field = wall();
    rsv_renderer *r = rsv_renderer_create();
    rc = render_setup("render", r, ds, f, tf, &fo, &ro);
    if (rc == 0 && have_ub)
        rsv_renderer_set_lattice(r, ub); /* (checked by hkl_resolve) */
    const double t_setup = wall();
    uint8_t *rgba = NULL;
    if (rc == 0) {
        const rsv_render_params *p = &fo.s.render;
        rgba = malloc((size_t)p->width * (size_t)p->height * 4);
        if (!rgba) {
            fprintf(stderr, "rsv render: out of memory for a %dx%d image\n", p->width, p->height);
            rc = 1;
        }
    }
    if (rc == 0) {
        progress_state ps = {wall(), 0};
        const int bar = !quiet && isatty(STDERR_FILENO);
        rsv_render_stats st;
        rsv_status s = rsv_renderer_render(r, rgba, &st, bar ? show_progress : NULL, &ps);
        if (ps.shown)
            fputc('\n', stderr);
        if (s == RSV_OK && repeat > 0)
            s = repeat_renders(r, rgba, repeat, quiet);
        const double t_png = wall();
        if (s == RSV_OK)
            s = annotate
                    ? rsv_renderer_write_annotated_png(r, rgba, out,
                                                       fo.s.grid_base_set ? fo.s.grid_base : NULL,
                                                       fo.s.grid_spacing)
                    : rsv_renderer_write_png(r, rgba, out);
        if (s == RSV_OK && timings)
            print_timings(ds, f, &fo, t_field - t_start, t_setup - t_field, st.seconds,
                          wall() - t_png, wall() - t_start);
        if (s == RSV_OK && trace) {
            char name[4200];
            if (!trace_file) {
                snprintf(name, sizeof name, "%s.ray-%d-%d.csv", out, ti, tj);
                trace_file = name;
            }
            s = rsv_renderer_trace(r, ti, tj, trace_file);
            if (s == RSV_OK && !quiet)
                fprintf(stderr, "rsv render: ray dump of pixel %d,%d in %s\n", ti, tj, trace_file);
        }
        if (s == RSV_OK && 2 * st.neighbours < st.estimates) /* most points without a sample */
            warn_if_radius_small("render", &fo, ds);
        if (s != RSV_OK) {
            fprintf(stderr, "rsv render: %s\n", rsv_renderer_error(r));
            rc = s == RSV_ERR_ARGUMENT ? EXIT_USAGE : 1;
        } else if (!quiet) {
            double pts = (double)(st.estimates + st.skipped);
            printf("wrote %s: %dx%d in %.2f s (%llu rays, %llu estimates, %.0f%% of points "
                   "skipped, %llu rays ended early)\n",
                   out, fo.s.render.width, fo.s.render.height, st.seconds,
                   (unsigned long long)st.rays, (unsigned long long)st.estimates,
                   pts > 0 ? 100.0 * (double)st.skipped / pts : 0.0,
                   (unsigned long long)st.terminated);
            if (st.candidates && st.seconds > 0)
                printf("search: %.3g candidates tested (%.3g/s), %.1f%% within r; %.3g "
                       "neighbours/s\n",
                       (double)st.candidates, (double)st.candidates / st.seconds,
                       100.0 * (double)st.neighbours / (double)st.candidates,
                       (double)st.neighbours / st.seconds);
            print_device(r);
            if (st.device_seconds > 0)
                printf("gpu: %.2f ms in the kernels\n", 1e3 * st.device_seconds);
        }
    }
    free(rgba);
    rsv_renderer_free(r);
    rsv_field_free(f);
    rsv_dataset_free(ds);
    rsv_tf_free(tf);
    return rc;
}
