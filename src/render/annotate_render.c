/* annotate_render.c — the figure of a rendered image: the bounding box with ticks and
 * labels, a colour bar of the transfer function, a line with the settings. */
#include <cairo.h>
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "annotate.h"
#include "view_json.h"
#include "renderer_internal.h"

#define BAR_MARGIN 150 /* the colour bar's column, right of the image's margin */
#define LINE_MARGIN 26 /* the settings line, below */
/* Room around the image for the labels of the box's edges: the camera frames the box
 * tightly, so that an edge's ticks and name often fall outside the image. */
#define PAD_X 56
#define PAD_TOP 40
#define PAD_BOTTOM 48

/* Pixel position of relative point p; 0 if it is behind the eye. */
static int project(const rsv__camera *c, const double p[3], double *x, double *y)
{
    const double v[3] = {p[0] - c->eye[0], p[1] - c->eye[1], p[2] - c->eye[2]};
    const double zc = rsv__dot(v, c->f);
    if (zc <= 1e-12)
        return 0;
    const double X = rsv__dot(v, c->r) / (zc * c->tan_half * c->aspect);
    const double Y = rsv__dot(v, c->u) / (zc * c->tan_half);
    *x = (X + 1) * c->width / 2; /* pixel i's centre is at i + 1/2 */
    *y = (1 - Y) * c->height / 2;
    return 1;
}

static void tf_colour(const void *ctx, double s, double rgb[3])
{
    double v[4];
    rsv_tf_eval((const rsv_tf *)ctx, s, v);
    memcpy(rgb, v, 3 * sizeof *rgb);
}

static void corner(const rsv_renderer *r, int bits, double p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = (bits >> a) & 1 ? r->hi[a] : r->lo[a];
}

