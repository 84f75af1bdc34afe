/* ray_lists.h — the CPU's image-order path for IDW renders (internal). */
#ifndef RSV_RAY_LISTS_H
#define RSV_RAY_LISTS_H

#include "renderer_internal.h"

int rsv__lists_usable(const rsv_renderer *r);
int rsv__lists_render(rsv_renderer *r, uint8_t *rgba, int skip_coarser, rsv_render_stats *stats,
                      rsv_progress_fn progress, void *user);

#endif
