/* test_suggest.c — the analysis that chooses settings from the data (rsv_dataset_suggest,
 * docs/suggest.md), rsv_dataset_threshold and rsv_tf_set_colormap_range, against values
 * worked out by hand on synthetic data whose answers are known. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "rsv.h"

#define NX 60
#define NY 60
#define NZ 20
#define A 0.01 /* in-layer pitch */
#define B 0.03 /* layer spacing (along z) */

/* A detector-like lattice: NZ layers of NX x NY pixels, background `bg` everywhere but a
 * ball of radius `spot_r` around `spot` of intensity `peak`. Frames are the layers. */
static rsv_dataset *lattice(double bg, double peak, const double spot[3], double spot_r, int frames,
                            size_t *in_spot)
{
    const size_t n = (size_t)NX * NY * NZ;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
    double *v = malloc(n * sizeof *v);
    int32_t *f = malloc(n * sizeof *f);
    size_t k = 0, inside = 0;
    for (int l = 0; l < NZ; l++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++, k++) {
                x[k] = i * A, y[k] = j * A, z[k] = l * B;
                const double d = hypot(hypot(x[k] - spot[0], y[k] - spot[1]), z[k] - spot[2]);
                v[k] = d < spot_r ? peak : bg;
                inside += d < spot_r;
                f[k] = l;
            }
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, n, x, y, z, v, frames ? f : NULL) == RSV_OK);
    free(x), free(y), free(z), free(v), free(f);
    *in_spot = inside;
    return ds;
}

static void test_counts(void)
{
    /* counts: background 1 (median 1, MAD 0: Poisson's sqrt(1) = 1), threshold 1 + 3 = 4 */
    const double spot[3] = {0.30, 0.30, 0.30};
    size_t inside;
    rsv_dataset *ds = lattice(1, 1000, spot, 0.055, 1, &inside);
    rsv_suggestion g;
    CHECK(rsv_dataset_suggest(ds, 2, &g) == RSV_OK);
    CHECK_NEAR(g.background, 1, 0);
    CHECK_NEAR(g.background_sigma, 1, 0);
    CHECK_NEAR(g.threshold, 4, 0);
    CHECK_MSG(g.signal == inside, "%zu signal samples, %zu in the spot", g.signal, inside);
    CHECK_NEAR(g.frame_background[0], 1, 0); /* every layer's median is the background */
    CHECK_NEAR(g.frame_background[1], 1, 0);
    /* the spacing where the signal is: the pixel pitch and the layer spacing */
    CHECK_NEAR(g.spacing.in_layer, A, 1e-6);
    CHECK_NEAR(g.spacing.between_layer, B, 1e-6);
    const double cover = 1.2 * sqrt(0.25 * B * B + 0.5 * A * A);
    CHECK_NEAR(g.radius, fmax(2 * A, cover), 1e-6);
    CHECK_NEAR(g.step, g.radius / 2, 1e-12);
    /* the TF: from the threshold to the maximum */
    CHECK_NEAR(g.tf_low, 4, 0);
    CHECK_NEAR(g.tf_high, 1000, 0);
    /* the camera frames the spot: its samples' box (the ball), widened by r, not the data's */
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    for (int a = 0; a < 3; a++) {
        CHECK_MSG(g.lo[a] >= spot[a] - 0.055 - g.radius - 1e-9 &&
                      g.hi[a] <= spot[a] + 0.055 + g.radius + 1e-9,
                  "axis %d: [%g, %g] around %g", a, g.lo[a], g.hi[a], spot[a]);
        CHECK(g.hi[a] - g.lo[a] < 0.5 * (hi[a] - lo[a]));
    }
    /* the feature depth: the ball's mean chord (4/3 of its radius) in steps, within a cell
     * (2r) */
    const double chord = 4.0 / 3.0 * 0.055;
    CHECK_MSG(fabs(g.feature_size - chord) < 2 * g.radius, "mean chord %g, the ball's %g",
              g.feature_size, chord);
    CHECK(g.feature_steps >= 1 && g.feature_steps <= 64);
    CHECK_NEAR(g.feature_steps, g.feature_size / g.step, 1e-9);

    /* the threshold applied: exactly the spot is left, counted as dropped by threshold */
    rsv_load_report before, after;
    rsv_dataset_report(ds, &before);
    CHECK(rsv_dataset_threshold(ds, g.threshold) == RSV_OK);
    rsv_dataset_report(ds, &after);
    CHECK(rsv_dataset_count(ds) == inside);
    CHECK(after.dropped_threshold == before.dropped_threshold + (before.kept - inside));
    CHECK(after.kept == inside);
    double imin, imax;
    rsv_dataset_intensity_range(ds, &imin, &imax);
    CHECK_NEAR(imin, 1000, 0);
    rsv_dataset_bounds(ds, lo, hi);
    for (int a = 0; a < 3; a++)
        CHECK(lo[a] >= spot[a] - 0.055 && hi[a] <= spot[a] + 0.055);
    CHECK(rsv_dataset_frame(ds, 0) == (int32_t)floor((spot[2] - 0.055) / B) + 1); /* runs rebuilt */
    CHECK(rsv_dataset_threshold(ds, NAN) == RSV_ERR_ARGUMENT);
    /* a threshold that removes nothing changes nothing */
    CHECK(rsv_dataset_threshold(ds, 0) == RSV_OK && rsv_dataset_count(ds) == inside);
    rsv_dataset_free(ds);
}

