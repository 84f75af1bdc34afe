/* annotate.h — drawing labels, axes and colour bars with Cairo (internal). */
#ifndef RSV_ANNOTATE_H
#define RSV_ANNOTATE_H

#include <cairo.h>
#include <cjson/cJSON.h>

#include "png.h"
#include <stddef.h>
#include <stdint.h>

#include "../core/error.h"

/* Up to `max` "nice" tick values (1, 2, 5 x 10^k steps) in [lo, hi]; returns the count. */
int rsv__nice_ticks(double lo, double hi, int target, double *ticks, int max);

/* Formats a tick value compactly ("0.004", "-0.12", "3.25"): the decimals of the step
 * between ticks, more where the value needs them (ticks from a base off the step's
 * multiples); a step <= 0 stands for the value's own size. */
void rsv__format_tick(double v, double step, char *buf, size_t size);

/* Text at (x, y) anchored by ax, ay in [0, 1] (0 left/top, 1 right/bottom). */
void rsv__text(cairo_t *cr, double x, double y, double ax, double ay, const char *text);

/* The colour of s in [0, 1] for a colour bar. */
typedef void (*rsv__colour_fn)(const void *ctx, double s, double rgb[3]);

/* The colour of a colormap table (ctx is the table). */
void rsv__table_colour(const void *table, double s, double rgb[3]);

/* A vertical colour bar of the log-intensity scale s = log(I) / log(i_max) at (x, y), w x h,
 * with ticks at the decades of I between 1 and i_max labelled in counts. */
void rsv__colorbar(cairo_t *cr, double x, double y, double w, double h, rsv__colour_fn colour,
                   const void *ctx, double i_max, const char *label);

/* The box of an annotated render in the image's pixels (cr translated to the image): its
 * edges clipped to the view, ticks (GRID_BASE/GRID_SPACING when spacing > 0) on the visible
 * part of one edge of each axis, the axis names, labels kept apart and inside the figure
 * (pad: its margins left, top, right, bottom), a scale bar when no edge is in view. What is
 * drawn goes to record (may be NULL): "ticks", "names", "scale_bar", in figure pixels. */
void rsv__annotate_box(cairo_t *cr, const rsv_renderer *r, const double *base, double spacing,
                       const double pad[4], cJSON *record);

/* Writes a Cairo ARGB32 surface as an RGB(A) PNG with the chunk `text` (may be NULL). */
rsv_status rsv__surface_write_png(rsv__error *err, cairo_surface_t *surface, const char *path,
                                  int alpha, const rsv__png_text *text);

/* The same PNG's bytes (without a text chunk) in *png (malloc'ed), *length of them. */
rsv_status rsv__surface_encode_png(rsv__error *err, cairo_surface_t *surface, int alpha,
                                   uint8_t **png, size_t *length);

/* The RGB(A) bytes of a Cairo ARGB32 surface (malloc'ed), colour un-premultiplied. */
uint8_t *rsv__surface_pixels(cairo_surface_t *surface, int alpha);

#endif
