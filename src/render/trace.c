/* trace.c — one ray traced point by point for a caller (rsv_renderer_trace_ray): the
 * public face of rsv__march's trace hook, so that programs on the public API (the viewer's
 * server) can plot a ray without the renderer's internals; and its CSV file
 * (rsv_renderer_trace, over the same). */
#include <errno.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>

#include "../io/atomic_file.h"
#include "renderer.h"

typedef struct trace_relay {
    rsv_trace_fn on_point;
    void *user;
    const double *origin; /* the field's: rsv__march's points are relative to it */
    rsv_renderer *r;
    int stopped;
} trace_relay;

static void relay_point(void *ctx, double t, const double q[3], double value, double s,
                        const double C[3], double A)
{
    trace_relay *relay = ctx;
    if (relay->stopped || !relay->on_point)
        return;
    const rsv_trace_point point = {
        .t = t,
        .q = {q[0] + relay->origin[0], q[1] + relay->origin[1], q[2] + relay->origin[2]},
        .value = value,
        .s = s,
        .color = {C[0], C[1], C[2]},
        .alpha = A,
    };
    if (relay->on_point(relay->user, &point)) {
        relay->stopped = 1; /* the march sees the flag within 4096 points */
        atomic_store(&relay->r->cancel, 1);
    }
}

/* A trace's renderer set up and pixel inside its image (its error cleared first). */
static rsv_status check_pixel(rsv_renderer *r, int i, int j)
{
    rsv__error_clear(&r->err);
    RSV__TRY(rsv__renderer_check_ready(r));
    RSV__FAIL_IF(i < 0 || j < 0 || i >= r->p.width || j >= r->p.height, &r->err, RSV_ERR_ARGUMENT,
                 "traced pixel %d,%d is outside the %dx%d image", i, j, r->p.width, r->p.height);
    return RSV_OK;
}

rsv_status rsv_renderer_trace_ray(rsv_renderer *r, int i, int j, rsv_trace_fn on_point, void *user,
                                  double result[4])
{
    RSV__TRY(check_pixel(r, i, j));
    atomic_store(&r->cancel, 0);
    trace_relay relay = {on_point, user, r->field->origin, r, 0};
    rsv__scratch scratch = {0};
    rsv__ray_counts counts = {0};
    double res[4];
    /* with a trace hook rsv__march estimates every point (no exact skipping), on this thread */
    rsv__march(r, &scratch, i, j, res, &counts, relay_point, &relay);
    rsv__scratch_free(&scratch);
    RSV__FAIL_IF(relay.stopped || atomic_load(&r->cancel), &r->err, RSV_ERR_CANCELLED,
                 "the trace of pixel %d,%d was cancelled", i, j);
    if (result)
        for (int c = 0; c < 4; c++)
            result[c] = res[c];
    return RSV_OK;
}

/* rsv_renderer_trace's lines: t, the point (absolute), value, s, DVR's C and A so far. */
static int trace_line(void *user, const rsv_trace_point *p)
{
    fprintf(user, "%.9g,%.9g,%.9g,%.9g,%.9g,%.6f,%.6f,%.6f,%.6f,%.6f\n", p->t, p->q[0], p->q[1],
            p->q[2], p->value, p->s, p->color[0], p->color[1], p->color[2], p->alpha);
    return 0;
}

rsv_status rsv_renderer_trace(rsv_renderer *r, int i, int j, const char *path)
{
    RSV__TRY(check_pixel(r, i, j));
    char tmp[4200];
    FILE *f;
    RSV__TRY(rsv__temp_open(&r->err, path, tmp, sizeof tmp, "w", &f));
    fprintf(f, "t,x,y,z,value,s,r,g,b,a\n");
    const rsv_status st = rsv_renderer_trace_ray(r, i, j, trace_line, f, NULL);
    return rsv__temp_close(&r->err, f, st, tmp, path, NULL);
}
