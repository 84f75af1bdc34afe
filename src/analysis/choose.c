/* choose.c — the settings chosen from the data where the user gave none (rsv_settings_choose,
 * rsv_suggestion_tf_range): one rule for the CLI's commands and the Python package. */
#include <math.h>
#include <stdio.h>

#include "analysis.h"


rsv_status rsv_settings_choose(rsv_settings *s, const rsv_suggestion *g, unsigned *chosen,
                               char *error, size_t size)
{
    unsigned what = 0;
    if (chosen)
        *chosen = 0;
    if (!s->radius_set && !(g && g->radius > 0 && isfinite(g->radius))) {
        if (error && size)
            snprintf(error, size,
                     "cannot estimate a radius from the data (too few samples, or "
                     "none apart)");
        return RSV_ERR_ARGUMENT;
    }
    if (g && !s->threshold_set && g->threshold > s->load.threshold) {
        s->load.threshold = g->threshold;
        what |= RSV_CHOSE_THRESHOLD;
    }
    if (!s->radius_set) {
        s->field.radius = g->radius;
        what |= RSV_CHOSE_RADIUS;
    }
    if (chosen)
        *chosen = what;
    return RSV_OK;
}

void rsv_suggestion_tf_range(const rsv_suggestion *g, double threshold, double step,
                             double range[3])
{
    range[0] = threshold > 1 ? threshold : g->tf_low;
    range[1] = g->tf_high;
    /* the features' depth in the steps in use, in the analysis's bounds [1, 64] */
    range[2] = step > 0 && g->feature_size > 0
                   ? fmin(RSV__FEATURE_STEPS_MAX, fmax(1, g->feature_size / step))
                   : g->feature_steps;
}
