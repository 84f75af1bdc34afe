/* tile.c — one tile of the image-order path, portable C (tile_parts.h). */
#include "lists.h"

#define RSV__LISTS_AVX512 0
#include "tile_parts.h"

int rsv__lists_tile_c(const rsv_renderer *r, const lists_samples *s, const tile_job *job, long t,
                      lists_tile *tb, rsv__ray_counts *mine)
{
    return tile_body(r, s, job, t, tb, mine);
}
