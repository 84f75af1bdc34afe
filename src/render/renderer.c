/* renderer.c — a renderer's set-up (conventions §5-§6): its parameters checked, the camera,
 * the macrocells of exact empty-space skipping marked for the TF and mode, the device it
 * renders on; the ray trace and the PNG it writes. The rays and images: march.c. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <pthread.h>

#include "../analysis/analysis.h"
#include "../gpu/device_field.h"
#include "../gpu/gpu.h"
#include "../io/atomic_file.h"
#include "gpu_scene.h"
#include "png.h"
#include "ray_lists.h"
#include "renderer.h"
#include "view_json.h"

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

const char *const *rsv_render_mode_names(void)
{
    static const char *const names[] = {"dvr", "mip", "sum", NULL};
    return names;
}

const char *const *rsv_skip_method_names(void)
{
    static const char *const names[] = {"exact", "legacy", "none", NULL};
    return names;
}

double rsv_render_step(double step, double radius) { return step > 0 ? step : 0.5 * radius; }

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
    for (int tries = 0; v > 1 && rsv__tf_max_alpha(tf, 0, rsv__normalised(v, inv_log_max)) != 0;
         tries++)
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
        if (st == RSV_OK &&
            (r->p.device == RSV_DEVICE_CUDA || rsv__gpu_check(r, why, sizeof why))) {
            d->device = RSV_DEVICE_CUDA;
            rsv_cuda_available(d->name, sizeof d->name);
            rsv__gpu_samples_stats(samples, &d->upload_bytes, &d->upload_seconds);
            return RSV_OK;
        }
        if (st != RSV_OK)
            snprintf(why, sizeof why, "%s", r->err.message);
    }
    if (r->p.device == RSV_DEVICE_CUDA)
        return rsv__fail(&r->err,
                         st == RSV_ERR_NOMEM || st == RSV_ERR_DEVICE ? st : RSV_ERR_UNSUPPORTED,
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
    r->step = rsv_render_step(params->step, field->params.radius);
    double diagonal = 0;
    for (int a = 0; a < 3; a++)
        diagonal += (field->hi[a] - field->lo[a]) * (field->hi[a] - field->lo[a]);
    diagonal = sqrt(diagonal);
    RSV__FAIL_IF(diagonal / r->step > RSV__MAX_RAY_POINTS && params->step > 0, &r->err,
                 RSV_ERR_ARGUMENT,
                 "STEP_SIZE %g is too small for the data: %.3g points along the bounds' diagonal "
                 "(at most %.3g)",
                 r->step, diagonal / r->step, (double)RSV__MAX_RAY_POINTS);
    RSV__FAIL_IF(diagonal / r->step > RSV__MAX_RAY_POINTS, &r->err, RSV_ERR_ARGUMENT,
                 "the radius %g is too small for the data: its step (radius / 2 = %g) puts %.3g "
                 "points along the bounds' diagonal (at most %.3g; a radius of at least %.3g)",
                 field->params.radius, r->step, diagonal / r->step, (double)RSV__MAX_RAY_POINTS,
                 2 * diagonal / RSV__MAX_RAY_POINTS);
    r->inv_log_max = field->i_max > 1 ? 1 / log(field->i_max) : 0;
    r->comp = (rsv__compositing){(int)params->mode,
                                 params->skip == RSV_SKIP_LEGACY,
                                 params->opacity_threshold,
                                 params->step_factor,
                                 params->step_limit,
                                 tf->n,
                                 tf->x,
                                 (const double(*)[4])tf->rgba,
                                 r->inv_log_max,
                                 clear_intensity(tf, r->inv_log_max)};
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

rsv_status rsv_renderer_set_lattice(rsv_renderer *r, const double *ub)
{
    rsv__error_clear(&r->err);
    char why[160];
    RSV__FAIL_IF(ub && rsv_ub_check(ub, why, sizeof why) != RSV_OK, &r->err, RSV_ERR_ARGUMENT,
                 "lattice: %s", why);
    r->hkl = ub != NULL;
    r->hkl_field = 0;
    if (ub)
        memcpy(r->ub, ub, sizeof r->ub);
    if (ub && r->field) { /* the samples' box in h, k, l, for every annotated frame */
        const rsv__index *ix = &r->field->ix;
        rsv__hkl_bounds(r->ub, r->field->origin, ix->n, ix->x, ix->y, ix->z, r->hkl_lo, r->hkl_hi);
        r->hkl_field = r->field->id;
    }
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
        memcmp(rel, r->cam.eye, sizeof rel) == 0 &&
        memcmp(forward, r->forward, sizeof r->forward) == 0) {
        /* the view rsv_renderer_camera reports: kept as it is (normalising its unit forward
         * vector again could move it by an ulp), and computed anew at the next render */
        invalidate_view(r);
        return RSV_OK;
    }
    rsv__camera cam;
    RSV__FAIL_IF(!rsv__camera_init(&cam, rel, forward, fov_deg, r->p.width, r->p.height), &r->err,
                 RSV_ERR_ARGUMENT, "the forward vector is zero: the camera looks nowhere");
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
rsv_status rsv__renderer_check_ready(rsv_renderer *r)
{
    RSV__FAIL_IF(!r->ready, &r->err, RSV_ERR_ARGUMENT, "the renderer is not set up");
    RSV__FAIL_IF(r->field->id != r->mc_field, &r->err, RSV_ERR_ARGUMENT,
                 "the field was rebuilt after rsv_renderer_setup: set the renderer up again");
    return RSV_OK;
}

void rsv__renderer_use_mask(rsv_renderer *r, int on)
{
    r->debug.mask = on;
    invalidate_view(r);
}


/* The ray mask of the current camera and skip flags; every tile live when turned off, and
 * where exact skipping is not used (the walk would not read it). Returns 1 if it was built
 * now, 0 if the one built before still holds. */

/* ---- output ---------------------------------------------------------------------------- */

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
