/* renderer.c — ray casting through the samples (conventions §5-§6): camera, macrocells of exact
 * empty-space skipping, DVR / MIP / sum, legacy skipping, parallel tiles, progressive
 * levels, cancellation. */
#include <errno.h>
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <pthread.h>

#include "../gpu/gpu.h"
#include "../gpu/device_field.h"
#include "gpu_scene.h"
#include "../io/atomic_file.h"
#include "png.h"
#include "ray_lists.h"
#include "renderer_internal.h"
#include "view_json.h"

#define TILE 16
#define RSV__MAX_RAY_POINTS 1e6 /* lattice points along the bounds' diagonal */

void rsv_render_params_init(rsv_render_params *p)
{
    memset(p, 0, sizeof *p);
    p->width = p->height = 512;
    p->fov_deg = 30;
    p->mode = RSV_MODE_DVR;
    p->skip = RSV_SKIP_EXACT;
    p->step_factor = 2;
    p->step_limit = 8;
    p->opacity_threshold = 0.99;
    p->device = RSV_DEVICE_AUTO;
}

rsv_renderer *rsv_renderer_create(void)
{
    rsv_renderer *r = calloc(1, sizeof *r);
    if (r) {
        atomic_init(&r->cancel, 0);
        const char *lists = getenv("RSV_LISTS"), *lut = getenv("RSV_TF_LUT");
        r->debug.lists = lists && lists[0] == '1' ? 1 : lists && lists[0] == '0' ? 0 : -1;
        r->debug.tf_lut = !(lut && lut[0] == '0');
        r->debug.mask = 1;
    }
    return r;
}

void rsv_renderer_free(rsv_renderer *r)
{
    if (!r)
        return;
    rsv__macrocells_free(&r->mc);
    rsv__ray_mask_free(&r->mask);
    rsv__lists_free(r->lists);
    rsv__gpu_close(r->gpu);
    free(r->view_note);
    free(r);
}

const char *rsv_renderer_error(const rsv_renderer *r) { return r ? r->err.message : "no renderer"; }

void rsv_renderer_cancel(rsv_renderer *r) { atomic_store(&r->cancel, 1); }

/* ---- setup ------------------------------------------------------------------------------- */

void rsv_default_camera(const double lo[3], const double hi[3], double fov_deg, int width,
                        int height, double eye[3], double forward[3])
{
    double dir[3] = {1, -0.8, 0.5}, centre[3], radius = 0;
    rsv__normalize(dir);
    for (int a = 0; a < 3; a++) {
        centre[a] = 0.5 * (lo[a] + hi[a]);
        radius += 0.25 * (hi[a] - lo[a]) * (hi[a] - lo[a]);
    }
    radius = sqrt(radius);
    if (!(radius > 0))
        radius = 1e-3 * (fabs(centre[0]) + fabs(centre[1]) + fabs(centre[2]) + 1);
    const double half_v = 0.5 * fov_deg * M_PI / 180;
    const double half_h = atan(tan(half_v) * width / height);
    const double half = half_v < half_h ? half_v : half_h;
    const double dist = radius / sin(half);
    for (int a = 0; a < 3; a++) {
        eye[a] = centre[a] + dist * dir[a];
        forward[a] = -dir[a];
    }
}

