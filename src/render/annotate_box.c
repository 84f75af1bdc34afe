/* annotate_box.c — the box of an annotated render: its edges clipped to the view (a camera
 * inside or near the box sees parts of them), ticks on the visible part of one edge of each
 * axis, each axis's name beside its edge, labels that never overlap one another nor leave
 * the figure, and a scale bar in the data's units when no edge is in view. What is drawn is
 * also recorded (figure pixels) for the view's JSON. The box is the data's in Q, or, with a
 * lattice (rsv_renderer_set_lattice), the box in h, k, l that holds it: a parallelepiped in
 * Q with edges along a*, b*, c* and ticks in r.l.u. */
#include <cairo.h>
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../analysis/analysis.h"
#include "annotate.h"
#include "renderer.h"

#define MAX_LABELS 320
#define MIN_EDGE_PX 24 /* an edge shorter than this on screen gets no ticks */

typedef struct rect {
    double x0, y0, x1, y1;
} rect;

#define MAX_SEGMENTS 12

/* The box's coordinates: point p of the box [lo, hi] lies at Q = m p, relative to the
 * field's origin at Q - origin; names: the axes' letters ("xyz" or "hkl"). */
typedef struct frame {
    double m[9], lo[3], hi[3], origin[3];
    int hkl;
    const char *names;
} frame;

typedef struct layout {
    cairo_t *cr;
    frame F;
    rect placed[MAX_LABELS];
    char placed_axis[MAX_LABELS]; /* the axis of each label ('x', 'y', 'z'; 's' the scale bar) */
    int n;
    double seg[MAX_SEGMENTS][4]; /* the box's edges as drawn: labels keep off them */
    int n_seg;
    rect bounds;   /* the figure, in image pixels */
    double off[2]; /* image pixels to figure pixels */
    cJSON *ticks, *names;
} layout;

/* The part of one axis's edge that is drawn, ticked and named. */
typedef struct edge_view {
    int ok;
    double p0[3], p1[3];   /* the edge's ends, relative to the field's origin */
    double f0[3];          /* its start in the frame's coordinates */
    double t0, t1;         /* its visible part: p0 + t (p1 - p0), t in [t0, t1] */
    double x0, y0, x1, y1; /* that part on screen */
    double nx, ny;         /* the side its labels go: away from the box's centre */
    double ticks[64];
    char text[64][32];
    double tw[64], th[64];
    int n_ticks;
    double step, reach; /* tick step; how far the labels reach out from the edge */
} edge_view;

/* Frame point c relative to the field's origin. */
static void frame_point(const frame *F, const double c[3], double p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = F->m[3 * a] * c[0] + F->m[3 * a + 1] * c[1] + F->m[3 * a + 2] * c[2] - F->origin[a];
}

/* The box's corner `bits` (bit a set: hi on axis a) in frame coordinates c and relative p. */
static void corner(const frame *F, int bits, double c[3], double p[3])
{
    for (int a = 0; a < 3; a++)
        c[a] = (bits >> a) & 1 ? F->hi[a] : F->lo[a];
    frame_point(F, c, p);
}

/* The frame of r: the Q box, or the smallest box in h, k, l that holds the field's samples
 * (set with the lattice; computed here if the field changed since). */
