/* scene.c — the host side of the GPU backend's scene: flattening a set-up renderer, the
 * settings the GPU cannot serve, and a host run of the GPU's per-pixel code (the tests
 * compare it with the CPU renderer, pixel for pixel). */
#include <stdio.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../render/renderer_internal.h"
#include "scene_internal.h"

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

void rsv__scene_render_host(const rsv__scene *sc, uint8_t *rgba, int width, int height, int stride,
                            int skip_coarser, int threads, rsv__ray_counts *cnt)
{
    const int paths = rsv__scene_paths(sc);
    const long count = rsv__level_count(width, height, stride);
#pragma omp parallel num_threads(threads > 0 ? threads : omp_get_max_threads())
    {
        rsv__ray_counts mine = {0};
#pragma omp for schedule(dynamic, 64)
        for (long n = 0; n < count; n++) {
            int i, j;
            if (rsv__level_pixel(width, height, stride, skip_coarser, n, &i, &j))
                rsv__scene_pixel(sc, paths, i, j, rgba + 4 * ((size_t)j * (size_t)width + (size_t)i), &mine);
        }
#pragma omp critical(rsv_scene_counts)
        rsv__ray_counts_sum(cnt, &mine);
    }
}