static rsv_status check_params(rsv__error *err, const rsv_render_params *p)
{
    RSV__FAIL_IF(p->width < 1 || p->height < 1 || p->width > RSV_MAX_IMAGE_SIDE ||
                     p->height > RSV_MAX_IMAGE_SIDE,
                 err, RSV_ERR_ARGUMENT, "image size %dx%d: each side must be 1 to %d", p->width,
                 p->height, RSV_MAX_IMAGE_SIDE);
    RSV__FAIL_IF(!(p->fov_deg > 0 && p->fov_deg < 180), err, RSV_ERR_ARGUMENT,
                 "field of view %g: must be in (0, 180) degrees", p->fov_deg);
    RSV__FAIL_IF(!(p->step >= 0) || !isfinite(p->step), err, RSV_ERR_ARGUMENT,
                 "STEP_SIZE must be a positive number (got %g)", p->step);
    RSV__FAIL_IF(p->mode < RSV_MODE_DVR || p->mode > RSV_MODE_SUM, err, RSV_ERR_ARGUMENT,
                 "unknown render mode %d", (int)p->mode);
    RSV__FAIL_IF(p->skip < RSV_SKIP_EXACT || p->skip > RSV_SKIP_NONE, err, RSV_ERR_ARGUMENT,
                 "unknown skip method %d", (int)p->skip);
    RSV__FAIL_IF(!(p->step_factor >= 1) || !isfinite(p->step_factor), err, RSV_ERR_ARGUMENT,
                 "STEP_FACTOR must be >= 1 (got %g)", p->step_factor);
    RSV__FAIL_IF(!(p->step_limit >= 1) || !isfinite(p->step_limit), err, RSV_ERR_ARGUMENT,
                 "STEP_LIMIT must be >= 1 (got %g)", p->step_limit);
    RSV__FAIL_IF(!(p->opacity_threshold > 0 && p->opacity_threshold <= 1), err, RSV_ERR_ARGUMENT,
                 "OPACITY_THRESHOLD must be in (0, 1] (got %g)", p->opacity_threshold);
    RSV__FAIL_IF(p->device < RSV_DEVICE_AUTO || p->device > RSV_DEVICE_CUDA, err, RSV_ERR_ARGUMENT,
                 "unknown device %d", (int)p->device);
    for (int c = 0; c < 3; c++)
        RSV__FAIL_IF(!(p->background[c] >= 0 && p->background[c] <= 1), err, RSV_ERR_ARGUMENT,
                     "background channel %d = %g is outside [0, 1]", c + 1, p->background[c]);
    if (p->camera_set)
        for (int a = 0; a < 3; a++)
            RSV__FAIL_IF(!isfinite(p->eye[a]) || !isfinite(p->forward[a]), err, RSV_ERR_ARGUMENT,
                         "the eye and forward vectors must be finite");
    return RSV_OK;
}

/* A new camera or set-up: every ray live until the next render builds the mask again, and
 * the lists' samples chosen again. */
static void invalidate_view(rsv_renderer *r)
{
    r->mask.live = NULL;
    r->mask_valid = 0;
    rsv__lists_invalidate(r->lists);
}

/* The renderer's macrocells for its field and step (macrocells.c). */
static rsv_status build_macrocells(rsv_renderer *r)
{
    return rsv__macrocells_build(&r->mc, &r->err, &r->field->ix, r->lo, r->hi,
                                 r->field->params.radius, r->step);
}

/* Which macrocells are provably transparent for this transfer function and mode: no
 * estimate in the cell can have TF alpha > 0 (DVR) or s > 0 (MIP, sum). */
static void mark_skippable(rsv_renderer *r)
{
    const rsv_field_params *fp = &r->field->params;
    const double clear = rsv__renderer_clear(r);
    rsv__macrocells_mark(&r->mc, clear, r->p.skip == RSV_SKIP_EXACT && !fp->leaf_mode,
                         fp->method == RSV_INTERP_IDW && !fp->leaf_mode);
    r->marking++;
}

/* The largest intensity up to which every estimate is transparent in DVR: TF alpha 0 on
 * [0, s(v)] (s of conventions §4, monotone in v). -1 if alpha(0) > 0. The TF is 0 up to its last
 * control point x_k with alpha 0 on [0, x_k]; v is taken a little below I_max^x_k and checked. */
static double clear_intensity(const rsv_tf *tf, double inv_log_max)
{
    if (rsv__tf_max_alpha(tf, 0, 0) != 0)
        return -1;
    if (!(inv_log_max > 0))
        return INFINITY; /* I_max <= 1: every s is 0 */
    double s0 = 0;
    for (int k = 0; k < tf->n; k++)
        if (tf->x[k] > s0 && tf->x[k] <= 1 && rsv__tf_max_alpha(tf, 0, tf->x[k]) == 0)
            s0 = tf->x[k];
    if (s0 >= 1)
        return INFINITY;
    double v = exp(s0 / inv_log_max) * (1 - 1e-9);
    for (int tries = 0; v > 1 && rsv__tf_max_alpha(tf, 0, rsv__normalised(v, inv_log_max)) != 0; tries++)
        v = tries < 64 ? v * (1 - 1e-9) : 1;
    return v > 1 ? v : 1; /* values <= 1 have s = 0 */
}

/* 1 if the skip flags are already marked for this setup's skipping, mode and TF alphas (the
 * field and step are the macrocells' own: a rebuild clears `valid`); else records them for
 * the marking that follows. */
