/* request.c — what the viewer's handlers read from a request: its JSON body, its fields
 * checked one by one (every error names the field and what is wrong), the view it asks for
 * (the server's defaults overridden), its query string and the session it names. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "handlers.h"

int rsv__get_number(const cJSON *obj, const char *name, double lo, double hi, int required,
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
        snprintf(msg, size, "field '%s' = %g is out of range [%g, %g]", name, v->valuedouble, lo,
                 hi);
        return -1;
    }
    *out = v->valuedouble;
    return 0;
}

int rsv__get_vec(const cJSON *obj, const char *name, int n, int required, double *out, char *msg,
                 size_t size)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, name);
    if (!v) {
        if (required)
            snprintf(msg, size, "field '%s' is missing", name);
        return required ? -1 : 0;
    }
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != n) {
        snprintf(msg, size, "field '%s' must be an array of %d numbers", name, n);
        return -1;
    }
    for (int i = 0; i < n; i++) {
        const cJSON *e = cJSON_GetArrayItem(v, i);
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble) || fabs(e->valuedouble) > 1e30) {
            snprintf(msg, size, "field '%s' must be an array of %d finite numbers", name, n);
            return -1;
        }
        out[i] = e->valuedouble;
    }
    return 0;
}

int rsv__get_vec3(const cJSON *obj, const char *name, int required, double *out, char *msg,
                  size_t size)
{
    return rsv__get_vec(obj, name, 3, required, out, msg, size);
}

int rsv__get_lattice(const cJSON *obj, int *hkl, double ub[9], char *msg, size_t size)
{
    *hkl = 0;
    if (!cJSON_GetObjectItemCaseSensitive(obj, "ub"))
        return 0;
    char why[160];
    if (rsv__get_vec(obj, "ub", 9, 1, ub, msg, size))
        return -1;
    if (rsv_ub_check(ub, why, sizeof why) != RSV_OK) {
        snprintf(msg, size, "field 'ub': %s", why);
        return -1;
    }
    *hkl = 1;
    return 0;
}

int rsv__get_choice(const cJSON *obj, const char *name, const char *const *names, int count,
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

int rsv__parse_view(const rsv_server *s, const cJSON *obj, rsv__view *v, char *msg, size_t size)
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
    int mode = v->mode;
    if (rsv__get_number(obj, "width", 1, RSV__VIEW_MAX_SIDE, 0, &w, msg, size) ||
        rsv__get_number(obj, "height", 1, RSV__VIEW_MAX_SIDE, 0, &h, msg, size) ||
        rsv__get_vec3(obj, "eye", 1, v->eye, msg, size) ||
        rsv__get_vec3(obj, "forward", 1, v->forward, msg, size) ||
        rsv__get_number(obj, "fov", 1e-3, 179.9, 0, &v->fov, msg, size) ||
        rsv__get_number(obj, "step", 1e-12, 1e6, 0, &v->step, msg, size) ||
        rsv__get_number(obj, "radius", 1e-12, 1e6, 0, &v->key.radius, msg, size) ||
        rsv__get_number(obj, "threshold", d->load.threshold, 1e30, 0, &v->key.threshold, msg,
                        size) ||
        rsv__get_vec3(obj, "background", 0, v->background, msg, size) ||
        rsv__get_choice(obj, "mode", rsv_render_mode_names(), RSV_MODE_SUM + 1, &mode, msg, size))
        return -1;
    const cJSON *interp = cJSON_GetObjectItemCaseSensitive(obj, "interp");
    if (interp) { /* absent: the server's own (any IDW power) */
        rsv_field_params fp;
        rsv_field_params_init(&fp);
        fp.method = v->key.method;
        fp.power = v->key.power; /* (kriging leaves it) */
        char why[160];
        if (!cJSON_IsString(interp) ||
            rsv_interp_parse(&fp, interp->valuestring, why, sizeof why)) {
            snprintf(msg, size, "field 'interp' %s",
                     cJSON_IsString(interp) ? why
                                            : "must be a string: idw1, idw2, idw:U or kriging");
            return -1;
        }
        v->key.method = fp.method;
        v->key.power = fp.power;
    }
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
    v->step = rsv_render_step(v->step, v->key.radius);
    /* the transfer function: [[x, r, g, b, a], ...], channels 0-255 */
    const cJSON *tf = cJSON_GetObjectItemCaseSensitive(obj, "tf");
    if (!tf) { /* the server's own, whole: it never has more points than a view holds */
        v->tf_n = rsv_tf_count(s->tf);
        for (int k = 0; k < v->tf_n; k++)
            rsv_tf_point(s->tf, k, &v->tf_x[k], v->tf_rgba[k]);
        return 0;
    }
    const int n = cJSON_IsArray(tf) ? cJSON_GetArraySize(tf) : -1;
    if (n > RSV__VIEW_TF_MAX) { /* said, never cut to the cap */
        snprintf(msg, size, "field 'tf' has %d points, over the cap of %d", n, RSV__VIEW_TF_MAX);
        return -1;
    }
    if (n < 1) {
        snprintf(msg, size, "field 'tf' must be an array of 1 to %d [x, r, g, b, a] points",
                 RSV__VIEW_TF_MAX);
        return -1;
    }
    int k = 0;
    for (const cJSON *pt = tf->child; pt; pt = pt->next, k++) {
        if (!cJSON_IsArray(pt) || cJSON_GetArraySize(pt) != 5) {
            snprintf(msg, size, "field 'tf': point %d must be [x, r, g, b, a]", k + 1);
            return -1;
        }
        double vals[5];
        for (int c = 0; c < 5; c++) {
            const cJSON *e = cJSON_GetArrayItem(pt, c);
            double hi = c == 0 ? 1 : 255;
            if (!cJSON_IsNumber(e) || !(e->valuedouble >= 0 && e->valuedouble <= hi)) {
                snprintf(msg, size, "field 'tf': point %d: value %d must be a number in [0, %g]",
                         k + 1, c + 1, hi);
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

cJSON *rsv__parse_body(const rsv__request *q, rsv_http_response *r)
{
    const uint8_t *body = q->body;
    const size_t len = q->length;
    if (!body || len == 0) {
        rsv__respond_error(r, 400, "the request needs a JSON body");
        return NULL;
    }
    cJSON *j = cJSON_ParseWithLength((const char *)body, len);
    if (!j) {
        const char *at = cJSON_GetErrorPtr();
        size_t off = at && at >= (const char *)body && at <= (const char *)body + len
                         ? (size_t)(at - (const char *)body)
                         : 0;
        rsv__respond_error(r, 400, "malformed JSON near byte %zu", off);
    }
    return j;
}

int rsv__query_value(const char *query, const char *key, char *out, size_t size)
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

rsv__session *rsv__session_of(rsv_server *s, const cJSON *obj, const char *query, int create,
                              rsv_http_response *r)
{
    char id[RSV__SESSION_ID_MAX + 8] = "";
    const cJSON *sj = obj ? cJSON_GetObjectItemCaseSensitive(obj, "session") : NULL;
    if (sj && cJSON_IsString(sj))
        snprintf(id, sizeof id, "%s", sj->valuestring);
    else if (!obj)
        rsv__query_value(query, "session", id, sizeof id);
    if (!valid_session_id(id)) {
        rsv__respond_error(r, 400, "field 'session' must be 1 to %d letters, digits, '-' or '_'",
                           RSV__SESSION_ID_MAX - 1);
        return NULL;
    }
    rsv__session *ss = rsv__session_get(s, id, create);
    if (!ss)
        rsv__respond_error(r, create ? 503 : 404,
                           create ? "cannot start a session: every session is busy (try again)"
                                  : "no session '%s'",
                           id);
    return ss;
}

void rsv__settings_view_json(cJSON *v, const rsv_settings *st, int only_given)
{
    cJSON_AddNumberToObject(v, "width", st->render.width);
    cJSON_AddNumberToObject(v, "height", st->render.height);
    if (!only_given || st->eye_set)
        cJSON_AddItemToObject(v, "eye", cJSON_CreateDoubleArray(st->render.eye, 3));
    if (!only_given || st->forward_set)
        cJSON_AddItemToObject(v, "forward", cJSON_CreateDoubleArray(st->render.forward, 3));
    if (!only_given) {
        cJSON_AddNumberToObject(v, "fov", st->render.fov_deg);
        cJSON_AddStringToObject(v, "mode", rsv_render_mode_names()[st->render.mode]);
    }
    if (!only_given || st->radius_set)
        cJSON_AddNumberToObject(v, "radius", st->field.radius);
    if (!only_given || st->render.step > 0)
        cJSON_AddNumberToObject(v, "step", rsv_render_step(st->render.step, st->field.radius));
    cJSON_AddNumberToObject(v, "threshold", st->load.threshold);
    char interp[40];
    rsv_interp_format(&st->field, interp, sizeof interp);
    cJSON_AddStringToObject(v, "interp", interp);
}

cJSON *rsv__tf_json(const rsv_tf *tf)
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
