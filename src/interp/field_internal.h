/* field_internal.h — the layout of rsv_field (internal). */
#ifndef RSV_FIELD_INTERNAL_H
#define RSV_FIELD_INTERNAL_H

#include <pthread.h>

#include "interp.h"

struct rsv__gpu_samples;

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
    uint64_t id;       /* unique to each build in the process (what derived data is of) */
    pthread_mutex_t gpu_lock;
    struct rsv__gpu_samples *gpu; /* the samples and index on the GPU, made at first use */
    rsv_status gpu_status;        /* of that upload's last try: a failure is not retried */
    rsv__error gpu_err;
};

/* The field's samples and index on the GPU, uploaded by the first caller (any thread). */
rsv_status rsv__field_gpu_samples(rsv_field *f, rsv__error *err, const struct rsv__gpu_samples **out);

#endif
