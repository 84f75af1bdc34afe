/* test_ray_lists.c — the CPU's image-order path for IDW (src/render/lists/) against
 * the march it stands in for, and its parts against brute force:
 *  - images and counters against the march: several views, DVR / MIP / sum, exact and no
 *    skipping, IDW powers 1, 2, 1.5 and 16, one pass and progressive, rays ended early;
 *  - exact skipping: the points estimated are exactly those with a sample brighter than the
 *    transfer function's clear value within r (counted by brute force over the index);
 *  - the samples exact skipping keeps (within 2 r of one above the clear value) against
 *    brute force, and none dropped when alpha(0) > 0;
 *  - the pixel disc of a sample holds every pixel whose ray passes within r of it (brute
 *    force over whole images, views up to 150 degrees), and its single-precision copy holds it;
 *  - the AVX-512 and portable loops give the same image and counters bit for bit;
 *  - views the lists decline (the eye inside the data, a 179.9 degree view) are marched, and
 *    so is a level whose lists fail part way (out of memory, a tile too big, out of memory for
 *    the samples exact skipping keeps);
 *  - a cancel, a new camera, a new transfer function;
 *  - the choice between lists and march (ray_lists.h's model), by the index's samples and by
 *    those exact skipping keeps. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/interp/field.h"
#include "../src/render/ray_lists.h"
#include "../src/render/renderer.h"
#include "check.h"
#include "film_data.h"

static rsv_field *field_with(rsv_dataset *ds, double power)
{
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.0072;
    fp.power = power;
    rsv_field *f = rsv_field_create();
    CHECK(rsv_field_build(f, ds, &fp) == RSV_OK);
    return f;
}

/* Transparent for s up to s0, then rising to opaque white. */
static rsv_tf *clear_below(double s0)
{
    rsv_tf *tf = rsv_tf_create();
    const double x[3] = {0, s0, 1};
    const double rgba[3][4] = {{0, 0, 1, 0}, {0, 1, 0, 0}, {1, 1, 1, 0.9}};
    CHECK(rsv_tf_set_points(tf, 3, x, rgba) == RSV_OK);
    return tf;
}

/* One render (progressive from stride 8, or one pass), with the lists or the march. */
static rsv_render_stats render_one(rsv_renderer *r, rsv_field *f, const rsv_tf *tf,
                                   const rsv_render_params *p, int lists, int progressive,
                                   uint8_t *img, int *used)
{
    rsv_render_stats st;
    memset(&st, 0, sizeof st);
    CHECK(rsv_renderer_setup(r, f, tf, p) == RSV_OK);
    r->debug.lists = lists ? 1 : 0; /* these images are small: the lists always */
    CHECK(progressive ? rsv_renderer_render_progressive(r, img, 8, NULL, NULL, &st) == RSV_OK
                      : rsv_renderer_render(r, img, &st, NULL, NULL) == RSV_OK);
    if (used)
        *used = r->debug.lists_used;
    return st;
}

/* The channels of a and b that differ. */
static size_t differing(const uint8_t *a, const uint8_t *b, size_t n)
{
    size_t d = 0;
    for (size_t i = 0; i < n; i++)
        d += a[i] != b[i];
    return d;
}

enum { DEFAULT, NEAR, SIDE, ZOOM, VIEWS }; /* ZOOM: 8 degrees, most samples outside the view */

static void view_of(rsv_render_params *p, int view, const double lo[3], const double hi[3])
{
    if (view == DEFAULT)
        return;
    p->camera_set = 1;
    for (int k = 0; k < 3; k++) {
        const double mid = 0.5 * (lo[k] + hi[k]), ext = hi[k] - lo[k];
        p->eye[k] = mid + (view == NEAR   ? (k == 2 ? 0.1 : -0.7)
                           : view == ZOOM ? (k == 0   ? 1.5
                                             : k == 1 ? -1.2
                                                      : 0.75)
                                          : (k == 0   ? 3
                                             : k == 1 ? 0.2
                                                      : -0.5)) *
                              ext;
        p->forward[k] = mid - p->eye[k];
    }
    if (view == SIDE)
        p->fov_deg = 70;
    if (view == ZOOM)
        p->fov_deg = 8;
}

/* Images within the stated tolerance of the march's (the weights are rounded to single
 * precision here: at most 1 in 255, in at most 0.2 % of the channels), the same points, and
 * with exact skipping no more points estimated than the march's cells allow; all with DVR's
 * colours from log and the TF as the march computes them (debug.tf_lut = 0, as RSV_TF_LUT=0 sets it). With the table of
 * colours (the default, tf_lut.h: each point's colour within 1/4096), DVR images within 1 in
 * 255 but where a ray's opacity crosses the termination threshold a point earlier or later
 * (that point's colour, at most (1 - 0.99) of full scale: 4 in 255), in at most 0.1 % of the
 * channels. */
