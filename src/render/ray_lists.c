/* ray_lists.c — the CPU's image-order path for IDW renders (ray_lists.h). */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "ray_lists.h"
#include "tf_lut.h"

#if RSV__HAVE_AVX512
#include <immintrin.h>
#endif

#define LT 24 /* pixels a side of a tile: its lists are built and used by one thread (bench/RESULTS:
               24 against 16 and 32, film and the Au(111) close-up) */
#define LANES RSV__IDW_LANES /* the estimate's sums, kept per lane (estimate.h) */
#define MAX_BUCKETS ((size_t)1 << 26)
/* the parts of a tile's work, inlined into tile_c and tile_avx512 (compiled twice) */
#define TILE_PART static inline __attribute__((always_inline))
#define LISTS_KEEP_BYTES ((size_t)64 << 20) /* a thread's tile buffers kept between views */

/* The samples a render can need, in order of their distance from the eye (by buckets of
 * r / 8), with the disc (centre pi, pj, radius rp, in pixels) that holds every pixel whose
 * ray passes within r of them: the cache of one camera and marking. 32 bytes: the sort
 * scatters them, and the tiles read them in no order. */
typedef struct lists_sample {
    float x, y, z, v; /* the index's (the fill takes x - eye in double, as choose does) */
    float pi, pj, rp; /* the disc, rp widened past the roundings to float (rsv__lists_disc_float) */
    float pad;
} lists_sample;
_Static_assert(sizeof(lists_sample) == 32, "a sample of the lists is 32 bytes");

struct lists_tile;

/* The renderer's cache: the samples of the current view, and the memory of its renders,
 * kept from one to the next (grow only: a view's first touch of megabytes costs page
 * faults, and the viewer renders views one after another). */
struct rsv__lists {
    int valid;   /* for the renderer's current camera, set-up and marking */
    int usable;  /* 0: this view needs the march (see choose) */
    size_t n;
    lists_sample *sm;
    double margin; /* the eye distance's bucket plus the most a ray's t can fall below it */
    size_t sm_cap, rho_cap, bucket_cap, first_cap, per_cap, items_cap;
    double *rho;            /* choose: each index sample's eye distance */
    unsigned char *needed;  /* exact skipping: the index samples an estimate may need (needed_samples) */
    size_t needed_cap;
    uint64_t needed_marking; /* the renderer's marking they are for (0: none yet) */
    uint32_t *bucket_first; /* choose: the counting sort's offsets */
    uint32_t *first, *items; /* bin: the tiles' samples */
    uint32_t *per;          /* bin: the threads' counts, then offsets */
    struct lists_tile **tiles; /* a tile's lists, one a thread */
    int tiles_n;
    rsv__tf_lut lut; /* DVR's colours of estimates (kept while the TF and I_max are) */
};
typedef struct rsv__lists lists_samples;

/* Makes *p hold at least `need` elements of `size` bytes, its capacity doubled from 1024 as
 * needed: the contents kept (realloc), or, `aligned`, not kept and at a 64-byte boundary (a
 * tile's lists, built anew each tile). Returns -1 out of memory. */
static int grow_as(void *p, size_t *cap, size_t need, size_t size, int aligned)
{
    if (need <= *cap)
        return 0;
    size_t c = *cap ? *cap : 1024;
    while (c < need)
        c *= 2;
    void *q;
    if (aligned) {
        free(*(void **)p);
        *(void **)p = NULL;
        *cap = 0;
        q = aligned_alloc(64, (c * size + 63) & ~(size_t)63);
    } else {
        q = realloc(*(void **)p, c * size);
    }
    if (!q)
        return -1;
    *(void **)p = q;
    *cap = c;
    return 0;
}

static int grow(void *p, size_t *cap, size_t need, size_t size) { return grow_as(p, cap, need, size, 0); }
static int grow_aligned(void *p, size_t *cap, size_t need, size_t size) { return grow_as(p, cap, need, size, 1); }

/* A level of the image: its pixels (a, b) are the image's (a stride, b stride), W x H of
 * them, in tiles of LT x LT. */
typedef struct lists_level {
    int stride, W, H, tiles_x, tiles_y;
    double inv; /* 1 / stride */
    int hit[4]; /* [hit[0], hit[1]] x [hit[2], hit[3]]: the level's pixels whose rays may meet
                   the bounds (those outside miss them) */
} lists_level;

/* Corner c (0 .. 7: bit a set, the upper bound along axis a) of the renderer's bounds. */
static inline void bounds_corner(const rsv_renderer *r, int c, double p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = c >> a & 1 ? r->hi[a] : r->lo[a];
}

/* The level's pixels whose rays may meet the bounds: those within 2 pixels of the rectangle
 * that holds the projections of the bounds' corners, when all of them lie in front of the
 * eye (then the bounds' projection is their corners' convex hull, and a pixel whose ray
 * meets the bounds lies in it; 2 pixels are far beyond a rounding); else every pixel. */
static void level_hits(const rsv_renderer *r, lists_level *lv)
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

/* A row of a sample's disc within a tile: pixels a .. b of row j (from the tile's corner),
 * and the sample k, in one word (one store in the counting pass): k | j << 32 | a << 40 | b
 * << 48. */
typedef uint64_t disc_span;
#define SPAN(k, j, a, b) ((uint64_t)(k) | (uint64_t)(j) << 32 | (uint64_t)(a) << 40 | (uint64_t)(b) << 48)
#define SPAN_K(s) ((uint32_t)(s))
#define SPAN_J(s) ((int)((s) >> 32 & 0xFF))
#define SPAN_A(s) ((int)((s) >> 40 & 0xFF))
#define SPAN_B(s) ((int)((s) >> 48 & 0xFF))
_Static_assert(LT <= 255, "a disc span's row and columns take 8 bits");

/* One tile's lists: pixel p's entries are start[p] .. fill[p] of t (the sample's parameter
 * along the pixel's ray), h2 (the square of its distance from the ray) and v. */
struct lists_tile {
    double dx[LT * LT], dy[LT * LT], dz[LT * LT]; /* the pixels' ray directions */
    double t0[LT * LT];   /* where each pixel's ray enters the bounds (rsv__ray_begin) */
    int32_t npts[LT * LT]; /* its lattice points (rsv__ray_end), -1 if it misses them */
    uint32_t start[LT * LT + 1], fill[LT * LT];
    int32_t rows[LT][LT + 1]; /* build_tile's counts, as differences */
    uint32_t nbright[LT * LT]; /* the entries of each list above `clear` */
    size_t cap, h2_cap, v_cap;
    double *t, *h2;
    float *v;
    size_t span_cap;
    disc_span *span;
    size_t diff_cap;
    int32_t *diff; /* per lattice point of the pixel's ray: where runs of points to estimate
                      begin and end (mark_needed); zero between pixels */
};
typedef struct lists_tile lists_tile;

static void free_tile(lists_tile *tb)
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

