/* handlers.c — the JSON API of the viewer (docs/api.md): every request validated, errors
 * as 400 {"error": "..."} naming the field, unknown paths 404, static files only from the
 * embedded set. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../interp/field_internal.h"
#include "../io/dataset_internal.h"
#include "../io/settings_internal.h"
#include "../render/annotate.h"
#include "../render/png.h"
#include "../render/renderer_internal.h"
#include "rsv.h"
#include "server_internal.h"

/* ---- responses --------------------------------------------------------------------------- */

static void respond(rsv_http_response *r, int status, const char *type, const void *body,
                    size_t len)
{
    r->status = status;
    r->content_type = type;
    r->body = malloc(len ? len : 1);
    r->length = r->body ? len : 0;
    if (r->body && len)
        memcpy(r->body, body, len);
}

/* Length of the valid UTF-8 sequence at p (1 to 4), or 0 if there is none. */
static int utf8_sequence(const unsigned char *p)
{
    if (p[0] < 0x80)
        return 1;
    int n = p[0] >= 0xc2 && p[0] <= 0xdf ? 2 : p[0] >= 0xe0 && p[0] <= 0xef ? 3
            : p[0] >= 0xf0 && p[0] <= 0xf4 ? 4 : 0;
    for (int k = 1; k < n; k++)
        if ((p[k] & 0xc0) != 0x80)
            return 0;
    if ((n == 3 && p[0] == 0xe0 && p[1] < 0xa0) || (n == 3 && p[0] == 0xed && p[1] >= 0xa0) ||
        (n == 4 && p[0] == 0xf0 && p[1] < 0x90) || (n == 4 && p[0] == 0xf4 && p[1] >= 0x90))
        return 0; /* overlong, surrogate, beyond U+10FFFF */
    return n;
}

/* Replaces each byte that is not part of valid UTF-8 with '?': requests may carry any bytes,
 * and what is echoed back in a JSON answer must still be valid JSON text. */
static void utf8_sanitize(char *text)
{
    for (unsigned char *p = (unsigned char *)text; *p;) {
        int n = utf8_sequence(p);
        if (n == 0)
            *p++ = '?';
        else
            p += n;
    }
}

static void respond_json(rsv_http_response *r, int status, cJSON *json)
{
    char *text = json ? cJSON_PrintUnformatted(json) : NULL;
    if (text)
        utf8_sanitize(text);
    if (!text) {
        respond(r, 500, "application/json", "{\"error\":\"out of memory\"}", 25);
    } else {
        respond(r, status, "application/json", text, strlen(text));
        free(text);
    }
    cJSON_Delete(json);
}

static void respond_error(rsv_http_response *r, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void respond_error(rsv_http_response *r, int status, const char *fmt, ...)
{
    char msg[600];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "error", msg);
    respond_json(r, status, j);
}

void rsv_http_response_free(rsv_http_response *r)
{
    free(r->body);
    r->body = NULL;
    r->length = 0;
}

/* ---- validation -------------------------------------------------------------------------- */

/* A number field in [lo, hi]; `required` or else *out keeps its default. Returns 0 or -1
 * with msg set. */
static int get_number(const cJSON *obj, const char *name, double lo, double hi, int required,
                      double *out, char *msg, size_t size)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, name);
    if (!v) {
        if (required)
            snprintf(msg, size, "field '%s' is missing", name);
        return required ? -1 : 0;
    }
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble)) {
        snprintf(msg, size, "field '%s' must be a number", name);
        return -1;
    }
    if (!(v->valuedouble >= lo && v->valuedouble <= hi)) {
        snprintf(msg, size, "field '%s' = %g is out of range [%g, %g]", name, v->valuedouble, lo, hi);
        return -1;
    }
    *out = v->valuedouble;
    return 0;
}

static int get_vec3(const cJSON *obj, const char *name, int required, double *out, char *msg,
                    size_t size)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, name);
    if (!v) {
        if (required)
            snprintf(msg, size, "field '%s' is missing", name);
        return required ? -1 : 0;
    }
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != 3) {
        snprintf(msg, size, "field '%s' must be an array of 3 numbers", name);
        return -1;
    }
    for (int i = 0; i < 3; i++) {
        const cJSON *e = cJSON_GetArrayItem(v, i);
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble) || fabs(e->valuedouble) > 1e30) {
            snprintf(msg, size, "field '%s' must be an array of 3 finite numbers", name);
            return -1;
        }
        out[i] = e->valuedouble;
    }
    return 0;
}