static void against_march(void)
{
    rsv_dataset *ds = film_data(6, 5, 1);
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    rsv_tf *tf = clear_below(0.3);
    const int W = 83, H = 61;
    const size_t bytes = (size_t)W * H * 4;
    uint8_t *a = malloc(bytes), *b = malloc(bytes), *c = malloc(bytes), *e = malloc(bytes);
    rsv_renderer *r = rsv_renderer_create();
    const double powers[4] = {1, 2, 1.5, 16}; /* (16: weights beyond single precision) */
    int cases = 0, lit_cases = 0, lut_worst = 0, ended_cases = 0;
    size_t worst_channels = 0, lut_channels = 0;
    r->debug.tf_lut = 0;
    for (int pw = 0; pw < 4; pw++) {
        rsv_field *f = field_with(ds, powers[pw]);
        for (int view = 0; view < VIEWS; view++)
            for (int mode = RSV_MODE_DVR; mode <= RSV_MODE_SUM; mode++)
                for (int progressive = 0; progressive < 2; progressive++) {
                    rsv_render_params p;
                    rsv_render_params_init(&p);
                    p.width = W;
                    p.height = H;
                    p.threads = 2;
                    p.mode = (rsv_render_mode)mode;
                    view_of(&p, view, lo, hi);
                    int used = 0;
                    const rsv_render_stats le = render_one(r, f, tf, &p, 1, progressive, a, &used);
                    const rsv_render_stats me = render_one(r, f, tf, &p, 0, progressive, b, NULL);
                    p.skip = RSV_SKIP_NONE;
                    const rsv_render_stats ln = render_one(r, f, tf, &p, 1, progressive, c, NULL);
                    const rsv_render_stats mn = render_one(r, f, tf, &p, 0, progressive, e, NULL);
                    CHECK_MSG(!r->debug.lists_lut_used,
                              "u=%g view %d: the table was used with RSV_TF_LUT=0", powers[pw],
                              view);
                    if (mode == RSV_MODE_DVR) { /* the table's colours, against the march */
                        rsv_render_params q = p;
                        q.skip = RSV_SKIP_EXACT;
                        r->debug.tf_lut = 1;
                        uint8_t *g = malloc(bytes), *gn = malloc(bytes);
                        render_one(r, f, tf, &q, 1, progressive, g, NULL);
                        CHECK_MSG(r->debug.lists_lut_used,
                                  "u=%g view %d progressive %d: the table was not used", powers[pw],
                                  view, progressive);
                        q.skip = RSV_SKIP_NONE; /* its exact skipping equals none, bit for bit */
                        render_one(r, f, tf, &q, 1, progressive, gn, NULL);
                        CHECK_MSG(memcmp(g, gn, bytes) == 0,
                                  "u=%g view %d progressive %d: with the table, "
                                  "exact skipping differs from none by %d",
                                  powers[pw], view, progressive, max_diff(g, gn, bytes));
                        q.skip = RSV_SKIP_EXACT; /* an earlier termination threshold: no table */
                        q.opacity_threshold = 0.9;
                        render_one(r, f, tf, &q, 1, progressive, gn, NULL);
                        CHECK_MSG(!r->debug.lists_lut_used,
                                  "u=%g view %d: the table was used at threshold 0.9", powers[pw],
                                  view);
                        free(gn);
                        r->debug.tf_lut = 0;
                        size_t over1 = 0;
                        for (size_t k = 0; k < bytes; k++)
                            over1 += abs(g[k] - b[k]) > 1;
                        const int md = max_diff(g, b, bytes);
                        lut_worst = md > lut_worst ? md : lut_worst;
                        lut_channels = differing(g, b, bytes) > lut_channels
                                           ? differing(g, b, bytes)
                                           : lut_channels;
                        CHECK_MSG(md <= 4 && over1 * 1000 <= bytes,
                                  "u=%g view %d progressive %d: with the table, lists and march "
                                  "differ by up to %d "
                                  "(%zu channels by more than 1)",
                                  powers[pw], view, progressive, md, over1);
                        free(g);
                    }
                    char what[96];
                    snprintf(what, sizeof what, "u=%g view %d mode %d progressive %d", powers[pw],
                             view, mode, progressive);
                    CHECK_MSG(used, "%s: the lists were not used", what);
                    const size_t d = differing(a, b, bytes);
                    worst_channels = d > worst_channels ? d : worst_channels;
                    CHECK_MSG(max_diff(a, b, bytes) <= 1 && d * 500 <= bytes,
                              "%s: lists and march differ by up to %d in %zu of %zu channels", what,
                              max_diff(a, b, bytes), d, bytes);
                    /* no skipping: every lattice point of every ray, either way */
                    CHECK_MSG(ln.estimates == mn.estimates && ln.skipped == 0 && ln.rays == mn.rays,
                              "%s: %llu points estimated without skipping, the march %llu", what,
                              (unsigned long long)ln.estimates, (unsigned long long)mn.estimates);
                    /* exact skipping: each point estimated or skipped, and never more estimated
                     * than where the march's cells are not skippable */
                    CHECK_MSG(
                        le.estimates + le.skipped == ln.estimates && le.estimates <= me.estimates,
                        "%s: %llu estimated + %llu skipped of %llu points (march: %llu estimated)",
                        what, (unsigned long long)le.estimates, (unsigned long long)le.skipped,
                        (unsigned long long)ln.estimates, (unsigned long long)me.estimates);
                    ended_cases += mode == RSV_MODE_DVR && le.terminated > 0;
                    CHECK_MSG(le.terminated == me.terminated || mode != RSV_MODE_DVR,
                              "%s: %llu rays ended early, the march %llu", what,
                              (unsigned long long)le.terminated, (unsigned long long)me.terminated);
                    /* the lists' own exact skipping equals theirs without it, bit for bit */
                    CHECK_MSG(memcmp(a, c, bytes) == 0, "%s: exact skipping differs by %d", what,
                              max_diff(a, c, bytes));
                    int lit = 0;
                    for (size_t k = 0; k < bytes; k += 4)
                        lit += a[k] + a[k + 1] + a[k + 2] > 30;
                    lit_cases += lit > 20;
                    cases++;
                }
        rsv_field_free(f);
    }
    CHECK_MSG(lit_cases * 4 >= cases * 3, "only %d of %d images show anything", lit_cases, cases);
    /* (the estimates a pixel batches past its ray's end are dropped uncounted: seen to be) */
    CHECK_MSG(ended_cases > 0, "no DVR case ends a ray early");
    printf("lists against the march: %d cases, at most %zu of %zu channels differ\n", cases,
           worst_channels, bytes);
    printf("with the table of DVR colours: at most %zu of %zu channels differ, by up to %d\n",
           lut_channels, bytes, lut_worst);
    r->debug.tf_lut = 1;
    rsv_renderer_free(r);
    rsv_tf_free(tf);
    free(a);
    free(b);
    free(c);
    free(e);
    rsv_dataset_free(ds);
}

