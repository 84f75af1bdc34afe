/* test_trace.c — rsv_renderer_trace_ray against independent computations: each point's
 * value is the field's estimate there (rsv_field_probe), its s the normalised value, its
 * colour and opacity the front-to-back composite of the TF at the points so far (SPEC §6,
 * recomputed here from rsv_tf_eval), the points a step apart; the result composited over the
 * background and rounded is the rendered pixel, for every pixel of DVR, MIP and sum images
 * of 24x20, which the renderer marches; of a 160x128 DVR image, which it renders from its
 * image-order lists (2 W H >= the samples), within the 4/255 test_ray_lists allows those.
 * Also its errors and its stop. Public API only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rsv.h"

#define MAX_POINTS 4096

typedef struct traced {
    int n;
    rsv_trace_point p[MAX_POINTS];
    int stop_after; /* > 0: the callback stops the trace at this point */
} traced;

static int keep_point(void *user, const rsv_trace_point *point)
{
    traced *t = user;
    if (t->n < MAX_POINTS)
        t->p[t->n] = *point;
    t->n++;
    return t->stop_after > 0 && t->n >= t->stop_after;
}

/* SPEC §6's 8-bit channel. */
static int to8(double v)
{
    v = v < 0 ? 0 : v > 1 ? 1 : v;
    return (int)(255.0 * v + 0.5);
}

/* A Gaussian blob on a 20 x 20 x 10 lattice. */
static rsv_dataset *make_dataset(void)
{
    enum { N = 4000 };
    static double x[N], y[N], z[N], v[N];
    for (int i = 0; i < N; i++) {
        x[i] = 1.5 + (i % 20) * 0.001;
        y[i] = ((i / 20) % 20) * 0.001;
        z[i] = (i / 400) * 0.001;
        const double dx = x[i] - 1.51, dy = y[i] - 0.01, dz = z[i] - 0.005;
        v[i] = 1 + 1e4 * exp(-(dx * dx + dy * dy + dz * dz) / 2e-5);
    }
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, N, x, y, z, v, NULL) == RSV_OK);
    return ds;
}

/* Checks the points of one DVR trace against the composite recomputed from them. */
static void check_dvr_points(const traced *t, rsv_tf *tf, double step, double opacity_threshold,
                             int *bad)
{
    double C[3] = {0, 0, 0}, A = 0;
    for (int k = 0; k < t->n && k < MAX_POINTS; k++) {
        const rsv_trace_point *p = &t->p[k];
        double rgba[4];
        rsv_tf_eval(tf, p->s, rgba);
        const double w = (1 - A) * rgba[3];
        for (int c = 0; c < 3; c++)
            C[c] += w * rgba[c];
        A += w;
        for (int c = 0; c < 3; c++)
            *bad += fabs(p->color[c] - C[c]) > 1e-12;
        *bad += fabs(p->alpha - A) > 1e-12;
        if (k > 0)
            *bad += fabs(p->t - t->p[k - 1].t - step) > 1e-9 * step;
        /* early termination: nothing after the point that made the ray opaque enough */
        *bad += A >= opacity_threshold && k != t->n - 1;
    }
}

