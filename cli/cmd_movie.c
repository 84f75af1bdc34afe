/* cmd_movie.c — rsv movie INPUT (--path batch.txt | --orbit N) -o OUT.mp4: frames along a
 * camera path, rendered in order and piped to ffmpeg (H.264); PNG frames kept with
 * --frames-dir, or when ffmpeg is missing. */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.h"
#include "field_options.h"
#include "hkl_options.h"
#include "options.h"
#include "render_options.h"

static const char *const movie_help_head =
    "usage: rsv movie [INPUT] (--path batch.txt | --orbit N) -o OUT.mp4 [options]\n"
    "\n"
    "Renders the frames of a camera path in order and pipes them to ffmpeg (H.264 MP4,\n"
    "written atomically). batch.txt alternates camera keys 'xe ye ze xf yf zf' and frame\n"
    "counts 'n' (docs/conventions.md §7). --orbit N turns the camera evenly once around the\n"
    "data in N frames.\n"
    "\n"
    "  --path FILE            camera keys (batch.txt)\n"
    "  --orbit N              N frames of a 360-degree orbit, from the camera options (--eye),\n"
    "                         about the axis through the centre, looking at it\n"
    "  --orbit-centre X,Y,Z   the orbit's centre (default: --look-at, else the centre of the\n"
    "                         signal's box chosen from the data)\n"
    "  --orbit-axis X,Y,Z     the orbit's axis (default 0,0,1)\n"
    "  -o, --output FILE      the MP4 to write\n"
    "  --annotate             frames as render --annotate draws them: the box with ticks in\n"
    "                         1/angstrom (GRID_SPACING, GRID_BASE from --config), a colour bar,\n"
    "                         the settings (with --ub or --cell: the box in h, k, l)\n"
    "  (each frame's view, as JSON, a line a frame in OUT.mp4.views.jsonl: --view reads one)\n"
    "  --frames-dir DIR       also keep every frame as DIR/frame-00000.png (without ffmpeg the\n"
    "                         frames go to OUT.mp4.frames/ and the command fails)\n"
    "  --fps F                frames per second (default 25)\n"
    "  --quiet                no progress line\n"
    "  -h, --help             this help\n\n";