/* ---- exact skipping against brute force --------------------------------------------------- */

typedef struct bright_probe {
    const rsv__index *ix;
    const double *q;
    double r2, clear;
    int found;
} bright_probe;

static void bright_visit(void *ctx, size_t start, size_t count)
{
    bright_probe *b = ctx;
    for (size_t i = start; i < start + count && !b->found; i++) {
        const double dx = (double)b->ix->x[i] - b->q[0], dy = (double)b->ix->y[i] - b->q[1],
                     dz = (double)b->ix->z[i] - b->q[2];
        b->found = b->ix->v[i] > b->clear && dx * dx + dy * dy + dz * dz < b->r2;
    }
}

/* The lattice points of the image's rays with a sample brighter than `clear` within r: the
 * points whose estimate can be above it (up to the early ends of DVR rays, which the
 * caller's TF makes rare). */
static uint64_t points_near_bright(const rsv_renderer *r, double clear)
{
    const rsv__index *ix = &r->field->ix;
    uint64_t n = 0;
    for (int j = 0; j < r->p.height; j++)
        for (int i = 0; i < r->p.width; i++) {
            rsv__ray ray;
            if (!rsv__ray_begin(&r->cam, i, j, r->lo, r->hi, r->step, &ray))
                continue;
            const double npts = rsv__ray_end(&ray, 0, INFINITY);
            for (double k = 0; k < npts; k++) {
                const double t = ray.t0 + k * ray.step;
                const double q[3] = {ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1],
                                     ray.o[2] + t * ray.d[2]};
                bright_probe b = {ix, q, r->field->in.r2, clear, 0};
                rsv__index_candidates(ix, q, r->field->in.r, bright_visit, &b);
                n += (uint64_t)b.found;
            }
        }
    return n;
}

