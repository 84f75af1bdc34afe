/* choose.c — the samples a view of the image-order path can need (lists.h): each sample's
 * disc of pixels, which samples exact skipping keeps (those that may lie near a cell that is
 * not skippable and, for the renderer's clear value, those with a brighter sample within r),
 * chosen in order of their distance from the eye. */
#ifdef _OPENMP
#include <omp.h>
#endif

#include "lists.h"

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
    free(l->pick);
    free(l->chosen);
    free(l->needed);
    free(l->bucket_first);
    free(l->first);
    free(l->items);
    free(l->per);
    for (int t = 0; t < l->tiles_n; t++)
        rsv__lists_free_tile(l->tiles[t]);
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

/* The samples brighter than `clear` in a grid of cells of side `reach` (their own copy, in
 * the grid's order): a sample's bright neighbours within reach lie in the 3^3 cells around
 * its own, and few samples are bright where most are kept (a film at threshold 0). */
typedef struct bright_grid {
    rsv__cell_grid g;
    float *x, *y, *z, *v; /* the bright samples in grid order (v: 0, unused) */
    size_t n;
} bright_grid;

static void bright_grid_free(bright_grid *b)
{
    if (b->n)
        rsv__grid_free(&b->g);
    free(b->x);
    free(b->y);
    free(b->z);
    free(b->v);
}

static int bright_grid_build(const rsv__index *ix, double clear, double reach, bright_grid *b)
{
    memset(b, 0, sizeof *b);
    size_t n = 0;
    for (size_t i = 0; i < ix->n; i++)
        n += ix->v[i] > clear;
    if (n == 0)
        return 0;
    float *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
    b->x = malloc(n * sizeof *b->x);
    b->y = malloc(n * sizeof *b->y);
    b->z = malloc(n * sizeof *b->z);
    b->v = malloc(n * sizeof *b->v);
    int rc = -1;
    if (x && y && z && b->x && b->y && b->z && b->v) {
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (size_t i = 0, k = 0; i < ix->n; i++)
            if (ix->v[i] > clear) {
                const float p[3] = {ix->x[i], ix->y[i], ix->z[i]};
                x[k] = p[0], y[k] = p[1], z[k] = p[2], k++;
                for (int a = 0; a < 3; a++) {
                    lo[a] = fmin(lo[a], p[a]);
                    hi[a] = fmax(hi[a], p[a]);
                }
            }
        rsv__error err;
        rsv__error_clear(&err);
        float *const out[4] = {b->x, b->y, b->z, b->v};
        if (rsv__grid_build(&b->g, &err, n, x, y, z, NULL, lo, hi, reach, 1, out) == RSV_OK) {
            b->n = n;
            rc = 0;
        }
    }
    free(x);
    free(y);
    free(z);
    if (rc)
        bright_grid_free(b);
    return rc;
}

/* Is a sample of b within reach (reach2 = reach^2) of q? The exact test of every bright
 * sample in the cells that q's box of +-reach meets (the cell coordinate is monotone: a
 * sample in that box lies in one of them). */
static int bright_near(const bright_grid *b, const double q[3], double reach, double reach2)
{
    int64_t c0[3], c1[3];
    for (int a = 0; a < 3; a++) {
        c0[a] = rsv__grid_axis(&b->g, a, q[a] - reach);
        c1[a] = rsv__grid_axis(&b->g, a, q[a] + reach);
    }
    for (int64_t k = c0[2]; k <= c1[2]; k++)
        for (int64_t j = c0[1]; j <= c1[1]; j++)
            for (int64_t i = c0[0]; i <= c1[0]; i++) {
                size_t start, end;
                if (!rsv__grid_cell(&b->g, i, j, k, &start, &end))
                    continue;
                for (size_t m = start; m < end; m++) {
                    const double dx = (double)b->x[m] - q[0], dy = (double)b->y[m] - q[1],
                                 dz = (double)b->z[m] - q[2];
                    if (dx * dx + dy * dy + dz * dz < reach2)
                        return 1;
                }
            }
    return 0;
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
    if (r->debug.lists_fault == 3) /* (tests: out of memory here) */
        return -1;
    if (s->needed_marking == r->marking)
        return 0;
    const rsv__index *ix = &r->field->ix;
    const size_t n = ix->n;
    if (grow(&s->needed, &s->needed_cap, n ? n : 1, sizeof *s->needed))
        return -1;
    const double reach = 2 * r->field->in.r * (1 + 1e-6);
    bright_grid b;
    if (bright_grid_build(ix, clear, reach, &b) != 0)
        return -1;
    size_t count = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 4096) reduction(+ : count)
    for (size_t i = 0; i < n; i++) {
        const double p[3] = {ix->x[i], ix->y[i], ix->z[i]};
        int need = near_live(&r->mc, p);
        if (need && !(ix->v[i] > clear))
            need = b.n && bright_near(&b, p, reach, reach * reach);
        s->needed[i] = (unsigned char)need;
        count += (size_t)need;
    }
    bright_grid_free(&b);
    s->needed_count = count;
    s->needed_marking = r->marking;
    return 0;
}

