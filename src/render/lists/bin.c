/* bin.c — a level's tiles of the image-order path (lists.h): the pixels whose rays may meet
 * the bounds, and the tiles each chosen sample's disc touches. */
#ifdef _OPENMP
#include <omp.h>
#endif

#include "lists.h"

/* The level's pixels whose rays may meet the bounds: those within 2 pixels of the rectangle
 * that holds the projections of the bounds' corners, when all of them lie in front of the
 * eye (then the bounds' projection is their corners' convex hull, and a pixel whose ray
 * meets the bounds lies in it; 2 pixels are far beyond a rounding); else every pixel. */
void rsv__lists_level_hits(const rsv_renderer *r, lists_level *lv)
{
    lv->hit[0] = 0, lv->hit[1] = lv->W - 1, lv->hit[2] = 0, lv->hit[3] = lv->H - 1;
    double i0 = INFINITY, i1 = -INFINITY, j0 = INFINITY, j1 = -INFINITY;
    for (int c = 0; c < 8; c++) {
        double p[3];
        bounds_corner(r, c, p);
        double pi, pj;
        if (!rsv__camera_project(&r->cam, p, &pi, &pj) || !isfinite(pi) || !isfinite(pj))
            return;
        i0 = pi < i0 ? pi : i0;
        i1 = pi > i1 ? pi : i1;
        j0 = pj < j0 ? pj : j0;
        j1 = pj > j1 ? pj : j1;
    }
    const double a0 = floor((i0 - 2) * lv->inv), a1 = ceil((i1 + 2) * lv->inv);
    const double b0 = floor((j0 - 2) * lv->inv), b1 = ceil((j1 + 2) * lv->inv);
    lv->hit[0] = a0 > 0 ? (a0 < lv->W ? (int)a0 : lv->W) : 0;
    lv->hit[1] = a1 < lv->W - 1 ? (a1 >= -1 ? (int)a1 : -1) : lv->W - 1;
    lv->hit[2] = b0 > 0 ? (b0 < lv->H ? (int)b0 : lv->H) : 0;
    lv->hit[3] = b1 < lv->H - 1 ? (b1 >= -1 ? (int)b1 : -1) : lv->H - 1;
}

/* The tiles of the level's pixels (every stride-th of each row and column: level pixel (a,
 * b) is image pixel (a stride, b stride)) that sample k's disc touches: [box[0], box[1]] x
 * [box[2], box[3]] (box[0] > box[1]: none). */
static void tiles_of(const lists_sample *c, double inv, int W, int H, int tiles_x, int tiles_y,
                     int box[4])
{
    const double pi = c->pi, pj = c->pj, rp = c->rp; /* (in double, as build_tile) */
    const double i0 = (pi - rp) * inv, i1 = (pi + rp) * inv;
    const double j0 = (pj - rp) * inv, j1 = (pj + rp) * inv;
    if (!(i1 >= 0 && j1 >= 0 && i0 <= W - 1 && j0 <= H - 1)) {
        box[0] = 1, box[1] = 0, box[2] = 1, box[3] = 0;
        return;
    }
    box[0] = i0 <= 0 ? 0 : (int)i0 / LT;
    box[1] = i1 >= W - 1 ? tiles_x - 1 : (int)i1 / LT;
    box[2] = j0 <= 0 ? 0 : (int)j0 / LT;
    box[3] = j1 >= H - 1 ? tiles_y - 1 : (int)j1 / LT;
}

/* The tiles each sample's disc touches: tile t's samples are items[first[t] .. first[t +
 * 1]), in the samples' order. The threads take contiguous runs of samples and count into
 * their own rows of `per`, whose prefix over (tile, thread) places each thread's items of a
 * tile after those of the threads before it: the order is the samples'. Returns -1 out of
 * memory, 1 if the items are too many to count in 32 bits. */
int rsv__lists_bin(lists_samples *s, int threads, int stride, int W, int H, int tiles_x,
                   int tiles_y)
{
    const size_t tiles = (size_t)tiles_x * (size_t)tiles_y, n = s->n;
    const double inv = 1.0 / stride;
    if (grow(&s->first, &s->first_cap, tiles + 1, sizeof *s->first) ||
        grow(&s->per, &s->per_cap, (size_t)threads * tiles, sizeof *s->per))
        return -1;
    uint32_t *first = s->first, *per = s->per;
    memset(per, 0, (size_t)threads * tiles * sizeof *per);
    int status = 0;
    /* one region: its two loops' static schedules give each thread the same samples */
#pragma omp parallel num_threads(threads)
    {
        uint32_t *mine = per + (size_t)omp_get_thread_num() * tiles;
#pragma omp for schedule(static)
        for (size_t k = 0; k < n; k++) {
            int box[4];
            tiles_of(&s->sm[k], inv, W, H, tiles_x, tiles_y, box);
            for (int ty = box[2]; ty <= box[3]; ty++)
                for (int tx = box[0]; tx <= box[1]; tx++)
                    mine[(size_t)ty * (size_t)tiles_x + (size_t)tx]++;
        }
#pragma omp single
        {
            uint64_t total = 0;
            for (size_t t = 0; t < tiles && total < UINT32_MAX; t++) {
                first[t] = (uint32_t)total;
                for (int th = 0; th < threads; th++) {
                    const uint64_t c = per[(size_t)th * tiles + t];
                    per[(size_t)th * tiles + t] = (uint32_t)
                        total; /* where its items of tile t go */
                    total += c;
                }
            }
            if (total >= UINT32_MAX)
                status = 1; /* too many to count in 32 bits */
            else if (grow(&s->items, &s->items_cap, total ? total : 1, sizeof *s->items))
                status = -1;
            else
                first[tiles] = (uint32_t)total;
        } /* (a barrier: every thread sees status and the offsets) */
        if (status == 0) {
            uint32_t *items = s->items;
#pragma omp for schedule(static)
            for (size_t k = 0; k < n; k++) {
                int box[4];
                tiles_of(&s->sm[k], inv, W, H, tiles_x, tiles_y, box);
                for (int ty = box[2]; ty <= box[3]; ty++)
                    for (int tx = box[0]; tx <= box[1]; tx++)
                        items[mine[(size_t)ty * (size_t)tiles_x + (size_t)tx]++] = (uint32_t)k;
            }
        }
    }
    return status;
}
