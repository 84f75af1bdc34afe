/* grid.h — the field on a grid of voxels, slab by slab (internal): grid.c computes the slabs,
 * grid_write.c writes them as NeXus, .npy or .vti. */
#ifndef RSV_INTERP_GRID_H
#define RSV_INTERP_GRID_H

#include <stdint.h>

#include "field.h"

/* The order voxels are computed and stored in: rows along `inner`, `middle` next, `outer`
 * slowest (0, 1, 2: C order (NX, NY, NZ), k fastest; 2, 1, 0: VTK's, i fastest). */
typedef struct rsv__grid_order {
    int outer, middle, inner;
} rsv__grid_order;

/* Takes the float32 values of rows [r0, r1) (row r = outer index * N_middle + middle index,
 * each N_inner voxels, in the order's layout). Returns RSV_OK or the failure (err set). */
typedef rsv_status (*rsv__grid_sink)(void *ctx, rsv__error *err, int64_t r0, int64_t r1,
                                     const float *values);

/* Computes the field on the grid row range by row range (about 2^20 voxels at a time), NaN
 * where no sample is within r, handing each to sink; progress after each. */
rsv_status rsv__grid_run(rsv_field *f, const rsv_grid_params *p, rsv__grid_order order,
                         rsv__grid_sink sink, void *ctx, rsv_progress_fn progress, void *user);

#endif
