/* gpu.h — the renderer's view of the GPU backend (internal). The CUDA build implements it
 * in cuda.cu; a build without nvcc links gpu_none.c, whose probe says why there is no GPU.
 * Every function is called by one thread at a time for a given rsv__gpu. */
#ifndef RSV_GPU_H
#define RSV_GPU_H

#include "../core/error.h"
#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rsv__gpu rsv__gpu;
typedef struct rsv__gpu_samples rsv__gpu_samples;

/* 1 if a CUDA device can render, with its name and memory in info; 0 with the reason
 * ("no CUDA device: ...", "this build of RSV has no CUDA backend ..."). */
int rsv__gpu_probe(char *info, size_t size);

/* A field's samples and index on the device (x, y, z, v; the grid's cells and hash table or
 * the octree's nodes), uploaded once and shared by every renderer of the field. */
rsv_status rsv__gpu_samples_upload(rsv__gpu_samples **out, rsv__error *err, const rsv__index *ix);
void rsv__gpu_samples_free(rsv__gpu_samples *s);
/* Bytes and seconds of that upload. */
void rsv__gpu_samples_stats(const rsv__gpu_samples *s, size_t *bytes, double *seconds);

/* A renderer's GPU state: its stream, per-render buffers and the scene with device
 * pointers. */
rsv_status rsv__gpu_open(rsv__gpu **out, rsv__error *err);
void rsv__gpu_close(rsv__gpu *g);

/* Prepares a frame of `host` (a scene whose pointers address host memory) over the
 * field's uploaded `samples`: copies the transfer function, and the macrocells' skip flags
 * unless the device holds those of generation `flags_gen` already (the renderer's marking
 * count: the viewer's next view of the same field, TF and mode keeps them), and makes the
 * device scene. */
rsv_status rsv__gpu_prepare(rsv__gpu *g, rsv__error *err, const rsv__scene *host,
                            const rsv__gpu_samples *samples, uint64_t flags_gen);

/* Changes the prepared scene's camera (the renderer's camera moves without a new setup). */
rsv_status rsv__gpu_set_camera(rsv__gpu *g, rsv__error *err, const rsv__camera *cam);

/* Gives the prepared scene the ray mask's live tiles (tiles_x a row, `bytes` in all; NULL:
 * every ray is live), copied to the device. */
rsv_status rsv__gpu_set_mask(rsv__gpu *g, rsv__error *err, const unsigned char *live, int tiles_x,
                             size_t bytes);

/* Called after each launch with the fraction of the level done; nonzero stops the level
 * (the renderer's cancellation and progress). */
typedef int (*rsv__gpu_poll)(void *ctx, double fraction);

/* Renders the pixels of one progressive level (rsv__level_pixel) and copies the device's
 * image to rgba (width x height x 4): this level's pixels and those of the levels before it
 * in the same render (which the device image keeps), the rest undefined. Counters are added
 * to *cnt and the kernels' time (CUDA events) to *kernel_seconds. With a poll (may be
 * NULL) the level stops after each launch to call it; RSV_ERR_CANCELLED when it said stop. */
rsv_status rsv__gpu_render_level(rsv__gpu *g, rsv__error *err, unsigned char *rgba, int width,
                                 int height, int stride, int skip_coarser, rsv__ray_counts *cnt,
                                 double *kernel_seconds, rsv__gpu_poll poll, void *ctx);

#ifdef __cplusplus
}
#endif

#endif