int rsv__lists_usable(const rsv_renderer *r, int stride)
{
    const rsv__interp *in = &r->field->in;
    if (r->lists_mode == 0 || !(in->method == RSV_INTERP_IDW && !in->anisotropic && !in->leaf_mode &&
                                r->p.skip != RSV_SKIP_LEGACY))
        return 0;
    const char *env = getenv("RSV_LISTS"); /* comparisons: 0 marches always, 1 lists always */
    if (r->lists_mode == 2 || (env && env[0] == '1'))
        return 1;
    if (env && env[0] == '0')
        return 0;
    /* a small image, or a coarse level, marches: the lists' cost grows with the samples (each
     * is chosen, sorted and binned), the march's with the pixels (film, 244 k samples: the
     * lists take 15 ms at 128^2, the march 5; at 512^2 50 and 61) */
    const double w = (r->p.width + stride - 1) / stride, h = (r->p.height + stride - 1) / stride;
    return 2 * w * h >= (double)r->field->ix.n;
}

/* ---- the samples ------------------------------------------------------------------------- */

/* The disc of pixels whose rays pass within r of the point w (relative to the eye, at least
 * 4 r in front of it). A ray within r of w makes an angle below a = asin(r / |w|) with it;
 * the image plane stretches arcs by at most 1 + |T|^2 at a point T of it, so the pixel
 * centres lie within R of w's projection P wherever tan(a) (1 + (|P| + R)^2) <= R. Returns
 * 0 where no such R < 1 is found (a very wide view: the caller marches instead). */
int rsv__lists_footprint(const rsv__camera *c, const double w[3], double r, double *pi, double *pj,
                         double *rp)
{
    const double z = rsv__dot(w, c->f), n2 = rsv__dot(w, w);
    if (!(z > 0) || !(n2 > r * r))
        return 0;
    const double x = rsv__dot(w, c->r) / z, y = rsv__dot(w, c->u) / z;
    const double ta = r / sqrt(n2 - r * r), p = sqrt(x * x + y * y);
    /* from below towards the least fixed point; R (1.001) holds once it bounds itself (a
     * super-solution lies at or above the fixed point), after 1 or 2 steps but in very wide
     * views */
    double R = ta * (1 + p * p), bound = INFINITY;
    for (int it = 0; it < 8; it++) {
        R = ta * (1 + (p + R) * (p + R));
        const double Rs = 1.001 * R;
        if (ta * (1 + (p + Rs) * (p + Rs)) <= Rs) {
            bound = Rs;
            break;
        }
    }
    R = bound;
    if (!(R < 1))
        return 0;
    const double scale = 0.5 * c->height / c->tan_half; /* pixels a unit of the image plane */
    *pi = (x / (c->aspect * c->tan_half) + 1.0) * 0.5 * c->width - 0.5;
    *pj = (1.0 - y / c->tan_half) * 0.5 * c->height - 0.5;
    *rp = R * scale + 0.01 + 1e-9 * (c->width + c->height);
    return 1;
}

void rsv__lists_free(struct rsv__lists *l)
{
    if (!l)
        return;
    free(l->sm);
    free(l->rho);
    free(l->needed);
    free(l->bucket_first);
    free(l->first);
    free(l->items);
    free(l->per);
    for (int t = 0; t < l->tiles_n; t++)
        free_tile(l->tiles[t]);
    free(l->tiles);
    rsv__tf_lut_free(&l->lut);
    free(l);
}

void rsv__lists_invalidate(struct rsv__lists *l)
{
    if (l)
        l->valid = 0;
}

/* 1 if the sample at p may lie in a macrocell next to one that is not skippable (an
 * estimated point's cell is not: its neighbours lie within r of it, so in that cell or the
 * next). The cells of p widened by a rounding's worth are looked at: the macrocells' own
 * look-ups round their way. */
static int near_live(const rsv__macrocells *mc, const double p[3])
{
    int c0[3], c1[3];
    const double pad = 1e-9 * mc->size;
    for (int a = 0; a < 3; a++) {
        const double v0 = (p[a] - pad - mc->lo[a]) * mc->inv_size,
                     v1 = (p[a] + pad - mc->lo[a]) * mc->inv_size;
        if (!(v0 >= 0) || !(v1 < mc->dims[a]))
            return 1; /* at the grid's edge (or beyond): kept */
        c0[a] = (int)v0;
        c1[a] = (int)v1;
    }
    for (int z = c0[2]; z <= c1[2]; z++)
        for (int y = c0[1]; y <= c1[1]; y++)
            for (int x = c0[0]; x <= c1[0]; x++)
                if (mc->skip[((size_t)z * (size_t)mc->dims[1] + (size_t)y) * (size_t)mc->dims[0] +
                             (size_t)x] <= 1)
                    return 1;
    return 0;
}

/* (ray_lists.h) */
float rsv__lists_disc_float(double pi, double pj, double rp)
{
    return (float)(rp + 0x1p-20 * (rp + fabs(pi) + fabs(pj)));
}

/* (ray_lists.h) */
int rsv__lists_near_live(const rsv__macrocells *mc, const double p[3]) { return near_live(mc, p); }

/* needed_samples' probe: is a sample brighter than `clear` within r of q? */
typedef struct bright_probe {
    const rsv__index *ix;
    double q[3], r2, clear;
    int found;
} bright_probe;

static void bright_visit(void *ctx, size_t start, size_t count)
{
    bright_probe *b = ctx;
    const rsv__index *ix = b->ix;
    for (size_t i = start; i < start + count && !b->found; i++) {
        const double dx = (double)ix->x[i] - b->q[0], dy = (double)ix->y[i] - b->q[1],
                     dz = (double)ix->z[i] - b->q[2];
        b->found = ix->v[i] > b->clear && dx * dx + dy * dy + dz * dz < b->r2;
    }
}

/* Which index samples an estimate of exact skipping may need, for the renderer's marking and
 * clear >= 0: those near_live, and brighter than `clear` or within 2 r of one that is. (A
 * point is estimated only within r of a sample brighter than clear, give or take the marks'
 * margin, and its neighbours lie within r of it; 2 r is widened by 2e-6 r, far more than
 * that margin and the roundings while the eye lies within NEEDED_FAR r of the data: see
 * choose.) The others are chosen by no view of this marking. Kept across views (the cache's
 * `valid` is the view's) until the renderer's marking counter moves: the macrocells are
 * marked again whenever clear (rsv__renderer_clear: the mode, the TF's alphas, the field's
 * I_max) may have changed. Returns -1 out of memory. */
#define NEEDED_FAR 1e6
static int needed_samples(const rsv_renderer *r, double clear, int threads, lists_samples *s)
{
    if (r->lists_fault == 3) /* (tests: out of memory here) */
        return -1;
    if (s->needed_marking == r->marking)
        return 0;
    const rsv__index *ix = &r->field->ix;
    const size_t n = ix->n;
    if (grow(&s->needed, &s->needed_cap, n ? n : 1, sizeof *s->needed))
        return -1;
    const double reach = 2 * r->field->in.r * (1 + 1e-6);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 4096)
    for (size_t i = 0; i < n; i++) {
        const double p[3] = {ix->x[i], ix->y[i], ix->z[i]};
        int need = near_live(&r->mc, p);
        if (need && !(ix->v[i] > clear)) {
            bright_probe b = {ix, {p[0], p[1], p[2]}, reach * reach, clear, 0};
            rsv__index_candidates(ix, b.q, reach, bright_visit, &b);
            need = b.found;
        }
        s->needed[i] = (unsigned char)need;
    }
    s->needed_marking = r->marking;
    return 0;
}