static void frame_of(const rsv_renderer *r, frame *F)
{
    memset(F, 0, sizeof *F);
    memcpy(F->origin, r->field->origin, sizeof F->origin);
    for (int a = 0; a < 3; a++) {
        F->lo[a] = r->lo[a] + F->origin[a];
        F->hi[a] = r->hi[a] + F->origin[a];
        F->m[4 * a] = 1;
    }
    F->names = "xyz";
    if (!r->hkl)
        return;
    if (r->hkl_field == r->field->id) {
        memcpy(F->lo, r->hkl_lo, sizeof F->lo);
        memcpy(F->hi, r->hkl_hi, sizeof F->hi);
    } else {
        const rsv__index *ix = &r->field->ix;
        rsv__hkl_bounds(r->ub, r->field->origin, ix->n, ix->x, ix->y, ix->z, F->lo, F->hi);
    }
    double widest = 0; /* a flat extent (one layer along a lattice plane): a hundredth of
                          the widest, so that the box still has edges to tick */
    for (int a = 0; a < 3; a++)
        widest = fmax(widest, F->hi[a] - F->lo[a]);
    for (int a = 0; a < 3; a++)
        if (!(F->hi[a] > F->lo[a])) {
            F->lo[a] -= widest > 0 ? 0.01 * widest : 0.5;
            F->hi[a] += widest > 0 ? 0.01 * widest : 0.5;
        }
    for (int k = 0; k < 9; k++)
        F->m[k] = 2 * M_PI * r->ub[k];
    F->hkl = 1;
    F->names = "hkl";
}

/* The camera's coordinates of relative point p: along right and up, and depth. */
static void view_coords(const rsv__camera *c, const double p[3], double *xr, double *yu, double *z)
{
    const double v[3] = {p[0] - c->eye[0], p[1] - c->eye[1], p[2] - c->eye[2]};
    *xr = rsv__dot(v, c->r);
    *yu = rsv__dot(v, c->u);
    *z = rsv__dot(v, c->f);
}

/* Pixel position of relative point p; 0 if it is not in front of the eye. */
static int project(const rsv__camera *c, const double p[3], double *x, double *y)
{
    double xr, yu, z;
    view_coords(c, p, &xr, &yu, &z);
    if (z <= 1e-12)
        return 0;
    *x = (xr / (z * c->tan_half * c->aspect) + 1) * c->width / 2; /* pixel i's centre: i + 1/2 */
    *y = (1 - yu / (z * c->tan_half)) * c->height / 2;
    return 1;
}

/* Clips segment p0 + t (p1 - p0), t in [0, 1], to the view's frustum (in front of the eye,
 * inside the image): each side is a plane through the eye, so its test is linear in t. */
static int clip_segment(const rsv__camera *c, const double p0[3], const double p1[3], double *t0,
                        double *t1)
{
    double a[3], b[3];
    view_coords(c, p0, &a[0], &a[1], &a[2]);
    view_coords(c, p1, &b[0], &b[1], &b[2]);
    const double tx = c->tan_half * c->aspect, ty = c->tan_half;
    const double extent = fmax(fabs(a[2]), fabs(b[2])), near = 1e-9 * (extent > 0 ? extent : 1);
    /* g(t) <= 0 for: near - z, x - z tx, -x - z tx, y - z ty, -y - z ty */
    const double g0[5] = {near - a[2], a[0] - a[2] * tx, -a[0] - a[2] * tx, a[1] - a[2] * ty,
                          -a[1] - a[2] * ty};
    const double g1[5] = {near - b[2], b[0] - b[2] * tx, -b[0] - b[2] * tx, b[1] - b[2] * ty,
                          -b[1] - b[2] * ty};
    double lo = 0, hi = 1;
    for (int k = 0; k < 5; k++) {
        const double d = g1[k] - g0[k];
        if (fabs(d) < 1e-300) {
            if (g0[k] > 0)
                return 0;
            continue;
        }
        const double t = -g0[k] / d;
        if (d > 0)
            hi = t < hi ? t : hi;
        else
            lo = t > lo ? t : lo;
    }
    *t0 = lo;
    *t1 = hi;
    return hi > lo;
}

static void lerp(const double p0[3], const double p1[3], double t, double out[3])
{
    for (int k = 0; k < 3; k++)
        out[k] = p0[k] + t * (p1[k] - p0[k]);
}

