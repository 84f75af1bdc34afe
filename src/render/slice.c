/* slice.c — the field on a plane patch: values, a PNG figure with axes and a colour bar,
 * and CSV. */
#include <cairo.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../interp/field.h"
#include "../io/atomic_file.h"
#include "annotate.h"
#include "colormap.h"
#include "png.h"

#define SLICE_MAX_SIDE 16384

void rsv_slice_params_init(rsv_slice_params *p)
{
    memset(p, 0, sizeof *p);
    p->width = p->height = 256;
    p->colormap = "viridis";
}

/* The parameters' checks, into err (no field needed). */
static rsv_status check_slice(rsv__error *err, const rsv_slice_params *p)
{
    RSV__FAIL_IF(p->width < 1 || p->height < 1 || p->width > SLICE_MAX_SIDE ||
                     p->height > SLICE_MAX_SIDE,
                 err, RSV_ERR_ARGUMENT, "slice size %dx%d: each side must be 1 to %d", p->width,
                 p->height, SLICE_MAX_SIDE);
    double nu = 0, nv = 0;
    for (int a = 0; a < 3; a++) {
        RSV__FAIL_IF(!isfinite(p->origin[a]) || !isfinite(p->u[a]) || !isfinite(p->v[a]), err,
                     RSV_ERR_ARGUMENT, "slice: origin, u and v must be finite");
        nu += p->u[a] * p->u[a];
        nv += p->v[a] * p->v[a];
    }
    RSV__FAIL_IF(nu == 0 || nv == 0, err, RSV_ERR_ARGUMENT,
                 "slice: u and v must be non-zero vectors");
    const double cross[3] = {p->u[1] * p->v[2] - p->u[2] * p->v[1],
                             p->u[2] * p->v[0] - p->u[0] * p->v[2],
                             p->u[0] * p->v[1] - p->u[1] * p->v[0]};
    double nc = sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]);
    RSV__FAIL_IF(nc < 1e-9 * sqrt(nu * nv), err, RSV_ERR_ARGUMENT,
                 "slice: u and v are parallel; they must span a plane");
    RSV__FAIL_IF(!p->colormap || !rsv__colormap_find(p->colormap), err, RSV_ERR_ARGUMENT,
                 "unknown colormap '%s' (choose %s)", p->colormap ? p->colormap : "",
                 rsv_colormap_names());
    char why[160];
    RSV__FAIL_IF(p->hkl && rsv_ub_check(p->ub, why, sizeof why) != RSV_OK, err, RSV_ERR_ARGUMENT,
                 "slice in h, k, l: %s", why);
    return RSV_OK;
}

/* Point (i, j) of the slice: its coordinates as given (h, k, l with hkl) in c, its Q in q. */
static void slice_point(const rsv_slice_params *p, int i, int j, double c[3], double q[3])
{
    for (int a = 0; a < 3; a++)
        c[a] = p->origin[a] + i * p->u[a] / p->width + j * p->v[a] / p->height;
    if (p->hkl)
        rsv_hkl_to_q(p->ub, c, q);
    else
        memcpy(q, c, 3 * sizeof *q);
}

rsv_status rsv_slice_params_check(const rsv_slice_params *p, char *error, size_t size)
{
    rsv__error err;
    rsv__error_clear(&err);
    rsv_status st = check_slice(&err, p);
    if (error && size)
        snprintf(error, size, "%s", st == RSV_OK ? "" : err.message);
    return st;
}

static rsv_status check_params(rsv_field *f, const rsv_slice_params *p)
{
    RSV__FAIL_IF(!f->built, &f->err, RSV_ERR_ARGUMENT, "slice: the field is not built");
    return check_slice(&f->err, p);
}

rsv_status rsv_field_slice(rsv_field *f, const rsv_slice_params *p, double *values,
                           uint32_t *neighbours)
{
    rsv__error_clear(&f->err);
    RSV__TRY(check_params(f, p));
    const size_t n = (size_t)p->width * (size_t)p->height;
    double *xyz = malloc(3 * n * sizeof *xyz);
    RSV__FAIL_IF(!xyz, &f->err, RSV_ERR_NOMEM, "out of memory for a %dx%d slice", p->width,
                 p->height);
    for (int j = 0; j < p->height; j++)
        for (int i = 0; i < p->width; i++) {
            double c[3];
            slice_point(p, i, j, c, xyz + 3 * ((size_t)j * (size_t)p->width + (size_t)i));
        }
    rsv_status st = rsv_field_probe(f, n, xyz, values, neighbours);
    free(xyz);
    return st;
}

/* The axis a vector runs along, or -1 if it is not axis-aligned. */
static int aligned_axis(const double v[3])
{
    int axis = -1;
    for (int a = 0; a < 3; a++)
        if (v[a] != 0) {
            if (axis >= 0)
                return -1;
            axis = a;
        }
    return axis;
}