/* (ray_lists.h) */
const unsigned char *rsv__lists_needed(const rsv_renderer *r)
{
    const lists_samples *s = r->lists;
    return s && s->needed && s->needed_marking == r->marking ? s->needed : NULL;
}

/* Chooses the samples of the current view (exact skipping: those needed_samples marks, or
 * near_live when clear < 0 or the eye is farther than NEEDED_FAR r from a corner of the
 * bounds; else all),
 * sorted by their distance from the eye into buckets of r / 8, with their discs. Returns -1
 * out of memory; else 0, with s->usable 0 where the march must render this view instead: a
 * sample within 4 r of the eye's plane (the lists assume t > 0 and a small margin; samples
 * that no ray passes within r of, outside the view, are left out), a view
 * too wide for the disc's bound, or discs holding more than LISTS_PAIRS entries a pixel
 * (the eye close to the data: the march is cheaper). */
#define LISTS_PAIRS 1024
static int choose(const rsv_renderer *r, int exact, double clear, int threads, lists_samples *s)
{
    const rsv__index *ix = &r->field->ix;
    const double *e = r->cam.eye, rad = r->field->in.r;
    const size_t n = ix->n;
    s->valid = 1;
    s->usable = 0;
    s->n = 0;
    /* the marks' margin grows with the distance along a ray (1e-14 of it): needed_samples'
     * reach spares 2e-6 r, so its samples are used while the data lie within NEEDED_FAR r */
    int needed = exact && clear >= 0;
    for (int c = 0; needed && c < 8; c++) {
        double p[3];
        bounds_corner(r, c, p);
        const double d[3] = {p[0] - e[0], p[1] - e[1], p[2] - e[2]};
        needed = rsv__dot(d, d) <= NEEDED_FAR * NEEDED_FAR * rad * rad;
    }
    if (grow(&s->rho, &s->rho_cap, n ? n : 1, sizeof *s->rho) ||
        (needed && needed_samples(r, clear, threads, s)))
        return -1;
    double *rho = s->rho; /* -1: not chosen */
    double lo = INFINITY, hi = 0;
    size_t count = 0;
    int close = 0;
    /* the half angle of a cone around f that holds every pixel's ray (the image's corners) */
    const double th = atan(r->cam.tan_half * sqrt(r->cam.aspect * r->cam.aspect + 1)) + 1e-9;
    const double cos_th = cos(th), sin_th = sin(th);
#pragma omp parallel for num_threads(threads) reduction(min : lo) reduction(max : hi) \
    reduction(+ : count) reduction(| : close) schedule(static)
    for (size_t i = 0; i < n; i++) {
        const double p[3] = {ix->x[i], ix->y[i], ix->z[i]};
        if (exact && !(needed ? s->needed[i] : near_live(&r->mc, p))) {
            rho[i] = -1;
            continue;
        }
        const double w[3] = {p[0] - e[0], p[1] - e[1], p[2] - e[2]}, z = rsv__dot(w, r->cam.f);
        const double w2 = rsv__dot(w, w);
        /* outside the cone around f that holds every ray (half angle th) widened by the angle
         * a = asin(r / |w|) under which the sample's r-ball is seen: farther than r from
         * every ray (angle(w, f) > th + a, as cosines; behind the eye included) */
        if (w2 > rad * rad && z < cos_th * sqrt(w2 - rad * rad) - sin_th * rad - 1e-9 * sqrt(w2)) {
            rho[i] = -1;
            continue;
        }
        rho[i] = sqrt(w2);
        close |= !(z >= 4 * rad);
        lo = rho[i] < lo ? rho[i] : lo;
        hi = rho[i] > hi ? rho[i] : hi;
        count++;
    }
    const double bucket = 0.125 * rad;
    const size_t buckets = count ? (size_t)((hi - lo) / bucket) + 2 : 1;
    if (close || buckets > MAX_BUCKETS || count > UINT32_MAX)
        return 0; /* usable = 0 */
    s->margin = bucket + (count ? rad * rad / lo : 0);
    /* a counting sort by bucket, stable (the index order within one): the threads count
     * their runs of samples into their own rows, whose prefix over (bucket, thread) places
     * each thread's samples of a bucket after those of the threads before it (one region:
     * the two loops' static schedules give each thread the same samples) */
    const int sorters = (double)buckets * threads <= (double)(1u << 22) ? threads : 1;
    if (grow(&s->bucket_first, &s->bucket_cap, (size_t)sorters * buckets, sizeof *s->bucket_first) ||
        grow(&s->sm, &s->sm_cap, count ? count : 1, sizeof *s->sm))
        return -1;
    uint32_t *per = s->bucket_first;
    memset(per, 0, (size_t)sorters * buckets * sizeof *per);
    int wide = 0;
    double pairs = 0;
#pragma omp parallel num_threads(sorters) reduction(| : wide) reduction(+ : pairs)
    {
        uint32_t *mine = per + (size_t)omp_get_thread_num() * buckets;
#pragma omp for schedule(static)
        for (size_t i = 0; i < n; i++)
            if (rho[i] >= 0)
                mine[(size_t)((rho[i] - lo) / bucket)]++;
#pragma omp single
        {
            uint32_t at = 0;
            for (size_t b = 0; b < buckets; b++)
                for (int th = 0; th < sorters; th++) {
                    const uint32_t c = per[(size_t)th * buckets + b];
                    per[(size_t)th * buckets + b] = at;
                    at += c;
                }
        }
#pragma omp for schedule(static)
        for (size_t i = 0; i < n; i++) {
            if (!(rho[i] >= 0))
                continue;
            lists_sample *c = &s->sm[mine[(size_t)((rho[i] - lo) / bucket)]++];
            const double w[3] = {ix->x[i] - e[0], ix->y[i] - e[1], ix->z[i] - e[2]};
            double pi, pj, rp;
            wide |= !rsv__lists_footprint(&r->cam, w, rad, &pi, &pj, &rp);
            *c = (lists_sample){ix->x[i], ix->y[i], ix->z[i], ix->v[i], (float)pi, (float)pj,
                                rsv__lists_disc_float(pi, pj, rp), 0};
            pairs += rp * rp;
        }
    }
    s->n = count;
    s->usable = !wide && M_PI * pairs <= LISTS_PAIRS * (double)r->p.width * (double)r->p.height + 1e6;
    return 0;
}

/* The tiles of the level's pixels (every stride-th of each row and column: level pixel (a,
 * b) is image pixel (a stride, b stride)) that sample k's disc touches: [box[0], box[1]] x
 * [box[2], box[3]] (box[0] > box[1]: none). */
static void tiles_of(const lists_sample *c, double inv, int W, int H, int tiles_x, int tiles_y, int box[4])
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
static int bin(lists_samples *s, int threads, int stride, int W, int H, int tiles_x, int tiles_y)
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
                    per[(size_t)th * tiles + t] = (uint32_t)total; /* where its items of tile t go */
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

/* ---- one tile ---------------------------------------------------------------------------- */