/* The box, and ticks on the edge of each axis that lies farthest out on screen. */
static void draw_box(cairo_t *cr, const rsv_renderer *r, const double *base, double spacing)
{
    const rsv__camera *cam = &r->cam;
    double cx = 0, cy = 0;
    int n_proj = 0;
    for (int b = 0; b < 8; b++) {
        double p[3], x, y;
        corner(r, b, p);
        if (project(cam, p, &x, &y)) {
            cx += x;
            cy += y;
            n_proj++;
        }
    }
    if (n_proj)
        cx /= n_proj, cy /= n_proj;
    cairo_save(cr);
    cairo_rectangle(cr, 0, 0, cam->width, cam->height); /* the edges stay on the image */
    cairo_clip(cr);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.75);
    cairo_set_line_width(cr, 1);
    for (int b = 0; b < 8; b++)
        for (int a = 0; a < 3; a++) {
            if ((b >> a) & 1)
                continue;
            double p0[3], p1[3], x0, y0, x1, y1;
            corner(r, b, p0);
            corner(r, b | 1 << a, p1);
            if (project(cam, p0, &x0, &y0) && project(cam, p1, &x1, &y1)) {
                cairo_move_to(cr, x0, y0);
                cairo_line_to(cr, x1, y1);
            }
        }
    cairo_stroke(cr);
    cairo_restore(cr);
    const double *origin = r->field->origin;
    for (int a = 0; a < 3; a++) {
        int best = -1;
        double best_d = -1;
        for (int b = 0; b < 8; b++) { /* the four edges along axis a start at corners with bit a clear */
            if ((b >> a) & 1)
                continue;
            double p0[3], p1[3], x0, y0, x1, y1;
            corner(r, b, p0);
            corner(r, b | 1 << a, p1);
            if (!project(cam, p0, &x0, &y0) || !project(cam, p1, &x1, &y1))
                continue;
            double mx = 0.5 * (x0 + x1) - cx, my = 0.5 * (y0 + y1) - cy, d = mx * mx + my * my;
            if (d > best_d) {
                best_d = d;
                best = b;
            }
        }
        if (best < 0)
            continue;
        const double lo = r->lo[a] + origin[a], hi = r->hi[a] + origin[a];
        double ticks[64];
        int n;
        double step;
        if (spacing > 0) {
            const double b0 = base ? base[a] : 0, k0 = ceil((lo - b0) / spacing);
            n = 0; /* each tick from its index (a running sum drifts off 0 and off the end) */
            for (double t = b0 + k0 * spacing; t <= hi + 1e-9 * spacing && n < 64;
                 t = b0 + (k0 + n) * spacing)
                ticks[n++] = t;
            step = spacing;
        } else {
            n = rsv__nice_ticks(lo, hi, 4, ticks, 64);
            step = n > 1 ? ticks[1] - ticks[0] : hi - lo;
        }
        double p0[3], p1[3];
        corner(r, best, p0);
        corner(r, best | 1 << a, p1);
        double reach = 0; /* how far out the tick labels go: the axis name goes beyond */
        for (int k = 0; k < n; k++) {
            double p[3], x, y;
            memcpy(p, p0, sizeof p);
            p[a] = ticks[k] - origin[a];
            if (!project(cam, p, &x, &y) || x < 0 || y < 0 || x > cam->width || y > cam->height)
                continue; /* (a tick off the image: its label would name nothing drawn) */
            double ox = x - cx, oy = y - cy, on = sqrt(ox * ox + oy * oy);
            if (on < 1e-9)
                on = 1, ox = 0, oy = 1;
            ox /= on, oy /= on;
            cairo_set_source_rgb(cr, 1, 1, 1);
            cairo_move_to(cr, x, y);
            cairo_line_to(cr, x + 6 * ox, y + 6 * oy);
            cairo_stroke(cr);
            char buf[32];
            rsv__format_tick(ticks[k], step, buf, sizeof buf);
            rsv__text(cr, x + 10 * ox, y + 10 * oy, ox < -0.3 ? 1 : ox > 0.3 ? 0 : 0.5,
                      oy < -0.3 ? 1 : oy > 0.3 ? 0 : 0.5, buf);
            cairo_text_extents_t te;
            cairo_text_extents(cr, buf, &te);
            const double out = 10 + fabs(ox) * te.x_advance + fabs(oy) * te.height;
            reach = out > reach ? out : reach;
        }
        double mid[3], x, y;
        for (int c = 0; c < 3; c++)
            mid[c] = 0.5 * (p0[c] + p1[c]);
        if (project(cam, mid, &x, &y)) {
            double ox = x - cx, oy = y - cy, on = sqrt(ox * ox + oy * oy);
            if (on < 1e-9)
                on = 1, ox = 0, oy = 1;
            ox /= on, oy /= on;
            char label[96];
            snprintf(label, sizeof label, "Q%c (%s)", "xyz"[a], r->field->units);
            cairo_set_source_rgb(cr, 1, 0.9, 0.4);
            cairo_text_extents_t e;
            cairo_text_extents(cr, label, &e);
            const double ax = ox < -0.3 ? 1 : ox > 0.3 ? 0 : 0.5, gap = reach + 8 > 34 ? reach + 8 : 34;
            double lx = x + gap * ox - ax * e.x_advance; /* keep the label on the figure */
            lx = lx + e.x_advance > cam->width + PAD_X - 4 ? cam->width + PAD_X - 4 - e.x_advance : lx;
            lx = lx < 4 - PAD_X ? 4 - PAD_X : lx;
            const double ay = oy < -0.3 ? 1 : oy > 0.3 ? 0 : 0.5;
            double ly = y + gap * oy - ay * e.height; /* the label's top, kept on the figure */
            ly = ly + e.height > cam->height + PAD_BOTTOM - 4 ? cam->height + PAD_BOTTOM - 4 - e.height : ly;
            ly = ly < 4 - PAD_TOP ? 4 - PAD_TOP : ly;
            rsv__text(cr, lx, ly, 0, 0, label);
        }
    }
}

