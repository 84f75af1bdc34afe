/* lists.c — the image-order path's render of one level (../ray_lists.h): when it is used,
 * the view's samples (kept until the camera changes), the tiles run on every thread, their
 * counters, and the buffers kept for the next view. */
#ifdef _OPENMP
#include <omp.h>
#endif

#include "lists.h"

void rsv__lists_free_tile(lists_tile *tb)
{
    if (!tb)
        return;
    free(tb->t);
    free(tb->h2);
    free(tb->v);
    free(tb->span);
    free(tb->diff);
    free(tb);
}

int rsv__lists_pay(double pixels, double chosen)
{
    return RSV__LISTS_PIXEL_SAMPLES * pixels >= chosen;
}

int rsv__lists_fit(double index_samples, double chosen)
{
    return 48 * chosen <= 16 * index_samples + 268435456.0;
}

int rsv__lists_usable(rsv_renderer *r, int stride)
{
    const rsv__interp *in = &r->field->in;
    if (r->debug.lists == 0 || !(in->method == RSV_INTERP_IDW && !in->anisotropic &&
                                 !in->leaf_mode && r->p.skip != RSV_SKIP_LEGACY))
        return 0;
    if (r->debug.lists == 1)
        return 1;
    /* the lists' cost grows with the samples they choose (each is chosen, sorted and binned),
     * the march's with the pixels: a small image, or a coarse level, marches (ray_lists.h) */
    const double w = (r->p.width + stride - 1) / stride, h = (r->p.height + stride - 1) / stride;
    const double n = (double)r->field->ix.n;
    if (rsv__lists_pay(w * h, n) && rsv__lists_fit(n, n))
        return 1; /* even were every sample chosen */
    size_t needed;
    return w * h >= RSV__LISTS_MIN_PIXELS && n <= RSV__LISTS_COUNT_SAMPLES * w * h &&
           rsv__lists_needed_count(r, &needed) == 0 && rsv__lists_pay(w * h, (double)needed) &&
           rsv__lists_fit(n, (double)needed);
}


/* ---- the image --------------------------------------------------------------------------- */

/* The lists of the current view, chosen anew when the cache is not valid. */
static int current_samples(rsv_renderer *r, int exact, double clear, int threads,
                           lists_samples **out)
{
    if (!r->lists) {
        r->lists = calloc(1, sizeof *r->lists);
        if (!r->lists)
            return -1;
    }
    if (!r->lists->valid && rsv__lists_choose(r, exact, clear, threads, r->lists) != 0) {
        r->lists->valid = 0;
        return -1;
    }
    *out = r->lists;
    return 0;
}