static int marked_for(rsv_renderer *r)
{
    const rsv_tf *tf = r->tf;
    int same = r->marked.valid && r->marked.skip == (int)r->p.skip &&
               r->marked.mode == (int)r->p.mode && r->marked.tf_n == tf->n;
    for (int k = 0; same && k < tf->n; k++)
        same = r->marked.tf[k][0] == tf->x[k] && r->marked.tf[k][1] == tf->rgba[k][3];
    if (same)
        return 1;
    r->marked.valid = 1;
    r->marked.skip = (int)r->p.skip;
    r->marked.mode = (int)r->p.mode;
    r->marked.tf_n = tf->n;
    for (int k = 0; k < tf->n; k++) {
        r->marked.tf[k][0] = tf->x[k];
        r->marked.tf[k][1] = tf->rgba[k][3];
    }
    return 0;
}

/* ---- device ------------------------------------------------------------------------------ */

/* The CUDA probe, once a process: starting the CUDA runtime can take a second. */
static pthread_once_t probe_once = PTHREAD_ONCE_INIT;
static int probe_ok;
static char probe_info[256];

static void probe_run(void) { probe_ok = rsv__gpu_probe(probe_info, sizeof probe_info); }

int rsv_cuda_available(char *info, size_t size)
{
    pthread_once(&probe_once, probe_run);
    if (info && size)
        snprintf(info, size, "%s", probe_info);
    return probe_ok;
}

/* Chooses the device of this setup and, for the GPU, uploads what it needs (the field's
 * samples and index once per field, shared by its renderers). AUTO falls back to the CPU
 * with a note; CUDA fails with the reason. */
static rsv_status choose_device(rsv_renderer *r)
{
    rsv_device_info *d = &r->device;
    memset(d, 0, sizeof *d);
    d->device = RSV_DEVICE_CPU;
    snprintf(d->name, sizeof d->name, "CPU");
    if (r->p.device == RSV_DEVICE_CPU)
        return RSV_OK;
    char why[sizeof d->note];
    rsv_status st = RSV_ERR_UNSUPPORTED;
    if (!rsv_cuda_available(why, sizeof why)) {
        /* why: the probe's reason */
    } else if (rsv__scene_unsupported(r, why, sizeof why)) {
        /* why: the setting */
    } else {
        rsv__scene sc;
        rsv__scene_from_renderer(&sc, r);
        const rsv__gpu_samples *samples = NULL;
        st = rsv__field_gpu_samples(r->field, &r->err, &samples);
        if (st == RSV_OK && !r->gpu)
            st = rsv__gpu_open(&r->gpu, &r->err);
        if (st == RSV_OK)
            st = rsv__gpu_prepare(r->gpu, &r->err, &sc, samples, r->marking);
        /* AUTO: the first GPU set-up of the process is checked against the CPU */
        if (st == RSV_OK && (r->p.device == RSV_DEVICE_CUDA || rsv__gpu_check(r, why, sizeof why))) {
            d->device = RSV_DEVICE_CUDA;
            rsv_cuda_available(d->name, sizeof d->name);
            rsv__gpu_samples_stats(samples, &d->upload_bytes, &d->upload_seconds);
            return RSV_OK;
        }
        if (st != RSV_OK)
            snprintf(why, sizeof why, "%s", r->err.message);
    }
    if (r->p.device == RSV_DEVICE_CUDA)
        return rsv__fail(&r->err, st == RSV_ERR_NOMEM || st == RSV_ERR_DEVICE ? st : RSV_ERR_UNSUPPORTED,
                         "cannot render on the GPU: %s", why);
    rsv__error_clear(&r->err);
    static const char tail[] = "; rendering on the CPU"; /* kept whatever the reason's length */
    const int room = (int)(sizeof d->note - sizeof tail) - 3;
    if ((int)strlen(why) <= room + 3)
        snprintf(d->note, sizeof d->note, "%s%s", why, tail);
    else
        snprintf(d->note, sizeof d->note, "%.*s...%s", room, why, tail);
    return RSV_OK;
}

void rsv_renderer_device_info(const rsv_renderer *r, rsv_device_info *info) { *info = r->device; }

