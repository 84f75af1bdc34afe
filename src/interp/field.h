/* field.h — the layout of rsv_field (internal). */
#ifndef RSV_INTERP_FIELD_H
#define RSV_INTERP_FIELD_H

#include <pthread.h>

#include "interp.h"

/* A copy of the field's samples and index on a device, made by the backend at first use
 * (gpu/device_field.c) and opaque here: the field only frees it, through free_data, when
 * its index goes (a rebuild, rsv_field_free). */
typedef struct rsv__device_copy {
    pthread_mutex_t lock;
    void *data;
    void (*free_data)(void *data);
    rsv_status status; /* of the last try to make it: a failure is not retried */
    rsv__error err;
} rsv__device_copy;

struct rsv_field {
    rsv__error err;
    rsv_field_params params;
    rsv__index ix;
    rsv__interp in;
    double origin[3];    /* of the index's relative coordinates */
    double lo[3], hi[3]; /* bounds of the samples */
    double i_max;        /* I_max of conventions §2 */
    char units[64];
    int built;
    double build_seconds;
    uint64_t estimates, fallbacks;
    uint64_t id;             /* unique to each build in the process (what derived data is of) */
    rsv__device_copy device; /* the samples and index on the GPU */
};

#endif
