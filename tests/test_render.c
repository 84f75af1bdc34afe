/* test_render.c — the renderer's invariants: exact skipping changes no pixel; any thread
 * count gives the same pixels; progressive rendering ends in the same image and can be
 * cancelled; the ray dump matches the pixel; the default camera frames the bounds; and the
 * parsers of color.txt, config.txt and batch.txt accept the legacy forms and reject bad
 * input with the place named. Usage: test_render WORKDIR */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/ray/walk.h"
#include "../src/render/renderer.h"
#include "check.h"
#include "film_data.h"
#include "rsv.h"

static const char *dir;

static void write_file(const char *name, const char *text, char *path, size_t size)
{
    snprintf(path, size, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    fputs(text, f);
    fclose(f);
}

/* film-small, 6 frames, above a threshold */
static rsv_dataset *film_above(double threshold) { return film_data(6, threshold, 1); }

static rsv_dataset *film(void) { return film_above(5); }

static rsv_field *field_of(rsv_dataset *ds, rsv_interp_method m)
{
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.0072;
    fp.method = m;
    fp.kriging_max = 16;
    rsv_field *f = rsv_field_create();
    CHECK(rsv_field_build(f, ds, &fp) == RSV_OK);
    return f;
}

static int stop_after_first(void *user, int level, int stride, const uint8_t *rgba)
{
    (void)rgba;
    (void)stride;
    int *levels = user;
    *levels = level + 1;
    return level == 0; /* cancel after the first level */
}

static int count_levels(void *user, int level, int stride, const uint8_t *rgba)
{
    (void)rgba;
    int *strides = user;
    strides[level] = stride;
    return 0;
}

/* Cancellation from another thread, made deterministic: the render's progress callback
 * waits until the main thread has called rsv_renderer_cancel(). */
typedef struct cancel_sync {
    pthread_mutex_t lock;
    pthread_cond_t cond;
    int started, cancelled;
    rsv_renderer *r;
    uint8_t *rgba;
    rsv_status result;
} cancel_sync;

static int wait_for_cancel(void *user, double fraction)
{
    (void)fraction;
    cancel_sync *c = user;
    pthread_mutex_lock(&c->lock);
    c->started = 1;
    pthread_cond_broadcast(&c->cond);
    while (!c->cancelled)
        pthread_cond_wait(&c->cond, &c->lock);
    pthread_mutex_unlock(&c->lock);
    return 0;
}

static void *render_thread(void *arg)
{
    cancel_sync *c = arg;
    c->result = rsv_renderer_render(c->r, c->rgba, NULL, wait_for_cancel, c);
    return NULL;
}

static void cancel_from_thread(rsv_renderer *r, uint8_t *rgba)
{
    cancel_sync c = {PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER, 0, 0, r, rgba, RSV_OK};
    pthread_t t;
    CHECK(pthread_create(&t, NULL, render_thread, &c) == 0);
    pthread_mutex_lock(&c.lock);
    while (!c.started)
        pthread_cond_wait(&c.cond, &c.lock);
    rsv_renderer_cancel(r);
    c.cancelled = 1;
    pthread_cond_broadcast(&c.cond);
    pthread_mutex_unlock(&c.lock);
    pthread_join(t, NULL);
    CHECK(c.result == RSV_ERR_CANCELLED);
}

/* Exact skipping where only part of the volume can show (a TF transparent below s0): rays
 * outside the live cells' box jump over it, and the image still equals the unskipped one,
 * every point counted once; with a TF transparent everywhere nothing is estimated. */
static void live_range(void)
{
    rsv_dataset *ds = film();
    rsv_field *f = field_of(ds, RSV_INTERP_IDW);
    const int W = 61, H = 53;
    const size_t bytes = (size_t)W * H * 4;
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    /* one renderer for all, the most transparent TF first: skip flags kept from an earlier
     * setup would skip what a later TF shows */
    rsv_renderer *r = rsv_renderer_create();
    static const double s0[] = {2, 0.5, 0.3};
    for (int t = 0; t < 3; t++) {
        rsv_tf *tf = rsv_tf_create();
        const double x[3] = {0, s0[t] < 1 ? s0[t] : 0.5, 1};
        const double rgba[3][4] = {{0, 0, 1, 0}, {0, 1, 0, 0}, {1, 1, 1, s0[t] < 1 ? 0.9 : 0}};
        CHECK(rsv_tf_set_points(tf, 3, x, rgba) == RSV_OK);
        rsv_render_params p;
        rsv_render_params_init(&p);
        p.width = W;
        p.height = H;
        p.threads = 2;
        rsv_render_stats st_exact, st_none;
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        CHECK(rsv_renderer_render(r, a, &st_exact, NULL, NULL) == RSV_OK);
        p.skip = RSV_SKIP_NONE;
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        CHECK(rsv_renderer_render(r, b, &st_none, NULL, NULL) == RSV_OK);
        CHECK_MSG(max_diff(a, b, bytes) == 0, "TF above %g: exact skipping differs by %d", s0[t],
                  max_diff(a, b, bytes));
        CHECK(st_exact.estimates + st_exact.skipped == st_none.estimates);
        if (s0[t] > 1) {
            CHECK_MSG(st_exact.estimates == 0, "a transparent TF still estimated %llu points",
                      (unsigned long long)st_exact.estimates);
        } else {
            CHECK(st_exact.estimates > 0 && st_exact.estimates * 4 < st_none.estimates);
            int lit = 0;
            for (size_t k = 0; k < bytes; k += 4)
                lit += a[k] + a[k + 1] + a[k + 2] > 30;
            CHECK_MSG(lit > 5, "TF above %g: only %d lit pixels", s0[t], lit);
        }
        /* the same TF again, exact: the kept flags give the same image and counts */
        rsv_render_stats st_again;
        p.skip = RSV_SKIP_EXACT;
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        CHECK(rsv_renderer_render(r, b, &st_again, NULL, NULL) == RSV_OK);
        CHECK(memcmp(a, b, bytes) == 0 && st_again.estimates == st_exact.estimates);
        rsv_tf_free(tf);
    }
    rsv_renderer_free(r);
    free(a);
    free(b);
    rsv_field_free(f);
    rsv_dataset_free(ds);
}

/* A TF transparent for s up to s0, then rising to opaque white: exact skipping has cells to
 * skip and cells to estimate. */
static rsv_tf *clear_below(double s0)
{
    rsv_tf *tf = rsv_tf_create();
    const double x[3] = {0, s0, 1};
    const double rgba[3][4] = {{0, 0, 1, 0}, {0, 1, 0, 0}, {1, 1, 1, 0.9}};
    CHECK(rsv_tf_set_points(tf, 3, x, rgba) == RSV_OK);
    return tf;
}

/* The macrocells' reach against brute force: the Chebyshev distance to the nearest cell
 * not skippable, capped, on grids from one cell to a few thousand, from none not skippable
 * to all. */
static void skip_reach(void)
{
    static const int dims[][3] = {{13, 9, 7}, {1, 1, 1}, {20, 1, 3}, {2, 17, 5}};
    static const double density[] = {0, 0.004, 0.05, 0.3, 1};
    static const int caps[] = {1, 2, 5, 8};
    unsigned seed = 12345;
    int bad = 0, cases = 0, reached = 0;
    for (size_t g = 0; g < sizeof dims / sizeof dims[0]; g++)
        for (size_t dn = 0; dn < sizeof density / sizeof density[0]; dn++)
            for (size_t cp = 0; cp < sizeof caps / sizeof caps[0]; cp++) {
                const int *d = dims[g], cap = caps[cp];
                const size_t n = (size_t)d[0] * d[1] * d[2];
                unsigned char *skip = malloc(n), *live = malloc(n);
                for (size_t c = 0; c < n; c++) {
                    seed = seed * 1103515245u + 12345u;
                    live[c] = (double)(seed >> 8) / (double)(1u << 24) < density[dn];
                    skip[c] = !live[c];
                }
                CHECK(rsv__skip_reach(skip, d, cap) == 0);
                for (int z = 0; z < d[2]; z++)
                    for (int y = 0; y < d[1]; y++)
                        for (int x = 0; x < d[0]; x++) {
                            int want = cap;
                            for (int zz = 0; zz < d[2]; zz++)
                                for (int yy = 0; yy < d[1]; yy++)
                                    for (int xx = 0; xx < d[0]; xx++)
                                        if (live[((size_t)zz * d[1] + yy) * d[0] + xx]) {
                                            int m = abs(xx - x);
                                            m = abs(yy - y) > m ? abs(yy - y) : m;
                                            m = abs(zz - z) > m ? abs(zz - z) : m;
                                            want = m < want ? m : want;
                                        }
                            const int got = skip[((size_t)z * d[1] + y) * d[0] + x];
                            bad += got != want;
                            reached += want > 1 && want < cap;
                        }
                cases++;
                free(skip);
                free(live);
            }
    CHECK_MSG(bad == 0, "%d cells' reach differs from brute force (%d grids)", bad, cases);
    CHECK_MSG(reached > 100, "only %d cells with a reach between 1 and the cap", reached);
}

/* Exact skipping, ray by ray: over the macrocells of a real set-up, random rays walked as
 * the renderer walks them (rsv__ray_skip, else an estimate) visit every lattice point whose
 * cell is not skippable (or lies outside the grid), and count every other one. */
static void skip_exactness(void)
{
    rsv_dataset *ds = film();
    rsv_field *f = field_of(ds, RSV_INTERP_IDW);
    rsv_tf *tf = clear_below(0.3);
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = p.height = 16;
    rsv_renderer *r = rsv_renderer_create();
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
    const rsv__macrocells *mc = &r->mc;
    const size_t cells = (size_t)mc->dims[0] * mc->dims[1] * mc->dims[2];
    size_t far = 0, live = 0;
    for (size_t c = 0; c < cells; c++) {
        far += mc->skip[c] >= 3;
        live += mc->skip[c] == 0;
    }
    CHECK_MSG(far > 100 && live > 100, "%zu cells with a reach of 3 or more, %zu not skippable",
              far, live);
    unsigned seed = 777;
#define UNIFORM() ((seed = seed * 1103515245u + 12345u), (double)(seed >> 8) / (double)(1u << 24))
    uint64_t missed = 0, points = 0, visited = 0, miscounted = 0, live_points = 0;
    static char seen[1 << 16];
    for (int n = 0; n < 4000; n++) {
        /* the ray of a one-pixel camera (its direction is the forward vector), aimed at a
         * point of the bounds: most of them pass the data */
        double o[3], fwd[3];
        for (int a = 0; a < 3; a++) {
            const double ext = r->hi[a] - r->lo[a];
            o[a] = r->lo[a] - 0.3 * ext + 1.6 * ext * UNIFORM();
            fwd[a] = r->lo[a] + ext * UNIFORM() - o[a];
        }
        rsv__camera cam;
        rsv__ray ray;
        if (!rsv__camera_init(&cam, o, fwd, 30, 1, 1) ||
            !rsv__ray_begin(&cam, 0, 0, r->lo, r->hi, r->step, &ray))
            continue;
        const double total = rsv__ray_end(&ray, 0, INFINITY);
        if (total > (double)sizeof seen)
            continue;
        memset(seen, 0, (size_t)total);
        rsv__ray_acc acc;
        rsv__ray_acc_init(&acc);
        uint64_t skipped = 0, est = 0;
        for (double k = 0;;) {
            const double t = ray.t0 + k * ray.step;
            if (!(t <= ray.t1))
                break;
            const double q[3] = {ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1],
                                 ray.o[2] + t * ray.d[2]};
            if (rsv__ray_skip(mc, q, &ray, &k, &acc, &skipped))
                continue;
            seen[(size_t)k] = 1;
            est++;
            k += 1;
        }
        for (size_t k = 0; k < (size_t)total; k++) {
            const double t = ray.t0 + (double)k * ray.step;
            const double q[3] = {ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1],
                                 ray.o[2] + t * ray.d[2]};
            int c3[3];
            const long cell = rsv__macrocell_of(mc, q, c3);
            const int must = cell < 0 || mc->skip[cell] == 0;
            live_points += must;
            missed += must && !seen[k];
        }
        points += (uint64_t)total;
        visited += est;
        miscounted += est + skipped != (uint64_t)total;
    }