rsv_status rsv_renderer_setup(rsv_renderer *r, rsv_field *field, const rsv_tf *tf,
                              const rsv_render_params *params)
{
    rsv__error_clear(&r->err);
    r->ready = 0;
    RSV__FAIL_IF(!field || !field->built, &r->err, RSV_ERR_ARGUMENT,
                 "the renderer needs a built field");
    RSV__FAIL_IF(!tf, &r->err, RSV_ERR_ARGUMENT, "the renderer needs a transfer function");
    RSV__TRY(check_params(&r->err, params));
    r->field = field;
    r->tf = tf;
    r->p = *params;
    r->step = params->step > 0 ? params->step : 0.5 * field->params.radius;
    double diagonal = 0;
    for (int a = 0; a < 3; a++)
        diagonal += (field->hi[a] - field->lo[a]) * (field->hi[a] - field->lo[a]);
    diagonal = sqrt(diagonal);
    RSV__FAIL_IF(diagonal / r->step > RSV__MAX_RAY_POINTS && params->step > 0, &r->err,
                 RSV_ERR_ARGUMENT,
                 "STEP_SIZE %g is too small for the data: %.3g points along the bounds' diagonal "
                 "(at most %.3g)", r->step, diagonal / r->step, (double)RSV__MAX_RAY_POINTS);
    RSV__FAIL_IF(diagonal / r->step > RSV__MAX_RAY_POINTS, &r->err, RSV_ERR_ARGUMENT,
                 "the radius %g is too small for the data: its step (radius / 2 = %g) puts %.3g "
                 "points along the bounds' diagonal (at most %.3g; a radius of at least %.3g)",
                 field->params.radius, r->step, diagonal / r->step, (double)RSV__MAX_RAY_POINTS,
                 2 * diagonal / RSV__MAX_RAY_POINTS);
    r->inv_log_max = field->i_max > 1 ? 1 / log(field->i_max) : 0;
    r->comp = (rsv__compositing){(int)params->mode, params->skip == RSV_SKIP_LEGACY,
                                 params->opacity_threshold, params->step_factor,
                                 params->step_limit, tf->n, tf->x, (const double(*)[4])tf->rgba,
                                 r->inv_log_max, clear_intensity(tf, r->inv_log_max)};
    for (int a = 0; a < 3; a++) {
        r->lo[a] = field->lo[a] - field->origin[a];
        r->hi[a] = field->hi[a] - field->origin[a];
    }
    double eye[3], fwd[3];
    if (params->camera_set) {
        memcpy(eye, params->eye, sizeof eye);
        memcpy(fwd, params->forward, sizeof fwd);
    } else {
        rsv_default_camera(field->lo, field->hi, params->fov_deg, params->width, params->height,
                           eye, fwd);
    }
    RSV__TRY(rsv_renderer_set_camera(r, eye, fwd, params->fov_deg));
    if (r->mc_field != field->id || r->mc_step != r->step || !r->mc.vmax) {
        /* the samples' largest intensities per cell depend on the field and the step only:
         * a new view of the same field (the viewer's next frame) reuses them */
        r->mc_field = 0;
        r->marked.valid = 0;
        RSV__TRY(build_macrocells(r));
        r->mc_field = field->id;
        r->mc_step = r->step;
    }
    if (!marked_for(r)) /* a new view of the same field, TF and mode keeps the flags */
        mark_skippable(r);
    RSV__TRY(choose_device(r));
    invalidate_view(r);
    r->ready = 1;
    return RSV_OK;
}

rsv_status rsv_renderer_set_camera(rsv_renderer *r, const double eye[3], const double forward[3],
                                   double fov_deg)
{
    RSV__FAIL_IF(!(fov_deg > 0 && fov_deg < 180), &r->err, RSV_ERR_ARGUMENT,
                 "field of view %g: must be in (0, 180) degrees", fov_deg);
    double rel[3];
    for (int a = 0; a < 3; a++) {
        RSV__FAIL_IF(!isfinite(eye[a]) || !isfinite(forward[a]), &r->err, RSV_ERR_ARGUMENT,
                     "the eye and forward vectors must be finite");
        rel[a] = eye[a] - r->field->origin[a];
    }
    if (r->cam.width == r->p.width && r->cam.height == r->p.height && fov_deg == r->p.fov_deg &&
        memcmp(rel, r->cam.eye, sizeof rel) == 0 && memcmp(forward, r->forward, sizeof r->forward) == 0) {
        /* the view rsv_renderer_camera reports: kept as it is (normalising its unit forward
         * vector again could move it by an ulp), and computed anew at the next render */
        invalidate_view(r);
        return RSV_OK;
    }
    rsv__camera cam;
    RSV__FAIL_IF(!rsv__camera_init(&cam, rel, forward, fov_deg, r->p.width, r->p.height),
                 &r->err, RSV_ERR_ARGUMENT, "the forward vector is zero: the camera looks nowhere");
    r->cam = cam;
    invalidate_view(r);
    memcpy(r->eye, eye, sizeof r->eye);
    memcpy(r->forward, cam.f, sizeof r->forward);
    memcpy(r->forward_given, forward, sizeof r->forward_given);
    r->p.fov_deg = fov_deg;
    return RSV_OK;
}

