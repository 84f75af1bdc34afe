/* march.c — the CPU's march and the images (conventions §5-§6): each ray stepped through the
 * lattice (ray/walk.h) with the field's estimate at every point, two rays a thread side by
 * side; a level of pixels in parallel tiles, from the image-order lists where they serve
 * (lists/) or from the GPU (gpu/); whole and progressive renders, cancellation. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../gpu/gpu.h"
#include "ray_lists.h"
#include "renderer.h"

#define TILE 16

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
    RSV__TRY(rsv__renderer_check_ready(r));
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
    RSV__TRY(rsv__renderer_check_ready(r));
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
