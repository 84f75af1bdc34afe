/* device_check.c — until a card has confirmed the GPU path, `--device auto` checks it
 * (issue #22): the first GPU set-up of a process also renders a small view (64 x 48, the same
 * field, transfer function, settings and camera) on the GPU and on the CPU; the backends are
 * meant to agree (to the byte, but for libdevice's log / exp / pow: 1 level a channel), so a
 * larger difference sends this process's renders to the CPU, with a note naming the first
 * differing pixel. RSV_DEVICE_CUDA skips the check; so does
 * RSV_GPU_CHECK=0 in the environment. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "renderer.h"

#define CHECK_W 64
#define CHECK_H 48

static pthread_mutex_t verdict_lock = PTHREAD_MUTEX_INITIALIZER;
static int verdict; /* 0 not checked yet, 1 the GPU agrees, -1 it does not (why: bad_note) */
static char bad_note[256];

/* Renders the check view on `device` into rgba[CHECK_W * CHECK_H * 4]. */
static rsv_status check_render(const rsv_renderer *r, rsv_device device, uint8_t *rgba, char *why,
                               size_t size)
{
    rsv_renderer *chk = rsv_renderer_create();
    if (!chk) {
        snprintf(why, size, "out of memory");
        return RSV_ERR_NOMEM;
    }
    rsv_render_params p = r->p;
    p.width = CHECK_W;
    p.height = CHECK_H;
    p.device = device;
    p.camera_set = 1;
    memcpy(p.eye, r->eye, sizeof p.eye);
    memcpy(p.forward, r->forward_given, sizeof p.forward);
    rsv_status st = rsv_renderer_setup(chk, r->field, r->tf, &p);
    if (st == RSV_OK)
        st = rsv_renderer_render(chk, rgba, NULL, NULL, NULL);
    if (st != RSV_OK)
        snprintf(why, size, "%s", rsv_renderer_error(chk));
    rsv_renderer_free(chk);
    return st;
}

int rsv__gpu_check(const rsv_renderer *r, char *note, size_t size)
{
    const char *off = getenv("RSV_GPU_CHECK");
    if (off && strcmp(off, "0") == 0)
        return 1;
    pthread_mutex_lock(&verdict_lock);
    if (verdict == 0) {
        static uint8_t gpu[CHECK_W * CHECK_H * 4], cpu[CHECK_W * CHECK_H * 4];
        char why[200] = "";
        rsv_status st = check_render(r, RSV_DEVICE_CUDA, gpu, why, sizeof why);
        if (st == RSV_OK)
            st = check_render(r, RSV_DEVICE_CPU, cpu, why, sizeof why);
        verdict = 1;
        if (st != RSV_OK) {
            verdict = -1;
            snprintf(bad_note, sizeof bad_note, "the GPU's check render failed (%.120s)", why);
        } else {
            for (int k = 0; k < CHECK_W * CHECK_H; k++) {
                const uint8_t *g = gpu + 4 * k, *c = cpu + 4 * k;
                int off = 0; /* libdevice's log / exp / pow are a few ulp from glibc's: at
                                most 1 level a channel (docs/spec-decisions.md), allowed */
                for (int ch = 0; ch < 4; ch++)
                    off |= abs((int)g[ch] - (int)c[ch]) > 1;
                if (off) {
                    verdict = -1;
                    snprintf(bad_note, sizeof bad_note,
                             "the GPU's %dx%d check render differs from the CPU's at pixel %d,%d "
                             "(GPU %u,%u,%u,%u, CPU %u,%u,%u,%u: please report it)",
                             CHECK_W, CHECK_H, k % CHECK_W, k / CHECK_W, g[0], g[1], g[2], g[3],
                             c[0], c[1], c[2], c[3]);
                    break;
                }
            }
        }
    }
    const int ok = verdict > 0;
    if (!ok)
        snprintf(note, size, "%s", bad_note);
    pthread_mutex_unlock(&verdict_lock);
    return ok;
}
