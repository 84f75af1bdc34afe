/* annotate.c — axes, ticks, colour bars and PNG output of Cairo surfaces. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "annotate.h"
#include "colormap.h"
#include "png.h"

int rsv__nice_ticks(double lo, double hi, int target, double *ticks, int max)
{
    if (!(hi > lo) || target < 1)
        return 0;
    double raw = (hi - lo) / target, mag = pow(10, floor(log10(raw))), step = mag;
    const double steps[3] = {1, 2, 5};
    for (int i = 0; i < 3; i++)
        if (steps[i] * mag >= raw) {
            step = steps[i] * mag;
            break;
        }
    if (step < raw)
        step = 10 * mag;
    int n = 0;
    for (double t = ceil(lo / step) * step; t <= hi + 1e-9 * step && n < max; t += step)
        ticks[n++] = fabs(t) < 1e-12 * step ? 0.0 : t;
    return n;
}

void rsv__format_tick(double v, double step, char *buf, size_t size)
{
    if (!(step > 0) || !isfinite(step))
        step = fabs(v) > 0 && isfinite(v) ? fabs(v) : 1;
    if (fabs(v) < 1e-9 * step)
        v = 0; /* (a tick at 0 from a sum of steps: not "-0.0") */
    /* the step's decimals, and more where the value needs them: ticks from a GRID_BASE off
     * the step's multiples (2.75, 2.85, ... a step of 0.1 apart) */
    int decimals = step >= 1 ? 0 : (int)ceil(-log10(step) - 1e-9);
    if (decimals > 8)
        decimals = 8;
    while (decimals < 8 && isfinite(v)) {
        const double scale = pow(10, decimals);
        if (fabs(round(v * scale) / scale - v) <= fmax(1e-6 * step, 8 * DBL_EPSILON * fabs(v)))
            break;
        decimals++;
    }
    snprintf(buf, size, "%.*f", decimals, v);
}

void rsv__text(cairo_t *cr, double x, double y, double ax, double ay, const char *text)
{
    cairo_text_extents_t e;
    cairo_text_extents(cr, text, &e);
    cairo_move_to(cr, x - ax * e.x_advance, y - e.y_bearing - ay * e.height);
    cairo_show_text(cr, text);
}

void rsv__table_colour(const void *table, double s, double rgb[3])
{
    rsv__colormap_at((const unsigned char(*)[3])table, s, rgb);
}

void rsv__colorbar(cairo_t *cr, double x, double y, double w, double h, rsv__colour_fn colour,
                   const void *ctx, double i_max, const char *label)
{
    cairo_pattern_t *ink = cairo_pattern_reference(cairo_get_source(cr)); /* text colour */
    for (int py = 0; py < (int)h; py++) {                                 /* top = s 1 */
        double s = 1 - (py + 0.5) / h, rgb[3];
        colour(ctx, s, rgb);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_rectangle(cr, x, y + py, w, 1);
        cairo_fill(cr);
    }
    cairo_set_source(cr, ink);
    cairo_pattern_destroy(ink);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, x + 0.5, y + 0.5, w - 1, h - 1);
    cairo_stroke(cr);
    if (i_max > 1) {
        const double top = log(i_max);
        for (int k = 0; pow(10, k) <= i_max * 1.0000001; k++) {
            double s = k == 0 ? 0 : k * log(10) / top, py = y + h * (1 - s);
            cairo_move_to(cr, x + w, py);
            cairo_line_to(cr, x + w + 5, py);
            cairo_stroke(cr);
            char buf[32];
            if (k <= 4)
                snprintf(buf, sizeof buf, "%.0f", pow(10, k));
            else
                snprintf(buf, sizeof buf, "1e%d", k);
            rsv__text(cr, x + w + 8, py, 0, 0.5, buf);
        }
    }
    cairo_save(cr); /* to the right of the tick labels, reading upwards */
    cairo_translate(cr, x + w + 62, y + h / 2);
    cairo_rotate(cr, -M_PI / 2);
    rsv__text(cr, 0, 0, 0.5, 0, label);
    cairo_restore(cr);
}

uint8_t *rsv__surface_pixels(cairo_surface_t *surface, int alpha)
{
    cairo_surface_flush(surface);
    const int w = cairo_image_surface_get_width(surface),
              h = cairo_image_surface_get_height(surface);
    const int stride = cairo_image_surface_get_stride(surface);
    const unsigned char *data = cairo_image_surface_get_data(surface);
    const int channels = alpha ? 4 : 3;
    uint8_t *rgb = malloc((size_t)w * (size_t)h * (size_t)channels);
    if (!rgb)
        return NULL;
    for (int y = 0; y < h; y++) {
        const uint32_t *row = (const uint32_t *)(data + (size_t)y * (size_t)stride);
        for (int x = 0; x < w; x++) {
            uint32_t p = row[x];
            unsigned a = p >> 24, c[3] = {(p >> 16) & 255, (p >> 8) & 255, p & 255};
            uint8_t *o = rgb + ((size_t)y * (size_t)w + (size_t)x) * (size_t)channels;
            for (int k = 0; k < 3; k++) /* Cairo stores premultiplied colour */
                o[k] = (uint8_t)(a ? (c[k] * 255 + a / 2) / a : 0);
            if (alpha)
                o[3] = (uint8_t)a;
        }
    }
    return rgb;
}

rsv_status rsv__surface_encode_png(rsv__error *err, cairo_surface_t *surface, int alpha,
                                   uint8_t **png, size_t *length)
{
    const int w = cairo_image_surface_get_width(surface),
              h = cairo_image_surface_get_height(surface);
    const int channels = alpha ? 4 : 3;
    uint8_t *rgb = rsv__surface_pixels(surface, alpha);
    RSV__FAIL_IF(!rgb, err, RSV_ERR_NOMEM, "out of memory for a %dx%d image", w, h);
    /* level 6, as rsv__png_write: the bytes of the file rsv__surface_write_png writes */
    rsv_status st = rsv__png_encode(err, w, h, channels, rgb, (size_t)w * (size_t)channels, 6, NULL,
                                    png, length);
    free(rgb);
    return st;
}

rsv_status rsv__surface_write_png(rsv__error *err, cairo_surface_t *surface, const char *path,
                                  int alpha, const rsv__png_text *text)
{
    const int w = cairo_image_surface_get_width(surface),
              h = cairo_image_surface_get_height(surface);
    const int channels = alpha ? 4 : 3;
    uint8_t *rgb = rsv__surface_pixels(surface, alpha);
    RSV__FAIL_IF(!rgb, err, RSV_ERR_NOMEM, "out of memory for a %dx%d image", w, h);
    rsv_status st = rsv__png_write(err, path, w, h, channels, rgb, (size_t)w * (size_t)channels,
                                   text);
    free(rgb);
    return st;
}