/* rsv__text in colour rgb over a dark halo, readable on the image's bright parts too. */
static void halo_text(cairo_t *cr, double x, double y, double ax, double ay, const char *text,
                      double red, double green, double blue)
{
    cairo_text_extents_t e;
    cairo_text_extents(cr, text, &e);
    cairo_new_path(cr);
    cairo_move_to(cr, x - ax * e.x_advance, y - e.y_bearing - ay * e.height);
    cairo_text_path(cr, text);
    cairo_set_source_rgba(cr, 0, 0, 0, 0.8);
    cairo_set_line_width(cr, 3);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke_preserve(cr);
    cairo_set_source_rgb(cr, red, green, blue);
    cairo_fill(cr);
}

/* The rectangle rsv__text(x, y, ax, ay) covers. */
static rect text_rect(cairo_t *cr, double x, double y, double ax, double ay, const char *text)
{
    cairo_text_extents_t e;
    cairo_text_extents(cr, text, &e);
    const rect q = {x - ax * e.x_advance, y - ay * e.height, 0, 0};
    return (rect){q.x0, q.y0, q.x0 + e.x_advance, q.y0 + e.height};
}

/* 1 if segment (x0, y0)-(x1, y1) meets rectangle q (Liang-Barsky). */
static int segment_meets(const double s[4], rect q)
{
    const double dx = s[2] - s[0], dy = s[3] - s[1];
    const double p[4] = {-dx, dx, -dy, dy},
                 v[4] = {s[0] - q.x0, q.x1 - s[0], s[1] - q.y0, q.y1 - s[1]};
    double lo = 0, hi = 1;
    for (int k = 0; k < 4; k++) {
        if (p[k] == 0) {
            if (v[k] < 0)
                return 0;
            continue;
        }
        const double t = v[k] / p[k];
        if (p[k] < 0)
            lo = t > lo ? t : lo;
        else
            hi = t < hi ? t : hi;
    }
    return lo <= hi;
}

/* 1 if q, a label of `axis`, lies on the figure, clear of every label placed (2 px apart,
 * 7 px from another axis's, so that two numbers never read as one) and, unless `cross`, of
 * the box's edges. */
static int fits(const layout *L, rect q, char axis, int cross)
{
    if (q.x0 < L->bounds.x0 || q.y0 < L->bounds.y0 || q.x1 > L->bounds.x1 || q.y1 > L->bounds.y1)
        return 0;
    for (int i = 0; i < L->n; i++) {
        const rect *o = &L->placed[i];
        const double gap = L->placed_axis[i] == axis ? 2 : 7;
        if (q.x0 < o->x1 + gap && o->x0 < q.x1 + gap && q.y0 < o->y1 + gap && o->y0 < q.y1 + gap)
            return 0;
    }
    const rect inner = {q.x0 - 1, q.y0 - 1, q.x1 + 1, q.y1 + 1};
    for (int k = 0; !cross && k < L->n_seg; k++)
        if (segment_meets(L->seg[k], inner))
            return 0;
    return 1;
}

static cJSON *pixel_array(const layout *L, const double *xy, int n)
{
    double v[4];
    for (int k = 0; k < n; k++)
        v[k] = xy[k] + L->off[k % 2];
    return cJSON_CreateDoubleArray(v, n);
}

/* Places q (fits() checked by the caller) and records it under `list`. */
static void place(layout *L, rect q, cJSON *list, char axis, const char *text, double value,
                  const double *at, int at_n)
{
    if (L->n < MAX_LABELS) {
        L->placed_axis[L->n] = axis;
        L->placed[L->n++] = q;
    }
    cJSON *item = list ? cJSON_CreateObject() : NULL;
    if (!item)
        return;
    const char name[2] = {axis, '\0'};
    cJSON_AddStringToObject(item, "axis", name);
    cJSON_AddStringToObject(item, "text", text);
    if (isfinite(value))
        cJSON_AddNumberToObject(item, "value", value);
    cJSON_AddItemToObject(item, at_n == 4 ? "edge" : "at", pixel_array(L, at, at_n));
    const double box[4] = {q.x0, q.y0, q.x1, q.y1};
    cJSON_AddItemToObject(item, "box", pixel_array(L, box, 4));
    cJSON_AddItemToArray(list, item);
}

