/* tile_parts.h — one tile's work in the image-order path: its rays, its lists (the samples
 * of each pixel, ordered by t), and each pixel's march over its list (exact skipping's
 * marks, the estimates, the compositing: ray/ and interp/estimate.h). TILE_PART functions
 * inlined into the tile function of the file that includes this one: tile.c (portable) and
 * tile_avx512.c (AVX-512F, with RSV__LISTS_AVX512 1: its vector kernels too). */
#ifndef RSV__LISTS_AVX512
#error "define RSV__LISTS_AVX512 (0 or 1) before including tile_parts.h"
#endif

#include "tile_build.h"
#include "tile_pixel.h"

/* Builds tile t's lists and renders its pixels. Returns build_tile's status, or -1 out of
 * memory for a pixel's marks. */
TILE_PART int tile_body(const rsv_renderer *r, const lists_samples *s, const tile_job *job, long t,
                        lists_tile *tb, rsv__ray_counts *mine)
{
    const lists_level *lv = job->lv;
    const int all = job->all, stride = lv->stride;
    const int tx = (int)(t % lv->tiles_x), ty = (int)(t / lv->tiles_x);
    const uint32_t *items = job->items + job->first[t];
    const int built = build_tile(r, s, lv, items, job->first[t + 1] - job->first[t], tx, ty,
                                 all ? INFINITY : job->clear, tb);
    if (built)
        return built;
    const int x0 = tx * LT, y0 = ty * LT;
    for (int j = y0; j < y0 + LT && j < lv->H; j++)
        for (int i = x0; i < x0 + LT && i < lv->W; i++) {
            if (job->skip_coarser && i % 2 == 0 && j % 2 == 0)
                continue;
            const int p = (j - y0) * LT + (i - x0);
            uint8_t *px = job->rgba +
                          4 * ((size_t)(j * stride) * (size_t)r->p.width + (size_t)(i * stride));
            mine->rays++;
            if (tb->npts[p] < 0) { /* the ray misses the bounds */
                memcpy(px, job->missed, 4);
                continue;
            }
            if (!all && tb->nbright[p] == 0) {
                /* no bright sample near the ray: every point is transparent */
                mine->skipped += (uint64_t)tb->npts[p];
                memcpy(px, job->dark, 4);
                continue;
            }
            double res[4];
            if (march_pixel(r, tb, p, all, job->clear, s->margin, job->simd, job->lut, res, mine))
                return -1;
            rsv__store_pixel(r->p.mode, r->p.transparent, r->p.background, res, px);
        }
    return 0;
}