#undef UNIFORM
    CHECK_MSG(missed == 0, "exact skipping passed over %llu of %llu points in cells not skippable",
              (unsigned long long)missed, (unsigned long long)live_points);
    CHECK_MSG(miscounted == 0, "%llu rays' points visited and skipped do not add up",
              (unsigned long long)miscounted);
    CHECK_MSG(
        live_points > 1000 && visited * 5 < points,
        "%llu points in cells not skippable, %llu of %llu points visited: the test proves little",
        (unsigned long long)live_points, (unsigned long long)visited, (unsigned long long)points);
    rsv_renderer_free(r);
    rsv_tf_free(tf);
    rsv_field_free(f);
    rsv_dataset_free(ds);
}

/* Renders p with the ray mask (into a) and without (into b): the same pixels and counters.
 * Returns the mask the first render used. */
typedef struct mask_seen {
    int all, box_cells;
    size_t live, tiles; /* live tiles (all of them when it gave up) of tiles */
} mask_seen;

static mask_seen mask_case(rsv_renderer *r, rsv_field *f, const rsv_tf *tf,
                           const rsv_render_params *p, int progressive, uint8_t *a, uint8_t *b,
                           const char *what)
{
    rsv_render_stats s[2];
    mask_seen seen = {0, 0, 0, 0};
    for (int on = 1; on >= 0; on--) {
        CHECK(rsv_renderer_setup(r, f, tf, p) == RSV_OK);
        rsv__renderer_use_mask(r, on);
        uint8_t *img = on ? a : b;
        CHECK(progressive ? rsv_renderer_render_progressive(r, img, 8, NULL, NULL, &s[on]) == RSV_OK
                          : rsv_renderer_render(r, img, &s[on], NULL, NULL) == RSV_OK);
        if (on) {
            seen = (mask_seen){r->mask.live == NULL, r->mask.box_cells, 0,
                               (size_t)r->mask.tiles_x * (size_t)r->mask.tiles_y};
            for (size_t t = 0; t < seen.tiles; t++)
                seen.live += !r->mask.live || r->mask.live[t];
        }
    }
    const size_t bytes = (size_t)p->width * (size_t)p->height * 4;
    CHECK_MSG(memcmp(a, b, bytes) == 0 && s[0].rays == s[1].rays &&
                  s[0].estimates == s[1].estimates && s[0].skipped == s[1].skipped &&
                  s[0].terminated == s[1].terminated,
              "%s: with the mask, max diff %d, estimates %llu/%llu, skipped %llu/%llu", what,
              max_diff(a, b, bytes), (unsigned long long)s[1].estimates,
              (unsigned long long)s[0].estimates, (unsigned long long)s[1].skipped,
              (unsigned long long)s[0].skipped);
    rsv__renderer_use_mask(r, 1);
    return seen;
}

