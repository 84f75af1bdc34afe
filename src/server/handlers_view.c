/* handlers_view.c — the views of a session: a new view for its render thread
 * (POST /api/view), the long poll for its latest image (GET /api/frame), and the trace of
 * one pixel's ray for the profile plot (POST /api/trace). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "handlers.h"

void rsv__handle_view(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    cJSON *j = rsv__parse_body(q, r);
    if (!j)
        return;
    char msg[400];
    rsv__view v;
    if (rsv__parse_view(s, j, &v, msg, sizeof msg) != 0) {
        cJSON_Delete(j);
        rsv__respond_error(r, 400, "%s", msg);
        return;
    }
    rsv__session *ss = rsv__session_of(s, j, NULL, 1, r);
    cJSON_Delete(j);
    if (!ss)
        return;
    rsv__session_view(ss, &v);
    pthread_mutex_lock(&ss->lock);
    uint64_t seq = ss->seq;
    pthread_mutex_unlock(&ss->lock);
    rsv__session_release(s, ss);
    cJSON *out = cJSON_CreateObject();
    cJSON_AddNumberToObject(out, "seq", (double)seq);
    rsv__respond_json(r, 200, out);
}

/* Long poll: waits up to 10 s for a level newer than (seq, level) and returns the newest. */
void rsv__handle_frame(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    const char *query = q->query;
    rsv__session *ss = rsv__session_of(s, NULL, query, 0, r);
    if (!ss)
        return;
    char buf[32];
    uint64_t seq = rsv__query_value(query, "seq", buf, sizeof buf) ? strtoull(buf, NULL, 10) : 0;
    long level = rsv__query_value(query, "level", buf, sizeof buf) ? strtol(buf, NULL, 10) : -1;
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    double wait = s->params.frame_wait >= 0 && s->params.frame_wait <= 3600 ? s->params.frame_wait
                                                                            : 10;
    long long ns = until.tv_nsec + (long long)(1e9 * (wait - floor(wait)));
    until.tv_sec += (time_t)floor(wait) + (time_t)(ns / 1000000000);
    until.tv_nsec = (long)(ns % 1000000000);
    pthread_mutex_lock(&ss->lock);
    while ((!ss->png || ss->result_seq < seq ||
            (ss->result_seq == seq && ss->result_level <= level)) &&
           !(seq > 0 && ss->error_seq == seq)) {
        if (pthread_cond_timedwait(&ss->changed, &ss->lock, &until) != 0)
            break;
    }
    if (ss->error_seq == seq && seq > 0 && ss->result_seq < seq) {
        char msg[256];
        snprintf(msg, sizeof msg, "%s", ss->error);
        pthread_mutex_unlock(&ss->lock);
        rsv__session_release(s, ss);
        rsv__respond_error(r, 400, "view %llu cannot be rendered: %s", (unsigned long long)seq,
                           msg);
        return;
    }
    int ready = ss->png &&
                (ss->result_seq > seq || (ss->result_seq == seq && ss->result_level > level));
    if (ready) {
        rsv__respond(r, 200, "image/png", ss->png, ss->png_len);
        snprintf(r->headers, sizeof r->headers,
                 "X-RSV-Seq: %llu\nX-RSV-Level: %d\nX-RSV-Stride: %d\nX-RSV-Final: %d\n"
                 "X-RSV-Seconds: %.4f\nX-RSV-Rays: %llu\nX-RSV-Device: %s\n"
                 "X-RSV-Samples: %zu\nX-RSV-Bounds: %.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n"
                 "Cache-Control: no-store\n",
                 (unsigned long long)ss->result_seq, ss->result_level, ss->result_stride,
                 ss->result_final, ss->seconds, (unsigned long long)ss->rays,
                 ss->device == RSV_DEVICE_CUDA ? "gpu" : "cpu", ss->samples, ss->lo[0], ss->lo[1],
                 ss->lo[2], ss->hi[0], ss->hi[1], ss->hi[2]);
    }
    pthread_mutex_unlock(&ss->lock);
    rsv__session_release(s, ss);
    if (!ready)
        rsv__respond(r, 204, "text/plain", "", 0);
}

/* A trace's points ([t, value, s, alpha] a point) and its hit: the first point the transfer
 * function does not show as nothing (opacity > 0), what the viewer reads out under the
 * cursor. */
typedef struct trace_points {
    cJSON *points;
    const rsv_tf *tf;
    int hit;
    double t, q[3], value;
} trace_points;