static int get_choice(const cJSON *obj, const char *name, const char *const *names, int count,
                      int *out, char *msg, size_t size)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, name);
    if (!v)
        return 0;
    for (int i = 0; cJSON_IsString(v) && i < count; i++)
        if (strcmp(v->valuestring, names[i]) == 0) {
            *out = i;
            return 0;
        }
    char list[128] = "";
    for (int i = 0; i < count; i++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", i ? ", " : "", names[i]);
    snprintf(msg, size, "field '%s' must be one of %s", name, list);
    return -1;
}

/* The view of a request: the server's defaults overridden by the body's fields. */
static int parse_view(const rsv_server *s, const cJSON *obj, rsv__view *v, char *msg, size_t size)
{
    const rsv_settings *d = &s->defaults;
    memset(v, 0, sizeof *v);
    double w = d->render.width, h = d->render.height;
    v->fov = d->render.fov_deg;
    v->step = d->render.step;
    v->mode = d->render.mode;
    memcpy(v->background, d->render.background, sizeof v->background);
    v->key.threshold = d->load.threshold;
    v->key.radius = d->field.radius;
    v->key.method = d->field.method;
    v->key.power = d->field.power;
    if (!cJSON_IsObject(obj)) {
        snprintf(msg, size, "the body must be a JSON object");
        return -1;
    }
    int mode = v->mode, interp = v->key.method == RSV_INTERP_KRIGING ? 2 : v->key.power == 2 ? 1 : 0;
    static const char *const modes[] = {"dvr", "mip", "sum"};
    static const char *const interps[] = {"idw1", "idw2", "kriging"};
    if (get_number(obj, "width", 1, RSV__VIEW_MAX_SIDE, 0, &w, msg, size) ||
        get_number(obj, "height", 1, RSV__VIEW_MAX_SIDE, 0, &h, msg, size) ||
        get_vec3(obj, "eye", 1, v->eye, msg, size) || get_vec3(obj, "forward", 1, v->forward, msg, size) ||
        get_number(obj, "fov", 1e-3, 179.9, 0, &v->fov, msg, size) ||
        get_number(obj, "step", 1e-12, 1e6, 0, &v->step, msg, size) ||
        get_number(obj, "radius", 1e-12, 1e6, 0, &v->key.radius, msg, size) ||
        get_number(obj, "threshold", d->load.threshold, 1e30, 0, &v->key.threshold, msg, size) ||
        get_vec3(obj, "background", 0, v->background, msg, size) ||
        get_choice(obj, "mode", modes, 3, &mode, msg, size) ||
        get_choice(obj, "interp", interps, 3, &interp, msg, size))
        return -1;
    if (w != floor(w) || h != floor(h)) {
        snprintf(msg, size, "fields 'width' and 'height' must be whole numbers");
        return -1;
    }
    for (int c = 0; c < 3; c++)
        if (v->background[c] < 0 || v->background[c] > 1) {
            snprintf(msg, size, "field 'background' must hold numbers in [0, 1]");
            return -1;
        }
    if (v->forward[0] == 0 && v->forward[1] == 0 && v->forward[2] == 0) {
        snprintf(msg, size, "field 'forward' must not be the zero vector");
        return -1;
    }
    v->width = (int)w;
    v->height = (int)h;
    v->mode = (rsv_render_mode)mode;
    v->key.method = interp == 2 ? RSV_INTERP_KRIGING : RSV_INTERP_IDW;
    v->key.power = interp == 1 ? 2 : 1;
    if (v->step <= 0)
        v->step = v->key.radius / 2;
    /* the transfer function: [[x, r, g, b, a], ...], channels 0-255 */
    const cJSON *tf = cJSON_GetObjectItemCaseSensitive(obj, "tf");
    if (!tf) {
        v->tf_n = rsv_tf_count(s->tf) < 256 ? rsv_tf_count(s->tf) : 256;
        for (int k = 0; k < v->tf_n; k++)
            rsv_tf_point(s->tf, k, &v->tf_x[k], v->tf_rgba[k]);
        return 0;
    }
    int n = cJSON_IsArray(tf) ? cJSON_GetArraySize(tf) : -1;
    if (n < 1 || n > 256) {
        snprintf(msg, size, "field 'tf' must be an array of 1 to 256 [x, r, g, b, a] points");
        return -1;
    }
    for (int k = 0; k < n; k++) {
        const cJSON *pt = cJSON_GetArrayItem(tf, k);
        if (!cJSON_IsArray(pt) || cJSON_GetArraySize(pt) != 5) {
            snprintf(msg, size, "field 'tf': point %d must be [x, r, g, b, a]", k + 1);
            return -1;
        }
        double vals[5];
        for (int c = 0; c < 5; c++) {
            const cJSON *e = cJSON_GetArrayItem(pt, c);
            double hi = c == 0 ? 1 : 255;
            if (!cJSON_IsNumber(e) || !(e->valuedouble >= 0 && e->valuedouble <= hi)) {
                snprintf(msg, size, "field 'tf': point %d: value %d must be a number in [0, %g]", k + 1,
                         c + 1, hi);
                return -1;
            }
            vals[c] = e->valuedouble;
        }
        if (k > 0 && !(vals[0] > v->tf_x[k - 1])) {
            snprintf(msg, size, "field 'tf': point %d: x = %g is not greater than the previous %g",
                     k + 1, vals[0], v->tf_x[k - 1]);
            return -1;
        }
        v->tf_x[k] = vals[0];
        for (int c = 0; c < 4; c++)
            v->tf_rgba[k][c] = vals[c + 1] / 255;
    }
    v->tf_n = n;
    return 0;
}