/* The anchor of a label pushed out along (nx, ny) from its point. */
static double anchor(double n) { return n < -0.3 ? 1 : n > 0.3 ? 0 : 0.5; }

/* Ticks over [qa, qb] (absolute): GRID_SPACING's multiples from GRID_BASE, thinned to at
 * most about twice `target`, or nice steps. */
static int edge_ticks(double qa, double qb, int target, const double *base, int a, double spacing,
                      double *ticks, double *step)
{
    int n = 0;
    if (spacing > 0) {
        const double b0 = base ? base[a] : 0, k0 = ceil((qa - b0) / spacing);
        const double count = floor((qb - b0) / spacing) - k0 + 1;
        if (!(count >= 1))
            return 0;
        const double every = count > 2 * target ? ceil(count / (2 * target)) : 1;
        for (double k = 0; k < count && n < 64; k += every) /* each tick from its index */
            ticks[n++] = b0 + (k0 + k) * spacing;
        *step = spacing * every;
        return n;
    }
    n = rsv__nice_ticks(qa, qb, target, ticks, 64);
    *step = n > 1 ? ticks[1] - ticks[0] : qb - qa;
    return n;
}

/* The box's edge from corner b along axis a (bit a of b clear): its ends p0, p1 (relative),
 * the part of it in view (t0..t1) and that part on screen s = x0, y0, x1, y1; 0 if none. */
static int visible_edge(const rsv_renderer *r, const frame *F, int b, int a, double p0[3],
                        double p1[3], double *t0, double *t1, double s[4])
{
    double q0[3], q1[3], c[3];
    corner(F, b, c, p0);
    corner(F, b | 1 << a, c, p1);
    if (!clip_segment(&r->cam, p0, p1, t0, t1))
        return 0;
    lerp(p0, p1, *t0, q0);
    lerp(p0, p1, *t1, q1);
    return project(&r->cam, q0, &s[0], &s[1]) && project(&r->cam, q1, &s[2], &s[3]);
}

/* Chooses, for axis a, the edge whose visible part lies farthest out on screen from the
 * box's centre (cx, cy), and its ticks. */
static void choose_edge(const rsv_renderer *r, layout *L, int a, const double *base, double spacing,
                        double cx, double cy, edge_view *e)
{
    double best = -1, longest = 0;
    e->ok = 0;
    for (int pass = 0; pass < 2; pass++) /* the longest visible part first, then the choice */
        for (int b = 0; b < 8;
             b++) { /* the four edges along axis a start at corners with bit a clear */
            double p0[3], p1[3], t0, t1, sg[4];
            if (((b >> a) & 1) || !visible_edge(r, &L->F, b, a, p0, p1, &t0, &t1, sg))
                continue;
            const double x0 = sg[0], y0 = sg[1], x1 = sg[2], y1 = sg[3];
            const double len = hypot(x1 - x0, y1 - y0);
            if (pass == 0) {
                longest = len > longest ? len : longest;
                continue;
            }
            /* of the edges at least a third as long as the longest on screen (not a sliver in a
         * corner), the one farthest out */
            if (len < MIN_EDGE_PX || len < longest / 3)
                continue;
            const double d = hypot(0.5 * (x0 + x1) - cx, 0.5 * (y0 + y1) - cy);
            if (d > best) {
                best = d;
                *e = (edge_view){.ok = 1,
                                 .t0 = t0,
                                 .t1 = t1,
                                 .x0 = x0,
                                 .y0 = y0,
                                 .x1 = x1,
                                 .y1 = y1};
                memcpy(e->p0, p0, sizeof p0);
                memcpy(e->p1, p1, sizeof p1);
                corner(&L->F, b, e->f0, p0);
            }
        }
    if (!e->ok)
        return;
    const double len = hypot(e->x1 - e->x0, e->y1 - e->y0);
    double nx = -(e->y1 - e->y0) / len, ny = (e->x1 - e->x0) / len; /* perpendicular */
    const double mx = 0.5 * (e->x0 + e->x1) - cx, my = 0.5 * (e->y0 + e->y1) - cy;
    if (nx * mx + ny * my < 0 || (fabs(nx * mx + ny * my) < 1e-9 && ny < 0))
        nx = -nx, ny = -ny;
    e->nx = nx;
    e->ny = ny;
    const double lo = L->F.lo[a], hi = L->F.hi[a];
    const double qa = lo + e->t0 * (hi - lo), qb = lo + e->t1 * (hi - lo);
    int target = (int)(len / 70); /* (a target of 2 can give one tick: a step of 20 on +-10) */
    target = target < 3 ? 3 : target > 6 ? 6 : target;
    e->n_ticks = edge_ticks(qa, qb, target, base, a, spacing, e->ticks, &e->step);
    e->reach = 0;
    for (int k = 0; k < e->n_ticks; k++) {
        rsv__format_tick(e->ticks[k], e->step, e->text[k], sizeof e->text[k]);
        cairo_text_extents_t te;
        cairo_text_extents(L->cr, e->text[k], &te);
        e->tw[k] = te.x_advance;
        e->th[k] = te.height;
        const double out = 10 + fabs(nx) * te.x_advance + fabs(ny) * te.height;
        e->reach = out > e->reach ? out : e->reach;
    }
}