static void test_continuous(void)
{
    /* non-integer intensities: no Poisson floor; a background with spread: 0.2 +- 0.05 */
    const size_t n = 20000;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
    double *v = malloc(n * sizeof *v);
    for (size_t k = 0; k < n; k++) {
        x[k] = (double)(k % 100) * A, y[k] = (double)(k / 100 % 100) * A,
        z[k] = (double)(k / 10000) * B;
        v[k] = 0.2 + 0.05 * ((double)(k % 7) - 3) / 3; /* 0.15 ... 0.25, median 0.2 */
        if (k % 100 < 5 && k / 100 % 100 < 5)
            v[k] = 50.5; /* a 5 x 5 x 2 spot */
    }
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, n, x, y, z, v, NULL) == RSV_OK);
    free(x), free(y), free(z), free(v);
    rsv_suggestion g;
    CHECK(rsv_dataset_suggest(ds, 1, &g) == RSV_OK);
    CHECK_NEAR(g.background, 0.2, 1e-6);
    /* |v - 0.2| is 0 for 1/7 of the samples, 0.05/3, 0.1/3 and 0.05 for 2/7 each: the
     * median (the MAD) is 0.1/3 */
    const double mad = 0.1 / 3;
    CHECK_NEAR(g.background_sigma, 1.4826 * mad, 1e-6);
    CHECK_NEAR(g.threshold, 0.2 + 3 * 1.4826 * mad, 1e-6);
    CHECK(g.signal == 50);
    CHECK_NEAR(g.tf_high, 50.5, 1e-5);
    rsv_dataset_free(ds);

    /* no background to remove (every sample alike): nothing is removed */
    const double one[4][3] = {{0, 0, 0}, {A, 0, 0}, {0, A, 0}, {0, 0, B}};
    double px[4], py[4], pz[4], pv[4] = {7, 7, 7, 7};
    for (int k = 0; k < 4; k++)
        px[k] = one[k][0], py[k] = one[k][1], pz[k] = one[k][2];
    ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, 4, px, py, pz, pv, NULL) == RSV_OK);
    CHECK(rsv_dataset_suggest(ds, 1, &g) == RSV_OK);
    CHECK_NEAR(g.threshold, 7, 0);
    CHECK(g.signal == 4);
    rsv_dataset_free(ds);
    ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_suggest(ds, 1, &g) == RSV_ERR_EMPTY);
    rsv_dataset_free(ds);
}

static void test_stable(void)
{
    /* the radius does not move with a threshold below the bright level */
    const double spot[3] = {0.2, 0.3, 0.25};
    size_t inside;
    double radius[3];
    const double t[3] = {0, 2, 50};
    for (int k = 0; k < 3; k++) {
        rsv_dataset *ds = lattice(1, 1000, spot, 0.07, 1, &inside);
        CHECK(rsv_dataset_threshold(ds, t[k]) == RSV_OK);
        rsv_suggestion g;
        CHECK(rsv_dataset_suggest(ds, 2, &g) == RSV_OK);
        radius[k] = g.radius;
        rsv_dataset_free(ds);
    }
    CHECK_NEAR(radius[1], radius[0], 1e-12);
    CHECK_NEAR(radius[2], radius[0], 1e-12);
}