static cJSON *parse_body(const uint8_t *body, size_t len, rsv_http_response *r)
{
    if (!body || len == 0) {
        respond_error(r, 400, "the request needs a JSON body");
        return NULL;
    }
    cJSON *j = cJSON_ParseWithLength((const char *)body, len);
    if (!j) {
        const char *at = cJSON_GetErrorPtr();
        size_t off = at && at >= (const char *)body && at <= (const char *)body + len
                         ? (size_t)(at - (const char *)body)
                         : 0;
        respond_error(r, 400, "malformed JSON near byte %zu", off);
    }
    return j;
}

/* The value of key in a query string (copied into out); 0 if absent. */
static int query_value(const char *query, const char *key, char *out, size_t size)
{
    size_t klen = strlen(key);
    for (const char *p = query; p && *p;) {
        const char *amp = strchr(p, '&');
        size_t len = amp ? (size_t)(amp - p) : strlen(p);
        if (len > klen && strncmp(p, key, klen) == 0 && p[klen] == '=') {
            size_t vlen = len - klen - 1;
            if (vlen >= size)
                vlen = size - 1;
            memcpy(out, p + klen + 1, vlen);
            out[vlen] = '\0';
            return 1;
        }
        p = amp ? amp + 1 : NULL;
    }
    return 0;
}

static int valid_session_id(const char *id)
{
    size_t n = strlen(id);
    if (n < 1 || n >= RSV__SESSION_ID_MAX)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!(id[i] == '-' || id[i] == '_' || (id[i] >= '0' && id[i] <= '9') ||
              (id[i] >= 'a' && id[i] <= 'z') || (id[i] >= 'A' && id[i] <= 'Z')))
            return 0;
    return 1;
}

static rsv__session *session_of(rsv_server *s, const cJSON *obj, const char *query, int create,
                                rsv_http_response *r)
{
    char id[RSV__SESSION_ID_MAX + 8] = "";
    const cJSON *sj = obj ? cJSON_GetObjectItemCaseSensitive(obj, "session") : NULL;
    if (sj && cJSON_IsString(sj))
        snprintf(id, sizeof id, "%s", sj->valuestring);
    else if (!obj)
        query_value(query, "session", id, sizeof id);
    if (!valid_session_id(id)) {
        respond_error(r, 400, "field 'session' must be 1 to 39 letters, digits, '-' or '_'");
        return NULL;
    }
    rsv__session *ss = rsv__session_get(s, id, create);
    if (!ss)
        respond_error(r, create ? 503 : 404,
                      create ? "cannot start a session: every session is busy (try again)"
                             : "no session '%s'", id);
    return ss;
}

/* ---- handlers ---------------------------------------------------------------------------- */

static cJSON *tf_json(const rsv_tf *tf)
{
    cJSON *a = cJSON_CreateArray();
    for (int k = 0; k < rsv_tf_count(tf); k++) {
        double x, c[4];
        rsv_tf_point(tf, k, &x, c);
        double row[5] = {x, 255 * c[0], 255 * c[1], 255 * c[2], 255 * c[3]};
        cJSON_AddItemToArray(a, cJSON_CreateDoubleArray(row, 5));
    }
    return a;
}

