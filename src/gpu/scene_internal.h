/* scene_internal.h — building scenes from renderers, and running one on the host
 * (internal; C only: the CUDA side sees scene.h and gpu.h). */
#ifndef RSV_GPU_SCENE_INTERNAL_H
#define RSV_GPU_SCENE_INTERNAL_H

#include "scene.h"

/* The scene of a set-up renderer, pointing into its host arrays (borrowed). */
void rsv__scene_from_renderer(rsv__scene *sc, const rsv_renderer *r);

/* 1 with the reason in why when the renderer's settings are beyond what the GPU serves. */
int rsv__scene_unsupported(const rsv_renderer *r, char *why, size_t size);

/* Runs the GPU's per-pixel code on the host for the pixels of one level (as
 * rsv__gpu_render_level does on the device), with `threads` OpenMP threads (0: all). */
void rsv__scene_render_host(const rsv__scene *sc, uint8_t *rgba, int width, int height, int stride,
                            int skip_coarser, int threads, rsv__ray_counts *cnt);

#endif
