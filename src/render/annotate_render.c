/* annotate_render.c — the figure of a rendered image: the bounding box with ticks and
 * labels, a colour bar of the transfer function, a line with the settings. */
#include <cairo.h>
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "annotate.h"
#include "renderer.h"
#include "view_json.h"

#define BAR_MARGIN 150 /* the colour bar's column, right of the image's margin */
#define LINE_MARGIN 26 /* the settings line, below */
/* Room around the image for the labels of the box's edges: the camera frames the box
 * tightly, so that an edge's ticks and name often fall outside the image. */
#define PAD_X 56
#define PAD_TOP 40
#define PAD_BOTTOM 48

static void tf_colour(const void *ctx, double s, double rgb[3])
{
    double v[4];
    rsv_tf_eval((const rsv_tf *)ctx, s, v);
    memcpy(rgb, v, 3 * sizeof *rgb);
}

void rsv_renderer_figure_size(const rsv_renderer *r, int *width, int *height)
{
    *width = PAD_X + r->p.width + PAD_X + BAR_MARGIN;
    *height = PAD_TOP + r->p.height + PAD_BOTTOM + LINE_MARGIN;
}

/* The figure of the image rgba (W x H of the set-up renderer) as a surface, with what its box
 * draws in *annotation (may be NULL); NULL (the reason in r->err) when out of memory. */
static cairo_surface_t *draw_figure(rsv_renderer *r, const uint8_t *rgba, const double *grid_base,
                                    double grid_spacing, cJSON *annotation)
{
    const int W = r->p.width, H = r->p.height;
    int FW, FH;
    rsv_renderer_figure_size(r, &FW, &FH);
    cairo_surface_t *img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
    cairo_surface_t *fig = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, FW, FH);
    if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS ||
        cairo_surface_status(fig) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(img);
        cairo_surface_destroy(fig);
        rsv__fail(&r->err, RSV_ERR_NOMEM, "out of memory for a %dx%d figure", W, H);
        return NULL;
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
    const double pad[4] = {PAD_X, PAD_TOP, PAD_X, PAD_BOTTOM};
    rsv__annotate_box(cr, r, grid_base, grid_spacing, pad, annotation);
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
    cairo_surface_destroy(img);
    return fig;
}

rsv_status rsv_renderer_annotate(rsv_renderer *r, const uint8_t *rgba, const double *grid_base,
                                 double grid_spacing, uint8_t *figure)
{
    rsv__error_clear(&r->err);
    RSV__FAIL_IF(!r->ready, &r->err, RSV_ERR_ARGUMENT, "the renderer is not set up");
    cairo_surface_t *fig = draw_figure(r, rgba, grid_base, grid_spacing, NULL);
    if (!fig)
        return RSV_ERR_NOMEM;
    uint8_t *pixels = rsv__surface_pixels(fig, 1);
    int FW, FH;
    rsv_renderer_figure_size(r, &FW, &FH);
    if (pixels)
        memcpy(figure, pixels, (size_t)FW * (size_t)FH * 4);
    free(pixels);
    cairo_surface_destroy(fig);
    RSV__FAIL_IF(!pixels, &r->err, RSV_ERR_NOMEM, "out of memory for a %dx%d figure", FW, FH);
    return RSV_OK;
}

rsv_status rsv_renderer_write_annotated_png(rsv_renderer *r, const uint8_t *rgba, const char *path,
                                            const double *grid_base, double grid_spacing)
{
    rsv__error_clear(&r->err);
    RSV__FAIL_IF(!r->ready, &r->err, RSV_ERR_ARGUMENT, "the renderer is not set up");
    cJSON *annotation = cJSON_CreateObject();
    cairo_surface_t *fig = draw_figure(r, rgba, grid_base, grid_spacing, annotation);
    if (!fig) {
        cJSON_Delete(annotation);
        return RSV_ERR_NOMEM;
    }
    int FW, FH;
    rsv_renderer_figure_size(r, &FW, &FH);
    const int offset[2] = {PAD_X, PAD_TOP}, figure[2] = {FW, FH};
    char *view = rsv__view_json(r, offset, figure, annotation);
    cJSON_Delete(annotation);
    const rsv__png_text text = {RSV__VIEW_KEY, view};
    rsv_status st = view ? rsv__surface_write_png(&r->err, fig, path, 0, &text)
                         : rsv__fail(&r->err, RSV_ERR_NOMEM, "out of memory for the view's JSON");
    cJSON_free(view);
    cairo_surface_destroy(fig);
    return st;
}
