/* gpu_scene.h — a renderer's scene for the GPU backend (internal; gpu_scene.c). */
#ifndef RSV_RENDER_GPU_SCENE_H
#define RSV_RENDER_GPU_SCENE_H

#include <stddef.h>

#include "../gpu/scene.h"

/* The scene of a set-up renderer, pointing into its host arrays (borrowed). */
void rsv__scene_from_renderer(rsv__scene *sc, const rsv_renderer *r);

/* 1 with the reason in why when the renderer's settings are beyond what the GPU serves. */
int rsv__scene_unsupported(const rsv_renderer *r, char *why, size_t size);

#endif
