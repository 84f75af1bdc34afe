/* gpu_scene.c — the renderer's side of the GPU backend: its settings flattened into a scene
 * (gpu/scene.h, pointing into the renderer's and the field's host arrays), and the settings
 * the GPU cannot serve. The backend (gpu/) never sees struct rsv_renderer. */
#include <stdio.h>
#include <string.h>

#include "gpu_scene.h"
#include "renderer.h"

void rsv__scene_from_renderer(rsv__scene *sc, const rsv_renderer *r)
{
    memset(sc, 0, sizeof *sc);
    const rsv_field *f = r->field;
    sc->ix = f->ix;
    sc->in = f->in;
    sc->in.ix = NULL;
    sc->mc = r->mc;
    sc->cam = r->cam;
    memcpy(sc->lo, r->lo, sizeof sc->lo);
    memcpy(sc->hi, r->hi, sizeof sc->hi);
    sc->step = r->step;
    sc->inv_log_max = r->inv_log_max;
    sc->skip = (int)r->p.skip;
    sc->comp = r->comp;
    memcpy(sc->background, r->p.background, sizeof sc->background);
    sc->transparent = r->p.transparent;
    sc->mask = r->mask.live;
    sc->mask_tiles_x = r->mask.tiles_x;
}

int rsv__scene_unsupported(const rsv_renderer *r, char *why, size_t size)
{
    const rsv_field_params *p = &r->field->params;
    if (p->method == RSV_INTERP_KRIGING && p->kriging_max > RSV__GPU_KRIGING_MAX) {
        snprintf(why, size,
                 "kriging on the GPU takes at most %d neighbours a point (KRIGING_MAX is %d)",
                 RSV__GPU_KRIGING_MAX, p->kriging_max);
        return 1;
    }
    return 0;
}
