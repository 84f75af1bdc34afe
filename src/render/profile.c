/* profile.c — the field along a line (rsv profile): the values, CSV, and a PNG plot of the
 * value against the distance along the line on a log axis. */
#include <cairo.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../interp/field.h"
#include "../io/atomic_file.h"
#include "annotate.h"

#define PLOT_W 900
#define PLOT_H 480

static rsv_status check_line(rsv__error *err, const double from[3], const double to[3], int n)
{
    RSV__FAIL_IF(n < 2 || n > RSV_PROFILE_MAX_POINTS, err, RSV_ERR_ARGUMENT,
                 "profile: %d points: needs 2 to %d", n, RSV_PROFILE_MAX_POINTS);
    double len2 = 0;
    for (int a = 0; a < 3; a++) {
        RSV__FAIL_IF(!isfinite(from[a]) || !isfinite(to[a]), err, RSV_ERR_ARGUMENT,
                     "profile: the line's ends must be finite");
        len2 += (to[a] - from[a]) * (to[a] - from[a]);
    }
    RSV__FAIL_IF(!(len2 > 0), err, RSV_ERR_ARGUMENT,
                 "profile: the line's ends are the same point: it has no length");
    return RSV_OK;
}

static void point_at(const double from[3], const double to[3], int n, int i, double q[3])
{
    const double t = (double)i / (double)(n - 1);
    for (int a = 0; a < 3; a++)
        q[a] = from[a] + t * (to[a] - from[a]);
}

rsv_status rsv_field_profile(rsv_field *f, const double from[3], const double to[3], int n,
                             double *s, double *values, uint32_t *neighbours)
{
    rsv__error_clear(&f->err);
    RSV__TRY(check_line(&f->err, from, to, n));
    RSV__FAIL_IF(!s || !values, &f->err, RSV_ERR_ARGUMENT, "profile: NULL output arrays");
    double *xyz = malloc((size_t)n * 3 * sizeof *xyz);
    RSV__FAIL_IF(!xyz, &f->err, RSV_ERR_NOMEM, "out of memory for %d points", n);
    const double len = sqrt((to[0] - from[0]) * (to[0] - from[0]) +
                            (to[1] - from[1]) * (to[1] - from[1]) +
                            (to[2] - from[2]) * (to[2] - from[2]));
    for (int i = 0; i < n; i++) {
        point_at(from, to, n, i, xyz + 3 * i);
        s[i] = len * (double)i / (double)(n - 1);
    }
    const rsv_status st = rsv_field_probe(f, (size_t)n, xyz, values, neighbours);
    free(xyz);
    return st;
}

rsv_status rsv_field_profile_csv(rsv_field *f, const double from[3], const double to[3], int n,
                                 const double *s, const double *values, const uint32_t *neighbours,
                                 const double *ub, const char *path)
{
    rsv__error_clear(&f->err);
    RSV__TRY(check_line(&f->err, from, to, n));
    char tmp[4200];
    FILE *out;
    RSV__TRY(rsv__temp_open(&f->err, path, tmp, sizeof tmp, "w", &out));
    fprintf(out, "s,%sqx,qy,qz,value,neighbours\n", ub ? "h,k,l," : "");
    for (int i = 0; i < n; i++) {
        double q[3], h[3];
        point_at(from, to, n, i, q);
        fprintf(out, "%.17g,", s[i]);
        if (ub) {
            rsv_q_to_hkl(ub, q, h);
            fprintf(out, "%.17g,%.17g,%.17g,", h[0], h[1], h[2]);
        }
        fprintf(out, "%.17g,%.17g,%.17g,%.17g,%u\n", q[0], q[1], q[2], values[i],
                neighbours ? neighbours[i] : 1u);
    }
    return rsv__temp_close(&f->err, out, RSV_OK, tmp, path, NULL);
}

/* A point the plot shows: a positive value with neighbours. */
static int shown(const double *values, const uint32_t *nb, int i)
{
    return values[i] > 0 && isfinite(values[i]) && (!nb || nb[i] > 0);
}