/* The ray mask: rays of tiles whose projection meets no cell that is not skippable are
 * answered without marching. With the mask and without it, the same pixels and counters,
 * for views where it answers most rays, where the data fill the view, from inside the
 * data (boxes reaching behind the eye), looking away, in DVR, MIP and sum, progressive. */
static void ray_mask(void)
{
    /* the projection is the inverse of the pixel's ray */
    rsv__camera c;
    CHECK(rsv__camera_init(&c, (const double[3]){0.3, -2, 0.7}, (const double[3]){-0.1, 1, -0.2},
                           40, 64, 48));
    double worst = 0;
    for (int j = 0; j < 48; j += 7)
        for (int i = 0; i < 64; i += 5)
            for (double t = 0.25; t < 9; t *= 3) {
                double d[3], pi = NAN, pj = NAN;
                rsv__ray_dir(&c, i, j, d);
                const double p[3] = {c.eye[0] + t * d[0], c.eye[1] + t * d[1], c.eye[2] + t * d[2]};
                CHECK(rsv__camera_project(&c, p, &pi, &pj));
                worst = fmax(worst, fmax(fabs(pi - i), fabs(pj - j)));
            }
    CHECK_MSG(worst < 1e-9, "projection is off a pixel's ray by %g pixels", worst);
    double pi, pj;
    CHECK(!rsv__camera_project(&c, (const double[3]){0.3, -3, 0.7}, &pi, &pj)); /* behind */
    CHECK(!rsv__camera_project(&c, c.eye, &pi, &pj));

    rsv_dataset *ds = film();
    rsv_field *f = field_of(ds, RSV_INTERP_IDW);
    rsv_tf *tf = clear_below(0.3);
    double lo[3], hi[3], mid[3];
    rsv_dataset_bounds(ds, lo, hi);
    for (int a = 0; a < 3; a++)
        mid[a] = 0.5 * (lo[a] + hi[a]);
    enum { DEFAULT, NEAR, INSIDE, AWAY, VIEWS };
    const int W = 101, H = 77; /* tiles cut at the right and bottom edges */
    const size_t bytes = (size_t)W * H * 4;
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    rsv_renderer *r = rsv_renderer_create();
    r->debug.lists = 0; /* the mask is the march's */
    int answered = 0, gave_up = 0;
    for (int view = 0; view < VIEWS; view++)
        for (int mode = RSV_MODE_DVR; mode <= RSV_MODE_SUM; mode++)
            for (int progressive = 0; progressive < 2; progressive++) {
                rsv_render_params p;
                rsv_render_params_init(&p);
                p.width = W;
                p.height = H;
                p.threads = 2;
                p.mode = (rsv_render_mode)mode;
                if (view != DEFAULT) {
                    p.camera_set = 1;
                    const double out = view == NEAR ? 0.6 : view == INSIDE ? 0 : 1;
                    for (int k = 0; k < 3; k++) {
                        p.eye[k] = mid[k] + (view == AWAY ? 2 : -out) * (hi[k] - lo[k]);
                        p.forward[k] = view == AWAY ? hi[k] - lo[k]
                                                    : (k == 2 ? 0.1 : 1) * (hi[k] - lo[k]);
                    }
                }
                char what[80];
                snprintf(what, sizeof what, "view %d mode %d progressive %d", view, mode,
                         progressive);
                const mask_seen m = mask_case(r, f, tf, &p, progressive, a, b, what);
                answered += view == DEFAULT && !m.all && m.box_cells == RSV__COARSE && m.live > 0 &&
                            m.live * 2 < m.tiles;
                gave_up += view == INSIDE && m.all;
                if (view == DEFAULT && mode == RSV_MODE_DVR) {
                    int lit = 0;
                    for (size_t k = 0; k < bytes; k += 4)
                        lit += a[k] + a[k + 1] + a[k + 2] > 30;
                    CHECK_MSG(lit > 5, "only %d lit pixels: the mask test proves nothing", lit);
                }
            }
    CHECK_MSG(answered == 6, "the default view's mask answered most rays in %d of 6 renders",
              answered);
    CHECK_MSG(gave_up > 0, "from inside the data the mask never gave up: the test of the "
                           "boxes around the eye is not exercised");
    /* the eye at the upper face of the block holding the live range's last cells along y,
     * within a few ulps either way, looking along +y: every box is behind the eye or on its
     * plane, but the rays' first point is the eye, which the walk may find in a live cell */
    {
        int placed = 0;
        for (int st = 0; st < 40 && placed < 60; st++) {
            rsv_render_params p;
            rsv_render_params_init(&p);
            p.width = 32;
            p.height = 24;
            p.step = 0.0036 * (1.02 + 0.013 * st); /* macrocells of 2 steps (> r) */
            CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
            const rsv__macrocells *mc = &r->mc;
            const int y = mc->live_hi[1];
            if (y < 0 || y % RSV__COARSE != RSV__COARSE - 1)
                continue;
            const double *origin = r->field->origin;
            const double face = mc->lo[1] + (y + 1) * mc->size;
            for (int z = 0; z < mc->dims[2]; z++)
                for (int xc = 0; xc < mc->dims[0]; xc++) {
                    if (mc->skip[((size_t)z * mc->dims[1] + y) * mc->dims[0] + xc])
                        continue;
                    double ey = face + origin[1];
                    for (int u = 0; u < 3; u++)
                        ey = nextafter(ey, -INFINITY);
                    for (int u = 0; u < 7; u++, ey = nextafter(ey, INFINITY)) {
                        rsv_render_params q = p;
                        q.camera_set = 1;
                        q.eye[0] = mc->lo[0] + (xc + 0.5) * mc->size + origin[0];
                        q.eye[1] = ey;
                        q.eye[2] = mc->lo[2] + (z + 0.5) * mc->size + origin[2];
                        q.forward[0] = q.forward[2] = 0;
                        q.forward[1] = 1;
                        char what[112];
                        snprintf(what, sizeof what,
                                 "eye at a live block's face (step %g, cell %d,%d,%d, ulp %d)",
                                 p.step, xc, y, z, u - 3);
                        mask_case(r, f, tf, &q, 0, a, b, what);
                        placed++;
                    }
                    z = mc->dims[2]; /* one cell a step */
                    break;
                }
        }
        CHECK_MSG(placed >= 14, "only %d eyes placed at a live block's upper face", placed);
    }
    /* a new camera without a new set-up (rsv_renderer_set_camera, as movies do) builds a new
     * mask: the same image as a set-up at that camera without the mask */
    {
        rsv_render_params p;
        rsv_render_params_init(&p);
        p.width = W;
        p.height = H;
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        CHECK(rsv_renderer_render(r, a, NULL, NULL, NULL) == RSV_OK);
        double eye[3], fwd[3], fov;
        rsv_renderer_camera(r, eye, fwd, &fov);
        /* turned right by ~10 degrees (a third of the field of view): the data move across
         * the image, where a mask kept from the first view would be wrong */
        const double turned[3] = {fwd[0] + 0.18 * r->cam.r[0], fwd[1] + 0.18 * r->cam.r[1],
                                  fwd[2] + 0.18 * r->cam.r[2]};
        CHECK(rsv_renderer_set_camera(r, eye, turned, fov) == RSV_OK);
        rsv_render_stats s_moved, s_fresh;
        CHECK(rsv_renderer_render(r, a, &s_moved, NULL, NULL) == RSV_OK);
        const int moved_masked = r->mask.live != NULL;
        p.camera_set = 1;
        memcpy(p.eye, eye, sizeof eye);
        memcpy(p.forward, turned, sizeof turned);
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        rsv__renderer_use_mask(r, 0);
        CHECK(rsv_renderer_render(r, b, &s_fresh, NULL, NULL) == RSV_OK);
        rsv__renderer_use_mask(r, 1);
        CHECK_MSG(moved_masked && memcmp(a, b, bytes) == 0 &&
                      s_moved.estimates == s_fresh.estimates && s_moved.skipped == s_fresh.skipped,
                  "after rsv_renderer_set_camera: masked %d, max diff %d, estimates %llu/%llu",
                  moved_masked, max_diff(a, b, bytes), (unsigned long long)s_moved.estimates,
                  (unsigned long long)s_fresh.estimates);
    }
    /* a finer field: in MIP, more live blocks than a small image projects, so super-blocks */
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.0024;
    rsv_field *fine = rsv_field_create();
    CHECK(rsv_field_build(fine, ds, &fp) == RSV_OK);
    int supers = 0;
    for (int mode = RSV_MODE_DVR; mode <= RSV_MODE_MIP; mode++) {
        rsv_render_params p;
        rsv_render_params_init(&p);
        p.width = W;
        p.height = H;
        p.mode = (rsv_render_mode)mode;
        const mask_seen m = mask_case(r, fine, tf, &p, 0, a, b,
                                      mode == RSV_MODE_DVR ? "fine field, DVR" : "fine field, MIP");
        /* DVR's live blocks fit; MIP's (every cell with a sample) need super-blocks */
        const int want = mode == RSV_MODE_DVR ? RSV__COARSE : RSV__COARSE * RSV__COARSER;
        supers += !m.all && m.box_cells == want && m.live < m.tiles;
    }
    CHECK_MSG(supers == 2, "the fine field's masks used the expected boxes in %d of 2 renders",
              supers);
    rsv_field_free(fine);
    rsv_renderer_free(r);
    rsv_tf_free(tf);
    free(a);
    free(b);
    rsv_field_free(f);
    rsv_dataset_free(ds);
}