/* floor and ceil of |x| < 2^31 by truncation (no SSE4.1 in the baseline, and no call) */
static inline int ifloor(double x)
{
    const int i = (int)x;
    return i - (x < i);
}
static inline int iceil(double x)
{
    const int i = (int)x;
    return i + (x > i);
}

/* The second pass of build_tile: each span's pixels get the sample in their lists when its
 * ray passes within r of it (h2 < r^2; t <= 0 would put it farther than |w| >= 4 r from the
 * ray's points), counted in nbright too when v > clear. */
TILE_PART void fill_pass(const lists_samples *s, lists_tile *tb, size_t spans, const double e[3], double r2,
                         double clear)
{
    const lists_sample *restrict sm = s->sm;
    double *restrict ot = tb->t, *restrict oh2 = tb->h2;
    float *restrict ov = tb->v;
    uint32_t *restrict fill = tb->fill, *restrict nbright = tb->nbright;
    for (size_t q = 0; q < spans; q++) {
        const disc_span sp = tb->span[q];
        const lists_sample *c = &sm[SPAN_K(sp)];
        const double w0 = c->x - e[0], w1 = c->y - e[1], w2 = c->z - e[2];
        const float v = c->v;
        const int row = SPAN_J(sp) * LT, b = SPAN_B(sp);
        const uint32_t bright = v > clear;
        for (int i = SPAN_A(sp); i <= b; i++) {
            const int p = row + i;
            const double d0 = tb->dx[p], d1 = tb->dy[p], d2 = tb->dz[p];
            const double t = w0 * d0 + w1 * d1 + w2 * d2;
            const double ex = w0 - t * d0, ey = w1 - t * d1, ez = w2 - t * d2;
            const double h2 = ex * ex + ey * ey + ez * ez;
            if (!(h2 < r2) || !(t > 0))
                continue;
            const uint32_t at = fill[p]++;
            ot[at] = t;
            oh2[at] = h2;
            ov[at] = v;
            nbright[p] += bright;
        }
    }
}


/* The ray of level pixel (i, j) (image pixel (i stride, j stride)) into the tile's slot p:
 * its direction, entry and lattice points, as rsv__ray_begin and rsv__ray_end give them. */
static void ray_c(const rsv_renderer *r, int stride, int i, int j, lists_tile *tb, int p)
{
    double d[3];
    rsv__ray ray;
    rsv__ray_dir(&r->cam, i * stride, j * stride, d);
    tb->dx[p] = d[0];
    tb->dy[p] = d[1];
    tb->dz[p] = d[2];
    if (!rsv__ray_begin_dir(d, r->cam.eye, r->lo, r->hi, r->step, &ray)) {
        tb->npts[p] = -1;
        return;
    }
    tb->t0[p] = ray.t0;
    tb->npts[p] = (int32_t)rsv__ray_end(&ray, 0, INFINITY);
}

#if RSV__HAVE_AVX512
/* ray_c for the 8 pixels (i .. i + 7, j), AVX-512F: the same operations lane by lane (the
 * ternaries of rsv__normalize and rsv__slab_inv as masked blends), so the same values; a
 * lane with a direction not finite or an axis it runs along (d = 0), or whose point count
 * needs more than 4 steps back, is done by ray_c. */
__attribute__((target("avx512f"))) static void rays_avx512(const rsv_renderer *r, int stride, int i,
                                                          int j, lists_tile *tb, int p)
{
    const rsv__camera *c = &r->cam;
    const __m512d ONE = _mm512_set1_pd(1.0), TWO = _mm512_set1_pd(2.0), ZERO = _mm512_setzero_pd();
    double cols[8];
    for (int l = 0; l < 8; l++)
        cols[l] = (i + l) * stride;
    const __m512d I = _mm512_loadu_pd(cols);
    /* x = (2 (i + 0.5) / W - 1) a, y = 1 - 2 (j + 0.5) / H */
    const __m512d twice = _mm512_mul_pd(TWO, _mm512_add_pd(I, _mm512_set1_pd(0.5)));
    const __m512d x = _mm512_mul_pd(_mm512_sub_pd(_mm512_div_pd(twice, _mm512_set1_pd(c->width)), ONE),
                                    _mm512_set1_pd(c->aspect));
    const double y = 1.0 - 2.0 * (j * stride + 0.5) / c->height;
    const __m512d Y = _mm512_set1_pd(y), TH = _mm512_set1_pd(c->tan_half);
    __m512d d[3];
    for (int a = 0; a < 3; a++)
        d[a] = _mm512_add_pd(_mm512_set1_pd(c->f[a]),
                             _mm512_mul_pd(TH, _mm512_add_pd(_mm512_mul_pd(x, _mm512_set1_pd(c->r[a])),
                                                             _mm512_mul_pd(Y, _mm512_set1_pd(c->u[a])))));
    /* rsv__normalize: by the largest component, then by the length */
    const __m512d a0 = _mm512_abs_pd(d[0]), a1 = _mm512_abs_pd(d[1]), a2 = _mm512_abs_pd(d[2]);
    __mmask8 odd = (__mmask8)~(_mm512_cmp_pd_mask(a0, _mm512_set1_pd(INFINITY), _CMP_LT_OQ) &
                              _mm512_cmp_pd_mask(a1, _mm512_set1_pd(INFINITY), _CMP_LT_OQ) &
                              _mm512_cmp_pd_mask(a2, _mm512_set1_pd(INFINITY), _CMP_LT_OQ));
    __m512d m = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a0, a1, _CMP_GT_OQ), a1, a0);
    m = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a2, m, _CMP_GT_OQ), m, a2);
    odd |= (__mmask8)~_mm512_cmp_pd_mask(m, ZERO, _CMP_GT_OQ);
    for (int a = 0; a < 3; a++)
        d[a] = _mm512_div_pd(d[a], m);
    const __m512d n = _mm512_sqrt_pd(
        _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(d[0], d[0]), _mm512_mul_pd(d[1], d[1])),
                      _mm512_mul_pd(d[2], d[2])));
    for (int a = 0; a < 3; a++)
        d[a] = _mm512_div_pd(d[a], n);
    _mm512_storeu_pd(tb->dx + p, d[0]);
    _mm512_storeu_pd(tb->dy + p, d[1]);
    _mm512_storeu_pd(tb->dz + p, d[2]);
    /* rsv__slab_inv against the bounds, from the eye */
    __m512d tn = _mm512_set1_pd(-INFINITY), tf = _mm512_set1_pd(INFINITY);
    for (int a = 0; a < 3; a++) {
        odd |= _mm512_cmp_pd_mask(d[a], ZERO, _CMP_EQ_OQ);
        const __m512d inv = _mm512_div_pd(ONE, d[a]), o = _mm512_set1_pd(c->eye[a]);
        __m512d ta = _mm512_mul_pd(_mm512_sub_pd(_mm512_set1_pd(r->lo[a]), o), inv);
        __m512d tb2 = _mm512_mul_pd(_mm512_sub_pd(_mm512_set1_pd(r->hi[a]), o), inv);
        const __mmask8 swap = _mm512_cmp_pd_mask(ta, tb2, _CMP_GT_OQ);
        const __m512d lo = _mm512_mask_blend_pd(swap, ta, tb2), hi = _mm512_mask_blend_pd(swap, tb2, ta);
        tn = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(lo, tn, _CMP_GT_OQ), tn, lo);
        tf = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(hi, tf, _CMP_LT_OQ), tf, hi);
    }
    tn = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(tn, ZERO, _CMP_LT_OQ), tn, ZERO);
    const __mmask8 hit = _mm512_cmp_pd_mask(tn, tf, _CMP_LE_OQ);
    /* rsv__ray_end(ray, 0, INFINITY): from floor((t1 - t0) / step) + 2 back to the last point
     * with t0 + (k - 1) step <= t1 */
    const __m512d step = _mm512_set1_pd(r->step);
    __m512d k = _mm512_add_pd(_mm512_roundscale_pd(_mm512_div_pd(_mm512_sub_pd(tf, tn), step),
                                                   _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC),
                              TWO);
    __mmask8 back = hit;
    for (int it = 0; it < 4 && back; it++) {
        const __m512d last = _mm512_add_pd(tn, _mm512_mul_pd(_mm512_sub_pd(k, ONE), step));
        back &= _mm512_cmp_pd_mask(k, ZERO, _CMP_GT_OQ) & (__mmask8)~_mm512_cmp_pd_mask(last, tf, _CMP_LE_OQ);
        k = _mm512_mask_sub_pd(k, back, k, ONE);
    }
    if (back) { /* one more step back would be needed: recomputed below */
        const __m512d last = _mm512_add_pd(tn, _mm512_mul_pd(_mm512_sub_pd(k, ONE), step));
        odd |= hit & _mm512_cmp_pd_mask(k, ZERO, _CMP_GT_OQ) & (__mmask8)~_mm512_cmp_pd_mask(last, tf, _CMP_LE_OQ);
    }
    _mm512_storeu_pd(tb->t0 + p, tn);
    int32_t kk[8];
    _mm256_storeu_si256((__m256i *)kk, _mm512_cvttpd_epi32(k));
    for (int l = 0; l < 8; l++)
        tb->npts[p + l] = hit >> l & 1 ? kk[l] : -1;
    for (int l = 0; l < 8; l++)
        if (odd >> l & 1)
            ray_c(r, stride, i + l, j, tb, p + l);
}
#endif