/* Ticks and label of the axis along `dir` (pixels 0..pixels from the origin). */
static void draw_axis(cairo_t *cr, const rsv_slice_params *p, const double dir[3], int along_x,
                      double x0, double y0, double pixels, const char *units)
{
    const int axis = aligned_axis(dir);
    double q[3]; /* an oblique edge in h, k, l is ticked by its length in Q (r.l.u. along an
                    oblique direction have no one length) */
    if (p->hkl && axis < 0)
        rsv_hkl_to_q(p->ub, dir, q);
    else
        memcpy(q, dir, sizeof q);
    const double length = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    const double start = axis >= 0 ? p->origin[axis] : 0;
    const double extent = axis >= 0 ? dir[axis] : length;
    const double lo = fmin(start, start + extent), hi = fmax(start, start + extent);
    double ticks[16];
    int n = rsv__nice_ticks(lo, hi, 5, ticks, 16);
    const double step = n > 1 ? ticks[1] - ticks[0] : hi - lo;
    cairo_set_line_width(cr, 1);
    for (int k = 0; k < n; k++) {
        double frac = (ticks[k] - start) / extent, pos = frac * pixels;
        char buf[32];
        rsv__format_tick(ticks[k], step, buf, sizeof buf);
        if (along_x) {
            cairo_move_to(cr, x0 + pos, y0);
            cairo_line_to(cr, x0 + pos, y0 + 5);
            cairo_stroke(cr);
            rsv__text(cr, x0 + pos, y0 + 8, 0.5, 0, buf);
        } else {
            cairo_move_to(cr, x0, y0 - pos);
            cairo_line_to(cr, x0 - 5, y0 - pos);
            cairo_stroke(cr);
            rsv__text(cr, x0 - 8, y0 - pos, 1, 0.5, buf);
        }
    }
    char label[160];
    if (axis >= 0 && p->hkl)
        snprintf(label, sizeof label, "%c (r.l.u.)", "hkl"[axis]);
    else if (axis >= 0)
        snprintf(label, sizeof label, "Q%c (%s)", "xyz"[axis], units);
    else if (p->hkl) { /* the direction in h, k, l, its largest component 1 */
        const double big = fmax(fabs(dir[0]), fmax(fabs(dir[1]), fabs(dir[2])));
        snprintf(label, sizeof label, "along [%.3g %.3g %.3g] (%s from the origin)",
                 dir[0] / big + 0.0, dir[1] / big + 0.0, dir[2] / big + 0.0, units);
    } else
        snprintf(label, sizeof label, "along (%.3g, %.3g, %.3g) (%s)", dir[0] / length,
                 dir[1] / length, dir[2] / length, units);
    if (along_x) {
        rsv__text(cr, x0 + pixels / 2, y0 + 28, 0.5, 0, label);
    } else {
        cairo_save(cr);
        cairo_translate(cr, x0 - 62, y0 - pixels / 2);
        cairo_rotate(cr, -M_PI / 2);
        rsv__text(cr, 0, 0, 0.5, 1, label);
        cairo_restore(cr);
    }
}

/* Draws the slice figure; NULL when out of memory. */
#define FIGURE_LEFT 100
#define FIGURE_RIGHT 150
#define FIGURE_TOP 56
#define FIGURE_BOTTOM 64

/* Small slices are drawn larger: this many figure pixels a point. */
static int figure_zoom(const rsv_slice_params *p)
{
    const int big = p->width > p->height ? p->width : p->height;
    return big >= 400 ? 1 : (400 + big - 1) / big;
}

void rsv_slice_figure_plot(const rsv_slice_params *p, int rect[4])
{
    const int zoom = figure_zoom(p);
    rect[0] = FIGURE_LEFT;
    rect[1] = FIGURE_TOP;
    rect[2] = p->width * zoom;
    rect[3] = p->height * zoom;
}

