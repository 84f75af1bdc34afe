/* ray_mask.h — which pixels' rays can meet a macrocell that is not skippable (internal).
 *
 * Exact skipping jumps over provably transparent cells, but a ray that meets none of the
 * other cells still jumps from its entry to its exit. The mask answers those rays at once:
 * the boxes of the blocks (RSV__COARSE^3 cells; super-blocks where blocks are too many)
 * that hold a cell not skippable are projected onto the image, and the tiles of
 * RSV__MASK_TILE^2 pixels their projections (widened by a margin) touch are live. A ray of
 * a tile that is not live passes only skippable cells: every lattice point of it is
 * skipped, which rsv__ray_end counts without the jumps. The mask is conservative: with a
 * box that reaches behind the eye or holds it, too many boxes to project quickly, or no
 * memory, every tile is live. */
#ifndef RSV_RAY_MASK_H
#define RSV_RAY_MASK_H

#include <stddef.h>

#include "../ray/lattice.h"

#define RSV__MASK_BOXES (1 << 16) /* the most boxes projected for one mask */

typedef struct rsv__ray_mask {
    const unsigned char *live; /* tiles_x * tiles_y flags, row-major (rsv__mask_live), or NULL:
                                  every ray is live */
    int tiles_x, tiles_y;
    unsigned char *buf; /* live's memory, kept between masks */
    size_t capacity;
    int box_cells; /* the boxes' side in macrocells (RSV__COARSE or a super-block's; 0:
                            none projected) */
} rsv__ray_mask;

/* Builds the mask of the camera's image over the macrocells' current skip flags (m->live
 * left NULL where it cannot: see above). */
void rsv__ray_mask_build(rsv__ray_mask *m, const rsv__macrocells *mc, const rsv__camera *cam);

void rsv__ray_mask_free(rsv__ray_mask *m);

#endif
