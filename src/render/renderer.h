/* renderer.h — the layout of rsv_renderer (internal). */
#ifndef RSV_RENDER_RENDERER_H
#define RSV_RENDER_RENDERER_H

#include <stdatomic.h>

#include "../interp/field.h"
#include "../ray/walk.h"
#include "macrocells.h"
#include "ray_mask.h"
#include "tf.h"

/* What comparisons and tests change of a renderer, in one place, read from the environment
 * once when it is made (never during a render) and set directly by the C tests:
 * RSV_LISTS=0 marches always, RSV_LISTS=1 takes the image-order lists wherever they serve
 * (any image size); RSV_TF_LUT=0 computes DVR's colours from log and the TF, not the table. */
typedef struct rsv__render_debug {
    int lists;          /* -1 the lists where they pay (the default), 0 never, 1 wherever usable */
    int tf_lut;         /* 1 the table of DVR colours where it holds (the default), 0 never */
    int mask;           /* 1 the ray mask (the default), 0 every ray marched as if it were live */
    int lists_fault;    /* 0, or the lists' second tile fails (1 out of memory, 2 too big), or
                        3: finding the samples exact skipping keeps runs out of memory */
    int lists_used;     /* out: 1 if the last level rendered came from the lists */
    int lists_lut_used; /* out: 1 if its DVR colours came from the table (tf_lut.h) */
} rsv__render_debug;

struct rsv_renderer {
    rsv__error err;
    rsv_field *field;
    const rsv_tf *tf;
    rsv_render_params p;
    rsv__camera cam;
    double eye[3], forward[3]; /* absolute, as resolved */
    double forward_given[3];   /* the forward vector as set (the view's JSON: normalising
                                  it again gives forward to the bit, unlike forward itself) */
    double lo[3], hi[3];       /* bounds, relative to the field's origin */
    double step;
    double inv_log_max;
    rsv__compositing comp; /* of p and tf */
    rsv__macrocells mc;
    uint64_t mc_field; /* the field build (rsv_field.id) and step the macrocells are of */
    double mc_step;
    struct { /* what the macrocells' skip flags were marked for (mark_skippable) */
        int valid, skip, mode, tf_n;
        double tf[RSV_TF_MAX_POINTS][2]; /* the TF's x and alpha: its colours do not matter */
    } marked;
    uint64_t marking;         /* the skip flags' generation: + 1 at each marking (the GPU's copy
                              is of one; a new view that keeps the flags sends none) */
    rsv__ray_mask mask;       /* the pixels whose rays can meet a cell not skippable */
    int mask_valid;           /* 0 (and mask.live NULL) after a new camera, setup or
                              rsv__renderer_use_mask: built before the next render */
    struct rsv__lists *lists; /* lists/'s samples of the current view (NULL until used) */
    rsv__render_debug debug;
    char *view_note; /* the caller's members of the view's JSON (rsv_renderer_set_view_note) */
    int hkl;         /* 1: annotations in h, k, l of ub (rsv_renderer_set_lattice) */
    double ub[9];
    double hkl_lo[3], hkl_hi[3]; /* the field's samples' box in h, k, l (of build hkl_field) */
    uint64_t hkl_field;          /* 0: not computed */
    atomic_int cancel;
    int ready;
    struct rsv__gpu *gpu;   /* the CUDA backend, opened at the first setup that uses it */
    rsv_device_info device; /* .device: where this setup renders */
};

/* Marches the ray of pixel (i, j). out: DVR: the associated colour C and opacity A; MIP and
 * sum: the TF colour of the ray's s and 1 (0 if the ray missed the bounds). `trace` (may be
 * NULL) gets every point, and disables skipping. Per-ray counters go to *stats. */
typedef void (*rsv__trace_fn)(void *ctx, double t, const double q[3], double value, double s,
                              const double C[3], double A);
/* Tests: on = 0 marches every ray, as if the ray mask had every tile live (the default, 1,
 * answers the rays that can only meet skippable cells without marching them): debug.mask,
 * with the mask made again. */
void rsv__renderer_use_mask(rsv_renderer *r, int on);

/* RSV_OK if the renderer is set up and its field has not been rebuilt since (march.c's
 * renders and the trace need both), else the error in r->err. */
rsv_status rsv__renderer_check_ready(rsv_renderer *r);

void rsv__march(const rsv_renderer *r, rsv__scratch *scratch, int i, int j, double out[4],
                rsv__ray_counts *stats, rsv__trace_fn trace, void *trace_ctx);

/* The values every estimate up to which is transparent, for the current mode: DVR's v_clear
 * (the setup's, from the TF; -1 when alpha(0) > 0), MIP's and sum's s = 0 (v <= 1, or any v
 * when I_max <= 1). The macrocells are marked for it, and the lists skip by it. */
static inline double rsv__renderer_clear(const rsv_renderer *r)
{
    return r->p.mode == RSV_MODE_DVR ? r->comp.v_clear : (r->inv_log_max > 0 ? 1 : INFINITY);
}

/* AUTO's check of the GPU (device_check.c): 1 if the process's GPU agrees with the CPU on a
 * small view of this set-up (checked once a process), else 0 with the reason in note. */
int rsv__gpu_check(const rsv_renderer *r, char *note, size_t size);

#endif