static void estimated_points(void)
{
    rsv_dataset *ds = film_data(6, 5, 1);
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    rsv_field *f = field_with(ds, 1);
    const double s0[2] = {0.2, 0.35};
    const int W = 64, H = 48;
    uint8_t *img = malloc((size_t)W * H * 4);
    rsv_renderer *r = rsv_renderer_create();
    for (int t = 0; t < 2; t++)
        for (int mode = RSV_MODE_DVR; mode <= RSV_MODE_MIP; mode++)
            for (int view = 0; view < VIEWS; view++) {
                rsv_tf *tf = clear_below(s0[t]);
                rsv_render_params p;
                rsv_render_params_init(&p);
                p.width = W;
                p.height = H;
                p.mode = (rsv_render_mode)mode;
                p.opacity_threshold = 1; /* no early ends: every point the rule asks for */
                view_of(&p, view, lo, hi);
                int used = 0;
                const rsv_render_stats st = render_one(r, f, tf, &p, 1, 0, img, &used);
                CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
                const double clear = mode == RSV_MODE_DVR ? r->comp.v_clear : 1;
                const uint64_t want = points_near_bright(r, clear);
                CHECK_MSG(
                    used && st.estimates == want && want > 100,
                    "s0 %g mode %d view %d: %llu points estimated, %llu have a sample above %g "
                    "within r",
                    s0[t], mode, view, (unsigned long long)st.estimates, (unsigned long long)want,
                    clear);
                rsv_tf_free(tf);
            }
    rsv_renderer_free(r);
    free(img);
    rsv_field_free(f);
    rsv_dataset_free(ds);
}

/* The samples exact skipping keeps (the lists' needed_samples) against brute force over the
 * index: near_live, and above the clear value or within 2 r (widened by 1e-6) of a sample
 * that is; some near_live samples are dropped, and most are kept. With alpha(0) > 0 (clear
 * < 0: every point is estimated) none are dropped, and the lists match the march. */
static void needed_against_brute_force(void)
{
    rsv_dataset *ds = film_data(6, 5, 1);
    rsv_field *f = field_with(ds, 1);
    const int W = 64, H = 48;
    uint8_t *a = malloc((size_t)W * H * 4), *b = malloc((size_t)W * H * 4);
    rsv_renderer *r = rsv_renderer_create();
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = W;
    p.height = H;
    rsv_tf *tf = clear_below(0.35);
    int used = 0;
    render_one(r, f, tf, &p, 1, 0, a, &used);
    const unsigned char *needed = rsv__lists_needed(r);
    CHECK_MSG(used && needed, "the lists rendered (%d) without the samples they need", used);
    const rsv__index *ix = &f->ix;
    const double clear = r->comp.v_clear, reach = 2 * f->in.r * (1 + 1e-6);
    long wrong = 0, dropped = 0, kept = 0;
    for (size_t i = 0; needed && i < ix->n; i++) {
        const double q[3] = {ix->x[i], ix->y[i], ix->z[i]};
        const int live = rsv__lists_near_live(&r->mc, q);
        int want = live && ix->v[i] > clear;
        for (size_t j = 0; live && !want && j < ix->n; j++) {
            const double dx = (double)ix->x[j] - q[0], dy = (double)ix->y[j] - q[1],
                         dz = (double)ix->z[j] - q[2];
            want = ix->v[j] > clear && dx * dx + dy * dy + dz * dz < reach * reach;
        }
        wrong += needed[i] != want;
        dropped += live && !want;
        kept += want;
    }
    CHECK_MSG(wrong == 0, "%ld of %zu samples kept or dropped against brute force", wrong, ix->n);
    CHECK_MSG(dropped > 20 && kept > 2 * dropped,
              "%ld samples dropped, %ld kept: the test proves little", dropped, kept);
    printf("needed samples: %ld kept, %ld near_live dropped, as brute force\n", kept, dropped);
    rsv_tf_free(tf);
    /* alpha(0) > 0: no sample is transparent, none is dropped, the image is the march's */
    rsv_tf *opaque = rsv_tf_create();
    const double x[2] = {0, 1};
    const double rgba[2][4] = {{0, 0, 1, 0.02}, {1, 1, 1, 0.9}};
    CHECK(rsv_tf_set_points(opaque, 2, x, rgba) == RSV_OK);
    render_one(r, f, opaque, &p, 1, 0, a, &used);
    CHECK_MSG(used && rsv__lists_needed(r) == NULL && r->comp.v_clear < 0,
              "alpha(0) > 0: the lists dropped samples (used %d)", used);
    render_one(r, f, opaque, &p, 0, 0, b, NULL);
    CHECK_MSG(max_diff(a, b, (size_t)W * H * 4) <= 1, "alpha(0) > 0: lists and march differ by %d",
              max_diff(a, b, (size_t)W * H * 4));
    rsv_tf_free(opaque);
    rsv_renderer_free(r);
    free(a);
    free(b);
    rsv_field_free(f);
    rsv_dataset_free(ds);
}

/* ---- the disc of pixels ------------------------------------------------------------------- */

static double urand(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return (double)(*s >> 8) / (double)(1u << 24);
}