void rsv_renderer_camera(const rsv_renderer *r, double eye[3], double forward[3], double *fov_deg)
{
    memcpy(eye, r->eye, sizeof r->eye);
    memcpy(forward, r->forward, sizeof r->forward);
    if (fov_deg)
        *fov_deg = r->p.fov_deg;
}

/* A render needs a set-up renderer whose field has not been rebuilt since (the macrocells,
 * the bounds and the GPU's copy of the samples are of the build it was set up with). */
static rsv_status check_ready(rsv_renderer *r)
{
    RSV__FAIL_IF(!r->ready, &r->err, RSV_ERR_ARGUMENT, "the renderer is not set up");
    RSV__FAIL_IF(r->field->id != r->mc_field, &r->err, RSV_ERR_ARGUMENT,
                 "the field was rebuilt after rsv_renderer_setup: set the renderer up again");
    return RSV_OK;
}

/* ---- one ray ----------------------------------------------------------------------------- */

/* A ray on its way (ray/walk.h's stepper), and the points it has visited (for the cancel
 * check). A thread walks two rays at once: their skip jumps are long chains of dependent
 * operations; walked side by side, the processor overlaps them. */
typedef struct ray_walk {
    rsv__walk w;
    unsigned iter;
} ray_walk;

/* The walk's next move: a jump over provably transparent space (exact), or an estimate
 * composited into the ray; the walk ends at the ray's end, early termination or a cancel. */
static inline void walk_step(const rsv_renderer *r, rsv__scratch *scratch,
                             const rsv__compositing *comp, int exact, ray_walk *rw,
                             rsv__ray_counts *stats, rsv__trace_fn trace, void *trace_ctx)
{
    rsv__walk *w = &rw->w;
    if ((++rw->iter & 4095) == 0 && atomic_load_explicit(&r->cancel, memory_order_relaxed)) {
        w->live = 0; /* a long ray stops soon after a cancel; the image is discarded anyway */
        return;
    }
    if (rsv__walk_next(w, &r->mc, exact, stats) != RSV__WALK_POINT)
        return;
    uint32_t nb = 0;
    int fb = 0;
    const double v = rsv__estimate(&r->field->in, scratch, w->q, &nb, &fb);
    stats->fallbacks += (uint64_t)fb;
    rsv__walk_add(w, comp, v, nb, stats);
    if (trace)
        trace(trace_ctx, w->t, w->q, v, rsv__normalised(v, r->inv_log_max), w->acc.C, w->acc.A);
}

#define WALKS 2 /* the rays a thread walks side by side */

/* Marches the rays of the pixels px[0 .. n) (n <= WALKS; n = 1 with a trace), their walks
 * interleaved point by point: out[m] as rsv__march's out. */
static inline void march_walks(const rsv_renderer *r, rsv__scratch *scratch, int n,
                               const int px[][2], double out[][4], rsv__ray_counts *stats,
                               rsv__trace_fn trace, void *trace_ctx)
{
    const rsv__compositing comp = r->comp; /* a local copy: the counters' stores cannot alias it */
    const int exact = r->p.skip == RSV_SKIP_EXACT && !trace;
    ray_walk w[WALKS];
    int hit[WALKS], live = 0;
    for (int m = 0; m < n; m++) {
        hit[m] = rsv__walk_begin(&w[m].w, &r->cam, px[m][0], px[m][1], r->lo, r->hi, r->step, exact,
                                 r->mask.live, r->mask.tiles_x, stats);
        w[m].iter = 0;
        live |= hit[m];
        out[m][0] = out[m][1] = out[m][2] = out[m][3] = 0; /* a miss: the caller's background */
    }
    while (live) {
        live = 0;
        for (int m = 0; m < n; m++)
            if (w[m].w.live) {
                walk_step(r, scratch, &comp, exact, &w[m], stats, trace, trace_ctx);
                live |= w[m].w.live;
            }
    }
    for (int m = 0; m < n; m++)
        if (hit[m])
            rsv__ray_result(&comp, &w[m].w.acc, out[m]);
}

void rsv__march(const rsv_renderer *r, rsv__scratch *scratch, int i, int j, double out[4],
                rsv__ray_counts *stats, rsv__trace_fn trace, void *trace_ctx)
{
    const int px[1][2] = {{i, j}};
    double res[1][4];
    march_walks(r, scratch, 1, px, res, stats, trace, trace_ctx);
    memcpy(out, res[0], sizeof res[0]);
}