static void images(void)
{
    rsv_dataset *ds = film();
    rsv_tf *tf = rsv_tf_create();
    const int W = 67, H = 45; /* not powers of two */
    const size_t bytes = (size_t)W * H * 4;
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    for (int method = 0; method < 2; method++)
        for (int mode = 0; mode < 3; mode++) {
            rsv_field *f = field_of(ds, (rsv_interp_method)method);
            rsv_render_params p;
            rsv_render_params_init(&p);
            p.width = W;
            p.height = H;
            p.mode = (rsv_render_mode)mode;
            rsv_renderer *r = rsv_renderer_create();
            CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
            rsv_render_stats st_exact, st_none;
            p.threads = 2;
            CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
            CHECK(rsv_renderer_render(r, a, &st_exact, NULL, NULL) == RSV_OK);
            p.skip = RSV_SKIP_NONE;
            p.threads = 1;
            CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
            CHECK(rsv_renderer_render(r, b, &st_none, NULL, NULL) == RSV_OK);
            CHECK_MSG(max_diff(a, b, bytes) == 0, "method %d mode %d: exact skipping differs by %d",
                      method, mode, max_diff(a, b, bytes));
            CHECK(st_none.skipped == 0);
            /* every lattice point is either estimated or skipped (rays stop at the same point) */
            CHECK_MSG(st_exact.estimates + st_exact.skipped == st_none.estimates,
                      "method %d mode %d: %llu estimated + %llu skipped != %llu points", method,
                      mode, (unsigned long long)st_exact.estimates,
                      (unsigned long long)st_exact.skipped, (unsigned long long)st_none.estimates);
            if (method == 0 && mode == 0)
                CHECK_MSG(st_exact.skipped > st_exact.estimates, "exact skipping skipped only %llu",
                          (unsigned long long)st_exact.skipped);
            /* any thread count gives the same pixels (as libvips checks) */
            p.skip = RSV_SKIP_EXACT;
            static const int thread_counts[] = {1, 3, 7};
            for (int t = 0; t < 3; t++) {
                p.threads = thread_counts[t];
                CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
                CHECK(rsv_renderer_render(r, b, NULL, NULL, NULL) == RSV_OK);
                CHECK_MSG(memcmp(a, b, bytes) == 0, "%d threads differ", thread_counts[t]);
            }
            /* progressive: the final image equals the render; each ray cast once */
            int strides[8] = {0};
            rsv_render_stats st_prog;
            p.threads = 2;
            CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
            memset(b, 0, bytes);
            CHECK(rsv_renderer_render_progressive(r, b, 16, count_levels, strides, &st_prog) ==
                  RSV_OK);
            CHECK(memcmp(a, b, bytes) == 0);
            CHECK(st_prog.rays == (uint64_t)W * H && st_prog.levels == 5);
            CHECK(strides[0] == 16 && strides[4] == 1);
            rsv_renderer_free(r);
            rsv_field_free(f);
        }
    /* every interpolator works in the renderer: IDW with power 3, anisotropy, octree leaf mode */
    for (int variant = 0; variant < 3; variant++) {
        rsv_field_params fp;
        rsv_field_params_init(&fp);
        fp.radius = 0.0072;
        if (variant == 0)
            fp.power = 3;
        if (variant == 1) {
            const double spd[9] = {2, 0.5, -0.3, 0.5, 1, 0.2, -0.3, 0.2, 0.7};
            memcpy(fp.aniso, spd, sizeof spd);
        }
        if (variant == 2) {
            fp.index = RSV_INDEX_OCTREE;
            fp.leaf_mode = 1;
        }
        rsv_field *fv = rsv_field_create();
        CHECK(rsv_field_build(fv, ds, &fp) == RSV_OK);
        rsv_render_params pv;
        rsv_render_params_init(&pv);
        pv.width = W;
        pv.height = H;
        rsv_renderer *rv = rsv_renderer_create();
        CHECK(rsv_renderer_setup(rv, fv, tf, &pv) == RSV_OK);
        CHECK(rsv_renderer_render(rv, a, NULL, NULL, NULL) == RSV_OK);
        pv.skip = RSV_SKIP_NONE;
        CHECK(rsv_renderer_setup(rv, fv, tf, &pv) == RSV_OK);
        CHECK(rsv_renderer_render(rv, b, NULL, NULL, NULL) == RSV_OK);
        CHECK_MSG(memcmp(a, b, bytes) == 0, "variant %d: skipping changed the image", variant);
        int lit = 0;
        for (size_t k = 0; k < bytes; k += 4)
            lit += a[k] + a[k + 1] + a[k + 2] > 30;
        CHECK_MSG(lit > 20, "variant %d: only %d lit pixels", variant, lit);
        rsv_renderer_free(rv);
        rsv_field_free(fv);
    }
    /* cancellation from the level callback; a cancelled renderer renders again afterwards */
    rsv_field *f = field_of(ds, RSV_INTERP_IDW);
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = W;
    p.height = H;
    rsv_renderer *r = rsv_renderer_create();
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
    int levels = 0;
    CHECK(rsv_renderer_render_progressive(r, b, 8, stop_after_first, &levels, NULL) ==
          RSV_ERR_CANCELLED);
    CHECK(levels == 1);
    CHECK(strstr(rsv_renderer_error(r), "cancel") != NULL);
    CHECK(rsv_renderer_render(r, b, NULL, NULL, NULL) == RSV_OK);
    cancel_from_thread(r, a);
    CHECK(rsv_renderer_render(r, b, NULL, NULL, NULL) == RSV_OK);
    /* the ray dump: its last accumulated colour is the pixel's */
    char path[512];
    snprintf(path, sizeof path, "%s/ray.csv", dir);
    int ti = W / 2, tj = H / 2;
    CHECK(rsv_renderer_trace(r, ti, tj, path) == RSV_OK);
    FILE *fp = fopen(path, "r");
    char line[512], last[512] = "";
    int lines = 0;
    CHECK(fgets(line, sizeof line, fp) && strncmp(line, "t,x,y,z,value,s,r,g,b,a", 23) == 0);
    while (fgets(line, sizeof line, fp)) {
        strcpy(last, line);
        lines++;
    }
    fclose(fp);
    double t = 0, x = 0, y = 0, z = 0, v = 0, s = 0, cr = 0, cg = 0, cb = 0, ca = 0;
    CHECK(lines > 10 && sscanf(last, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &x, &y, &z, &v,
                               &s, &cr, &cg, &cb, &ca) == 10);
    const uint8_t *px = b + 4 * ((size_t)tj * W + ti);
    CHECK_MSG(abs(px[0] - (int)lround(255 * cr)) <= 1 && abs(px[1] - (int)lround(255 * cg)) <= 1 &&
                  abs(px[2] - (int)lround(255 * cb)) <= 1,
              "trace colour %g %g %g vs pixel %d %d %d", cr, cg, cb, px[0], px[1], px[2]);
    CHECK(rsv_renderer_trace(r, W, 0, path) == RSV_ERR_ARGUMENT);
    /* the default camera frames the bounds: every corner projects inside the image */
    double eye[3], fwd[3], lo[3], hi[3], fov;
    rsv_renderer_camera(r, eye, fwd, &fov);
    rsv_dataset_bounds(ds, lo, hi);
    rsv__camera cam;
    CHECK(rsv__camera_init(&cam, eye, fwd, fov, W, H));
    int inside = 1;
    for (int c = 0; c < 8; c++) {
        double pt[3] = {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]};
        double v3[3] = {pt[0] - eye[0], pt[1] - eye[1], pt[2] - eye[2]};
        double zc = rsv__dot(v3, cam.f);
        double X = rsv__dot(v3, cam.r) / (zc * cam.tan_half * cam.aspect);
        double Y = rsv__dot(v3, cam.u) / (zc * cam.tan_half);
        inside &= zc > 0 && fabs(X) <= 1 && fabs(Y) <= 1;
    }
    CHECK(inside);
    double dir3[3] = {eye[0] - 0.5 * (lo[0] + hi[0]), eye[1] - 0.5 * (lo[1] + hi[1]),
                      eye[2] - 0.5 * (lo[2] + hi[2])};
    rsv__normalize(dir3);
    CHECK_NEAR(dir3[0], 1 / sqrt(1 + 0.64 + 0.25), 1e-9);
    /* bad parameters */
    rsv_render_params bad = p;
    bad.width = 0;
    CHECK(rsv_renderer_setup(r, f, tf, &bad) == RSV_ERR_ARGUMENT);
    bad = p;
    bad.width = RSV_MAX_IMAGE_SIDE + 1;
    CHECK(rsv_renderer_setup(r, f, tf, &bad) == RSV_ERR_ARGUMENT);
    bad = p;
    bad.fov_deg = 180;
    CHECK(rsv_renderer_setup(r, f, tf, &bad) == RSV_ERR_ARGUMENT);
    bad = p;
    bad.camera_set = 1;
    CHECK(rsv_renderer_setup(r, f, tf, &bad) == RSV_ERR_ARGUMENT); /* zero forward */
    CHECK(strstr(rsv_renderer_error(r), "forward") != NULL);
    bad = p;
    bad.step = -1;
    CHECK(rsv_renderer_setup(r, f, tf, &bad) == RSV_ERR_ARGUMENT);
    bad = p;
    bad.opacity_threshold = 1.5;
    CHECK(rsv_renderer_setup(r, f, tf, &bad) == RSV_ERR_ARGUMENT);
    bad = p;
    bad.step = 1e-12; /* 10^12 points a ray: refused, never an endless render */
    CHECK(rsv_renderer_setup(r, f, tf, &bad) == RSV_ERR_ARGUMENT);
    CHECK(strstr(rsv_renderer_error(r), "too small") != NULL);
    rsv_renderer_free(r);
    rsv_field_free(f);
    free(a);
    free(b);
    rsv_tf_free(tf);
    rsv_dataset_free(ds);
}