/* The axis's name beside the visible part of its edge, beyond its tick labels: at the middle,
 * else a little along the edge or on its other side, wherever it fits. */
static void place_name(const rsv_renderer *r, layout *L, int a, const edge_view *e)
{
    char label[96];
    if (L->F.hkl)
        snprintf(label, sizeof label, "%c (r.l.u.)", "hkl"[a]);
    else
        snprintf(label, sizeof label, "Q%c (%s)", "xyz"[a], r -> field -> units);
    static const double along[5] = {0.5, 0.3, 0.7, 0.15, 0.85};
    const double gap = e->reach + 6 > 24 ? e->reach + 6 : 24;
    for (int cross = 0; cross < 2; cross++) /* off every edge if it can be, else over one */
        for (int side = 1; side >= -1; side -= 2)
            for (int k = 0; k < 5; k++) {
                const double px = e->x0 + along[k] * (e->x1 - e->x0),
                             py = e->y0 + along[k] * (e->y1 - e->y0);
                const double nx = side * e->nx, ny = side * e->ny;
                const double x = px + (side > 0 ? gap : 12) * nx,
                             y = py + (side > 0 ? gap : 12) * ny;
                const rect q = text_rect(L->cr, x, y, anchor(nx), anchor(ny), label);
                if (!fits(L, q, L->F.names[a], cross))
                    continue;
                halo_text(L->cr, x, y, anchor(nx), anchor(ny), label, 1, 0.9, 0.4);
                const double seg[4] = {e->x0, e->y0, e->x1, e->y1};
                place(L, q, L->names, L->F.names[a], label, NAN, seg, 4);
                return;
            }
}

