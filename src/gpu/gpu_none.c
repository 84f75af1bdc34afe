/* gpu_none.c — the GPU backend of a build without nvcc: there is no device to find. */
#include <stdio.h>

#include "gpu.h"

#ifndef RSV_NO_CUDA_REASON
#define RSV_NO_CUDA_REASON "it was built without nvcc"
#endif

int rsv__gpu_probe(char *info, size_t size)
{
    snprintf(info, size, "this build of RSV has no CUDA backend (%s)", RSV_NO_CUDA_REASON);
    return 0;
}

rsv_status rsv__gpu_open(rsv__gpu **out, rsv__error *err)
{
    *out = NULL;
    return rsv__fail(err, RSV_ERR_UNSUPPORTED, "this build of RSV has no CUDA backend");
}

void rsv__gpu_close(rsv__gpu *g) { (void)g; }

rsv_status rsv__gpu_samples_upload(rsv__gpu_samples **out, rsv__error *err, const rsv__index *ix)
{
    (void)ix;
    *out = NULL;
    return rsv__fail(err, RSV_ERR_UNSUPPORTED, "this build of RSV has no CUDA backend");
}

void rsv__gpu_samples_free(rsv__gpu_samples *s) { (void)s; }

void rsv__gpu_samples_stats(const rsv__gpu_samples *s, size_t *bytes, double *seconds)
{
    (void)s;
    *bytes = 0;
    *seconds = 0;
}

rsv_status rsv__gpu_prepare(rsv__gpu *g, rsv__error *err, const rsv__scene *host,
                            const rsv__gpu_samples *samples, uint64_t flags_gen)
{
    (void)g, (void)host, (void)samples, (void)flags_gen;
    return rsv__fail(err, RSV_ERR_UNSUPPORTED, "this build of RSV has no CUDA backend");
}

rsv_status rsv__gpu_set_camera(rsv__gpu *g, rsv__error *err, const rsv__camera *cam)
{
    (void)g, (void)cam;
    return rsv__fail(err, RSV_ERR_UNSUPPORTED, "this build of RSV has no CUDA backend");
}

rsv_status rsv__gpu_set_mask(rsv__gpu *g, rsv__error *err, const unsigned char *live, int tiles_x,
                             size_t bytes)
{
    (void)g, (void)live, (void)tiles_x, (void)bytes;
    return rsv__fail(err, RSV_ERR_UNSUPPORTED, "this build of RSV has no CUDA backend");
}

rsv_status rsv__gpu_render_level(rsv__gpu *g, rsv__error *err, unsigned char *rgba, int width,
                                 int height, int stride, int skip_coarser, rsv__ray_counts *cnt,
                                 double *kernel_seconds, rsv__gpu_poll poll, void *ctx)
{
    (void)g, (void)rgba, (void)width, (void)height, (void)stride, (void)skip_coarser, (void)cnt;
    (void)kernel_seconds, (void)poll, (void)ctx;
    return rsv__fail(err, RSV_ERR_UNSUPPORTED, "this build of RSV has no CUDA backend");
}