/* Marches the pixels px[0 .. n) together and stores them into the image. */
static void march_and_store(const rsv_renderer *r, rsv__scratch *scratch, int n, const int px[][2],
                            uint8_t *rgba, rsv__ray_counts *stats)
{
    double res[WALKS][4];
    if (n == WALKS) /* the usual case, with its loops unrolled */
        march_walks(r, scratch, WALKS, px, res, stats, NULL, NULL);
    else
        march_walks(r, scratch, n, px, res, stats, NULL, NULL);
    for (int m = 0; m < n; m++)
        rsv__store_pixel(r->p.mode, r->p.transparent, r->p.background, res[m],
                         rgba + 4 * ((size_t)px[m][1] * (size_t)r->p.width + (size_t)px[m][0]));
}

/* ---- images ------------------------------------------------------------------------------ */

/* The rays' counters into a render's statistics. */
static void add_counts(rsv_render_stats *st, const rsv__ray_counts *c)
{
    st->rays += c->rays;
    st->estimates += c->estimates;
    st->skipped += c->skipped;
    st->terminated += c->terminated;
    st->fallbacks += c->fallbacks;
    st->candidates += c->candidates;
    st->neighbours += c->neighbours;
}

typedef struct gpu_poll_ctx {
    rsv_renderer *r;
    rsv_progress_fn progress;
    void *user;
} gpu_poll_ctx;

/* After each of the GPU's launches (the last one too, as the CPU reports its last tile):
 * the progress callback, then the cancel flag. */
static int gpu_poll(void *ctx, double fraction)
{
    gpu_poll_ctx *c = ctx;
    if (c->progress && c->progress(c->user, fraction))
        atomic_store(&c->r->cancel, 1);
    return atomic_load(&c->r->cancel);
}

void rsv__renderer_use_mask(rsv_renderer *r, int on)
{
    r->debug.mask = on;
    invalidate_view(r);
}


/* The ray mask of the current camera and skip flags; every tile live when turned off, and
 * where exact skipping is not used (the walk would not read it). Returns 1 if it was built
 * now, 0 if the one built before still holds. */
static int prepare_mask(rsv_renderer *r)
{
    if (r->mask_valid)
        return 0;
    if (r->debug.mask && r->p.skip == RSV_SKIP_EXACT && !r->field->params.leaf_mode)
        rsv__ray_mask_build(&r->mask, &r->mc, &r->cam);
    r->mask_valid = 1;
    return 1;
}

static rsv_status render_level_gpu(rsv_renderer *r, uint8_t *rgba, int stride, int skip_coarser,
                                   rsv_render_stats *stats, rsv_progress_fn progress, void *user)
{
    rsv__ray_counts cnt = {0};
    gpu_poll_ctx c = {r, progress, user};
    RSV__TRY(rsv__gpu_set_camera(r->gpu, &r->err, &r->cam));
    if (prepare_mask(r)) /* a new mask (after a new camera or setup) goes to the device */
        RSV__TRY(rsv__gpu_set_mask(r->gpu, &r->err, r->mask.live, r->mask.tiles_x,
                                   (size_t)r->mask.tiles_x * (size_t)r->mask.tiles_y));
    /* with a progress callback, the level stops after each launch to report (and see a
     * cancel); without, its launches run back to back and a cancel is seen at its end */
    rsv_status st = rsv__gpu_render_level(r->gpu, &r->err, rgba, r->p.width, r->p.height, stride,
                                          skip_coarser, &cnt, &stats->device_seconds,
                                          progress ? gpu_poll : NULL, &c);
    add_counts(stats, &cnt);
    if (st != RSV_OK && st != RSV_ERR_CANCELLED)
        return st; /* a device error stays one, whether or not a cancel came too */
    return st == RSV_ERR_CANCELLED || atomic_load(&r->cancel) ? RSV_ERR_CANCELLED : RSV_OK;
}

/* Casts the rays of the pixels (i, j) with i % stride == 0 and j % stride == 0, skipping
 * those of the coarser level (stride * 2) when `skip_coarser`; tiles claimed dynamically. */