static void footprints(void)
{
    unsigned seed = 12345;
    long missed = 0, inside = 0, disc_pixels = 0, points = 0;
    for (int cam_k = 0; cam_k < 60; cam_k++) {
        const double fov = 10 + 140 * urand(&seed);
        const int W = 40 + (int)(120 * urand(&seed)), H = 30 + (int)(90 * urand(&seed));
        const double eye[3] = {urand(&seed), urand(&seed), urand(&seed)};
        const double fwd[3] = {urand(&seed) - 0.5, urand(&seed) - 0.5, urand(&seed) - 0.5};
        rsv__camera c;
        if (!rsv__camera_init(&c, eye, fwd, fov, W, H))
            continue;
        for (int s = 0; s < 40; s++) {
            const double r = 0.002 + 0.05 * urand(&seed);
            /* a point in front of the eye, at 4 r or more from its plane, often off the image */
            const double z = 4 * r + 2 * urand(&seed), x = (urand(&seed) - 0.5) * 3 * z,
                         y = (urand(&seed) - 0.5) * 3 * z;
            const double w[3] = {z * c.f[0] + x * c.r[0] + y * c.u[0],
                                 z * c.f[1] + x * c.r[1] + y * c.u[1],
                                 z * c.f[2] + x * c.r[2] + y * c.u[2]};
            double pi, pj, rp;
            if (!rsv__lists_footprint(&c, w, r, &pi, &pj, &rp))
                continue;
            points++;
            for (int j = 0; j < H; j++)
                for (int i = 0; i < W; i++) {
                    double d[3];
                    rsv__ray_dir(&c, i, j, d);
                    const double t = rsv__dot(w, d);
                    const double e[3] = {w[0] - t * d[0], w[1] - t * d[1], w[2] - t * d[2]};
                    const int in_disc = (i - pi) * (i - pi) + (j - pj) * (j - pj) <= rp * rp;
                    disc_pixels += in_disc;
                    if (t > 0 && rsv__dot(e, e) < r * r) {
                        inside++;
                        missed += !in_disc;
                    }
                }
        }
    }
    CHECK_MSG(missed == 0, "%ld of %ld pixels within r of a point lie outside its disc", missed,
              inside);
    CHECK_MSG(points > 1000 && inside > 10000,
              "%ld points, %ld pixels within r: the test proves little", points, inside);
    /* and the discs are not wasteful: at most twice the pixels they must hold */
    CHECK_MSG(disc_pixels < 2 * inside, "the discs hold %ld pixels for %ld within r", disc_pixels,
              inside);
    printf("footprints: %ld points, %ld pixels within r, all in their discs (%ld disc pixels)\n",
           points, inside, disc_pixels);
}

/* The lists keep each disc in single precision: the disc about the rounded centre, of the
 * widened radius, holds the disc itself (its farthest point from the rounded centre lies at
 * the centres' distance + rp, computed here in long double). Centres from the image to far
 * outside it, radii from a hundredth of a pixel to hundreds. */
static void discs_in_float(void)
{
    unsigned seed = 777;
    long bad = 0, tight = 0;
    const int n = 200000;
    for (int k = 0; k < n; k++) {
        const double scale = pow(10, 6 * urand(&seed) - 1); /* 0.1 .. 1e5 pixels */
        const double pi = (urand(&seed) - 0.3) * scale, pj = (urand(&seed) - 0.3) * scale;
        const double rp = 0.01 + pow(10, 4 * urand(&seed) - 1.5) * urand(&seed);
        const float rf = rsv__lists_disc_float(pi, pj, rp);
        const long double di = (long double)(float)pi - pi, dj = (long double)(float)pj - pj;
        const long double need = sqrtl(di * di + dj * dj) + rp;
        bad += !((long double)rf >= need);
        tight += (long double)rf <= need + 1e-5L * (rp + fabs(pi) + fabs(pj));
    }
    CHECK_MSG(bad == 0, "%ld of %d discs in single precision do not hold their disc", bad, n);
    CHECK_MSG(tight == n, "%ld of %d discs in single precision are widened by more than 1e-5",
              n - tight, n);
    printf("discs in single precision: %d discs, %ld not held\n", n, bad);
}

/* ---- the vector loops, declined views, cancel and the cache -------------------------------- */