static void handle_info(rsv_server *s, rsv_http_response *r)
{
    const rsv_dataset *ds = s->dataset;
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "version", rsv_version_string());
    char gpu[256], device[300];
    if (s->defaults.render.device == RSV_DEVICE_CPU)
        snprintf(device, sizeof device, "CPU");
    else if (rsv_cuda_available(gpu, sizeof gpu))
        snprintf(device, sizeof device, "GPU %s", gpu);
    else
        snprintf(device, sizeof device, "CPU (%s)", gpu);
    cJSON_AddStringToObject(j, "device", device);
    cJSON_AddStringToObject(j, "source", ds->source);
    cJSON_AddStringToObject(j, "units", ds->units);
    cJSON_AddNumberToObject(j, "samples", (double)ds->count);
    cJSON_AddNumberToObject(j, "intensity_max", ds->i_max);
    cJSON_AddItemToObject(j, "lo", cJSON_CreateDoubleArray(ds->lo, 3));
    cJSON_AddItemToObject(j, "hi", cJSON_CreateDoubleArray(ds->hi, 3));
    cJSON_AddItemToObject(j, "histogram", cJSON_CreateDoubleArray(s->histogram, 64));
    cJSON *mem = cJSON_AddObjectToObject(j, "memory"); /* the views' images: budget, now, most */
    pthread_mutex_lock(&s->lock);
    cJSON_AddNumberToObject(mem, "budget", (double)s->params.max_memory);
    cJSON_AddNumberToObject(mem, "used", (double)s->memory_used);
    cJSON_AddNumberToObject(mem, "peak", (double)s->memory_peak);
    pthread_mutex_unlock(&s->lock);
    cJSON *v = cJSON_AddObjectToObject(j, "view");
    const rsv_settings *d = &s->defaults;
    cJSON_AddNumberToObject(v, "width", d->render.width);
    cJSON_AddNumberToObject(v, "height", d->render.height);
    cJSON_AddItemToObject(v, "eye", cJSON_CreateDoubleArray(d->render.eye, 3));
    cJSON_AddItemToObject(v, "forward", cJSON_CreateDoubleArray(d->render.forward, 3));
    cJSON_AddNumberToObject(v, "fov", d->render.fov_deg);
    cJSON_AddNumberToObject(v, "radius", d->field.radius);
    cJSON_AddNumberToObject(v, "step", d->render.step > 0 ? d->render.step : d->field.radius / 2);
    cJSON_AddNumberToObject(v, "threshold", d->load.threshold);
    static const char *const modes[] = {"dvr", "mip", "sum"};
    cJSON_AddStringToObject(v, "mode", modes[d->render.mode]);
    cJSON_AddStringToObject(v, "interp", d->field.method == RSV_INTERP_KRIGING ? "kriging"
                                         : d->field.power == 2             ? "idw2"
                                                                           : "idw1");
    cJSON_AddItemToObject(v, "tf", tf_json(s->tf));
    cJSON *maps = cJSON_AddObjectToObject(j, "colormaps");
    static const char *const names[] = {"viridis", "magma", "inferno", "plasma", "cividis", "gray"};
    rsv_tf *tmp = rsv_tf_create();
    for (int i = 0; tmp && i < 6; i++)
        if (rsv_tf_set_colormap(tmp, names[i]) == RSV_OK)
            cJSON_AddItemToObject(maps, names[i], tf_json(tmp));
    rsv_tf_free(tmp);
    respond_json(r, 200, j);
}

static void handle_view(rsv_server *s, const uint8_t *body, size_t len, rsv_http_response *r)
{
    cJSON *j = parse_body(body, len, r);
    if (!j)
        return;
    char msg[400];
    rsv__view v;
    if (parse_view(s, j, &v, msg, sizeof msg) != 0) {
        cJSON_Delete(j);
        respond_error(r, 400, "%s", msg);
        return;
    }
    rsv__session *ss = session_of(s, j, NULL, 1, r);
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
    respond_json(r, 200, out);
}

