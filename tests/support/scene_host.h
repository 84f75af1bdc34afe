/* scene_host.h — the GPU's per-pixel code run on the host (tests only; scene_host.c). */
#ifndef RSV_TESTS_SCENE_HOST_H
#define RSV_TESTS_SCENE_HOST_H

#include <stdint.h>

#include "../../src/gpu/scene.h"

/* Runs the GPU's per-pixel code on the host for the pixels of one level (as
 * rsv__gpu_render_level does on the device), with `threads` OpenMP threads (0: all). */
void rsv__scene_render_host(const rsv__scene *sc, uint8_t *rgba, int width, int height, int stride,
                            int skip_coarser, int threads, rsv__ray_counts *cnt);

#endif
