/* analysis.h — what the analyses of a dataset share (internal). */
#ifndef RSV_ANALYSIS_H
#define RSV_ANALYSIS_H

#include "rsv.h"

/* rsv_dataset_spacing over the probes chosen[0..probes) (dataset indices; NULL: `probes`
 * spread over the whole dataset, 0 meaning 4000). The neighbours are every sample of the
 * dataset. */
rsv_status rsv__spacing_at(rsv_dataset *ds, const size_t *chosen, size_t probes, int threads,
                           rsv_spacing *out);

#endif