static cairo_surface_t *slice_figure(rsv_field *f, const rsv_slice_params *p, const double *values,
                                     const uint32_t *neighbours)
{
    const unsigned char(*table)[3] = rsv__colormap_find(p->colormap);
    const int zoom = figure_zoom(p);
    const int w = p->width * zoom, h = p->height * zoom;
    const int left = FIGURE_LEFT, right = FIGURE_RIGHT, top = FIGURE_TOP, bottom = FIGURE_BOTTOM;
    cairo_surface_t *field_img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, p->width,
                                                            p->height);
    cairo_surface_t *fig = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w + left + right,
                                                      h + top + bottom);
    if (cairo_surface_status(field_img) != CAIRO_STATUS_SUCCESS ||
        cairo_surface_status(fig) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(field_img);
        cairo_surface_destroy(fig);
        return NULL;
    }
    /* The field: row j of the slice is drawn H-1-j rows from the top, so v points up. */
    cairo_surface_flush(field_img);
    unsigned char *data = cairo_image_surface_get_data(field_img);
    const int stride = cairo_image_surface_get_stride(field_img);
    const double log_max = f->i_max > 1 ? log(f->i_max) : 1;
    for (int j = 0; j < p->height; j++) {
        uint32_t *row = (uint32_t *)(data + (size_t)(p->height - 1 - j) * (size_t)stride);
        for (int i = 0; i < p->width; i++) {
            size_t k = (size_t)j * (size_t)p->width + (size_t)i;
            double v = values[k], rgb[3] = {0.5, 0.5, 0.5};
            if (!neighbours || neighbours[k] > 0) {
                double s = v > 1 && f->i_max > 1 ? log(v) / log_max : 0;
                rsv__colormap_at(table, s, rgb);
            }
            row[i] = (uint32_t)lround(rgb[0] * 255) << 16 | (uint32_t)lround(rgb[1] * 255) << 8 |
                     (uint32_t)lround(rgb[2] * 255);
        }
    }
    cairo_surface_mark_dirty(field_img);

    cairo_t *cr = cairo_create(fig);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_save(cr);
    cairo_translate(cr, left, top);
    cairo_scale(cr, zoom, zoom);
    cairo_set_source_surface(cr, field_img, 0, 0);
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
    cairo_paint(cr);
    cairo_restore(cr);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 12);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, left - 0.5, top - 0.5, w + 1, h + 1);
    cairo_stroke(cr);
    draw_axis(cr, p, p->u, 1, left, top + h, w, f->units);
    draw_axis(cr, p, p->v, 0, left, top + h, h, f->units);
    rsv__colorbar(cr, left + w + 24, top, 18, h, rsv__table_colour, table, f->i_max,
                  "intensity (counts, log)");
    char settings[256], line[512];
    rsv_field_describe(f, settings, sizeof settings);
    snprintf(line, sizeof line, "slice from (%.5g, %.5g, %.5g) %s; grey: no sample within r",
             p->origin[0], p->origin[1], p->origin[2], p->hkl ? "r.l.u. (h, k, l)" : f->units);
    rsv__text(cr, 12, 10, 0, 0, line);
    rsv__text(cr, 12, 28, 0, 0, settings);
    cairo_destroy(cr);
    cairo_surface_destroy(field_img);
    return fig;
}

/* The slice's figure in *fig, its parameters checked first. */
static rsv_status checked_figure(rsv_field *f, const rsv_slice_params *p, const double *values,
                                 const uint32_t *neighbours, cairo_surface_t **fig)
{
    rsv__error_clear(&f->err);
    RSV__TRY(check_params(f, p));
    *fig = slice_figure(f, p, values, neighbours);
    RSV__FAIL_IF(!*fig, &f->err, RSV_ERR_NOMEM, "out of memory for a %dx%d figure", p->width,
                 p->height);
    return RSV_OK;
}

rsv_status rsv_field_slice_png(rsv_field *f, const rsv_slice_params *p, const double *values,
                               const uint32_t *neighbours, const char *path)
{
    cairo_surface_t *fig;
    RSV__TRY(checked_figure(f, p, values, neighbours, &fig));
    rsv_status st = rsv__surface_write_png(&f->err, fig, path, 0, NULL);
    cairo_surface_destroy(fig);
    return st;
}

rsv_status rsv_field_slice_png_encode(rsv_field *f, const rsv_slice_params *p, const double *values,
                                      const uint32_t *neighbours, uint8_t **png, size_t *length)
{
    *png = NULL;
    *length = 0;
    cairo_surface_t *fig;
    RSV__TRY(checked_figure(f, p, values, neighbours, &fig));
    rsv_status st = rsv__surface_encode_png(&f->err, fig, 0, png, length);
    cairo_surface_destroy(fig);
    return st;
}

rsv_status rsv_field_slice_csv(rsv_field *f, const rsv_slice_params *p, const double *values,
                               const uint32_t *neighbours, const char *path)
{
    rsv__error_clear(&f->err);
    RSV__TRY(check_params(f, p));
    char tmp[4200];
    FILE *out;
    RSV__TRY(rsv__temp_open(&f->err, path, tmp, sizeof tmp, "w", &out));
    fprintf(out, "i,j,%sx,y,z,value,neighbours\n", p->hkl ? "h,k,l," : "");
    for (int j = 0; j < p->height; j++)
        for (int i = 0; i < p->width; i++) {
            size_t k = (size_t)j * (size_t)p->width + (size_t)i;
            double c[3], q[3];
            slice_point(p, i, j, c, q);
            fprintf(out, "%d,%d,", i, j);
            if (p->hkl)
                fprintf(out, "%.9g,%.9g,%.9g,", c[0], c[1], c[2]);
            fprintf(out, "%.9g,%.9g,%.9g,%.9g,%u\n", q[0], q[1], q[2], values[k],
                    neighbours ? neighbours[k] : 0u);
        }
    return rsv__temp_close(&f->err, out, RSV_OK, tmp, path, NULL);
}