static void simd_same(void)
{
    if (rsv__simd_best() != RSV__SIMD_AVX512) {
        printf("simd_same: this CPU has no AVX-512F; the portable loops alone were tested\n");
        return;
    }
    rsv_dataset *ds = film_data(6, 5, 1);
    const double powers[2] = {1, 2};
    const int W = 83, H = 61;
    const size_t bytes = (size_t)W * H * 4;
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    rsv_tf *tf = clear_below(0.3);
    rsv_renderer *r = rsv_renderer_create();
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    for (int pw = 0; pw < 3; pw++) {
        rsv_field *f = field_with(ds, powers[pw % 2]);
        rsv_render_params p;
        rsv_render_params_init(&p);
        p.width = W;
        p.height = H;
        if (pw == 2) { /* along +y from the middle of the near face: the middle row's rays have
                          d_z = 0 and the middle one d_x = 0 too (slabs along an axis) */
            p.camera_set = 1;
            p.eye[0] = 0.5 * (lo[0] + hi[0]);
            p.eye[1] = lo[1] - 2 * (hi[1] - lo[1]);
            p.eye[2] = 0.5 * (lo[2] + hi[2]);
            p.forward[1] = 1;
        }
        rsv_render_stats s[2];
        for (int v = 0; v < 2; v++) {
            f->in.simd = v ? RSV__SIMD_AVX512 : RSV__SIMD_NONE;
            s[v] = render_one(r, f, tf, &p, 1, 0, v ? a : b, NULL);
        }
        CHECK_MSG(memcmp(a, b, bytes) == 0 && s[0].estimates == s[1].estimates &&
                      s[0].neighbours == s[1].neighbours && s[0].candidates == s[1].candidates &&
                      s[0].skipped == s[1].skipped && s[0].rays == s[1].rays,
                  "case %d: AVX-512 and portable differ by %d, neighbours %llu/%llu", pw,
                  max_diff(a, b, bytes), (unsigned long long)s[1].neighbours,
                  (unsigned long long)s[0].neighbours);
        rsv_field_free(f);
    }
    rsv_renderer_free(r);
    rsv_tf_free(tf);
    free(a);
    free(b);
    rsv_dataset_free(ds);
}

static int cancel_at_half(void *user, double fraction)
{
    int *calls = user;
    (*calls)++;
    return fraction >= 0.5;
}