rsv_status rsv_field_profile_png(rsv_field *f, const double from[3], const double to[3], int n,
                                 const double *s, const double *values, const uint32_t *nb,
                                 const double *ub, const char *path)
{
    rsv__error_clear(&f->err);
    RSV__TRY(check_line(&f->err, from, to, n));
    double vmin = INFINITY, vmax = 0;
    for (int i = 0; i < n; i++)
        if (shown(values, nb, i)) {
            vmin = fmin(vmin, values[i]);
            vmax = fmax(vmax, values[i]);
        }
    const int any = vmax > 0;
    double d0 = any ? floor(log10(vmin)) : 0, d1 = any ? ceil(log10(vmax)) : 1;
    if (d1 <= d0)
        d1 = d0 + 1;
    cairo_surface_t *surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, PLOT_W, PLOT_H);
    cairo_t *cr = cairo_create(surface);
    if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
        cairo_destroy(cr);
        cairo_surface_destroy(surface);
        return rsv__fail(&f->err, RSV_ERR_NOMEM, "out of memory for the plot");
    }
    const double L = 90, R = PLOT_W - 30, T = 50, B = PLOT_H - 60; /* the axes' box */
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 13);
    const double smax = s[n - 1];
    double ticks[32];
    char text[400];
    cairo_set_line_width(cr, 1);
    const int nt = rsv__nice_ticks(0, smax, 8, ticks, 32);
    for (int k = 0; k < nt; k++) { /* x: the distance along the line */
        const double x = L + (R - L) * ticks[k] / smax;
        cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
        cairo_move_to(cr, x, T);
        cairo_line_to(cr, x, B);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        rsv__format_tick(ticks[k], nt > 1 ? ticks[1] - ticks[0] : 0, text, sizeof text);
        rsv__text(cr, x, B + 6, 0.5, 0, text);
    }
    for (double d = d0; d <= d1; d++) { /* y: decades of the value */
        const double y = B - (B - T) * (d - d0) / (d1 - d0);
        cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
        cairo_move_to(cr, L, y);
        cairo_line_to(cr, R, y);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        snprintf(text, sizeof text, "1e%g", d);
        rsv__text(cr, L - 6, y, 1, 0.5, text);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_rectangle(cr, L, T, R - L, B - T);
    cairo_stroke(cr);
    snprintf(text, sizeof text, "distance along the line (%s)", f->units[0] ? f->units : "1/A");
    rsv__text(cr, 0.5 * (L + R), PLOT_H - 22, 0.5, 0, text);
    cairo_save(cr);
    cairo_translate(cr, 22, 0.5 * (T + B));
    cairo_rotate(cr, -M_PI / 2);
    rsv__text(cr, 0, 0, 0.5, 0.5, "field (counts)");
    cairo_restore(cr);
    char settings[300];
    rsv_field_describe(f, settings, sizeof settings);
    double a[3], b[3];
    memcpy(a, from, sizeof a);
    memcpy(b, to, sizeof b);
    if (ub) { /* the ends in h, k, l */
        rsv_q_to_hkl(ub, from, a);
        rsv_q_to_hkl(ub, to, b);
    }
    snprintf(text, sizeof text, "%s(%.5g, %.5g, %.5g) to (%.5g, %.5g, %.5g), %d points; %s%s",
             ub ? "hkl " : "", a[0], a[1], a[2], b[0], b[1], b[2], n, settings,
             any ? "" : "; no point has a sample within r");
    rsv__text(cr, L, 18, 0, 0, text);
    cairo_set_source_rgb(cr, 0.12, 0.35, 0.75);
    cairo_set_line_width(cr, 1.6);
    int pen = 0;
    for (int i = 0; i < n; i++) {
        if (!shown(values, nb, i)) {
            pen = 0;
            continue;
        }
        const double x = L + (R - L) * s[i] / smax;
        const double y = B - (B - T) * (log10(values[i]) - d0) / (d1 - d0);
        if (pen)
            cairo_line_to(cr, x, y);
        else
            cairo_move_to(cr, x, y);
        pen = 1;
        if (i + 1 == n || !shown(values, nb, i + 1)) { /* a lone point still shows */
            cairo_stroke(cr);
            cairo_arc(cr, x, y, 1.5, 0, 2 * M_PI);
            cairo_fill(cr);
            pen = 0;
        }
    }
    cairo_destroy(cr);
    const rsv_status st = rsv__surface_write_png(&f->err, surface, path, 0, NULL);
    cairo_surface_destroy(surface);
    return st;
}