static int collect_point(void *user, const rsv_trace_point *p)
{
    trace_points *tp = user;
    const double row[4] = {p->t, p->value, p->s, p->alpha};
    cJSON *item = cJSON_CreateDoubleArray(row, 4);
    if (!item)
        return 1; /* out of memory: stop the trace */
    cJSON_AddItemToArray(tp->points, item);
    double rgba[4];
    rsv_tf_eval(tp->tf, p->s, rgba);
    if (!tp->hit && p->s > 0 && rgba[3] > 0) {
        tp->hit = 1;
        tp->t = p->t;
        tp->value = p->value;
        memcpy(tp->q, p->q, sizeof tp->q);
    }
    return 0;
}

/* The pixel [i, j] of a trace request inside its view's image: 0, or -1 with msg set. */
static int parse_pixel(const cJSON *j, const rsv__view *v, int px[2], char *msg, size_t size)
{
    const cJSON *pix = cJSON_GetObjectItemCaseSensitive(j, "pixel");
    const cJSON *pi = cJSON_GetArrayItem(pix, 0), *pj = cJSON_GetArrayItem(pix, 1);
    if (!cJSON_IsArray(pix) || cJSON_GetArraySize(pix) != 2 || !cJSON_IsNumber(pi) ||
        !cJSON_IsNumber(pj)) {
        snprintf(msg, size, "field 'pixel' must be [i, j]");
        return -1;
    }
    const double i = pi->valuedouble, jj = pj->valuedouble;
    if (!(i >= 0 && i < v->width && jj >= 0 && jj < v->height)) {
        snprintf(msg, size, "field 'pixel' is outside the %dx%d image", v->width, v->height);
        return -1;
    }
    px[0] = (int)i;
    px[1] = (int)jj;
    return 0;
}

void rsv__handle_trace(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    cJSON *j = rsv__parse_body(q, r);
    if (!j)
        return;
    char msg[400] = "";
    rsv__view v;
    int px[2], hkl = 0;
    double ub[9];
    const int bad = rsv__parse_view(s, j, &v, msg, sizeof msg) ||
                    parse_pixel(j, &v, px, msg, sizeof msg) ||
                    rsv__get_lattice(j, &hkl, ub, msg, sizeof msg);
    cJSON_Delete(j);
    if (bad) {
        rsv__respond_error(r, 400, "%s", msg);
        return;
    }
    rsv__error err = {""};
    rsv__cached_field *cf;
    rsv_status st = rsv__field_acquire(s, &v.key, &cf, &err);
    rsv_renderer *rr = rsv_renderer_create();
    rsv_tf *tf = rsv_tf_create();
    cJSON *points = cJSON_CreateArray();
    trace_points tp = {0};
    if (st == RSV_OK && !(rr && tf && points))
        st = rsv__fail(&err, RSV_ERR_NOMEM, "out of memory for the trace");
    if (st == RSV_OK) /* on the CPU: one ray, which a GPU would not speed up */
        st = rsv__view_setup(s, rr, tf, cf->field, &v, 1, &err);
    if (st == RSV_OK) {
        tp.points = points;
        tp.tf = tf;
        st = rsv_renderer_trace_ray(rr, px[0], px[1], collect_point, &tp, NULL);
        if (st != RSV_OK) /* cancelled: collect_point ran out of memory */
            rsv__fail(&err, st, "%s",
                      st == RSV_ERR_CANCELLED ? "out of memory for the trace's points"
                                              : rsv_renderer_error(rr));
    }
    if (st == RSV_OK) {
        cJSON *out = cJSON_CreateObject();
        cJSON_AddStringToObject(out, "columns", "t,value,s,a");
        cJSON_AddItemToObject(out, "points", points);
        if (tp.hit) {
            cJSON *hit = cJSON_AddObjectToObject(out, "hit");
            cJSON_AddNumberToObject(hit, "t", tp.t);
            cJSON_AddItemToObject(hit, "q", cJSON_CreateDoubleArray(tp.q, 3));
            if (hkl) {
                double h[3];
                rsv_q_to_hkl(ub, tp.q, h);
                cJSON_AddItemToObject(hit, "hkl", cJSON_CreateDoubleArray(h, 3));
            }
            cJSON_AddNumberToObject(hit, "value", tp.value);
        } else {
            cJSON_AddNullToObject(out, "hit");
        }
        points = NULL;
        rsv__respond_json(r, 200, out);
    } else {
        rsv__respond_error(r, rsv__http_status(st), "%s",
                           err.message[0] ? err.message : "out of memory");
    }
    cJSON_Delete(points);
    rsv_tf_free(tf);
    rsv_renderer_free(rr);
    rsv__field_release(s, cf);
}