/* The first pass of build_tile: the rows of each item's disc within the tile (x0 .. x1 - 1,
 * y0 .. y1 - 1) as spans, and the slots each pixel's list may need, counted as differences
 * along tb->rows. Returns the spans' number, SIZE_MAX out of memory. `round`: floor and
 * ceil as instructions (SSE4.1), else by truncation: the same integers. */
TILE_PART size_t count_pass(const lists_sample *restrict sm, const uint32_t *items, size_t count, double inv,
                            int x0, int x1, int y0, int y1, lists_tile *tb, int round)
{
#define FLOOR(x) (round ? (int)floor(x) : ifloor(x))
#define CEIL(x) (round ? (int)ceil(x) : iceil(x))
    size_t spans = 0;
    for (size_t q = 0; q < count; q++) {
        const uint32_t k = items[q];
        if (q + 16 < count) /* the items are scattered over the samples: fetched ahead */
            __builtin_prefetch(&sm[items[q + 16]]);
        const double c = sm[k].pj * inv, rad = sm[k].rp * inv, rr = rad * rad, ci = sm[k].pi * inv;
        int j0 = CEIL(c - rad), j1 = FLOOR(c + rad);
        j0 = j0 < y0 ? y0 : j0;
        j1 = j1 > y1 - 1 ? y1 - 1 : j1;
        if (j0 > j1)
            continue;
        if (grow(&tb->span, &tb->span_cap, spans + (size_t)(j1 - j0 + 1), sizeof *tb->span))
            return SIZE_MAX;
        for (int j = j0; j <= j1; j++) {
            const double dy = j - c, h = rr - dy * dy;
            if (!(h >= 0))
                continue;
            const double hw = sqrt(h);
            int a = CEIL(ci - hw), b = FLOOR(ci + hw);
            a = a < x0 ? x0 : a;
            b = b > x1 - 1 ? x1 - 1 : b;
            if (a > b)
                continue;
            tb->span[spans++] = SPAN(k, j - y0, a - x0, b - x0);
            /* counted as differences along the row: + 1 at a, - 1 after b */
            int32_t *row = tb->rows[j - y0];
            row[a - x0]++;
            row[b - x0 + 1]--;
        }
    }
    return spans;
#undef FLOOR
#undef CEIL
}

/* Builds the lists of tile (tx, ty) from its samples items[0 .. count). Returns -1 out of
 * memory, 1 if they would hold more than LISTS_TILE_MAX entries (the view is marched). */
#define LISTS_TILE_MAX ((uint64_t)1 << 27) /* ~2.7 GB of a thread's lists */
TILE_PART int build_tile(const rsv_renderer *r, const lists_samples *s, const lists_level *lv,
                         const uint32_t *items, size_t count, int tx, int ty, double clear, int simd,
                         lists_tile *tb)
{
    const int x0 = tx * LT, y0 = ty * LT;
    const int x1 = x0 + LT < lv->W ? x0 + LT : lv->W;
    const int y1 = y0 + LT < lv->H ? y0 + LT : lv->H;
    const double r2 = r->field->in.r2, inv = lv->inv;
    const lists_sample *restrict sm = s->sm;
    uint32_t *restrict start = tb->start;
    if (count > LISTS_TILE_MAX) /* (so that no pixel's count below can overflow either) */
        return 1;
    if (count == 0 && (x1 - 1 < lv->hit[0] || x0 > lv->hit[1] || y1 - 1 < lv->hit[2] || y0 > lv->hit[3])) {
        /* no sample, and every ray misses the bounds (level_hits): no list, no ray */
        for (int p = 0; p < LT * LT; p++)
            tb->npts[p] = -1;
        return 0;
    }
    memset(tb->rows, 0, sizeof tb->rows);
    memset(tb->nbright, 0, sizeof tb->nbright);
    start[0] = 0;
    /* the discs' rows within the tile, and the slots each pixel's list may need (floor and
     * ceil as instructions in tile_avx512) */
    const size_t spans = count_pass(sm, items, count, inv, x0, x1, y0, y1, tb, simd);
    if (spans == SIZE_MAX)
        return -1;
    /* the rows' differences into counts (start[p + 1]: pixel p's), then into offsets */
    for (int j = 0; j < LT; j++) {
        int32_t c = 0;
        for (int i = 0; i < LT; i++) {
            c += tb->rows[j][i];
            start[j * LT + i + 1] = (uint32_t)c;
        }
    }
    uint64_t sum = 0; /* (in 64 bits: a tile's lists are capped below) */
    for (int p = 0; p < LT * LT; p++) { /* each list starts at a whole vector (LANES) */
        sum += ((uint64_t)start[p + 1] + LANES - 1) & ~(uint64_t)(LANES - 1);
        start[p + 1] = (uint32_t)sum;
    }
    if (sum > LISTS_TILE_MAX)
        return 1;
    const size_t need = start[LT * LT];
    if (grow_aligned(&tb->t, &tb->cap, need, sizeof *tb->t) ||
        grow_aligned(&tb->h2, &tb->h2_cap, need, sizeof *tb->h2) ||
        grow_aligned(&tb->v, &tb->v_cap, need, sizeof *tb->v))
        return -1;
    memcpy(tb->fill, start, sizeof tb->fill);
    for (int j = y0; j < y1; j++) {
        int i = x0;
#if RSV__HAVE_AVX512
        if (simd)
            for (; i + 8 <= x1; i += 8)
                rays_avx512(r, lv->stride, i, j, tb, (j - y0) * LT + (i - x0));
#endif
        for (; i < x1; i++)
            ray_c(r, lv->stride, i, j, tb, (j - y0) * LT + (i - x0));
    }
    fill_pass(s, tb, spans, r->cam.eye, r2, clear);
    /* each list's last vector completed with entries no point is near (t = +inf), so that
     * the windows load whole vectors */
    for (int p = 0; p < LT * LT; p++)
        for (uint32_t q = tb->fill[p]; q & (LANES - 1); q++) {
            tb->t[q] = INFINITY;
            tb->h2[q] = 0;
            tb->v[q] = 0;
        }
    return 0;
}