static void check_mode(rsv_field *field, rsv_tf *tf, rsv_render_mode mode, double i_max, int width,
                       int height)
{
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = width;
    p.height = height;
    p.mode = mode;
    p.device = RSV_DEVICE_CPU;
    p.camera_set = 0; /* SPEC §5's default: the bounds fill the view */
    p.background[0] = 0.1, p.background[1] = 0.2, p.background[2] = 0.3;
    rsv_renderer *r = rsv_renderer_create();
    CHECK_MSG(rsv_renderer_setup(r, field, tf, &p) == RSV_OK, "%s", rsv_renderer_error(r));
    uint8_t *rgba = malloc((size_t)p.width * p.height * 4);
    CHECK(rsv_renderer_render(r, rgba, NULL, NULL, NULL) == RSV_OK);
    const double step = p.step > 0 ? p.step : 0.0025 / 2;
    static traced t;
    const int lists = 2 * width * height >= 4000; /* the image-order path (lists/lists.c's rule) */
    int pixels_off = 0, pixels_bad = 0, points_bad = 0, values_bad = 0, results_bad = 0,
        rays_hit = 0, rays_seen = 0;
    for (int j = 0; j < p.height; j++)
        for (int i = 0; i < p.width; i++) {
            t.n = 0;
            t.stop_after = 0;
            double res[4];
            CHECK(rsv_renderer_trace_ray(r, i, j, keep_point, &t, res) == RSV_OK);
            if ((i + j) % 9 == 0) { /* without a callback: the same result alone */
                double alone[4];
                CHECK(rsv_renderer_trace_ray(r, i, j, NULL, NULL, alone) == RSV_OK &&
                      memcmp(alone, res, sizeof res) == 0);
            }
            CHECK(t.n <= MAX_POINTS);
            rays_hit += t.n > 0;
            rays_seen += res[3] > 0.05;
            /* each point: the field's estimate at q, and its normalised value */
            for (int k = 0; k < t.n && k < MAX_POINTS; k += 7) {
                double v;
                CHECK(rsv_field_probe(field, 1, t.p[k].q, &v, NULL) == RSV_OK);
                values_bad += fabs(v - t.p[k].value) > 1e-9 * (1 + fabs(v));
                values_bad += t.p[k].s != rsv_normalised_intensity(t.p[k].value, i_max);
            }
            double want[4] = {0, 0, 0, 0}; /* the result, from the points */
            if (mode == RSV_MODE_DVR) {
                check_dvr_points(&t, tf, step, p.opacity_threshold, &points_bad);
                if (t.n > 0) {
                    memcpy(want, t.p[t.n - 1].color, sizeof t.p[0].color);
                    want[3] = t.p[t.n - 1].alpha;
                }
            } else if (t.n > 0) {
                double s = 0;
                for (int k = 0; k < t.n; k++)
                    s = mode == RSV_MODE_MIP ? fmax(s, t.p[k].s) : s + t.p[k].s;
                if (mode == RSV_MODE_SUM)
                    s /= t.n;
                rsv_tf_eval(tf, s, want);
                want[3] = s > 0 && (mode == RSV_MODE_SUM || want[3] > 0) ? 1 : 0;
            }
            for (int c = 0; c < 4; c++)
                results_bad += fabs(res[c] - want[c]) > 1e-12 &&
                               !(mode != RSV_MODE_DVR && want[3] == 0 && c < 3);
            /* the pixel: the result over the background, rounded */
            const uint8_t *px = rgba + 4 * ((size_t)j * p.width + i);
            for (int c = 0; c < 3; c++) {
                const double lin = mode == RSV_MODE_DVR ? res[c] + (1 - res[3]) * p.background[c]
                                   : res[3] > 0         ? res[c]
                                                        : p.background[c];
                const int diff = abs(px[c] - to8(lin));
                pixels_bad += diff > (lists ? 4 : 0);
                pixels_off += diff > 0;
            }
        }
    CHECK_MSG(rays_hit > p.width * p.height / 4 && rays_seen > 20,
              "mode %d: %d rays meet the data, %d show it", mode, rays_hit, rays_seen);
    CHECK_MSG(pixels_bad == 0,
              "mode %d, %dx%d: %d channels differ from the rendered image (%d at all)", mode, width,
              height, pixels_bad, pixels_off);
    CHECK_MSG(points_bad == 0, "mode %d: %d points differ from the composite", mode, points_bad);
    CHECK_MSG(values_bad == 0, "mode %d: %d values differ from the field's estimates", mode,
              values_bad);
    CHECK_MSG(results_bad == 0, "mode %d: %d results differ from their points", mode, results_bad);

    /* the errors: a pixel outside, a stop from the callback */
    char want[80];
    snprintf(want, sizeof want, "traced pixel %d,0 is outside the %dx%d image", width, width,
             height);
    CHECK(rsv_renderer_trace_ray(r, p.width, 0, keep_point, &t, NULL) == RSV_ERR_ARGUMENT &&
          strstr(rsv_renderer_error(r), want));
    CHECK(rsv_renderer_trace_ray(r, 0, -1, NULL, NULL, NULL) == RSV_ERR_ARGUMENT);
    t.n = 0;
    t.stop_after = 1;
    CHECK(rsv_renderer_trace_ray(r, p.width / 2, p.height / 2, keep_point, &t, NULL) ==
              RSV_ERR_CANCELLED &&
          t.n == 1 && strstr(rsv_renderer_error(r), "cancelled"));
    /* and the renderer still renders the same image after it */
    uint8_t *again = malloc((size_t)p.width * p.height * 4);
    CHECK(rsv_renderer_render(r, again, NULL, NULL, NULL) == RSV_OK &&
          memcmp(again, rgba, (size_t)p.width * p.height * 4) == 0);
    free(again);
    free(rgba);
    rsv_renderer_free(r);
}

int main(void)
{
    rsv_dataset *ds = make_dataset();
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.0025;
    rsv_field *field = rsv_field_create();
    CHECK(rsv_field_build(field, ds, &fp) == RSV_OK);
    double i_max;
    rsv_dataset_intensity_range(ds, NULL, &i_max);
    rsv_tf *tf = rsv_tf_create();
    CHECK(rsv_tf_set_colormap_range(tf, "magma", 0.2, 1, 4) == RSV_OK);
    check_mode(field, tf, RSV_MODE_DVR, i_max, 24, 20);
    check_mode(field, tf, RSV_MODE_MIP, i_max, 24, 20);
    check_mode(field, tf, RSV_MODE_SUM, i_max, 24, 20);
    check_mode(field, tf, RSV_MODE_DVR, i_max, 160, 128);

    /* a renderer not set up */
    rsv_renderer *r = rsv_renderer_create();
    CHECK(rsv_renderer_trace_ray(r, 0, 0, NULL, NULL, NULL) == RSV_ERR_ARGUMENT &&
          strstr(rsv_renderer_error(r), "not set up"));
    rsv_renderer_free(r);
    rsv_tf_free(tf);
    rsv_field_free(field);
    rsv_dataset_free(ds);
    return check_report("test_trace");
}