static void camera_math(void)
{
    rsv__camera c;
    const double eye[3] = {0, 0, 0}, down[3] = {0, 0, -2};
    CHECK(rsv__camera_init(&c, eye, down, 90, 4, 2));
    CHECK_NEAR(c.u[1], 1, 1e-12); /* forward along z: up is +y */
    CHECK_NEAR(c.r[0] * c.r[0] + c.r[1] * c.r[1] + c.r[2] * c.r[2], 1, 1e-12);
    double d[3];
    rsv__ray_dir(&c, 0, 0, d); /* top-left pixel looks up-left */
    CHECK(rsv__dot(d, c.u) > 0 && rsv__dot(d, c.r) < 0);
    const double zero[3] = {0, 0, 0};
    CHECK(!rsv__camera_init(&c, eye, zero, 30, 4, 4));
    const double o[3] = {-1, 0.5, 0.5}, dx[3] = {1, 0, 0}, lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    const double inv[3] = {1, INFINITY, INFINITY}; /* 1 / dx */
    double t0, t1;
    CHECK(rsv__slab_inv(o, dx, inv, lo, hi, &t0, &t1) && t0 == 1 && t1 == 2);
    const double inside[3] = {0.5, 0.5, 0.5};
    CHECK(rsv__slab_inv(inside, dx, inv, lo, hi, &t0, &t1) && t0 == 0 && t1 == 0.5);
    const double behind[3] = {2, 0.5, 0.5}, beside[3] = {0.5, 1.5, 0.5};
    CHECK(!rsv__slab_inv(behind, dx, inv, lo, hi, &t0, &t1));
    CHECK(!rsv__slab_inv(beside, dx, inv, lo, hi, &t0, &t1)); /* parallel to y, outside it */
    /* a pixel's ray: t0, t1 as the slab's, k_cap two points past t1 */
    rsv__ray ray;
    CHECK(rsv__camera_init(&c, (const double[3]){-1, 0.5, 0.5}, (const double[3]){1, 0, 0}, 30, 1,
                           1));
    CHECK(rsv__ray_begin(&c, 0, 0, lo, hi, 0.3, &ray) && ray.t0 == 1 && ray.t1 == 2 &&
          ray.k_cap == floor(1 / 0.3) + 2 && ray.inv_step == 1 / 0.3);
    CHECK_NEAR(rsv__alpha_for_step(0.5, 2), 0.75, 1e-15);
    CHECK(rsv__normalised(1, 0.1) == 0 && rsv__normalised(0.5, 0.1) == 0);
    CHECK_NEAR(rsv__normalised(100, 1 / log(1e4)), 0.5, 1e-12);
    CHECK(rsv__normalised(1e9, 1 / log(1e4)) == 1);
    CHECK(rsv__to8(0.5) == 128 && rsv__to8(-1) == 0 && rsv__to8(2) == 255);
}