/* (ray_lists.h) */
int rsv__lists_needed_count(rsv_renderer *r, size_t *count)
{
    const double clear = rsv__renderer_clear(r);
    if (r->p.skip != RSV_SKIP_EXACT || !(clear >= 0))
        return -1;
    if (!r->lists && !(r->lists = calloc(1, sizeof *r->lists)))
        return -1;
    const int threads = r->p.threads > 0 ? r->p.threads : omp_get_max_threads();
    if (needed_samples(r, clear, threads, r->lists) != 0)
        return -1;
    *count = r->lists->needed_count;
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
int rsv__lists_choose(const rsv_renderer *r, int exact, double clear, int threads, lists_samples *s)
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
    if (grow(&s->pick, &s->pick_cap, n ? n : 1, sizeof *s->pick) ||
        (needed && needed_samples(r, clear, threads, s)))
        return -1;
    unsigned char *pick = s->pick; /* 1: chosen */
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
        pick[i] = 0;
        if (exact && !(needed ? s->needed[i] : near_live(&r->mc, p)))
            continue;
        const double w[3] = {p[0] - e[0], p[1] - e[1], p[2] - e[2]}, z = rsv__dot(w, r->cam.f);
        const double w2 = rsv__dot(w, w);
        /* outside the cone around f that holds every ray (half angle th) widened by the angle
         * a = asin(r / |w|) under which the sample's r-ball is seen: farther than r from
         * every ray (angle(w, f) > th + a, as cosines; behind the eye included) */
        if (w2 > rad * rad && z < cos_th * sqrt(w2 - rad * rad) - sin_th * rad - 1e-9 * sqrt(w2))
            continue;
        pick[i] = 1;
        const double d = sqrt(w2);
        close |= !(z >= 4 * rad);
        lo = d < lo ? d : lo;
        hi = d > hi ? d : hi;
        count++;
    }
    if (count > UINT32_MAX)
        return 0; /* usable = 0 */
    /* the chosen samples' indices and eye distances, in index order (each thread its block:
     * the blocks' counts, their offsets, then the copy), 12 bytes a chosen sample where a
     * distance for every sample took 8 bytes each */
    if (grow(&s->chosen, &s->chosen_cap, count ? count : 1, sizeof *s->chosen) ||
        grow(&s->rho, &s->rho_cap, count ? count : 1, sizeof *s->rho) ||
        grow(&s->per, &s->per_cap, (size_t)threads + 1, sizeof *s->per))
        return -1;
    uint32_t *chosen = s->chosen, *offset = s->per;
    double *rho = s->rho;
#pragma omp parallel num_threads(threads)
    {
        const int t = omp_get_thread_num(), T = omp_get_num_threads();
        const size_t b0 = n * (size_t)t / (size_t)T, b1 = n * (size_t)(t + 1) / (size_t)T;
        uint32_t mine = 0;
        for (size_t i = b0; i < b1; i++)
            mine += pick[i];
        offset[t + 1] = mine;
#pragma omp barrier
#pragma omp single
        {
            offset[0] = 0;
            for (int k = 0; k < T; k++)
                offset[k + 1] += offset[k];
        }
        uint32_t at = offset[t];
        for (size_t i = b0; i < b1; i++)
            if (pick[i]) {
                const double w[3] = {ix->x[i] - e[0], ix->y[i] - e[1], ix->z[i] - e[2]};
                chosen[at] = (uint32_t)i;
                rho[at++] = sqrt(rsv__dot(w, w));
            }
    }
    const double bucket = 0.125 * rad;
    const size_t buckets = count ? (size_t)((hi - lo) / bucket) + 2 : 1;
    if (close || buckets > MAX_BUCKETS)
        return 0; /* usable = 0 */
    s->margin = bucket + (count ? rad * rad / lo : 0);
    /* a counting sort by bucket, stable (the index order within one): the threads count
     * their runs of samples into their own rows, whose prefix over (bucket, thread) places
     * each thread's samples of a bucket after those of the threads before it (one region:
     * the two loops' static schedules give each thread the same samples) */
    const int sorters = (double)buckets * threads <= (double)(1u << 22) ? threads : 1;
    if (grow(&s->bucket_first, &s->bucket_cap, (size_t)sorters * buckets,
             sizeof *s->bucket_first) ||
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
        for (size_t k = 0; k < count; k++)
            mine[(size_t)((rho[k] - lo) / bucket)]++;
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
        for (size_t k = 0; k < count; k++) {
            const size_t i = chosen[k];
            lists_sample *c = &s->sm[mine[(size_t)((rho[k] - lo) / bucket)]++];
            const double w[3] = {ix->x[i] - e[0], ix->y[i] - e[1], ix->z[i] - e[2]};
            double pi, pj, rp;
            wide |= !rsv__lists_footprint(&r->cam, w, rad, &pi, &pj, &rp);
            *c = (lists_sample){ix->x[i],
                                ix->y[i],
                                ix->z[i],
                                ix->v[i],
                                (float)pi,
                                (float)pj,
                                rsv__lists_disc_float(pi, pj, rp),
                                0};
            pairs += rp * rp;
        }
    }
    s->n = count;
    s->usable = !wide &&
                M_PI * pairs <= LISTS_PAIRS * (double)r->p.width * (double)r->p.height + 1e6;
    return 0;
}
