/* device_field.h — a field's samples and index on the GPU, made once and shared by every
 * renderer of the field (internal). */
#ifndef RSV_GPU_DEVICE_FIELD_H
#define RSV_GPU_DEVICE_FIELD_H

#include "gpu.h"

/* The field's copy on the GPU, uploaded by the first caller (any thread) into the field's
 * device slot (interp/field.h), which frees it with the index. A failure (e.g. too
 * little GPU memory) is kept and returned again: it would fail at every frame. */
rsv_status rsv__field_gpu_samples(rsv_field *f, rsv__error *err, const rsv__gpu_samples **out);

#endif
