/* gpu.h — the renderer's view of the GPU backend (internal). The CUDA build implements it
 * in cuda.cu; a build without nvcc links gpu_none.c, whose probe says why there is no GPU.
 * Every function is called by one thread at a time for a given rsv__gpu. */
#ifndef RSV_GPU_H
#define RSV_GPU_H

#include "../core/error_internal.h"
#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rsv__gpu rsv__gpu;

/* 1 if a CUDA device can render, with its name and memory in info; 0 with the reason
 * ("no CUDA device: ...", "this build has no CUDA backend ..."). */
int rsv__gpu_probe(char *info, size_t size);

rsv_status rsv__gpu_open(rsv__gpu **out, rsv__error *err);
void rsv__gpu_close(rsv__gpu *g);

/* Uploads what a frame of `host` needs (a scene whose pointers address host memory). The
 * samples and the index are uploaded only when `field_id` differs from the last upload's;
 * the macrocells' skip flags and the transfer function every time (they are small). */
rsv_status rsv__gpu_prepare(rsv__gpu *g, rsv__error *err, const rsv__scene *host, uint64_t field_id);

/* Changes the prepared scene's camera (the renderer's camera moves without a new setup). */
rsv_status rsv__gpu_set_camera(rsv__gpu *g, rsv__error *err, const rsv__camera *cam);

/* Bytes and seconds of the last sample-and-index upload. */
void rsv__gpu_upload_stats(const rsv__gpu *g, size_t *bytes, double *seconds);

/* Called between launches with the fraction of the level done; nonzero stops the level
 * (the renderer's cancellation and progress). */
typedef int (*rsv__gpu_poll)(void *ctx, double fraction);

/* Renders the pixels of one progressive level (rsv__level_pixel) into rgba (width x height
 * x 4, only the level's pixels written); counters added to *cnt and the kernels' time (CUDA
 * events) to *kernel_seconds. Returns RSV_ERR_CANCELLED when poll stopped it. */
rsv_status rsv__gpu_render_level(rsv__gpu *g, rsv__error *err, unsigned char *rgba, int width,
                                 int height, int stride, int skip_coarser, rsv__ray_counts *cnt,
                                 double *kernel_seconds, rsv__gpu_poll poll, void *ctx);

#ifdef __cplusplus
}
#endif

#endif
