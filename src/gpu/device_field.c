/* device_field.c — a field's copy on the GPU (device_field.h): made in the field's device
 * slot at first use, freed by the field through the slot's free_data. */
#include "device_field.h"
#include "../interp/field.h"

static void free_samples(void *data) { rsv__gpu_samples_free(data); }

rsv_status rsv__field_gpu_samples(rsv_field *f, rsv__error *err, const rsv__gpu_samples **out)
{
    rsv__device_copy *d = &f->device;
    pthread_mutex_lock(&d->lock);
    if (!d->data && d->status == RSV_OK) {
        rsv__gpu_samples *s = NULL;
        d->status = rsv__gpu_samples_upload(&s, &d->err, &f->ix);
        d->data = s;
        d->free_data = free_samples;
    }
    const rsv_status st = d->status;
    if (st != RSV_OK)
        rsv__fail_copy(err, st, &d->err);
    *out = d->data;
    pthread_mutex_unlock(&d->lock);
    return st;
}