/* ---- one pixel --------------------------------------------------------------------------- */

/* What one estimate needs of the pixel's list and the field. */
typedef struct window {
    const double *t, *h2;
    const float *v;
    size_t first, lo, end; /* the list, and its entries not yet passed by: [lo, end) */
    double r, r2, margin;
    int power_kind; /* rsv__idw_single_kind */
    double power;
} window;

/* The first entry to test for the point at t, in whole vectors of LANES from the list's
 * first entry, so that entry i always sums in lane (i - first) % LANES and the estimate does
 * not depend on which points came before. The entries before lo (or at or below t - r: lo
 * moves past them) are neighbours of no point from here on; those the first vector holds
 * below lo are tested and fail. The scan ends before the first vector whose first entry
 * lies at or beyond t + r + margin: no entry after it lies within r. */
static inline size_t window_start(window *wn, double t)
{
    size_t k = wn->lo;
    while (k < wn->end && wn->t[k] <= t - wn->r)
        k++;
    wn->lo = k;
    return wn->first + ((k - wn->first) & ~(size_t)(LANES - 1));
}

/* The estimate at ray parameter t, portable C. */
static double estimate_c(window *wn, double t, uint32_t *nb, uint64_t *tested)
{
    const size_t k0 = window_start(wn, t);
    const double stop = t + wn->r + wn->margin;
    rsv__idw_lanes a = {{0}, {0}, 0, 0, 0};
    size_t base = k0;
    for (; base < wn->end && wn->t[base] < stop; base += LANES) {
        /* the lanes within r gathered without a branch (about half are), then weighted */
        double d2s[LANES];
        int near[LANES], m = 0;
        const int lanes = wn->end - base < LANES ? (int)(wn->end - base) : LANES;
        for (int l = 0; l < lanes; l++) {
            const double dt = wn->t[base + (size_t)l] - t;
            d2s[l] = wn->h2[base + (size_t)l] + dt * dt;
            near[m] = l;
            m += d2s[l] < wn->r2;
        }
        a.count += (uint32_t)m;
        for (int n = 0; n < m; n++) {
            const int l = near[n];
            const float v = wn->v[base + (size_t)l];
            if (d2s[l] == 0) { /* rare */
                a.zeros++;
                a.sz += v;
                continue;
            }
            const double w = rsv__idw_weight_single(wn->power_kind, wn->power, d2s[l]);
            a.sw[l] += w;
            a.swv[l] += w * (double)v;
        }
    }
    *tested += (base < wn->end ? base : wn->end) - k0;
    *nb = a.count;
    return rsv__idw_lanes_value(&a);
}

#if RSV__HAVE_AVX512
/* estimate_c, LANES entries a vector (AVX-512F): the same operations lane by lane, so the
 * same sums bit for bit. Powers 1 and 2 only (the others use estimate_c). */
__attribute__((target("avx512f"))) static double estimate_avx512(window *wn, double t, uint32_t *nb,
                                                                 uint64_t *tested)
{
    const size_t k0 = window_start(wn, t), end = wn->end;
    const double *restrict ts = wn->t, *restrict h2s = wn->h2;
    const float *restrict vs = wn->v;
    const int power_kind = wn->power_kind;
    const double stop = t + wn->r + wn->margin;
    const __m512d T = _mm512_set1_pd(t), R2 = _mm512_set1_pd(wn->r2), Z = _mm512_setzero_pd();
    const __m256 ONE = _mm256_set1_ps(1.0f), TINY = _mm256_set1_ps(FLT_MIN);
    __m512d sw = Z, swv = Z;
    rsv__idw_lanes a = {{0}, {0}, 0, 0, 0};
    size_t base = k0;
    /* whole vectors, aligned (build_tile completes the list's last one with t = +inf); no
     * branch on a vector with no lane within r (a mispredicted one costs more than its
     * weights) */
    const size_t end8 = (end + LANES - 1) & ~(size_t)(LANES - 1);
    for (; base < end8 && ts[base] < stop; base += LANES) {
        const __m512d dt = _mm512_sub_pd(_mm512_load_pd(ts + base), T);
        const __m512d d2 = _mm512_add_pd(_mm512_load_pd(h2s + base), _mm512_mul_pd(dt, dt));
        const __mmask8 in = _mm512_cmp_pd_mask(d2, R2, _CMP_LT_OQ);
        const __mmask8 zero = _mm512_mask_cmp_pd_mask(in, d2, Z, _CMP_EQ_OQ);
        a.count += (uint32_t)__builtin_popcount(in);
        if (__builtin_expect(zero != 0, 0)) /* a neighbour at distance 0: in order, as estimate_c */
            for (int l = 0; l < LANES; l++)
                if (zero >> l & 1) {
                    a.zeros++;
                    a.sz += vs[base + (size_t)l];
                }
        const __m256 f = _mm256_max_ps(_mm512_cvtpd_ps(d2), TINY);
        const __m256 w = power_kind == 1 ? _mm256_div_ps(ONE, _mm256_sqrt_ps(f)) : _mm256_div_ps(ONE, f);
        const __m512d wd = _mm512_cvtps_pd(w);
        const __m512d v = _mm512_cvtps_pd(_mm256_load_ps(vs + base));
        const __mmask8 add = in & (__mmask8)~zero;
        sw = _mm512_mask_add_pd(sw, add, sw, wd);
        swv = _mm512_mask_add_pd(swv, add, swv, _mm512_mul_pd(wd, v));
    }
    _mm512_storeu_pd(a.sw, sw);
    _mm512_storeu_pd(a.swv, swv);
    *tested += (base < end ? base : end) - k0;
    *nb = a.count;
    return rsv__idw_lanes_value(&a);
}
#endif

/* The t-intervals within r of the entries [0, n) of a list (t0 the ray's start) brighter
 * than `clear`, in their order: [lo[m], hi[m]] = t_s -+ (sqrt(r^2 - h2) + a margin far
 * beyond the estimate's own test's rounding). Returns m, their number; lo and hi have room
 * for n rounded up to a vector. */
