/* analysis.h — what the analyses of a dataset share (internal). */
#ifndef RSV_ANALYSIS_H
#define RSV_ANALYSIS_H

#include "rsv.h"

/* The most steps a typical feature is said to span (rsv_suggestion.feature_steps). */
#define RSV__FEATURE_STEPS_MAX 64.0

/* rsv_dataset_spacing over the probes chosen[0..probes) (dataset indices, ascending; NULL:
 * `probes` spread over the whole dataset, 0 meaning 4000). The neighbours within a layer are
 * every sample of the dataset; those of the next layer only the samples with I >= signal
 * (-INFINITY: all): a spot's continuation in the next frame, not an isolated noise pixel
 * that a sparse file keeps there. */
rsv_status rsv__spacing_at(rsv_dataset *ds, const size_t *chosen, size_t probes, double signal,
                           int threads, rsv_spacing *out);

/* The h, k, l bounds (rsv_dataset_hkl_bounds) of n points origin + (x, y, z). */
void rsv__hkl_bounds(const double ub[9], const double origin[3], size_t n, const float *x,
                     const float *y, const float *z, double lo[3], double hi[3]);

#endif
