/* ray_mask.c — the image tiles whose rays can meet a macrocell that is not skippable. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ray_mask.h"

/* Pixels added around each projection: the rays' rounding, and the camera basis' departure
 * from orthonormal (which the projection assumes), scaled by the image's extent. */
static double margin_of(const rsv__camera *c)
{
    double dev = fabs(rsv__dot(c->f, c->u)) + fabs(rsv__dot(c->f, c->r)) +
                 fabs(rsv__dot(c->u, c->r));
    const double *axes[3] = {c->f, c->u, c->r};
    for (int a = 0; a < 3; a++)
        dev += fabs(rsv__dot(axes[a], axes[a]) - 1);
    return 2.0 + 4.0 * dev * (1.0 + c->tan_half * (c->aspect > 1 ? c->aspect : 1)) *
                     (double)(c->width + c->height);
}

void rsv__ray_mask_free(rsv__ray_mask *m)
{
    free(m->buf);
    memset(m, 0, sizeof *m);
}

/* The boxes of one level: blocks of `cells` macrocells a side with their flags in `flags`
 * (dims `bd`), of which those overlapping the live range and not skippable. */
typedef struct box_level {
    const unsigned char *flags;
    const int *bd;
    int cells;
    int lo[3], hi[3]; /* the range of boxes over the live range */
} box_level;

static box_level level_of(const rsv__macrocells *mc, const unsigned char *flags, const int *bd,
                          int cells)
{
    box_level l = {flags, bd, cells, {0, 0, 0}, {-1, -1, -1}};
    for (int a = 0; a < 3; a++) {
        l.lo[a] = mc->live_lo[a] / cells;
        l.hi[a] = mc->live_hi[a] / cells;
    }
    return l;
}

static size_t live_boxes(const box_level *l, size_t stop)
{
    size_t n = 0;
    for (int z = l->lo[2]; z <= l->hi[2]; z++)
        for (int y = l->lo[1]; y <= l->hi[1]; y++)
            for (int x = l->lo[0]; x <= l->hi[0]; x++) {
                n += !l->flags[((size_t)z * (size_t)l->bd[1] + (size_t)y) * (size_t)l->bd[0] +
                               (size_t)x];
                if (n > stop)
                    return n;
            }
    return n;
}

/* Marks the tiles the projection of [lo, hi], widened by `margin` pixels, touches. Returns
 * 0 (the mask must give up) where the box could project anywhere: a corner in front of the
 * eye and another not, a projection that is not finite, or a box wholly behind the eye
 * that (widened by a rounding's worth) holds the eye, the first point of the rays that
 * start there. */
static int mark_box(unsigned char *live, int tiles_x, const rsv__camera *cam, double margin,
                    const double lo[3], const double hi[3])
{
    double imin = INFINITY, imax = -INFINITY, jmin = INFINITY, jmax = -INFINITY;
    int front = 0;
    for (int c = 0; c < 8; c++) {
        const double p[3] = {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]};
        double pi, pj;
        if (!rsv__camera_project(cam, p, &pi, &pj))
            continue;
        front++;
        imin = pi < imin ? pi : imin;
        imax = pi > imax ? pi : imax;
        jmin = pj < jmin ? pj : jmin;
        jmax = pj > jmax ? pj : jmax;
    }
    if (front == 0) {
        /* wholly behind the eye (or on its plane): a ray (t >= 0, d.f > 0) meets it at most
         * near the eye itself, where rounding decides the cell of the ray's first point */
        for (int a = 0; a < 3; a++) {
            const double slack = 1e-9 * (fabs(lo[a]) + fabs(hi[a]) + (hi[a] - lo[a]));
            if (cam->eye[a] < lo[a] - slack || cam->eye[a] > hi[a] + slack)
                return 1;
        }
        return 0;
    }
    if (front < 8 || !isfinite(imin) || !isfinite(imax) || !isfinite(jmin) || !isfinite(jmax))
        return 0;
    const double W = cam->width, H = cam->height;
    imin -= margin;
    jmin -= margin;
    imax += margin;
    jmax += margin;
    if (!(imax >= 0 && jmax >= 0 && imin <= W - 1 && jmin <= H - 1))
        return 1; /* off the image */
    const int i0 = imin > 0 ? (int)imin : 0, j0 = jmin > 0 ? (int)jmin : 0;
    const int i1 = imax < W - 1 ? (int)imax : (int)W - 1,
              j1 = jmax < H - 1 ? (int)jmax : (int)H - 1;
    for (int tj = j0 / RSV__MASK_TILE; tj <= j1 / RSV__MASK_TILE; tj++)
        memset(live + (size_t)tj * (size_t)tiles_x + (size_t)(i0 / RSV__MASK_TILE), 1,
               (size_t)(i1 / RSV__MASK_TILE - i0 / RSV__MASK_TILE + 1));
    return 1;
}

void rsv__ray_mask_build(rsv__ray_mask *m, const rsv__macrocells *mc, const rsv__camera *cam)
{
    m->live = NULL;
    m->box_cells = 0;
    m->tiles_x = (cam->width + RSV__MASK_TILE - 1) / RSV__MASK_TILE;
    m->tiles_y = (cam->height + RSV__MASK_TILE - 1) / RSV__MASK_TILE;
    const size_t need = (size_t)m->tiles_x * (size_t)m->tiles_y;
    if (need > m->capacity) {
        unsigned char *p = realloc(m->buf, need);
        if (!p)
            return; /* no mask: every ray is cast, as without one */
        m->buf = p;
        m->capacity = need;
    }
    const double margin = margin_of(cam);
    if (!(margin <= 64))
        return; /* a camera basis too far from orthonormal to project with */
    memset(m->buf, 0, need);
    if (mc->live_lo[0] > mc->live_hi[0]) { /* every cell is skippable: so is every ray */
        m->live = m->buf;
        return;
    }
    /* the blocks, or the super-blocks where blocks are too many: at most a box for every 4
     * pixels (a preview's mask stays cheap), and RSV__MASK_BOXES */
    const size_t pixels = (size_t)cam->width * (size_t)cam->height;
    size_t most = pixels / 4 > 1024 ? pixels / 4 : 1024;
    most = most < RSV__MASK_BOXES ? most : RSV__MASK_BOXES;
    box_level l = level_of(mc, mc->coarse_skip, mc->coarse_dims, RSV__COARSE);
    if (live_boxes(&l, most) > most) {
        l = level_of(mc, mc->coarse_skip + rsv__coarse_blocks(mc), mc->coarser_dims,
                     RSV__COARSE * RSV__COARSER);
        if (live_boxes(&l, most) > most)
            return; /* all live */
    }
    m->box_cells = l.cells;
    const double side = l.cells * mc->size;
    for (int z = l.lo[2]; z <= l.hi[2]; z++)
        for (int y = l.lo[1]; y <= l.hi[1]; y++)
            for (int x = l.lo[0]; x <= l.hi[0]; x++) {
                if (l.flags[((size_t)z * (size_t)l.bd[1] + (size_t)y) * (size_t)l.bd[0] +
                            (size_t)x])
                    continue;
                const int b[3] = {x, y, z};
                double lo[3], hi[3];
                for (int a = 0; a < 3; a++) {
                    lo[a] = mc->lo[a] + b[a] * side;
                    hi[a] = lo[a] + side;
                }
                if (!mark_box(m->buf, m->tiles_x, cam, margin, lo, hi))
                    return; /* all live */
            }
    m->live = m->buf;
}