/* Tick marks on the edge's visible part and the labels that fit; returns how many labels. */
static int place_ticks(const rsv_renderer *r, layout *L, int a, const edge_view *e)
{
    const rsv__camera *cam = &r->cam;
    int labelled = 0;
    cairo_set_source_rgb(L->cr, 1, 1, 1);
    cairo_set_line_width(L->cr, 1);
    for (int k = 0; k < e->n_ticks; k++) {
        double c[3], p[3], x, y;
        memcpy(c, e->f0, sizeof c);
        c[a] = e->ticks[k];
        frame_point(&L->F, c, p);
        if (!project(cam, p, &x, &y) || x < 0 || y < 0 || x > cam->width || y > cam->height)
            continue; /* (off the image: a label would name nothing drawn) */
        cairo_move_to(L->cr, x, y);
        cairo_line_to(L->cr, x + 6 * e->nx, y + 6 * e->ny);
        cairo_stroke(L->cr);
        const double lx = x + 10 * e->nx, ly = y + 10 * e->ny;
        const rect q = text_rect(L->cr, lx, ly, anchor(e->nx), anchor(e->ny), e->text[k]);
        if (!fits(L, q, L->F.names[a], 0))
            continue;
        halo_text(L->cr, lx, ly, anchor(e->nx), anchor(e->ny), e->text[k], 1, 1, 1);
        cairo_set_source_rgb(L->cr, 1, 1, 1);
        cairo_set_line_width(L->cr, 1);
        const double at[2] = {x, y};
        place(L, q, L->ticks, L->F.names[a], e->text[k], e->ticks[k], at, 2);
        labelled++;
    }
    return labelled;
}

/* A bar of a nice length in the data's units, lower left, true at one depth, which it
 * names: the middle of the box along the central ray (from the eye when it is inside), else
 * the box's centre's depth; recorded as "scale_bar". */
static void scale_bar(const rsv_renderer *r, layout *L, cJSON *record)
{
    const rsv__camera *cam = &r->cam;
    double inv[3], t0, t1, depth;
    for (int k = 0; k < 3; k++)
        inv[k] = 1.0 / cam->f[k];
    if (rsv__slab_inv(cam->eye, cam->f, inv, r->lo, r->hi, &t0, &t1)) {
        depth = 0.5 * (t0 + t1);
    } else {
        double c[3];
        for (int k = 0; k < 3; k++)
            c[k] = 0.5 * (r->lo[k] + r->hi[k]) - cam->eye[k];
        depth = rsv__dot(c, cam->f);
    }
    if (!(depth > 0) || !isfinite(depth))
        return;
    const double px_per_unit = cam->width / (2 * depth * cam->tan_half * cam->aspect);
    double ticks[8], step = 0;
    const double want = 0.2 * cam->width / px_per_unit; /* about a fifth of the image */
    int n = rsv__nice_ticks(0, 2.5 * want, 2, ticks, 8);
    step = n > 1 ? ticks[1] - ticks[0] : want;
    const double len = step * px_per_unit;
    if (!(len >= 4) || len > cam->width - 24)
        return;
    const double x0 = 16, y = cam->height - 18;
    for (int pass = 0; pass < 2; pass++) { /* dark under white */
        cairo_move_to(L->cr, x0, y);
        cairo_line_to(L->cr, x0 + len, y);
        cairo_move_to(L->cr, x0, y - 5);
        cairo_line_to(L->cr, x0, y + 5);
        cairo_move_to(L->cr, x0 + len, y - 5);
        cairo_line_to(L->cr, x0 + len, y + 5);
        cairo_set_source_rgba(L->cr, pass, pass, pass, pass ? 1 : 0.8);
        cairo_set_line_width(L->cr, pass ? 2 : 4);
        cairo_stroke(L->cr);
    }
    char value[32], at[32], label[128];
    rsv__format_tick(step, step, value, sizeof value);
    snprintf(at, sizeof at, "%.3g", depth);
    snprintf(label, sizeof label, "%s %s at %s %s from the eye", value, r->field->units, at,
             r->field->units);
    const rect q = text_rect(L->cr, x0, y - 8, 0, 1, label);
    halo_text(L->cr, x0, y - 8, 0, 1, label, 1, 1, 1);
    if (L->n < MAX_LABELS) {
        L->placed_axis[L->n] = 's';
        L->placed[L->n++] = q;
    }
    cJSON *bar = cJSON_AddObjectToObject(record, "scale_bar");
    if (!bar)
        return;
    cJSON_AddNumberToObject(bar, "length", step);
    cJSON_AddNumberToObject(bar, "depth", depth);
    const double seg[4] = {x0, y, x0 + len, y}, box[4] = {q.x0, q.y0, q.x1, q.y1};
    cJSON_AddItemToObject(bar, "edge", pixel_array(L, seg, 4));
    cJSON_AddItemToObject(bar, "box", pixel_array(L, box, 4));
}