/* Long poll: waits up to 10 s for a level newer than (seq, level) and returns the newest. */
static void handle_frame(rsv_server *s, const char *query, rsv_http_response *r)
{
    rsv__session *ss = session_of(s, NULL, query, 0, r);
    if (!ss)
        return;
    char buf[32];
    uint64_t seq = query_value(query, "seq", buf, sizeof buf) ? strtoull(buf, NULL, 10) : 0;
    long level = query_value(query, "level", buf, sizeof buf) ? strtol(buf, NULL, 10) : -1;
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    double wait = s->params.frame_wait >= 0 && s->params.frame_wait <= 3600 ? s->params.frame_wait : 10;
    long long ns = until.tv_nsec + (long long)(1e9 * (wait - floor(wait)));
    until.tv_sec += (time_t)floor(wait) + (time_t)(ns / 1000000000);
    until.tv_nsec = (long)(ns % 1000000000);
    pthread_mutex_lock(&ss->lock);
    while ((!ss->png || ss->result_seq < seq || (ss->result_seq == seq && ss->result_level <= level)) &&
           !(seq > 0 && ss->error_seq == seq)) {
        if (pthread_cond_timedwait(&ss->changed, &ss->lock, &until) != 0)
            break;
    }
    if (ss->error_seq == seq && seq > 0 && ss->result_seq < seq) {
        char msg[256];
        snprintf(msg, sizeof msg, "%s", ss->error);
        pthread_mutex_unlock(&ss->lock);
        rsv__session_release(s, ss);
        respond_error(r, 400, "view %llu cannot be rendered: %s", (unsigned long long)seq, msg);
        return;
    }
    int ready = ss->png && (ss->result_seq > seq || (ss->result_seq == seq && ss->result_level > level));
    if (ready) {
        respond(r, 200, "image/png", ss->png, ss->png_len);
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
        respond(r, 204, "text/plain", "", 0);
}

typedef struct trace_collect {
    cJSON *points;
} trace_collect;

static void collect_point(void *ctx, double t, const double q[3], double value, double s,
                          const double C[3], double A)
{
    (void)q;
    (void)C;
    trace_collect *tc = ctx;
    double row[4] = {t, value, s, A};
    cJSON_AddItemToArray(tc->points, cJSON_CreateDoubleArray(row, 4));
}

static void handle_trace(rsv_server *s, const uint8_t *body, size_t len, rsv_http_response *r)
{
    cJSON *j = parse_body(body, len, r);
    if (!j)
        return;
    char msg[400] = "";
    rsv__view v;
    double px[2] = {0, 0};
    const cJSON *pix = cJSON_GetObjectItemCaseSensitive(j, "pixel");
    int bad = parse_view(s, j, &v, msg, sizeof msg);
    if (!bad && (!cJSON_IsArray(pix) || cJSON_GetArraySize(pix) != 2 ||
                 !cJSON_IsNumber(cJSON_GetArrayItem(pix, 0)) ||
                 !cJSON_IsNumber(cJSON_GetArrayItem(pix, 1)))) {
        snprintf(msg, sizeof msg, "field 'pixel' must be [i, j]");
        bad = 1;
    }
    if (!bad) {
        px[0] = cJSON_GetArrayItem(pix, 0)->valuedouble;
        px[1] = cJSON_GetArrayItem(pix, 1)->valuedouble;
        if (!(px[0] >= 0 && px[0] < v.width && px[1] >= 0 && px[1] < v.height)) {
            snprintf(msg, sizeof msg, "field 'pixel' is outside the %dx%d image", v.width, v.height);
            bad = 1;
        }
    }
    cJSON_Delete(j);
    if (bad) {
        respond_error(r, 400, "%s", msg);
        return;
    }
    rsv__error err = {""};
    rsv__cached_field *cf = rsv__field_acquire(s, &v.key, &err);
    rsv_renderer *rr = rsv_renderer_create();
    rsv_tf *tf = rsv_tf_create();
    if (cf && rr && tf && rsv__view_setup(s, rr, tf, cf->field, &v, 1, &err) == RSV_OK) {
        trace_collect tc = {cJSON_CreateArray()};
        rsv__scratch scratch = {0};
        rsv__ray_counts st = {0};
        double res[4];
        rsv__march(rr, &scratch, (int)px[0], (int)px[1], res, &st, collect_point, &tc);
        rsv__scratch_free(&scratch);
        cJSON *out = cJSON_CreateObject();
        cJSON_AddStringToObject(out, "columns", "t,value,s,a");
        cJSON_AddItemToObject(out, "points", tc.points);
        respond_json(r, 200, out);
    } else {
        respond_error(r, 400, "%s", err.message[0] ? err.message : "out of memory");
    }
    rsv_tf_free(tf);
    rsv_renderer_free(rr);
    rsv__field_release(s, cf);
}

static void handle_slice(rsv_server *s, const uint8_t *body, size_t len, rsv_http_response *r)
{
    cJSON *j = parse_body(body, len, r);
    if (!j)
        return;
    char msg[400] = "";
    rsv__view v;
    rsv_slice_params sp;
    rsv_slice_params_init(&sp);
    double w = 256, h = 256;
    static const char *const maps[] = {"viridis", "magma", "inferno", "plasma", "cividis", "gray"};
    int map = 0;
    cJSON *view = cJSON_GetObjectItemCaseSensitive(j, "view");
    if (parse_view(s, view, &v, msg, sizeof msg) == 0 &&
        get_vec3(j, "origin", 1, sp.origin, msg, sizeof msg) == 0 &&
        get_vec3(j, "u", 1, sp.u, msg, sizeof msg) == 0 && get_vec3(j, "v", 1, sp.v, msg, sizeof msg) == 0 &&
        get_number(j, "width", 1, 2048, 0, &w, msg, sizeof msg) == 0 &&
        get_number(j, "height", 1, 2048, 0, &h, msg, sizeof msg) == 0 &&
        get_choice(j, "colormap", maps, 6, &map, msg, sizeof msg) == 0)
        msg[0] = '\0';
    else if (!msg[0])
        snprintf(msg, sizeof msg, "bad slice request");
    cJSON_Delete(j);
    if (msg[0]) {
        respond_error(r, 400, "%s", msg);
        return;
    }
    sp.width = (int)w;
    sp.height = (int)h;
    sp.colormap = maps[map];
    rsv__error err = {""};
    rsv__cached_field *cf = rsv__field_acquire(s, &v.key, &err);
    if (!cf) {
        respond_error(r, 400, "%s", err.message);
        return;
    }
    const size_t n = (size_t)sp.width * sp.height;
    double *values = malloc(n * sizeof *values);
    uint32_t *counts = malloc(n * sizeof *counts);
    cairo_surface_t *fig = NULL;
    /* slices write the shared field's error and counters: one at a time (renders only read) */
    pthread_mutex_lock(&s->slice_lock);
    if (values && counts && rsv__slice_check(cf->field, &sp) == RSV_OK &&
        rsv_field_slice(cf->field, &sp, values, counts) == RSV_OK)
        fig = rsv__slice_figure(cf->field, &sp, values, counts);
    char why[RSV__ERROR_SIZE];
    snprintf(why, sizeof why, "%s", rsv_field_error(cf->field)[0] ? rsv_field_error(cf->field) : "out of memory");
    pthread_mutex_unlock(&s->slice_lock);
    if (!fig) {
        respond_error(r, 400, "%s", why);
    } else {
        uint8_t *rgb = rsv__surface_pixels(fig, 0), *png = NULL;
        size_t png_len = 0;
        const int fw = cairo_image_surface_get_width(fig), fh = cairo_image_surface_get_height(fig);
        if (rgb && rsv__png_encode(&err, fw, fh, 3, rgb, (size_t)fw * 3, 3, NULL, &png, &png_len) == RSV_OK) {
            r->status = 200;
            r->content_type = "image/png";
            r->body = png;
            r->length = png_len;
        } else {
            respond_error(r, 500, "cannot encode the slice");
        }
        free(rgb);
        cairo_surface_destroy(fig);
    }
    free(values);
    free(counts);
    rsv__field_release(s, cf);
}

/* config.txt + color.txt text -> view fields, through the library's own parsers. */
static void handle_settings_parse(rsv_server *s, const uint8_t *body, size_t len,
                                  rsv_http_response *r)
{
    cJSON *j = parse_body(body, len, r);
    if (!j)
        return;
    const cJSON *config = cJSON_GetObjectItemCaseSensitive(j, "config");
    const cJSON *color = cJSON_GetObjectItemCaseSensitive(j, "color");
    if ((config && !cJSON_IsString(config)) || (color && !cJSON_IsString(color)) || (!config && !color)) {
        cJSON_Delete(j);
        respond_error(r, 400, "fields 'config' and/or 'color' must be strings (file contents)");
        return;
    }
    rsv_settings st = s->defaults;
    char why[1024] = "";
    rsv_status status = RSV_OK;
    if (config) {
        FILE *f = fmemopen(config->valuestring, strlen(config->valuestring), "r");
        status = f ? rsv__settings_read_stream(&st, f, "config.txt", why, sizeof why) : RSV_ERR_NOMEM;
        if (f)
            fclose(f);
    }
    rsv_tf *tf = rsv_tf_create();
    if (status == RSV_OK && color && tf) {
        FILE *f = fmemopen(color->valuestring, strlen(color->valuestring), "r");
        status = f ? rsv__tf_read_stream(tf, f, "color.txt", st.color_bands) : RSV_ERR_NOMEM;
        if (f)
            fclose(f);
        if (status != RSV_OK)
            snprintf(why, sizeof why, "%s", rsv_tf_error(tf));
    }
    cJSON_Delete(j);
    if (status != RSV_OK || !tf) {
        rsv_tf_free(tf);
        respond_error(r, 400, "%s", why[0] ? why : "out of memory");
        return;
    }
    cJSON *v = cJSON_CreateObject();
    if (config) {
        cJSON_AddNumberToObject(v, "width", st.render.width);
        cJSON_AddNumberToObject(v, "height", st.render.height);
        if (st.radius_set)
            cJSON_AddNumberToObject(v, "radius", st.field.radius);
        if (st.render.step > 0)
            cJSON_AddNumberToObject(v, "step", st.render.step);
        cJSON_AddNumberToObject(v, "threshold", st.load.threshold);
        cJSON_AddStringToObject(v, "interp", st.field.method == RSV_INTERP_KRIGING ? "kriging"
                                             : st.field.power == 2             ? "idw2"
                                                                               : "idw1");
        if (st.eye_set)
            cJSON_AddItemToObject(v, "eye", cJSON_CreateDoubleArray(st.render.eye, 3));
        if (st.forward_set)
            cJSON_AddItemToObject(v, "forward", cJSON_CreateDoubleArray(st.render.forward, 3));
    }
    if (color)
        cJSON_AddItemToObject(v, "tf", tf_json(tf));
    rsv_tf_free(tf);
    cJSON *out = cJSON_CreateObject();
    cJSON_AddItemToObject(out, "view", v);
    respond_json(r, 200, out);
}

#define LEGACY_BANDS 64 /* the bands of an exported legacy color.txt */

/* View fields -> config.txt + color.txt text. */
static void handle_settings_export(rsv_server *s, const uint8_t *body, size_t len,
                                   rsv_http_response *r)
{
    cJSON *j = parse_body(body, len, r);
    if (!j)
        return;
    char msg[400];
    rsv__view v;
    int bad = parse_view(s, j, &v, msg, sizeof msg);
    cJSON_Delete(j);
    if (bad) {
        respond_error(r, 400, "%s", msg);
        return;
    }
    char config[2048], color[256 * 48 + LEGACY_BANDS * 24 + 512];
    int used = snprintf(config, sizeof config,
             "# RSV viewer settings (legacy config.txt)\nINTERPOLATION_RADIUS=%.9g\nRESOLUTION=%dx%d\n"
             "INTERPOLATION_MODE=%d\nSTEP_SIZE=%.9g\nEYE_INITIAL=%.9g %.9g %.9g\n"
             "FORWARD_INITIAL=%.9g %.9g %.9g\nFILTERING_THRESHOLD=%.9g\nCOLOR_BANDS=%d\n"
             "# field of view %.6g deg: the legacy config has no key for it (rsv render --fov %.6g)\n",
             v.key.radius, v.width, v.height,
             v.key.method == RSV_INTERP_KRIGING ? 0 : (int)v.key.power, v.step, v.eye[0], v.eye[1],
             v.eye[2], v.forward[0], v.forward[1], v.forward[2], v.key.threshold, LEGACY_BANDS,
             v.fov, v.fov);
    if (v.mode != RSV_MODE_DVR && used > 0 && (size_t)used < sizeof config) /* said, not lost */
        snprintf(config + used, sizeof config - (size_t)used,
                 "# mode %s: the legacy config has no key for it (rsv render --mode %s)\n",
                 v.mode == RSV_MODE_MIP ? "mip" : "sum", v.mode == RSV_MODE_MIP ? "mip" : "sum");
    /* the form the 2012 tool reads: COLOR_BANDS lines 'r g b a' (0-255) at s = k / (n - 1),
     * the TF sampled there; its exact control points follow as comments (RSV reads both) */
    size_t off = (size_t)snprintf(color, sizeof color,
                                  "# legacy RSV color.txt: %d bands 'r g b a' (0-255) at evenly spaced "
                                  "s = k/%d (COLOR_BANDS=%d):\n# the viewer's transfer function sampled "
                                  "there. The bands cannot hold control points between them;\n# the exact "
                                  "points are the '#' lines 'x r g b a' at the end (rsv render --tf takes\n"
                                  "# them without the '# ').\n",
                                  LEGACY_BANDS, LEGACY_BANDS - 1, LEGACY_BANDS);
    for (int k = 0; k < LEGACY_BANDS && off < sizeof color; k++) {
        double c[4];
        rsv__tf_eval(v.tf_x, (const double(*)[4])v.tf_rgba, v.tf_n, (double)k / (LEGACY_BANDS - 1), c);
        off += (size_t)snprintf(color + off, sizeof color - off, "%d %d %d %d\n",
                                (int)lround(255 * c[0]), (int)lround(255 * c[1]),
                                (int)lround(255 * c[2]), (int)lround(255 * c[3]));
    }
    for (int k = 0; k < v.tf_n && off < sizeof color; k++)
        off += (size_t)snprintf(color + off, sizeof color - off, "# %.6f %.3f %.3f %.3f %.3f\n",
                                v.tf_x[k], 255 * v.tf_rgba[k][0], 255 * v.tf_rgba[k][1],
                                255 * v.tf_rgba[k][2], 255 * v.tf_rgba[k][3]);
    cJSON *out = cJSON_CreateObject();
    cJSON_AddStringToObject(out, "config", config);
    cJSON_AddStringToObject(out, "color", color);
    respond_json(r, 200, out);
}

size_t rsv__server_histogram(const rsv_dataset *ds, double threshold, double out[64])
{
    const double inv = ds->i_max > 1 ? 1 / log(ds->i_max) : 0;
    size_t n = 0;
    memset(out, 0, 64 * sizeof *out);
    for (size_t i = 0; i < ds->count; i++) {
        const double v = ds->intensity[i], sv = v > 1 ? log(v) * inv : 0;
        if (!(v >= threshold))
            continue;
        const int b = (int)(sv * 64);
        out[b < 0 ? 0 : b > 63 ? 63 : b] += 1;
        n++;
    }
    return n;
}

/* GET /api/histogram?threshold=T: the TF editor's histogram of the samples a view's
 * threshold keeps. */
static void handle_histogram(rsv_server *s, const char *query, rsv_http_response *r)
{
    char buf[64];
    double t = -INFINITY;
    if (query_value(query, "threshold", buf, sizeof buf)) {
        char *end;
        t = strtod(buf, &end);
        if (end == buf || *end || !isfinite(t)) {
            respond_error(r, 400, "threshold '%.40s' is not a number", buf);
            return;
        }
    }
    double h[64];
    const size_t n = rsv__server_histogram(s->dataset, t, h);
    cJSON *j = cJSON_CreateObject();
    cJSON_AddItemToObject(j, "histogram", cJSON_CreateDoubleArray(h, 64));
    cJSON_AddNumberToObject(j, "samples", (double)n);
    respond_json(r, 200, j);
}

static void handle_static(const char *path, rsv_http_response *r)
{
    if (strcmp(path, "/") == 0)
        path = "/index.html";
    for (const rsv__static_file *f = rsv__static_files; f->path; f++)
        if (strcmp(f->path, path) == 0) {
            respond(r, 200, f->content_type, f->data, f->length);
            snprintf(r->headers, sizeof r->headers, "Cache-Control: no-cache\n");
            return;
        }
    respond_error(r, 404, "no such page: %.200s", path);
}

void rsv_server_handle(rsv_server *s, const char *method, const char *path, const char *query,
                       const char *token, const uint8_t *body, size_t length,
                       rsv_http_response *r)
{
    memset(r, 0, sizeof *r);
    const int is_get = strcmp(method, "GET") == 0, is_post = strcmp(method, "POST") == 0;
    if (length > s->params.max_body) {
        respond_error(r, 400, "the body is over the limit of %zu bytes", s->params.max_body);
        return;
    }
    if (strncmp(path, "/api/", 5) != 0) {
        if (!is_get)
            respond_error(r, 405, "only GET for %.200s", path);
        else
            handle_static(path, r);
        return;
    }
    if (s->token[0] && (!token || strcmp(token, s->token) != 0)) {
        respond_error(r, 403, "this server needs its access token (printed when it started)");
        return;
    }
    static const struct {
        const char *path;
        int post;
    } routes[] = {{"/api/info", 0}, {"/api/view", 1}, {"/api/frame", 0}, {"/api/trace", 1},
                  {"/api/slice", 1}, {"/api/settings/parse", 1}, {"/api/settings/export", 1},
                  {"/api/histogram", 0}};
    int route = -1;
    for (int i = 0; i < (int)(sizeof routes / sizeof *routes); i++)
        if (strcmp(path, routes[i].path) == 0)
            route = i;
    if (route < 0) {
        respond_error(r, 404, "no such API: %.200s", path);
        return;
    }
    if ((routes[route].post && !is_post) || (!routes[route].post && !is_get)) {
        respond_error(r, 405, "%s takes %s", routes[route].path, routes[route].post ? "POST" : "GET");
        return;
    }
    switch (route) {
    case 0: handle_info(s, r); break;
    case 1: handle_view(s, body, length, r); break;
    case 2: handle_frame(s, query, r); break;
    case 3: handle_trace(s, body, length, r); break;
    case 4: handle_slice(s, body, length, r); break;
    case 5: handle_settings_parse(s, body, length, r); break;
    case 6: handle_settings_export(s, body, length, r); break;
    default: handle_histogram(s, query, r); break;
    }
}