rsv_status rsv_renderer_write_annotated_png(rsv_renderer *r, const uint8_t *rgba, const char *path,
                                            const double *grid_base, double grid_spacing)
{
    rsv__error_clear(&r->err);
    RSV__FAIL_IF(!r->ready, &r->err, RSV_ERR_ARGUMENT, "the renderer is not set up");
    const int W = r->p.width, H = r->p.height;
    cairo_surface_t *img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
    const int FW = PAD_X + W + PAD_X + BAR_MARGIN, FH = PAD_TOP + H + PAD_BOTTOM + LINE_MARGIN;
    cairo_surface_t *fig = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, FW, FH);
    if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS ||
        cairo_surface_status(fig) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(img);
        cairo_surface_destroy(fig);
        return rsv__fail(&r->err, RSV_ERR_NOMEM, "out of memory for a %dx%d figure", W, H);
    }
    cairo_surface_flush(img);
    unsigned char *data = cairo_image_surface_get_data(img);
    const int stride = cairo_image_surface_get_stride(img);
    for (int y = 0; y < H; y++) {
        uint32_t *row = (uint32_t *)(data + (size_t)y * (size_t)stride);
        for (int x = 0; x < W; x++) {
            const uint8_t *p = rgba + 4 * ((size_t)y * (size_t)W + (size_t)x);
            row[x] = 0xFF000000u | (uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2];
        }
    }
    cairo_surface_mark_dirty(img);
    cairo_t *cr = cairo_create(fig);
    const double *bg = r->p.background;
    cairo_set_source_rgb(cr, bg[0] * 0.5 + 0.1, bg[1] * 0.5 + 0.1, bg[2] * 0.5 + 0.1);
    cairo_paint(cr);
    cairo_set_source_surface(cr, img, PAD_X, PAD_TOP);
    cairo_paint(cr);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, W >= 800 ? 14 : 11);
    cairo_save(cr);
    cairo_translate(cr, PAD_X, PAD_TOP); /* the box in the image's pixels */
    cairo_rectangle(cr, -PAD_X, -PAD_TOP, W + 2 * PAD_X, H + PAD_TOP + PAD_BOTTOM);
    cairo_clip(cr); /* its labels stay off the colour bar and the settings line */
    draw_box(cr, r, grid_base, grid_spacing);
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 1, 1, 1);
    /* sum shows the mean of s = log I / log I_max along the ray: in counts, a geometric mean */
    rsv__colorbar(cr, PAD_X + W + PAD_X + 30, 20, 18, FH - LINE_MARGIN - 40, tf_colour, r->tf,
                  r->field->i_max,
                  r->p.mode == RSV_MODE_SUM ? "geometric mean along the ray (counts, log)"
                                            : "intensity (counts, log)");
    char settings[256], line[600];
    rsv_field_describe(r->field, settings, sizeof settings);
    static const char *const modes[] = {"DVR", "MIP", "sum"};
    snprintf(line, sizeof line, "%s; step %.3g; %s; fov %.3g°; %dx%d", settings, r->step,
             modes[r->p.mode], r->p.fov_deg, W, H);
    cairo_set_source_rgb(cr, 1, 1, 1);
    rsv__text(cr, 8, FH - LINE_MARGIN + 6, 0, 0, line);
    cairo_destroy(cr);
    const int offset[2] = {PAD_X, PAD_TOP}, figure[2] = {FW, FH};
    char *view = rsv__view_json(r, offset, figure);
    const rsv__png_text text = {RSV__VIEW_KEY, view};
    rsv_status st = view ? rsv__surface_write_png(&r->err, fig, path, 0, &text)
                         : rsv__fail(&r->err, RSV_ERR_NOMEM, "out of memory for the view's JSON");
    cJSON_free(view);
    cairo_surface_destroy(img);
    cairo_surface_destroy(fig);
    return st;
}