void rsv__annotate_box(cairo_t *cr, const rsv_renderer *r, const double *base, double spacing,
                       const double pad[4], cJSON *record)
{
    const rsv__camera *cam = &r->cam;
    layout *L = calloc(1, sizeof *L);
    edge_view *e = calloc(3, sizeof *e);
    if (!L || !e) {
        free(L);
        free(e);
        return;
    }
    L->cr = cr;
    L->bounds = (rect){2 - pad[0], 2 - pad[1], cam->width + pad[2] - 2, cam->height + pad[3] - 2};
    L->off[0] = pad[0];
    L->off[1] = pad[1];
    frame_of(r, &L->F);
    if (L->F.hkl) /* ticks at the lattice's nice values, not the samples' grid's */
        spacing = 0;
    if (record) { /* the box drawn, absolute (in h, k, l with a lattice: "axes" says) */
        cJSON *box = cJSON_AddObjectToObject(record, "box");
        if (box) {
            cJSON_AddItemToObject(box, "lo", cJSON_CreateDoubleArray(L->F.lo, 3));
            cJSON_AddItemToObject(box, "hi", cJSON_CreateDoubleArray(L->F.hi, 3));
            cJSON_AddStringToObject(box, "axes", L->F.hkl ? "hkl" : "q");
        }
    }
    L->ticks = record ? cJSON_AddArrayToObject(record, "ticks") : NULL;
    L->names = record ? cJSON_AddArrayToObject(record, "names") : NULL;

    /* the edges, as far as they are in view */
    cairo_save(cr);
    cairo_rectangle(cr, 0, 0, cam->width, cam->height);
    cairo_clip(cr);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.75);
    cairo_set_line_width(cr, 1);
    for (int b = 0; b < 8; b++)
        for (int a = 0; a < 3; a++) {
            double p0[3], p1[3], t0, t1, sg[4];
            if (((b >> a) & 1) || !visible_edge(r, &L->F, b, a, p0, p1, &t0, &t1, sg))
                continue;
            cairo_move_to(cr, sg[0], sg[1]);
            cairo_line_to(cr, sg[2], sg[3]);
            if (L->n_seg < MAX_SEGMENTS)
                memcpy(L->seg[L->n_seg++], sg, sizeof sg);
        }
    cairo_stroke(cr);
    cairo_restore(cr);
    cJSON *edges = record ? cJSON_AddArrayToObject(record, "edges") : NULL;
    for (int k = 0; edges && k < L->n_seg; k++)
        cJSON_AddItemToArray(edges, pixel_array(L, L->seg[k], 4));

    /* the box's centre on screen (the image's centre when it is behind the eye) */
    double mid[3], centre[3], cx = cam->width / 2.0, cy = cam->height / 2.0;
    for (int k = 0; k < 3; k++)
        mid[k] = 0.5 * (L->F.lo[k] + L->F.hi[k]);
    frame_point(&L->F, mid, centre);
    project(cam, centre, &cx, &cy);
    int shown = 0;
    for (int a = 0; a < 3; a++) {
        choose_edge(r, L, a, base, spacing, cx, cy, &e[a]);
        shown += e[a].ok;
    }
    for (int a = 0; a < 3; a++) /* the names first: they must be there; ticks make room */
        if (e[a].ok)
            place_name(r, L, a, &e[a]);
    int labelled = 0;
    for (int a = 0; a < 3; a++)
        if (e[a].ok)
            labelled += place_ticks(r, L, a, &e[a]);
    if (!shown || !labelled) /* no edge in view tells a length: a bar does */
        scale_bar(r, L, record);
    free(L);
    free(e);
}