static void parsers(void)
{
    char path[512], why[1024];
    rsv_tf *tf = rsv_tf_create();
    double rgba[4];
    write_file("tf5.txt", "# x r g b a\n0 0 0 0 0\n0.5 255 0 0 51\n1 255 255 255 255\n", path,
               sizeof path);
    CHECK(rsv_tf_load(tf, path, 0) == RSV_OK && rsv_tf_count(tf) == 3);
    rsv_tf_eval(tf, 0.25, rgba);
    CHECK_NEAR(rgba[0], 0.5, 1e-12);
    CHECK_NEAR(rgba[3], 0.1, 1e-12);
    rsv_tf_eval(tf, 2, rgba);
    CHECK(rgba[1] == 1);
    write_file("tf4.txt", "0 0 0 0\n255 0 0 255\n0 0 255 255\n", path, sizeof path);
    CHECK(rsv_tf_load(tf, path, 3) == RSV_OK && rsv_tf_count(tf) == 3);
    double x;
    rsv_tf_point(tf, 1, &x, rgba);
    CHECK(x == 0.5 && rgba[0] == 1);
    CHECK(rsv_tf_load(tf, path, 4) == RSV_ERR_FORMAT && strstr(rsv_tf_error(tf), "COLOR_BANDS"));
    static const struct {
        const char *text, *expect;
    } bad_tf[] = {{"0 0 0 0 0\n0.5 1 1 1 1\n0.4 1 1 1 1\n", "line 3"},
                  {"0 0 0 0 0\n0.5 1 1 1\n", "do not mix"},
                  {"0 300 0 0 0\n", "outside 0-255"},
                  {"0 0 0\n", "found 3"},
                  {"0 a 0 0 0\n", "not a number"},
                  {"# empty\n", "no colour lines"},
                  {"1.5 0 0 0 0\n", "outside [0, 1]"}};
    for (size_t i = 0; i < sizeof bad_tf / sizeof *bad_tf; i++) {
        write_file("bad_tf.txt", bad_tf[i].text, path, sizeof path);
        CHECK_MSG(rsv_tf_load(tf, path, 0) == RSV_ERR_FORMAT &&
                      strstr(rsv_tf_error(tf), bad_tf[i].expect),
                  "'%s': %s", bad_tf[i].text, rsv_tf_error(tf));
        CHECK(rsv_tf_count(tf) == 3); /* unchanged */
    }
    CHECK(rsv_tf_set_colormap(tf, "magma") == RSV_OK);
    rsv_tf_eval(tf, 0.1, rgba);
    CHECK(rgba[3] == 0); /* the ramp starts at 0.15 */
    /* The conventions' ramp (§4) alpha = ((s - 0.15) / 0.85)^2 at the colormap's 65 points, the faint ones
     * (below 0.01, from s = 0.15 to 0.235) included, and linear between them */
    for (int k = 0; k <= 64; k++) {
        const double x = k / 64.0, ramp = x > 0.15 ? (x - 0.15) / 0.85 : 0;
        rsv_tf_eval(tf, x, rgba);
        CHECK_MSG(fabs(rgba[3] - ramp * ramp) < 1e-12, "ramp at %g: %g, expected %g", x, rgba[3],
                  ramp * ramp);
        if (k < 64) {
            double next[4];
            const double x1 = (k + 1) / 64.0, r1 = x1 > 0.15 ? (x1 - 0.15) / 0.85 : 0;
            rsv_tf_eval(tf, x + 0.25 / 64, next);
            CHECK_MSG(fabs(next[3] - (0.75 * ramp * ramp + 0.25 * r1 * r1)) < 1e-12,
                      "ramp between %g and %g", x, x1);
        }
    }
    rsv_tf_eval(tf, 10 / 64.0, rgba);
    CHECK(rgba[3] > 0 && rgba[3] < 0.01); /* faint, not zero */
    CHECK(rsv_tf_set_colormap(tf, "jet") == RSV_ERR_ARGUMENT);
    /* save keeps the previous version as path~ */
    snprintf(path, sizeof path, "%s/saved.txt", dir);
    CHECK(rsv_tf_save(tf, path) == RSV_OK && rsv_tf_save(tf, path) == RSV_OK);
    char backup[600];
    snprintf(backup, sizeof backup, "%s~", path);
    FILE *bf = fopen(backup, "r");
    CHECK(bf != NULL);
    if (bf)
        fclose(bf);
    rsv_tf_free(tf);

    rsv_settings s;
    rsv_settings_init(&s);
    write_file("config.txt",
               "# legacy RSV\nINTERPOLATION_RADIUS=0.004\nRESOLUTION=256\nINTERPOLATION_MODE=0\n"
               "DATA_STRUCTURE = 0\nNEIGHBOUR_MODE=0\nSTEP_SIZE=0.002\n"
               "ANISO_MATRIX=2 0 0 0 1 0 0 0 1\nEYE_INITIAL=1 2 3\nFORWARD_INITIAL=-1 0 0\n"
               "FILTERING_THRESHOLD=10\nMEDIAN_FILTERING=1\nNUM_THREADS=2\nCOLOR_BANDS=8\n"
               "OPACITY_THRESHOLD=0.95\nTHRESHOLD_MEDIAN_FILTER=12\nVARIOGRAM_RADIUS=0.01\n"
               "BATCH_SIZE=1000000\nSTEP_FACTOR=1.5\nSTEP_LIMIT=4\nGRID_SPACING=0.05\n"
               "GRID_BASE=0 0 0\nVERBOSE=1\nDEFAULT_FOLDER=/data/scan\n",
               path, sizeof path);
    CHECK_MSG(rsv_settings_read_config(&s, path, why, sizeof why) == RSV_OK, "%s", why);
    CHECK(s.field.radius == 0.004 && s.radius_set && s.render.width == 256 &&
          s.render.height == 256);
    CHECK(s.field.method == RSV_INTERP_KRIGING && s.field.index == RSV_INDEX_OCTREE &&
          s.field.leaf_mode);
    CHECK(s.render.step == 0.002 && s.field.aniso[0] == 2 && s.render.camera_set);
    CHECK(s.render.eye[2] == 3 && s.render.forward[0] == -1 && s.load.threshold == 10);
    CHECK(s.median && s.field.threads == 2 && s.color_bands == 8 &&
          s.render.opacity_threshold == 0.95);
    CHECK(s.median_sigma == 12 && s.field.variogram_radius == 0.01 && s.load.batch_size == 1000000);
    CHECK(s.render.step_factor == 1.5 && s.render.step_limit == 4 && s.grid_spacing == 0.05);
    CHECK(strcmp(s.default_folder, "/data/scan") == 0 && s.verbose == 1);
    static const struct {
        const char *text, *expect;
    } bad_cfg[] = {{"STEP_SIZ=0.1\n", "line 1: unknown key STEP_SIZ (did you mean STEP_SIZE?)"},
                   {"\n\nINTERPOLATON_RADIUS=1\n",
                    "line 3: unknown key INTERPOLATON_RADIUS (did you mean INTERPOLATION_RADIUS?)"},
                   {"INTERPOLATION_RADIUS=abc\n", "INTERPOLATION_RADIUS = 'abc': not a number"},
                   {"INTERPOLATION_RADIUS=-1\n", "must be greater than 0"},
                   {"RESOLUTION=0\n", "RESOLUTION"},
                   {"RESOLUTION=20000\n", "RESOLUTION"},
                   {"INTERPOLATION_MODE=3\n", "must be 0 (kriging)"},
                   {"ANISO_MATRIX=1 0 0\n", "9 numbers"},
                   {"EYE_INITIAL=1 2\n", "3 numbers"},
                   {"OPACITY_THRESHOLD=2\n", "(0, 1]"},
                   {"just words\n", "expected NAME=value"},
                   {"STEP_SIZE=\n", "has no value"}};
    for (size_t i = 0; i < sizeof bad_cfg / sizeof *bad_cfg; i++) {
        write_file("bad.txt", bad_cfg[i].text, path, sizeof path);
        rsv_settings_init(&s);
        CHECK_MSG(rsv_settings_read_config(&s, path, why, sizeof why) == RSV_ERR_FORMAT &&
                      strstr(why, bad_cfg[i].expect) && strstr(why, "bad.txt"),
                  "'%s': %s", bad_cfg[i].text, why);
    }
    CHECK(rsv_settings_read_config(&s, "/no/such/config.txt", why, sizeof why) == RSV_ERR_IO);

    /* batch.txt: keys and frame counts; parallel keys do not turn */
    write_file("batch.txt", "0 0 0 1 0 0\n4\n4 0 0 1 0 0\n2\n4 0 0 0 1 0\n", path, sizeof path);
    rsv_camera_key *keys;
    size_t n;
    CHECK(rsv_camera_path_load(path, &keys, &n, why, sizeof why) == RSV_OK && n == 3);
    CHECK(rsv_camera_path_frames(keys, n) == 7);
    double e[3], fw[3];
    rsv_camera_path_at(keys, n, 2, e, fw);
    CHECK_NEAR(e[0], 2, 1e-12);
    CHECK_NEAR(fw[0], 1, 1e-12);           /* parallel keys: no turn, and no NaN */
    rsv_camera_path_at(keys, n, 5, e, fw); /* half way through a 90-degree turn */
    CHECK_NEAR(fw[0], sqrt(0.5), 1e-12);
    CHECK_NEAR(fw[1], sqrt(0.5), 1e-12);
    rsv_camera_path_at(keys, n, 6, e, fw);
    CHECK_NEAR(fw[1], 1, 1e-12);
    free(keys);
    write_file("batch_opposite.txt", "0 0 0 1 0 0\n2\n0 0 0 -1 0 0\n", path, sizeof path);
    CHECK(rsv_camera_path_load(path, &keys, &n, why, sizeof why) == RSV_OK);
    rsv_camera_path_at(keys, n, 1, e, fw);
    CHECK(isfinite(fw[0]) && fabs(fw[0]) < 1e-9 && fabs(sqrt(rsv__dot(fw, fw)) - 1) < 1e-12);
    free(keys);
    static const struct {
        const char *text, *expect;
    } bad_batch[] = {{"0 0 0 1 0\n", "line 1: expected a camera key"},
                     {"0 0 0 1 0 0\nx\n", "line 2: not a number"},
                     {"0 0 0 1 0 0\n2.5\n1 1 1 1 0 0\n", "line 2: expected the frame count"},
                     {"0 0 0 0 0 0\n", "forward vector is zero"},
                     {"0 0 0 1 0 0\n5\n", "no key follows"},
                     {"# nothing\n", "no camera keys"}};
    for (size_t i = 0; i < sizeof bad_batch / sizeof *bad_batch; i++) {
        write_file("bad_batch.txt", bad_batch[i].text, path, sizeof path);
        CHECK_MSG(rsv_camera_path_load(path, &keys, &n, why, sizeof why) == RSV_ERR_FORMAT &&
                      strstr(why, bad_batch[i].expect),
                  "'%s': %s", bad_batch[i].text, why);
    }
    const double centre[3] = {1, 1, 0}, eye0[3] = {2, 1, 5};
    rsv_camera_orbit(centre, eye0, 4, 1, e, fw); /* a quarter turn about z */
    CHECK_NEAR(e[0], 1, 1e-12);
    CHECK_NEAR(e[1], 2, 1e-12);
    CHECK_NEAR(e[2], 5, 1e-12);
}