int cmd_movie(int argc, char **argv)
{
    static const struct option own[] = {{"path", required_argument, 0, 'P'},
                                        {"orbit", required_argument, 0, 'O'},
                                        {"output", required_argument, 0, 'o'},
                                        {"frames-dir", required_argument, 0, 'D'},
                                        {"fps", required_argument, 0, 'f'},
                                        {"quiet", no_argument, 0, 'q'},
                                        {"help", no_argument, 0, 'h'},
                                        {"orbit-centre", required_argument, 0, 'C'},
                                        {"orbit-axis", required_argument, 0, 'X'},
                                        {"annotate", no_argument, 0, 'A'},
                                        HKL_LONGOPTS,
                                        {0, 0, 0, 0}};
    static const char shortopts[] = "o:h";
    struct option longopts[96];
    field_options fo;
    render_options ro;
    hkl_options hk = {0};
    const char *out = NULL, *path = NULL, *frames_dir = NULL;
    int orbit = 0, quiet = 0, centre_set = 0, annotate = 0, c;
    double orbit_centre[3] = {0, 0, 0}, orbit_axis[3] = {0, 0, 1};
    double fps = 25;
    int rc = command_begin("movie", shortopts, argc, argv, own, longopts, 96, &fo, &ro);
    if (rc != 0)
        return rc;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        switch (c) {
        case 'P': path = optarg; break;
        case 'O':
            if (opt_int("movie", "--orbit", optarg, 1, 100000, &orbit))
                return EXIT_USAGE;
            break;
        case 'o': out = optarg; break;
        case 'C':
            if (opt_vec("movie", "--orbit-centre", optarg, 3, orbit_centre))
                return EXIT_USAGE;
            centre_set = 1;
            break;
        case 'X':
            if (opt_vec("movie", "--orbit-axis", optarg, 3, orbit_axis))
                return EXIT_USAGE;
            if (orbit_axis[0] == 0 && orbit_axis[1] == 0 && orbit_axis[2] == 0)
                return usage_error("movie", "--orbit-axis %s: the axis is zero", optarg);
            break;
        case 'D': frames_dir = optarg; break;
        case 'f':
            if (opt_double("movie", "--fps", optarg, 0.1, 240, &fps))
                return EXIT_USAGE;
            break;
        case 'q': quiet = 1; break;
        case 'A': annotate = 1; break;
        case 'h': return print_hkl_command_help(movie_help_head, 1);
        default: {
            const int rc_opt = hkl_or_other_option("movie", c, argc, argv, &hk, &fo, &ro);
            if (rc_opt)
                return rc_opt;
        }
        }
    }
    const char *input;
    if ((rc = command_input("movie", argc, argv, 0, &input)) != 0)
        return rc;
    if (!out)
        return usage_error("movie", "-o OUT.mp4 is required");
    if (check_output("movie", "-o", out) ||
        (frames_dir && check_output("movie", "--frames-dir", frames_dir)))
        return 1;
    if (!path == !orbit)
        return usage_error("movie", "give one of --path batch.txt or --orbit N");
    /* camera flags a movie would not use: refused, rather than silently ignored */
    if (path && (ro.eye_flag || ro.forward_flag || ro.look_at_set))
        return usage_error("movie", "--path gives every frame's camera: --eye, --forward and "
                                    "--look-at do not apply");
    if (orbit && ro.forward_flag)
        return usage_error("movie", "an --orbit looks at its centre: --forward does not apply "
                                    "(--eye does; --look-at or --orbit-centre sets the centre)");
    if (orbit && ro.look_at_set && centre_set)
        return usage_error("movie",
                           "--look-at and --orbit-centre both set the orbit's centre: give one");
    if (!orbit && (centre_set || orbit_axis[0] != 0 || orbit_axis[1] != 0 || orbit_axis[2] != 1))
        return usage_error("movie", "--orbit-centre and --orbit-axis go with --orbit N");
    if (annotate && fo.s.render.transparent)
        return usage_error("movie", "--annotate draws its axes and colour bar on the background: "
                                    "it cannot be --transparent");
    double ub[9];
    int have_ub = 0;
    if ((rc = hkl_resolve_annotation("movie", &hk, annotate, ub, &have_ub)) != 0)
        return rc;
    rsv_tf *tf = render_tf("movie", &fo, &ro, &rc);
    if (!tf)
        return rc;
    render_needs(&fo, &ro, 1);
    rsv_camera_key *keys = NULL;
    size_t nkeys = 0;
    char why[1024];
    if (path) {
        rsv_status st = rsv_camera_path_load(path, &keys, &nkeys, why, sizeof why);
        if (st != RSV_OK) {
            fprintf(stderr, "rsv movie: %s\n", why);
            rsv_tf_free(tf);
            return st == RSV_ERR_IO ? 1 : EXIT_USAGE;
        }
    }
    char default_dir[4200];
    const int have_ffmpeg = rsv_movie_ffmpeg_available();
    if (!have_ffmpeg && !frames_dir) {
        snprintf(default_dir, sizeof default_dir, "%s.frames", out);
        frames_dir = default_dir;
    }
    if (!have_ffmpeg)
        fprintf(stderr,
                "rsv movie: ffmpeg not found (Debian: apt-get install ffmpeg): no MP4; "
                "the frames go to %s/\n",
                frames_dir);
    if (frames_dir && mkdir(frames_dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "rsv movie: --frames-dir %s: %s\n", frames_dir, strerror(errno));
        free(keys);
        rsv_tf_free(tf);
        return 1;
    }
    rsv_dataset *ds = NULL;
    rsv_field *f = NULL;
    rc = field_open_input("movie", input, &fo, &ds, &f);
    rsv_renderer *r = NULL;
    if (rc == 0) {
        r = rsv_renderer_create();
        rc = render_setup("movie", r, ds, f, tf, &fo, &ro);
        if (rc == 0 && have_ub)
            rsv_renderer_set_lattice(r, ub); /* (checked by hkl_resolve) */
    }
    const rsv_render_params *p = &fo.s.render;
    uint8_t *rgba = rc == 0 ? malloc((size_t)p->width * (size_t)p->height * 4) : NULL;
    if (rc == 0 && !rgba) {
        fprintf(stderr, "rsv movie: out of memory for a %dx%d frame\n", p->width, p->height);
        rc = 1;
    }
    int fw = p->width, fh = p->height; /* the movie's frames: the image, or its figure */
    uint8_t *figure = NULL;
    const double *grid_base = fo.s.grid_base_set ? fo.s.grid_base : NULL;
    if (rc == 0 && annotate) {
        rsv_renderer_figure_size(r, &fw, &fh);
        figure = malloc((size_t)fw * (size_t)fh * 4);
        if (!figure) {
            fprintf(stderr, "rsv movie: out of memory for a %dx%d figure\n", fw, fh);
            rc = 1;
        }
    }
    rsv_movie *movie = NULL;
    if (rc == 0 && have_ffmpeg) {
        movie = rsv_movie_open(out, fw, fh, fps, why, sizeof why);
        if (!movie) {
            fprintf(stderr, "rsv movie: %s\n", why);
            rc = 1;
        }
    }
    double centre[3], eye0[3], fwd0[3];
    if (rc == 0) {
        double lo[3], hi[3];
        rsv_dataset_bounds(ds, lo, hi);
        if (fo.have_sug) { /* the camera chosen from the data looks at the signal's centre */
            memcpy(lo, fo.sug.lo, sizeof lo);
            memcpy(hi, fo.sug.hi, sizeof hi);
        }
        for (int a = 0; a < 3; a++)
            centre[a] = centre_set       ? orbit_centre[a]
                        : ro.look_at_set ? ro.look_at[a]
                                         : 0.5 * (lo[a] + hi[a]);
        rsv_renderer_camera(r, eye0, fwd0, NULL);
    }
    const size_t frames = path ? rsv_camera_path_frames(keys, nkeys) : (size_t)orbit;
    char *views = NULL; /* every frame's view, a line each (OUT.mp4.views.jsonl) */
    size_t views_len = 0, views_cap = 0;
    for (size_t fr = 0; rc == 0 && fr < frames; fr++) {
        double eye[3], fwd[3];
        if (path)
            rsv_camera_path_at(keys, nkeys, fr, eye, fwd);
        else
            rsv_camera_orbit_about(centre, orbit_axis, eye0, orbit, (int)fr, eye, fwd);
        rsv_status st = rsv_renderer_set_camera(r, eye, fwd, p->fov_deg);
        if (st == RSV_OK)
            st = rsv_renderer_render(r, rgba, NULL, NULL, NULL);
        if (st == RSV_OK) {
            char *view = rsv_renderer_view(r);
            const size_t n = view ? strlen(view) + 1 : 0;
            if (view && views_len + n > views_cap) {
                const size_t cap = 2 * (views_len + n) + 4096;
                char *grown = realloc(views, cap);
                if (grown) {
                    views = grown;
                    views_cap = cap;
                }
            }
            if (!view || views_len + n > views_cap) {
                st = RSV_ERR_NOMEM;
            } else {
                memcpy(views + views_len, view, n - 1);
                views[views_len + n - 1] = '\n';
                views_len += n;
            }
            free(view);
        }
        if (st == RSV_OK && frames_dir) {
            char name[4300];
            snprintf(name, sizeof name, "%s/frame-%05zu.png", frames_dir, fr);
            st = annotate
                     ? rsv_renderer_write_annotated_png(r, rgba, name, grid_base, fo.s.grid_spacing)
                     : rsv_renderer_write_png(r, rgba, name);
        }
        if (st == RSV_OK && movie && annotate)
            st = rsv_renderer_annotate(r, rgba, grid_base, fo.s.grid_spacing, figure);
        if (st != RSV_OK) {
            fprintf(stderr, "\nrsv movie: frame %zu: %s\n", fr, rsv_renderer_error(r));
            rc = 1;
        } else if (movie && rsv_movie_add(movie, annotate ? figure : rgba) != RSV_OK) {
            fprintf(stderr, "\nrsv movie: frame %zu: ffmpeg stopped reading frames\n", fr);
            rc = 1;
        }
        if (!quiet && isatty(STDERR_FILENO))
            fprintf(stderr, "\rframe %zu/%zu", fr + 1, frames);
    }
    if (!quiet && isatty(STDERR_FILENO) && frames)
        fputc('\n', stderr);
    if (movie && rsv_movie_finish(movie, rc == 0, why, sizeof why) != RSV_OK && rc == 0) {
        fprintf(stderr, "rsv movie: %s\n", why);
        rc = 1;
    }
    if (rc == 0) { /* once the movie is in place */
        char views_name[4300];
        snprintf(views_name, sizeof views_name, "%s.views.jsonl", out);
        if (rsv_write_file(views_name, views, views_len, why, sizeof why) != RSV_OK) {
            fprintf(stderr, "rsv movie: %s\n", why);
            rc = 1;
        }
    }
    free(views);
    if (rc == 0 && !have_ffmpeg)
        rc = 1; /* frames kept, but the MP4 asked for was not made */
    else if (rc == 0 && !quiet) {
        printf("wrote %s: %zu frames of %dx%d%s at %g fps%s%s%s\n", out, frames, fw, fh,
               annotate ? " (annotated)" : "", fps,
               (fw | fh) & 1 ? " (padded to even sides in the MP4: H.264's 4:2:0)" : "",
               frames_dir ? "; frames in " : "", frames_dir ? frames_dir : "");
        print_device(r);
    }
    free(rgba);
    free(figure);
    free(keys);
    rsv_renderer_free(r);
    rsv_field_free(f);
    rsv_dataset_free(ds);
    rsv_tf_free(tf);
    return rc;
}