static rsv_status render_level(rsv_renderer *r, uint8_t *rgba, int stride, int skip_coarser,
                               rsv_render_stats *stats, rsv_progress_fn progress, void *user)
{
    if (r->device.device == RSV_DEVICE_CUDA)
        return render_level_gpu(r, rgba, stride, skip_coarser, stats, progress, user);
    r->debug.lists_used = r->debug.lists_lut_used = 0;
    if (rsv__lists_usable(r, stride)) {
        rsv__ray_counts cnt = {0};
        const int lr = rsv__lists_render(r, rgba, stride, skip_coarser, &cnt, progress, user);
        if (lr < 0) { /* out of memory for the lists: their memory back, and the march */
            rsv__lists_free(r->lists);
            r->lists = NULL;
        }
        if (lr == 0) {
            r->debug.lists_used = 1;
            add_counts(stats, &cnt);
            return atomic_load(&r->cancel) ? RSV_ERR_CANCELLED : RSV_OK;
        }
        /* 1 or -1: this level is marched */
    }
    (void)prepare_mask(r);
    const int W = r->p.width, H = r->p.height, tile = TILE * stride;
    const int tiles_x = (W + tile - 1) / tile, tiles_y = (H + tile - 1) / tile;
    const long tiles = (long)tiles_x * tiles_y;
    const int threads = r->p.threads > 0 ? r->p.threads : omp_get_max_threads();
    long done = 0;
    /* per-thread counters, summed after the parallel region: no lock in the ray loop */
    rsv__ray_counts *mine_all = calloc((size_t)threads, sizeof *mine_all);
    RSV__FAIL_IF(!mine_all, &r->err, RSV_ERR_NOMEM, "out of memory for %d threads", threads);
#pragma omp parallel num_threads(threads)
    {
        rsv__scratch scratch = {0};
        rsv__ray_counts *mine_p = &mine_all[omp_get_thread_num()];
        rsv__ray_counts mine = {0};
#pragma omp for schedule(dynamic, 1)
        for (long t = 0; t < tiles; t++) {
            if (atomic_load_explicit(&r->cancel, memory_order_relaxed))
                continue;
            const int x0 = (int)(t % tiles_x) * tile, y0 = (int)(t / tiles_x) * tile;
            int px[WALKS][2], held = 0; /* pixels are marched WALKS at a time */
            for (int j = y0; j < y0 + tile && j < H; j += stride)
                for (int i = x0; i < x0 + tile && i < W; i += stride) {
                    if (skip_coarser && i % (2 * stride) == 0 && j % (2 * stride) == 0)
                        continue;
                    px[held][0] = i;
                    px[held][1] = j;
                    if (++held == WALKS) {
                        march_and_store(r, &scratch, WALKS, (const int(*)[2])px, rgba, &mine);
                        held = 0;
                    }
                }
            if (held) /* the tile's last few */
                march_and_store(r, &scratch, held, (const int(*)[2])px, rgba, &mine);
            if (progress) { /* one thread at a time, whichever finished the tile */
#pragma omp critical(rsv_progress)
                {
                    done++;
                    if (progress(user, (double)done / (double)tiles))
                        atomic_store(&r->cancel, 1);
                }
            }
        }
        mine.candidates += scratch.tested;
        mine.neighbours += scratch.within;
        rsv__scratch_free(&scratch);
        *mine_p = mine;
    }
    for (int t = 0; t < threads; t++)
        add_counts(stats, &mine_all[t]);
    free(mine_all);
    return atomic_load(&r->cancel) ? RSV_ERR_CANCELLED : RSV_OK;
}

rsv_status rsv_renderer_render(rsv_renderer *r, uint8_t *rgba, rsv_render_stats *stats,
                               rsv_progress_fn progress, void *user)
{
    rsv__error_clear(&r->err);
    RSV__TRY(check_ready(r));
    atomic_store(&r->cancel, 0);
    double t0 = rsv__now();
    rsv_render_stats st = {0};
    rsv_status s = render_level(r, rgba, 1, 0, &st, progress, user);
    st.seconds = rsv__now() - t0;
    st.levels = s == RSV_OK;
    if (stats)
        *stats = st;
    if (progress && s == RSV_OK)
        progress(user, 1.0);
    RSV__FAIL_IF(s == RSV_ERR_CANCELLED, &r->err, s, "the render was cancelled");
    return s;
}

/* Fills every pixel with the value of the computed pixel of its stride x stride block. */
static void fill_blocks(const uint8_t *exact, uint8_t *display, int W, int H, int stride)
{
    for (int j = 0; j < H; j++) {
        const uint32_t *src = (const uint32_t *)exact + (size_t)(j - j % stride) * (size_t)W;
        uint32_t *dst = (uint32_t *)display + (size_t)j * (size_t)W;
        for (int i = 0; i < W; i++)
            dst[i] = src[i - i % stride];
    }
}