/* A renderer set up again keeps what does not depend on the change (the macrocells of a
 * field and step) and redoes what does: after a new step, a rebuilt field or another field,
 * it renders exactly what a fresh renderer renders. */
static void setup_again(void)
{
    /* the bright part alone, then everything: macrocells of the first that were kept would
     * skip space that the second fills */
    rsv_dataset *bright = film_above(300), *all = film();
    rsv_tf *tf = rsv_tf_create();
    const int W = 40, H = 30;
    const size_t bytes = (size_t)W * H * 4;
    uint8_t *a = malloc(bytes), *b = malloc(bytes), *prev = malloc(bytes);
    rsv_field *f = field_of(bright, RSV_INTERP_IDW), *g = rsv_field_create();
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.012; /* a wider radius: other macrocells, other pixels */
    CHECK(rsv_field_build(g, all, &fp) == RSV_OK);
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = W;
    p.height = H;
    p.camera_set = 1; /* one camera throughout, so that only the field and the step change */
    double lo[3], hi[3];
    rsv_dataset_bounds(all, lo, hi);
    rsv_default_camera(lo, hi, p.fov_deg, W, H, p.eye, p.forward);
    rsv_renderer *kept = rsv_renderer_create();
    CHECK(rsv_renderer_setup(kept, f, tf, &p) == RSV_OK);
    CHECK(rsv_renderer_render(kept, prev, NULL, NULL, NULL) == RSV_OK);
    /* a new step; the same field object rebuilt over all samples (same step); another
     * field; a new step */
    struct {
        rsv_field *field;
        double step;
    } steps[] = {{f, 0.002}, {f, 0.002}, {g, 0.004}, {g, 0}};
    int changed = 0;
    for (int k = 0; k < 4; k++) {
        if (k == 1)
            CHECK(rsv_field_build(f, all, &fp) == RSV_OK);
        p.step = steps[k].step;
        CHECK(rsv_renderer_setup(kept, steps[k].field, tf, &p) == RSV_OK);
        CHECK(rsv_renderer_render(kept, a, NULL, NULL, NULL) == RSV_OK);
        rsv_renderer *fresh = rsv_renderer_create();
        CHECK(rsv_renderer_setup(fresh, steps[k].field, tf, &p) == RSV_OK);
        memset(b, 0, bytes);
        CHECK(rsv_renderer_render(fresh, b, NULL, NULL, NULL) == RSV_OK);
        CHECK_MSG(memcmp(a, b, bytes) == 0,
                  "set-up %d: a reused renderer differs from a fresh one "
                  "by up to %d",
                  k, max_diff(a, b, bytes));
        changed += memcmp(a, prev, bytes) != 0; /* each change shows, or the test proves nothing */
        memcpy(prev, a, bytes);
        rsv_renderer_free(fresh);
    }
    CHECK_MSG(changed == 4, "only %d of 4 set-ups changed the image", changed);
    rsv_renderer_free(kept);
    rsv_field_free(f);
    rsv_field_free(g);
    rsv_tf_free(tf);
    rsv_dataset_free(bright);
    rsv_dataset_free(all);
    free(a);
    free(b);
    free(prev);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: test_render WORKDIR\n");
        return 2;
    }
    dir = argv[1];
    camera_math();
    parsers();
    images();
    live_range();
    skip_reach();
    skip_exactness();
    ray_mask();
    setup_again();
    return check_report("test_render");
}