#define MARK_CHUNK 64
static size_t bright_intervals_c(const double *ts, const double *h2, const float *v, size_t n, double clear,
                                 double r, double t0, double *lo, double *hi)
{
    const double r2 = r * r, m = 1e-9 * r;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) { /* every one written, those above clear kept */
        const double hw = sqrt(r2 - h2[i]) + m + 1e-14 * (fabs(ts[i]) + fabs(t0));
        lo[k] = ts[i] - hw;
        hi[k] = ts[i] + hw;
        k += v[i] > clear;
    }
    return k;
}

#if RSV__HAVE_AVX512
/* bright_intervals_c, 8 entries a vector: the same operations. */
__attribute__((target("avx512f"))) static size_t bright_intervals_avx512(const double *ts, const double *h2,
                                                                        const float *v, size_t n,
                                                                        double clear, double r,
                                                                        double t0, double *lo,
                                                                        double *hi)
{
    const __m512d R2 = _mm512_set1_pd(r * r), M = _mm512_set1_pd(1e-9 * r), E = _mm512_set1_pd(1e-14),
                  T0 = _mm512_set1_pd(fabs(t0)), C = _mm512_set1_pd(clear);
    size_t k = 0;
    for (size_t i = 0; i < n; i += 8) {
        const __mmask8 live = n - i >= 8 ? (__mmask8)0xFF : (__mmask8)((1u << (n - i)) - 1);
        const __m512d val = _mm512_cvtps_pd(_mm512_castps512_ps256(
            _mm512_maskz_loadu_ps((__mmask16)live, v + i)));
        const __mmask8 keep = _mm512_mask_cmp_pd_mask(live, val, C, _CMP_GT_OQ);
        if (!keep)
            continue;
        const __m512d t = _mm512_maskz_loadu_pd(keep, ts + i);
        const __m512d hw = _mm512_add_pd(
            _mm512_add_pd(_mm512_sqrt_pd(_mm512_sub_pd(R2, _mm512_maskz_loadu_pd(keep, h2 + i))), M),
            _mm512_mul_pd(E, _mm512_add_pd(_mm512_abs_pd(t), T0)));
        _mm512_storeu_pd(lo + k, _mm512_maskz_compress_pd(keep, _mm512_sub_pd(t, hw)));
        _mm512_storeu_pd(hi + k, _mm512_maskz_compress_pd(keep, _mm512_add_pd(t, hw)));
        k += (size_t)__builtin_popcount(keep);
    }
    return k;
}
#endif

/* Counts the lattice points of [a, b] (a t-interval) in diff[]: + 1 at the first, - 1 after
 * the last, and widens [*lo, *hi] to them. */
static inline void count_run(double a, double b, const rsv__ray *ray, int npts, int32_t *diff, int *lo,
                             int *hi)
{
    double x0 = (a - ray->t0) * ray->inv_step, x1 = (b - ray->t0) * ray->inv_step;
    x0 = x0 < 0 ? 0 : x0;
    x1 = x1 > npts - 1 ? npts - 1 : x1;
    x1 = x1 < -1 ? -1 : x1; /* (a sample behind the ray's start) */
    x0 = x0 > npts ? npts : x0;
    const int ka = iceil(x0), kb = ifloor(x1);
    if (ka > kb)
        return;
    diff[ka]++;
    diff[kb + 1]--;
    *lo = ka < *lo ? ka : *lo;
    *hi = kb > *hi ? kb : *hi;
}

/* Counts in diff[] where the runs of lattice points within r of a sample brighter than
 * `clear` begin (+1) and end (-1 after the last): the only points whose estimate can be above
 * it, as an IDW estimate is a weighted mean. A point k is within r of the sample (t_s, h2) if
 * |t_s - t_k| < sqrt(r^2 - h2); the interval is widened by a margin far beyond that and the
 * estimate's own test's rounding, so it holds every point the estimate finds the sample
 * near (and, but for a rounding's chance, no more). Overlapping intervals are merged (the
 * entries come nearly in order along the ray) and each union's points counted once: the
 * points of a union are those of its intervals. [*lo, *hi] gets the points counted (empty:
 * lo > hi). */
TILE_PART void mark_needed(const lists_tile *tb, int p, const rsv__ray *ray, int npts, double r, double clear,
                          int simd, int32_t *diff, int *lo, int *hi)
{
    double a = 1, b = 0; /* the union being merged (none while a > b) */
    double ilo[MARK_CHUNK + 8], ihi[MARK_CHUNK + 8]; /* (a vector's slack) */
    *lo = npts;
    *hi = -1;
    for (uint32_t q = tb->start[p]; q < tb->fill[p]; q += MARK_CHUNK) {
        const size_t n = tb->fill[p] - q < MARK_CHUNK ? tb->fill[p] - q : MARK_CHUNK;
        const size_t m =
#if RSV__HAVE_AVX512
            simd ? bright_intervals_avx512(tb->t + q, tb->h2 + q, tb->v + q, n, clear, r, ray->t0, ilo, ihi) :
#endif
                 bright_intervals_c(tb->t + q, tb->h2 + q, tb->v + q, n, clear, r, ray->t0, ilo, ihi);
        for (size_t i = 0; i < m; i++) {
            if (ilo[i] <= b && ihi[i] >= a) { /* overlaps: the usual case */
                a = ilo[i] < a ? ilo[i] : a;
                b = ihi[i] > b ? ihi[i] : b;
                continue;
            }
            if (a <= b)
                count_run(a, b, ray, npts, diff, lo, hi);
            a = ilo[i];
            b = ihi[i];
        }
    }
    (void)simd;
    if (a <= b)
        count_run(a, b, ray, npts, diff, lo, hi);
}

#define BATCH 8 /* march_pixel's estimates before their compositing */

/* Marches the ray of the tile's pixel p (which meets the bounds) over its list: out as
 * rsv__march's. Returns -1 out of memory. */