static void declined_and_cache(void)
{
    rsv_dataset *ds = film_data(6, 5, 1);
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    rsv_field *f = field_with(ds, 1);
    rsv_tf *tf = clear_below(0.3), *tf2 = clear_below(0.5);
    const int W = 70, H = 50;
    const size_t bytes = (size_t)W * H * 4;
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    rsv_renderer *r = rsv_renderer_create();
    /* the eye inside the data: marched, the march's image; a view of 179.9 degrees: within
     * the tolerance of the march's (the lists take it where the data lie near its centre) */
    for (int v = 0; v < 2; v++) {
        rsv_render_params p;
        rsv_render_params_init(&p);
        p.width = W;
        p.height = H;
        p.camera_set = 1;
        for (int k = 0; k < 3; k++) {
            p.eye[k] = v == 0 ? 0.5 * (lo[k] + hi[k]) : lo[k] - 0.05 * (hi[k] - lo[k]);
            p.forward[k] = hi[k] - lo[k];
        }
        p.fov_deg = v == 0 ? 60 : 179.9;
        int used = 1;
        render_one(r, f, tf, &p, 1, 0, a, &used);
        render_one(r, f, tf, &p, 0, 0, b, NULL);
        CHECK_MSG(v ? max_diff(a, b, bytes) <= 1 : !used && memcmp(a, b, bytes) == 0,
                  "view %d: lists used %d, differs by %d", v, used, max_diff(a, b, bytes));
    }
    /* by default (ray_lists.h's model) the lists where the pixels are at least a tenth of the
     * samples they could choose: of the index's n for a small level */
    {
        const double n = (double)f->ix.n;
        const double tenth = n / RSV__LISTS_PIXEL_SAMPLES;
        const int side[2] = {(int)floor(sqrt(tenth)) - 2, (int)ceil(sqrt(tenth)) + 2};
        CHECK_MSG((double)side[1] * side[1] < RSV__LISTS_MIN_PIXELS,
                  "%.0f samples: the test's images are not small", n);
        for (int big = 0; big < 2; big++) {
            rsv_render_params p;
            rsv_render_params_init(&p);
            p.width = p.height = side[big];
            uint8_t *img = malloc((size_t)side[big] * (size_t)side[big] * 4);
            CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
            r->debug.lists = -1;
            CHECK(rsv_renderer_render(r, img, NULL, NULL, NULL) == RSV_OK);
            CHECK_MSG(r->debug.lists_used == big, "%dx%d image of %.0f samples: lists used %d",
                      side[big], side[big], n, r->debug.lists_used);
            free(img);
        }
        CHECK(rsv__lists_pay(1000, 1000 * RSV__LISTS_PIXEL_SAMPLES) &&
              !rsv__lists_pay(999, 1000 * RSV__LISTS_PIXEL_SAMPLES));
        /* the memory bound: every sample of 8 M chosen fits (the film at 1024^2), of 121 M (the
         * sparse preset) not, 3 M of them do */
        CHECK(rsv__lists_fit(8e6, 8e6) && !rsv__lists_fit(121e6, 121e6) &&
              rsv__lists_fit(121e6, 3e6));
    }
    /* the lists failing after their first tile (out of memory, or a tile too big): the level
     * is marched, every pixel and counter as the march's alone */
    for (int fault = 1; fault <= 3; fault++) {
        rsv_render_params p;
        rsv_render_params_init(&p);
        p.width = W;
        p.height = H;
        p.threads = 1;
        const rsv_render_stats want = render_one(r, f, tf, &p, 0, 0, b, NULL);
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        r->debug.lists = 1;
        r->debug.lists_fault = fault;
        rsv_render_stats got;
        memset(a, 0x55, bytes);
        CHECK(rsv_renderer_render(r, a, &got, NULL, NULL) == RSV_OK);
        r->debug.lists_fault = 0;
        CHECK_MSG(!r->debug.lists_used && memcmp(a, b, bytes) == 0 &&
                      got.estimates == want.estimates && got.skipped == want.skipped &&
                      got.rays == want.rays,
                  "fault %d: lists used %d, differs by %d, estimates %llu/%llu, rays %llu/%llu",
                  fault, r->debug.lists_used, max_diff(a, b, bytes),
                  (unsigned long long)got.estimates, (unsigned long long)want.estimates,
                  (unsigned long long)got.rays, (unsigned long long)want.rays);
        CHECK_MSG(fault == 2 || r->lists == NULL, "out of memory: the lists' memory is kept");
    }
    /* a cancel half way, then the whole image again */
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = W;
    p.height = H;
    p.threads = 1;
    render_one(r, f, tf, &p, 1, 0, a, NULL);
    int calls = 0;
    memset(b, 0, bytes);
    CHECK(rsv_renderer_render(r, b, NULL, cancel_at_half, &calls) == RSV_ERR_CANCELLED);
    CHECK(calls > 1 && r->debug.lists_used);
    CHECK(rsv_renderer_render(r, b, NULL, NULL, NULL) == RSV_OK && memcmp(a, b, bytes) == 0);
    /* the camera the renderer reports, set again, is the same view to the bit, also where
     * normalising its forward vector once more would move it by an ulp */
    {
        unsigned seed = 99;
        double fwd0[3] = {0, 0, 0};
        for (int tries = 0; tries < 10000; tries++) { /* fwd0: the camera gets f = n(fwd0), and */
            double v[3] = {urand(&seed) - 0.5, urand(&seed) - 0.5, urand(&seed) - 1.5}, f[3], g[3];
            memcpy(f, v, sizeof v); /* n(f) != f: setting f would move it */
            rsv__normalize(f);
            memcpy(g, f, sizeof f);
            rsv__normalize(g);
            if (memcmp(f, g, sizeof f) != 0) {
                memcpy(fwd0, v, sizeof v);
                break;
            }
        }
        CHECK_MSG(fwd0[2] != 0, "no unit vector found whose normalisation moves it");
        double eye0[3], unused[3], fov0;
        rsv_renderer_camera(r, eye0, unused, &fov0);
        CHECK(rsv_renderer_set_camera(r, eye0, fwd0, fov0) == RSV_OK);
        const rsv__camera before = r->cam;
        double eye1[3], fwd1[3], fov1;
        rsv_renderer_camera(r, eye1, fwd1, &fov1);
        CHECK(rsv_renderer_set_camera(r, eye1, fwd1, fov1) == RSV_OK);
        CHECK_MSG(memcmp(&before, &r->cam, sizeof before) == 0,
                  "setting the reported camera moved the view");
    }
    /* a new camera and a new TF on the same renderer equal a fresh renderer's */
    rsv_renderer *fresh = rsv_renderer_create();
    double eye[3], fwd[3], fov;
    rsv_renderer_camera(r, eye, fwd, &fov);
    for (int k = 0; k < 3; k++)
        eye[k] += 0.2 * (hi[k] - lo[k]) * (k == 1 ? -1 : 1);
    CHECK(rsv_renderer_set_camera(r, eye, fwd, fov) == RSV_OK);
    CHECK(rsv_renderer_render(r, a, NULL, NULL, NULL) == RSV_OK);
    rsv_render_params q = p;
    q.camera_set = 1;
    memcpy(q.eye, eye, sizeof eye);
    memcpy(q.forward, fwd, sizeof fwd);
    render_one(fresh, f, tf, &q, 1, 0, b, NULL);
    CHECK_MSG(memcmp(a, b, bytes) == 0, "after a new camera the image differs by %d",
              max_diff(a, b, bytes));
    CHECK(rsv_renderer_setup(r, f, tf2, &q) == RSV_OK);
    CHECK(rsv_renderer_render(r, a, NULL, NULL, NULL) == RSV_OK);
    render_one(fresh, f, tf2, &q, 1, 0, b, NULL);
    CHECK_MSG(memcmp(a, b, bytes) == 0, "after a new TF the image differs by %d",
              max_diff(a, b, bytes));
    rsv_renderer_free(fresh);
    rsv_renderer_free(r);
    rsv_tf_free(tf);
    rsv_tf_free(tf2);
    free(a);
    free(b);
    rsv_field_free(f);
    rsv_dataset_free(ds);
}

