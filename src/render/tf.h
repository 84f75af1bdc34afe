/* tf.h — the layout of rsv_tf (internal). */
#ifndef RSV_RENDER_TF_H
#define RSV_RENDER_TF_H

#include "../core/error.h"

struct rsv_tf {
    rsv__error err;
    int n;
    double x[RSV_TF_MAX_POINTS];
    double rgba[RSV_TF_MAX_POINTS][4];
};

/* The largest alpha of the function over s in [s0, s1]: piecewise linear, so the maximum
 * is at an end or a control point. Exact empty-space skipping asks this. */
double rsv__tf_max_alpha(const struct rsv_tf *tf, double s0, double s1);

#endif