static void test_colormap_range(void)
{
    rsv_tf *tf = rsv_tf_create();
    const double lo = 0.25, hi = 0.75, steps = 4;
    CHECK(rsv_tf_set_colormap_range(tf, "viridis", lo, hi, steps) == RSV_OK);
    double c[4], first[4], last[4];
    rsv_tf_eval(tf, 0, c);
    CHECK_NEAR(c[3], 0, 0); /* transparent below */
    rsv_tf_eval(tf, lo, first);
    CHECK_NEAR(first[3], 0, 0);
    rsv_tf_eval(tf, hi, last);
    CHECK_NEAR(last[3], 1, 1e-12);
    rsv_tf_eval(tf, 1, c);
    CHECK_NEAR(c[3], 1, 1e-12);
    CHECK(memcmp(c, last, 3 * sizeof *c) == 0); /* the last colour above */
    rsv_tf_eval(tf, 0.5, c); /* halfway: steps of opacity 1 - (1 - sqrt(1/2))^(1/4) */
    CHECK_NEAR(c[3], 1 - pow(1 - sqrt(0.5), 1 / steps), 3e-3);
    /* 4 steps at u gather sqrt(u) */
    CHECK_NEAR(1 - pow(1 - c[3], steps), sqrt(0.5), 5e-3);
    /* the colours span the colormap: viridis's first is dark purple, its last yellow */
    CHECK(first[2] > first[1] && last[0] > 0.9 && last[1] > 0.85 && last[2] < 0.2);
    /* the whole range [0, 1] has no extra points */
    CHECK(rsv_tf_set_colormap_range(tf, "gray", 0, 1, 1) == RSV_OK);
    CHECK(rsv_tf_count(tf) == 65);
    rsv_tf_eval(tf, 0.5, c);
    CHECK_NEAR(c[3], sqrt(0.5), 1e-12);
    /* bad arguments leave the TF as it was */
    CHECK(rsv_tf_set_colormap_range(tf, "nope", 0, 1, 1) == RSV_ERR_ARGUMENT);
    CHECK(rsv_tf_set_colormap_range(tf, "gray", 0.5, 0.5, 1) == RSV_ERR_ARGUMENT);
    CHECK(rsv_tf_set_colormap_range(tf, "gray", -0.1, 0.5, 1) == RSV_ERR_ARGUMENT);
    CHECK(rsv_tf_set_colormap_range(tf, "gray", 0, 1.5, 1) == RSV_ERR_ARGUMENT);
    CHECK(rsv_tf_set_colormap_range(tf, "gray", 0, 1, 0.5) == RSV_ERR_ARGUMENT);
    CHECK(rsv_tf_set_colormap_range(tf, "gray", 0, 1, NAN) == RSV_ERR_ARGUMENT);
    CHECK(rsv_tf_count(tf) == 65);
    /* conventions §4's s of an intensity */
    CHECK_NEAR(rsv_normalised_intensity(100, 10000), 0.5, 1e-12);
    CHECK_NEAR(rsv_normalised_intensity(0.5, 10000), 0, 0);
    CHECK_NEAR(rsv_normalised_intensity(1e9, 10000), 1, 0);
    rsv_tf_free(tf);
}


static void test_view_json(void)
{
    /* the view a renderer writes into its PNGs, and the caller's members */
    const double spot[3] = {0.30, 0.30, 0.30};
    size_t inside;
    rsv_dataset *ds = lattice(1, 1000, spot, 0.055, 1, &inside);
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.02;
    rsv_field *f = rsv_field_create();
    CHECK(rsv_field_build(f, ds, &fp) == RSV_OK);
    rsv_tf *tf = rsv_tf_create();
    rsv_renderer *r = rsv_renderer_create();
    CHECK(rsv_renderer_view(r) == NULL); /* not set up */
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = 16;
    p.height = 12;
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
    char *v = rsv_renderer_view(r);
    CHECK(v && strstr(v, "\"eye\":[") && strstr(v, "\"width\":16") && strstr(v, "\"height\":12") &&
          strstr(v, "\"tf\":[[") && strstr(v, "\"radius\":0.02") && !strstr(v, "\"threshold\""));
    free(v);
    CHECK(rsv_renderer_set_view_note(r, "[1, 2]") == RSV_ERR_ARGUMENT);
    CHECK(rsv_renderer_set_view_note(r, "{not json") == RSV_ERR_ARGUMENT);
    CHECK(rsv_renderer_set_view_note(r, "{\"threshold\": 3.5, \"radius\": 7}") == RSV_OK);
    v = rsv_renderer_view(r);
    CHECK(v && strstr(v, "\"threshold\":3.5") && strstr(v, "\"radius\":7") && !strstr(v, "0.02"));
    free(v);
    CHECK(rsv_renderer_set_view_note(r, NULL) == RSV_OK);
    v = rsv_renderer_view(r);
    CHECK(v && !strstr(v, "\"threshold\""));
    free(v);
    rsv_renderer_free(r);
    rsv_tf_free(tf);
    rsv_field_free(f);
    rsv_dataset_free(ds);

    /* rsv_write_file: atomically, or a clear error */
    char why[256] = "";
    CHECK(rsv_write_file("/no/such/dir/view.json", "{}", 2, why, sizeof why) == RSV_ERR_IO &&
          strstr(why, "/no/such/dir"));
    char path[] = "/tmp/rsv-test-write-XXXXXX";
    const int fd = mkstemp(path);
    CHECK(fd >= 0);
    CHECK(rsv_write_file(path, "hello", 5, why, sizeof why) == RSV_OK);
    char back[16] = "";
    FILE *in = fopen(path, "rb");
    CHECK(in && fread(back, 1, sizeof back, in) == 5 && memcmp(back, "hello", 5) == 0);
    if (in)
        fclose(in);
    if (fd >= 0)
        close(fd);
    unlink(path);
}