rsv_status rsv_renderer_render_progressive(rsv_renderer *r, uint8_t *rgba, int coarsest,
                                           rsv_level_fn on_level, void *user,
                                           rsv_render_stats *stats)
{
    rsv__error_clear(&r->err);
    RSV__TRY(check_ready(r));
    RSV__FAIL_IF(coarsest < 1 || coarsest > 1024 || (coarsest & (coarsest - 1)), &r->err,
                 RSV_ERR_ARGUMENT, "the coarsest level stride %d is not a power of two up to 1024",
                 coarsest);
    atomic_store(&r->cancel, 0);
    const int W = r->p.width, H = r->p.height;
    uint8_t *display = malloc((size_t)W * (size_t)H * 4);
    RSV__FAIL_IF(!display, &r->err, RSV_ERR_NOMEM, "out of memory for a %dx%d image", W, H);
    double t0 = rsv__now();
    rsv_render_stats st = {0};
    rsv_status s = RSV_OK;
    int level = 0;
    for (int stride = coarsest; stride >= 1 && s == RSV_OK; stride /= 2, level++) {
        s = render_level(r, rgba, stride, stride != coarsest, &st, NULL, NULL);
        if (s != RSV_OK)
            break;
        st.levels = level + 1;
        if (on_level) {
            const uint8_t *shown = rgba;
            if (stride > 1) {
                fill_blocks(rgba, display, W, H, stride);
                shown = display;
            }
            if (on_level(user, level, stride, shown)) {
                s = RSV_ERR_CANCELLED;
                break;
            }
        }
    }
    free(display);
    st.seconds = rsv__now() - t0;
    if (stats)
        *stats = st;
    RSV__FAIL_IF(s == RSV_ERR_CANCELLED, &r->err, s, "the render was cancelled");
    return s;
}

/* ---- trace and output -------------------------------------------------------------------- */

typedef struct trace_out {
    FILE *f;
    const double *origin;
} trace_out;

static void trace_line(void *ctx, double t, const double q[3], double value, double s,
                       const double C[3], double A)
{
    trace_out *o = ctx;
    fprintf(o->f, "%.9g,%.9g,%.9g,%.9g,%.9g,%.6f,%.6f,%.6f,%.6f,%.6f\n", t, q[0] + o->origin[0],
            q[1] + o->origin[1], q[2] + o->origin[2], value, s, C[0], C[1], C[2], A);
}

rsv_status rsv_renderer_trace(rsv_renderer *r, int i, int j, const char *path)
{
    rsv__error_clear(&r->err);
    RSV__TRY(check_ready(r));
    RSV__FAIL_IF(i < 0 || j < 0 || i >= r->p.width || j >= r->p.height, &r->err, RSV_ERR_ARGUMENT,
                 "traced pixel %d,%d is outside the %dx%d image", i, j, r->p.width, r->p.height);
    char tmp[4200];
    RSV__TRY(rsv__temp_create(&r->err, path, tmp, sizeof tmp));
    FILE *f = fopen(tmp, "w");
    if (!f) {
        rsv__temp_discard(tmp);
        return rsv__fail(&r->err, RSV_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
    }
    fprintf(f, "t,x,y,z,value,s,r,g,b,a\n");
    trace_out o = {f, r->field->origin};
    rsv__scratch scratch = {0};
    rsv__ray_counts st = {0};
    double res[4];
    rsv__march(r, &scratch, i, j, res, &st, trace_line, &o);
    rsv__scratch_free(&scratch);
    if (ferror(f) | (fclose(f) != 0)) {
        rsv__temp_discard(tmp);
        return rsv__fail(&r->err, RSV_ERR_IO, "%s: writing failed (disk full?)", path);
    }
    return rsv__temp_commit(&r->err, tmp, path);
}

rsv_status rsv_renderer_write_png(rsv_renderer *r, const uint8_t *rgba, const char *path)
{
    rsv__error_clear(&r->err);
    RSV__FAIL_IF(!r->ready, &r->err, RSV_ERR_ARGUMENT, "the renderer is not set up");
    const int W = r->p.width, H = r->p.height;
    char *view = rsv__view_json(r, NULL, NULL, NULL);
    RSV__FAIL_IF(!view, &r->err, RSV_ERR_NOMEM, "out of memory for the view's JSON");
    const rsv__png_text text = {RSV__VIEW_KEY, view};
    rsv_status st = rsv__png_write(&r->err, path, W, H, r->p.transparent ? 4 : RSV__PNG_RGBX, rgba,
                                   (size_t)W * 4, &text);
    cJSON_free(view);
    return st;
}
