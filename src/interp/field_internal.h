/* field_internal.h — the layout of rsv_field (internal). */
#ifndef RSV_FIELD_INTERNAL_H
#define RSV_FIELD_INTERNAL_H

#include "interp.h"

struct rsv_field {
    rsv__error err;
    rsv_field_params params;
    rsv__index ix;
    rsv__interp in;
    double origin[3];  /* of the index's relative coordinates */
    double lo[3], hi[3]; /* bounds of the samples */
    double i_max;      /* I_max of SPEC §2 */
    char units[64];
    int built;
    double build_seconds;
    uint64_t estimates, fallbacks;
    uint64_t id;       /* unique to each build in the process: what a GPU upload is of */
};

#endif