/* rsv_dataset_suggest_parts: each part as the whole analysis measures it when given the
 * same radius; the parts not asked for left out (the spacing 0, the bounds the samples',
 * no feature size); parts without the spacing need a radius. */
static void test_parts(void)
{
    const double spot[3] = {0.30, 0.30, 0.30};
    size_t inside;
    rsv_dataset *ds = lattice(1, 1000, spot, 0.055, 1, &inside);
    rsv_suggestion all, g;
    CHECK(rsv_dataset_suggest(ds, 2, &all) == RSV_OK && all.parts == RSV_SUGGEST_ALL);
    CHECK(rsv_dataset_suggest_parts(ds, 2, RSV_SUGGEST_FEATURES | RSV_SUGGEST_BOUNDS, all.radius,
                                    &g) == RSV_OK);
    CHECK(g.parts == (RSV_SUGGEST_FEATURES | RSV_SUGGEST_BOUNDS) && g.spacing.in_layer == 0 &&
          g.radius == all.radius);
    CHECK(g.threshold == all.threshold && g.signal == all.signal && g.tf_low == all.tf_low &&
          g.tf_high == all.tf_high && g.feature_size == all.feature_size);
    for (int a = 0; a < 3; a++)
        CHECK_MSG(g.lo[a] == all.lo[a] && g.hi[a] == all.hi[a], "axis %d: [%g, %g] vs [%g, %g]", a,
                  g.lo[a], g.hi[a], all.lo[a], all.hi[a]);
    /* another radius widens the bounds by it */
    CHECK(rsv_dataset_suggest_parts(ds, 2, RSV_SUGGEST_BOUNDS, 2 * all.radius, &g) == RSV_OK);
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    for (int a = 0; a < 3; a++) { /* the robust bounds, all.lo + r (unless clamped), less 2 r */
        const double want_lo = all.lo[a] > lo[a] ? fmax(lo[a], all.lo[a] - all.radius) : lo[a];
        const double want_hi = all.hi[a] < hi[a] ? fmin(hi[a], all.hi[a] + all.radius) : hi[a];
        CHECK_MSG(fabs(g.lo[a] - want_lo) < 1e-12 && fabs(g.hi[a] - want_hi) < 1e-12,
                  "axis %d: [%.17g, %.17g], expected [%.17g, %.17g]", a, g.lo[a], g.hi[a], want_lo,
                  want_hi);
    }
    CHECK(g.feature_size == 0 && g.feature_steps == 1);
    /* nothing beyond the threshold: the samples' bounds */
    CHECK(rsv_dataset_suggest_parts(ds, 2, 0, 0, &g) == RSV_OK && g.parts == 0 &&
          g.threshold == all.threshold && g.radius == 0);
    for (int a = 0; a < 3; a++)
        CHECK(g.lo[a] == lo[a] && g.hi[a] == hi[a]);
    CHECK(rsv_dataset_suggest_parts(ds, 2, RSV_SUGGEST_BOUNDS, 0, &g) == RSV_ERR_ARGUMENT &&
          strstr(rsv_dataset_error(ds), "needs the radius in use"));
    rsv_dataset_free(ds);
}

int main(void)
{
    test_counts();
    test_continuous();
    test_stable();
    test_colormap_range();
    test_view_json();
    test_parts();
    return check_report("test_suggest");
}