int rsv__lists_render(rsv_renderer *r, uint8_t *rgba, int stride, int skip_coarser,
                      rsv__ray_counts *cnt, rsv_progress_fn progress, void *user)
{
    const int exact = r->p.skip == RSV_SKIP_EXACT;
    const double clear = rsv__renderer_clear(r);
    /* every point is estimated without skipping, and where an estimate of 0 is visible */
    const int all = !exact || !(clear >= 0);
    const rsv__interp *in = &r->field->in;
    const int simd = in->simd == RSV__SIMD_AVX512 && rsv__idw_single_kind(in) != 0;
    const int threads = r->p.threads > 0 ? r->p.threads : omp_get_max_threads();
    lists_samples *s;
    if (current_samples(r, exact, clear, threads, &s))
        return -1;
    if (!s->usable)
        return 1;
    /* DVR's colours from a table within conventions §4's bound (RSV_TF_LUT=0: log and the TF, for
     * comparisons; out of memory for it, the same). Only with early termination at 0.99 or
     * later: where a ray's opacity lies within the table's error of the threshold it may end
     * a point earlier or later than with the exact colours, which changes its pixel by that
     * point's colour, at most 1 - threshold of full scale. */
    const rsv__tf_lut *lut = NULL;
    if (r->p.mode == RSV_MODE_DVR && r->comp.opacity_threshold >= 0.99 && r->debug.tf_lut &&
        rsv__tf_lut_prepare(&s->lut, &r->comp) == 0 && s->lut.ready)
        lut = &s->lut;
    lists_level lv = {stride,
                      (r->p.width + stride - 1) / stride,
                      (r->p.height + stride - 1) / stride,
                      0,
                      0,
                      1.0 / stride,
                      {0, 0, 0, 0}};
    lv.tiles_x = (lv.W + LT - 1) / LT;
    lv.tiles_y = (lv.H + LT - 1) / LT;
    rsv__lists_level_hits(r, &lv);
    const int b = rsv__lists_bin(s, threads, stride, lv.W, lv.H, lv.tiles_x, lv.tiles_y);
    if (b)
        return b;
    if (s->tiles_n < threads) { /* a tile's buffers for each thread, kept */
        lists_tile **t = realloc(s->tiles, (size_t)threads * sizeof *t);
        if (!t)
            return -1;
        for (int k = s->tiles_n; k < threads; k++)
            t[k] = NULL;
        s->tiles = t;
        s->tiles_n = threads;
    }
    for (int k = 0; k < threads; k++)
        if (!s->tiles[k] && !(s->tiles[k] = calloc(1, sizeof *s->tiles[k])))
            return -1;
    const long tiles = (long)lv.tiles_x * lv.tiles_y;
    /* the pixels of a ray that misses the bounds, and of one whose every point is skipped */
    tile_job job = {&lv, s->first, s->items, rgba, skip_coarser, all, simd, clear, lut, {0}, {0}};
    {
        const double none[4] = {0, 0, 0, 0};
        double res[4];
        rsv__ray_acc acc;
        rsv__ray_acc_init(&acc);
        uint64_t ignored = 0;
        rsv__ray_pass(&acc, &ignored, 1);
        rsv__ray_result(&r->comp, &acc, res);
        rsv__store_pixel(r->p.mode, r->p.transparent, r->p.background, none, job.missed);
        rsv__store_pixel(r->p.mode, r->p.transparent, r->p.background, res, job.dark);
    }
    rsv__ray_counts *counts = calloc((size_t)threads, sizeof *counts);
    atomic_int failed;
    atomic_init(&failed, counts == NULL);
    long done = 0;
#pragma omp parallel num_threads(threads) if (counts)
    {
        lists_tile *tb = s->tiles[omp_get_thread_num()];
        rsv__ray_counts mine = {0};
#pragma omp for schedule(dynamic, 1)
        for (long t = 0; t < tiles; t++) {
            if (atomic_load_explicit(&failed, memory_order_relaxed) ||
                atomic_load_explicit(&r->cancel, memory_order_relaxed))
                continue;
            const int built = t == 1 && r->debug.lists_fault
                                  ? (r->debug.lists_fault == 1 ? -1 : 1) /* (tests) */
                              :
#if RSV__HAVE_AVX512
                              in->simd == RSV__SIMD_AVX512
                                  ? rsv__lists_tile_avx512(r, s, &job, t, tb, &mine)
                                  :
#endif
                                  rsv__lists_tile_c(r, s, &job, t, tb, &mine);
            if (built) {
                atomic_store(&failed, built < 0 ? 1 : 2);
                continue;
            }
            if (progress) {
#pragma omp critical(rsv_progress)
                {
                    done++;
                    if (progress(user, (double)done / (double)tiles))
                        atomic_store(&r->cancel, 1);
                }
            }
        }
        if (counts)
            counts[omp_get_thread_num()] = mine;
    }
    const int f = atomic_load(&failed);
    for (int t = 0; !f && t < threads; t++)
        rsv__ray_counts_sum(cnt, &counts[t]);
    free(counts);
    /* a thread's tile buffers are kept for the next view, unless one hot tile made them big */
    for (int t = 0; t < s->tiles_n; t++) {
        const lists_tile *tb = s->tiles[t];
        if (tb && tb->cap * (sizeof *tb->t + sizeof *tb->h2 + sizeof *tb->v) +
                          tb->span_cap * sizeof *tb->span >
                      LISTS_KEEP_BYTES) {
            rsv__lists_free_tile(s->tiles[t]);
            s->tiles[t] = NULL;
        }
    }
    r->debug.lists_lut_used = f == 0 && lut != NULL;
    return f == 1 ? -1 : f == 2 ? 1 : 0;
}