/* The lists' choice counts the samples exact skipping keeps when the index's n alone would
 * march: many dim samples far from a small bright spot (a film at threshold 0) take the
 * lists, and the count is the needed samples' (against the cached flags); the same lattice
 * bright everywhere (every sample needed) marches at the same size; a level with more than
 * RSV__LISTS_COUNT_SAMPLES samples a pixel marches without counting. */
static void chosen_by_needed(void)
{
    enum { NX = 120, NY = 120, NZ = 60 };
    const size_t n = (size_t)NX * NY * NZ;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z),
           *v = malloc(n * sizeof *v);
    for (int pass = 0; pass < 2; pass++) {
        for (size_t i = 0; i < n; i++) {
            x[i] = (double)(i % NX) * 0.004;
            y[i] = (double)(i / NX % NY) * 0.004;
            z[i] = (double)(i / NX / NY) * 0.004;
            const double dx = x[i] - 0.24, dy = y[i] - 0.24, dz = z[i] - 0.06;
            const int spot = dx * dx + dy * dy + dz * dz < 0.02 * 0.02;
            v[i] = pass == 0 ? (spot ? 1000 : 1) : 500 + (double)(i % 7);
        }
        rsv_dataset *ds = rsv_dataset_create(NULL);
        CHECK(rsv_dataset_append(ds, n, x, y, z, v, NULL) == RSV_OK);
        rsv_field *f = field_with(ds, 1);
        rsv_tf *tf = clear_below(0.3);
        rsv_renderer *r = rsv_renderer_create();
        rsv_render_params p;
        rsv_render_params_init(&p);
        p.width = p.height = 160; /* 25,600 pixels: >= RSV__LISTS_MIN_PIXELS, < n / 10 */
        CHECK((double)n <= RSV__LISTS_COUNT_SAMPLES * 160.0 * 160.0);
        CHECK((double)p.width * p.height >= RSV__LISTS_MIN_PIXELS &&
              !rsv__lists_pay((double)p.width * p.height, (double)n));
        uint8_t *img = malloc((size_t)p.width * p.height * 4);
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        r->debug.lists = -1;
        CHECK(rsv_renderer_render(r, img, NULL, NULL, NULL) == RSV_OK);
        size_t count = 0, flags = 0;
        CHECK(rsv__lists_needed_count(r, &count) == 0);
        const unsigned char *needed = rsv__lists_needed(r);
        for (size_t i = 0; needed && i < f->ix.n; i++)
            flags += needed[i];
        CHECK_MSG(needed && flags == count, "needed count %zu, flags %zu", count, flags);
        CHECK_MSG(r->debug.lists_used == (pass == 0),
                  "%s: %zu of %zu samples needed, %d pixels: lists used %d",
                  pass == 0 ? "a spot" : "bright everywhere", count, n, p.width * p.height,
                  r->debug.lists_used);
        CHECK_MSG(pass == 0 ? count > 100 && count < n / 50 : count == n,
                  "%zu of %zu samples needed", count, n);
        free(img);
        rsv_renderer_free(r);
        /* 128^2: over RSV__LISTS_COUNT_SAMPLES samples a pixel, marched uncounted */
        r = rsv_renderer_create();
        p.width = p.height = 128;
        CHECK((double)n > RSV__LISTS_COUNT_SAMPLES * 128.0 * 128.0);
        img = malloc((size_t)128 * 128 * 4);
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        r->debug.lists = -1;
        CHECK(rsv_renderer_render(r, img, NULL, NULL, NULL) == RSV_OK);
        CHECK_MSG(!r->debug.lists_used && rsv__lists_needed(r) == NULL,
                  "%zu samples at 128^2: lists used %d, needed counted %d", n, r->debug.lists_used,
                  rsv__lists_needed(r) != NULL);
        free(img);
        rsv_renderer_free(r);
        rsv_tf_free(tf);
        rsv_field_free(f);
        rsv_dataset_free(ds);
    }
    free(x), free(y), free(z), free(v);
}

int main(void)
{
    footprints();
    discs_in_float();
    against_march();
    estimated_points();
    needed_against_brute_force();
    simd_same();
    declined_and_cache();
    chosen_by_needed();
    return check_report("test_ray_lists");
}