TILE_PART int march_pixel(const rsv_renderer *r, lists_tile *tb, int p, int all, double clear, double margin,
                          int simd, const rsv__tf_lut *lut, double out[4], rsv__ray_counts *st)
{
    const rsv__interp *in = &r->field->in;
    const rsv__compositing *comp = &r->comp;
    rsv__ray ray; /* what mark_needed and the points need of it */
    rsv__ray_acc acc;
    ray.t0 = tb->t0[p];
    ray.step = r->step;
    ray.inv_step = 1.0 / r->step;
    rsv__ray_acc_init(&acc);
    const int npts = tb->npts[p];
    window wn = {tb->t, tb->h2, tb->v, tb->start[p], tb->start[p], tb->fill[p], in->r, in->r2, margin,
                 rsv__idw_single_kind(in), in->power};
    int lo = 0, hi = npts - 1;
    if (!all) {
        if (tb->diff_cap < (size_t)npts + 2) { /* new counts start at zero */
            const size_t had = tb->diff_cap;
            if (grow(&tb->diff, &tb->diff_cap, (size_t)npts + 2, sizeof *tb->diff))
                return -1;
            memset(tb->diff + had, 0, (tb->diff_cap - had) * sizeof *tb->diff);
        }
        mark_needed(tb, p, &ray, npts, in->r, clear, in->simd == RSV__SIMD_AVX512, tb->diff, &lo, &hi);
    }
    int k = 0; /* the first point not yet passed */
    int ended = 0, depth = 0;
    /* the points to estimate, BATCH at a time, then composited in order: the estimates of a
     * batch overlap in the processor (each one's sums, division and colour no longer wait for
     * the one before); those after a ray's end are dropped uncounted */
    for (int a = lo; a <= hi && !ended;) {
        int at[BATCH], m = 0;
        double val[BATCH];
        uint32_t nb[BATCH];
        uint64_t tested[BATCH];
        for (; a <= hi && m < BATCH; a++) {
            if (!all && (depth += tb->diff[a]) <= 0)
                continue;
            tested[m] = 0;
            val[m] =
#if RSV__HAVE_AVX512
                simd ? estimate_avx512(&wn, ray.t0 + a * ray.step, &nb[m], &tested[m]) :
#endif
                     estimate_c(&wn, ray.t0 + a * ray.step, &nb[m], &tested[m]);
            at[m++] = a;
        }
        for (int q = 0; q < m && !ended; q++) {
            if (at[q] > k)
                rsv__ray_pass(&acc, &st->skipped, (uint64_t)(at[q] - k));
            st->estimates++;
            st->neighbours += nb[q];
            st->candidates += tested[q];
            k = at[q] + 1;
            if ((lut ? rsv__ray_add_value_lut(comp, lut, &acc, val[q])
                     : rsv__ray_add_value(comp, &acc, val[q], nb[q])) == 0) {
                st->terminated++;
                ended = 1;
            }
        }
    }
    (void)simd;
    if (!all && lo <= hi) /* the counts end at hi + 1: zero again for the next pixel */
        memset(tb->diff + lo, 0, (size_t)(hi - lo + 2) * sizeof *tb->diff);
    if (!ended && npts > k)
        rsv__ray_pass(&acc, &st->skipped, (uint64_t)(npts - k));
    rsv__ray_result(comp, &acc, out);
    return 0;
}

/* What every tile of a level's render shares. */
typedef struct tile_job {
    const lists_level *lv;
    const uint32_t *first, *items; /* bin's */
    uint8_t *rgba;
    int skip_coarser, all, simd; /* simd: the estimates' (estimate_avx512) */
    double clear;
    const rsv__tf_lut *lut;
    uint8_t missed[4], dark[4]; /* the pixels of a ray that misses the bounds, and of one whose
                                   every point is skipped */
} tile_job;

/* Builds tile t's lists and renders its pixels. Returns build_tile's status, or -1 out of
 * memory for a pixel's marks. `build_simd`: the lists built with AVX-512F. */
TILE_PART int tile_body(const rsv_renderer *r, const lists_samples *s, const tile_job *job, long t, lists_tile *tb,
                        rsv__ray_counts *mine, int build_simd)
{
    const lists_level *lv = job->lv;
    const int all = job->all, stride = lv->stride;
    const int tx = (int)(t % lv->tiles_x), ty = (int)(t / lv->tiles_x);
    const uint32_t *items = job->items + job->first[t];
    const int built = build_tile(r, s, lv, items, job->first[t + 1] - job->first[t], tx, ty,
                                 all ? INFINITY : job->clear, build_simd, tb);
    if (built)
        return built;
    const int x0 = tx * LT, y0 = ty * LT;
    for (int j = y0; j < y0 + LT && j < lv->H; j++)
        for (int i = x0; i < x0 + LT && i < lv->W; i++) {
            if (job->skip_coarser && i % 2 == 0 && j % 2 == 0)
                continue;
            const int p = (j - y0) * LT + (i - x0);
            uint8_t *px = job->rgba + 4 * ((size_t)(j * stride) * (size_t)r->p.width + (size_t)(i * stride));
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

static int tile_c(const rsv_renderer *r, const lists_samples *s, const tile_job *job, long t, lists_tile *tb,
                  rsv__ray_counts *mine)
{
    return tile_body(r, s, job, t, tb, mine, 0);
}

#if RSV__HAVE_AVX512
/* tile_c compiled for AVX-512F: its scalar code VEX-encoded, floor and ceil instructions
 * (no contraction: the same values), and the AVX-512 kernels (rays, estimates, bright
 * intervals) called from it */
__attribute__((target("avx512f"))) static int tile_avx512(const rsv_renderer *r, const lists_samples *s,
                                                         const tile_job *job, long t, lists_tile *tb,
                                                         rsv__ray_counts *mine)
{
    return tile_body(r, s, job, t, tb, mine, 1);
}
#endif

/* ---- the image --------------------------------------------------------------------------- */

/* The lists of the current view, chosen anew when the cache is not valid. */
static int current_samples(rsv_renderer *r, int exact, double clear, int threads, lists_samples **out)
{
    if (!r->lists) {
        r->lists = calloc(1, sizeof *r->lists);
        if (!r->lists)
            return -1;
    }
    if (!r->lists->valid && choose(r, exact, clear, threads, r->lists) != 0) {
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
    /* DVR's colours from a table within SPEC §4's bound (RSV_TF_LUT=0: log and the TF, for
     * comparisons; out of memory for it, the same). Only with early termination at 0.99 or
     * later: where a ray's opacity lies within the table's error of the threshold it may end
     * a point earlier or later than with the exact colours, which changes its pixel by that
     * point's colour, at most 1 - threshold of full scale. */
    const char *lut_env = getenv("RSV_TF_LUT");
    const rsv__tf_lut *lut = NULL;
    if (r->p.mode == RSV_MODE_DVR && r->comp.opacity_threshold >= 0.99 && !(lut_env && lut_env[0] == '0') &&
        rsv__tf_lut_prepare(&s->lut, &r->comp) == 0 && s->lut.ready)
        lut = &s->lut;
    lists_level lv = {stride, (r->p.width + stride - 1) / stride, (r->p.height + stride - 1) / stride,
                      0, 0, 1.0 / stride, {0, 0, 0, 0}};
    lv.tiles_x = (lv.W + LT - 1) / LT;
    lv.tiles_y = (lv.H + LT - 1) / LT;
    level_hits(r, &lv);
    const int b = bin(s, threads, stride, lv.W, lv.H, lv.tiles_x, lv.tiles_y);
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
            const int built = t == 1 && r->lists_fault ? (r->lists_fault == 1 ? -1 : 1) /* (tests) */
                              :
#if RSV__HAVE_AVX512
                              in->simd == RSV__SIMD_AVX512 ? tile_avx512(r, s, &job, t, tb, &mine) :
#endif
                                                           tile_c(r, s, &job, t, tb, &mine);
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
        if (tb && tb->cap * (sizeof *tb->t + sizeof *tb->h2 + sizeof *tb->v) + tb->span_cap * sizeof *tb->span >
                      LISTS_KEEP_BYTES) {
            free_tile(s->tiles[t]);
            s->tiles[t] = NULL;
        }
    }
    r->lists_lut_used = f == 0 && lut != NULL;
    return f == 1 ? -1 : f == 2 ? 1 : 0;
}
