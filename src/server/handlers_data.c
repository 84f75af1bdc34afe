/* handlers_data.c — what the viewer asks about the data rather than a view: the dataset and
 * the server's defaults (GET /api/info, with the colormaps the preset menu offers), the TF
 * editor's histogram (GET /api/histogram) and a slice of the field as a PNG figure
 * (POST /api/slice). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "handlers.h"

/* The colormaps: {name: TF points} in the library's order (the keys are the menu), and
 * the names as a list, the order said twice over. */
/* The field of a request's view (rsv__field_acquire; rsv__field_release it), or NULL with the
 * error answered. */
static rsv__cached_field *field_or_error(rsv_server *s, const rsv__view *v, rsv_http_response *r)
{
    rsv__error err = {""};
    rsv__cached_field *cf;
    const rsv_status got = rsv__field_acquire(s, &v->key, &cf, &err);
    if (got == RSV_OK)
        return cf;
    rsv__respond_error(r, rsv__http_status(got), "%s", err.message);
    return NULL;
}

static void add_colormaps(cJSON *j)
{
    cJSON *maps = cJSON_AddObjectToObject(j, "colormaps");
    cJSON *names = cJSON_AddArrayToObject(j, "colormap_names");
    rsv_tf *tmp = rsv_tf_create();
    for (int i = 0; tmp && i < rsv_colormap_count(); i++) {
        const char *name = rsv_colormap_name(i);
        if (rsv_tf_set_colormap(tmp, name) == RSV_OK) {
            cJSON_AddItemToObject(maps, name, rsv__tf_json(tmp));
            cJSON_AddItemToArray(names, cJSON_CreateString(name));
        }
    }
    rsv_tf_free(tmp);
}

/* The start-up view, in the form POST /api/view takes. */
static void add_default_view(const rsv_server *s, cJSON *j)
{
    cJSON *v = cJSON_AddObjectToObject(j, "view");
    rsv__settings_view_json(v, &s->defaults, 0);
    cJSON_AddItemToObject(v, "tf", rsv__tf_json(s->tf));
}

void rsv__handle_info(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    (void)q;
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
    cJSON_AddStringToObject(j, "source", rsv_dataset_source(ds));
    cJSON_AddStringToObject(j, "units", rsv_dataset_units(ds));
    cJSON_AddNumberToObject(j, "samples", (double)rsv_dataset_count(ds));
    double i_max, lo[3], hi[3];
    rsv_dataset_intensity_range(ds, NULL, &i_max);
    rsv_dataset_bounds(ds, lo, hi);
    cJSON_AddNumberToObject(j, "intensity_max", i_max);
    cJSON_AddItemToObject(j, "lo", cJSON_CreateDoubleArray(lo, 3));
    cJSON_AddItemToObject(j, "hi", cJSON_CreateDoubleArray(hi, 3));
    cJSON_AddItemToObject(j, "histogram", cJSON_CreateDoubleArray(s->histogram, 64));
    cJSON *mem = cJSON_AddObjectToObject(j, "memory"); /* the views' images: budget, now, most */
    pthread_mutex_lock(&s->lock);
    cJSON_AddNumberToObject(mem, "budget", (double)s->params.max_memory);
    cJSON_AddNumberToObject(mem, "used", (double)s->memory_used);
    cJSON_AddNumberToObject(mem, "peak", (double)s->memory_peak);
    pthread_mutex_unlock(&s->lock);
    add_default_view(s, j);
    add_colormaps(j);
    if (s->params.hkl)
        cJSON_AddItemToObject(j, "lattice", rsv__lattice_json(s, s->params.ub));
    else
        cJSON_AddNullToObject(j, "lattice");
    rsv__respond_json(r, 200, j);
}

size_t rsv__server_histogram(const rsv_dataset *ds, double threshold, double out[64])
{
    const float *intensity;
    double i_max;
    rsv_dataset_columns(ds, NULL, NULL, NULL, &intensity);
    rsv_dataset_intensity_range(ds, NULL, &i_max);
    const double inv = i_max > 1 ? 1 / log(i_max) : 0;
    const size_t count = rsv_dataset_count(ds);
    size_t n = 0;
    memset(out, 0, 64 * sizeof *out);
    for (size_t i = 0; i < count; i++) {
        const double v = intensity[i];
        if (!(v >= threshold))
            continue;
        const double sv = v > 1 ? log(v) * inv : 0;
        const int b = (int)(sv * 64);
        out[b < 0 ? 0 : b > 63 ? 63 : b] += 1;
        n++;
    }
    return n;
}

/* GET /api/histogram?threshold=T: the TF editor's histogram of the samples a view's
 * threshold keeps. */
void rsv__handle_histogram(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    char buf[64];
    double t = -INFINITY;
    if (rsv__query_value(q->query, "threshold", buf, sizeof buf)) {
        char *end;
        t = strtod(buf, &end);
        if (end == buf || *end || !isfinite(t)) {
            rsv__respond_error(r, 400, "threshold '%.40s' is not a number", buf);
            return;
        }
    }
    double h[64];
    const size_t n = rsv__server_histogram(s->dataset, t, h);
    cJSON *j = cJSON_CreateObject();
    cJSON_AddItemToObject(j, "histogram", cJSON_CreateDoubleArray(h, 64));
    cJSON_AddNumberToObject(j, "samples", (double)n);
    rsv__respond_json(r, 200, j);
}

#define COLORMAPS_MAX 32

/* The slice a request asks for, checked: 0, or -1 with msg set. */
static int parse_slice(rsv_server *s, const cJSON *j, rsv__view *v, rsv_slice_params *sp, char *msg,
                       size_t size)
{
    rsv_slice_params_init(sp);
    double w = sp->width, h = sp->height;
    const char *maps[COLORMAPS_MAX];
    int map_count = 0, map = 0;
    for (; map_count < COLORMAPS_MAX && rsv_colormap_name(map_count); map_count++)
        maps[map_count] = rsv_colormap_name(map_count);
    const cJSON *view = cJSON_GetObjectItemCaseSensitive(j, "view");
    if (rsv__parse_view(s, view, v, msg, size) ||
        rsv__get_vec3(j, "origin", 1, sp->origin, msg, size) ||
        rsv__get_vec3(j, "u", 1, sp->u, msg, size) || rsv__get_vec3(j, "v", 1, sp->v, msg, size) ||
        rsv__get_number(j, "width", 1, 2048, 0, &w, msg, size) ||
        rsv__get_number(j, "height", 1, 2048, 0, &h, msg, size) ||
        rsv__get_choice(j, "colormap", maps, map_count, &map, msg, size) ||
        rsv__get_lattice(j, &sp->hkl, sp->ub, msg, size))
        return -1;
    sp->width = (int)w;
    sp->height = (int)h;
    sp->colormap = maps[map];
    /* the plane checked before any field is built for it (a build holds the sessions' lock) */
    return rsv_slice_params_check(sp, msg, size) == RSV_OK ? 0 : -1;
}

/* POST /api/slice: the field on a plane patch, drawn as rsv slice draws it. */
void rsv__handle_slice(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    cJSON *j = rsv__parse_body(q, r);
    if (!j)
        return;
    char msg[400] = "";
    rsv__view v;
    rsv_slice_params sp;
    const int bad = parse_slice(s, j, &v, &sp, msg, sizeof msg);
    cJSON_Delete(j);
    if (bad) {
        rsv__respond_error(r, 400, "%s", msg);
        return;
    }
    rsv__cached_field *cf = field_or_error(s, &v, r);
    if (!cf)
        return;
    const size_t n = (size_t)sp.width * sp.height;
    double *values = malloc(n * sizeof *values);
    uint32_t *counts = malloc(n * sizeof *counts);
    uint8_t *png = NULL;
    size_t png_len = 0;
    rsv_status st = RSV_ERR_NOMEM;
    char why[RSV__ERROR_SIZE];
    snprintf(why, sizeof why, "out of memory for a %dx%d slice", sp.width, sp.height);
    if (values && counts) {
        /* slices write the shared field's error and counters: one at a time (renders only
         * read the field) */
        pthread_mutex_lock(&s->slice_lock);
        if ((st = rsv_field_slice(cf->field, &sp, values, counts)) == RSV_OK)
            st = rsv_field_slice_png_encode(cf->field, &sp, values, counts, &png, &png_len);
        if (st != RSV_OK)
            snprintf(why, sizeof why, "%s", rsv_field_error(cf->field));
        pthread_mutex_unlock(&s->slice_lock);
    }
    if (st == RSV_OK) {
        r->status = 200;
        r->content_type = "image/png";
        r->body = png;
        r->length = png_len;
        int plot[4]; /* where the field is in the figure: the viewer maps clicks with it */
        rsv_slice_figure_plot(&sp, plot);
        snprintf(r->headers, sizeof r->headers, "X-RSV-Plot: %d,%d,%d,%d\n", plot[0], plot[1],
                 plot[2], plot[3]);
    } else {
        rsv__respond_error(r, rsv__http_status(st), "%s", why);
    }
    free(values);
    free(counts);
    rsv__field_release(s, cf);
}

/* POST /api/grid: the field of a view on a grid of voxels over the data's bounds (the
 * viewer's "save volume"), as a .npy file: float32 (NX, NY, NZ), NaN where no sample is
 * within r. Body: view, shape ([NX, NY, NZ], 1 to 256 each; default 64). */
void rsv__handle_grid(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    cJSON *j = rsv__parse_body(q, r);
    if (!j)
        return;
    char msg[400] = "";
    rsv__view v;
    rsv_grid_params gp;
    rsv_grid_params_init(&gp);
    double shape[3] = {64, 64, 64};
    int bad = rsv__parse_view(s, cJSON_GetObjectItemCaseSensitive(j, "view"), &v, msg, sizeof msg);
    const cJSON *sh = cJSON_GetObjectItemCaseSensitive(j, "shape");
    if (!bad && sh) {
        bad = !cJSON_IsArray(sh) || cJSON_GetArraySize(sh) != 3;
        for (int a = 0; !bad && a < 3; a++) {
            const cJSON *e = cJSON_GetArrayItem(sh, a);
            bad = !cJSON_IsNumber(e) || !(e->valuedouble >= 1 && e->valuedouble <= 256) ||
                  e->valuedouble != floor(e->valuedouble);
            if (!bad)
                shape[a] = e->valuedouble;
        }
        if (bad)
            snprintf(msg, sizeof msg, "shape: needs [NX, NY, NZ], whole numbers from 1 to 256");
    }
    cJSON_Delete(j);
    if (bad) {
        rsv__respond_error(r, 400, "%s", msg);
        return;
    }
    rsv__cached_field *cf = field_or_error(s, &v, r);
    if (!cf)
        return;
    double lo[3], hi[3];
    rsv_dataset_bounds(cf->filtered ? cf->filtered : s->dataset, lo, hi);
    for (int a = 0; a < 3; a++)
        gp.shape[a] = (int64_t)shape[a];
    rsv_grid_params_fit(&gp, lo, hi, v.key.radius);
    uint8_t *npy = NULL;
    size_t len = 0;
    pthread_mutex_lock(&s->slice_lock); /* (writes the shared field's error and counters) */
    const rsv_status st = rsv_field_grid_npy(cf->field, &gp, &npy, &len);
    char why[RSV__ERROR_SIZE];
    snprintf(why, sizeof why, "%s", rsv_field_error(cf->field));
    pthread_mutex_unlock(&s->slice_lock);
    if (st == RSV_OK) {
        r->status = 200;
        r->content_type = "application/octet-stream";
        r->body = npy;
        r->length = len;
    } else {
        rsv__respond_error(r, rsv__http_status(st), "%s", why);
    }
    rsv__field_release(s, cf);
}

/* POST /api/profile: the field of a view along a line (rsv profile): {s, value, neighbours},
 * value null where no sample lies within r. Body: view, from, to ([3 numbers]), n (2 to
 * 4096; 256). */
void rsv__handle_profile(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    cJSON *j = rsv__parse_body(q, r);
    if (!j)
        return;
    char msg[400] = "";
    rsv__view v;
    double from[3], to[3], n = 256, ub[9];
    int hkl = 0;
    const int bad = rsv__parse_view(s, cJSON_GetObjectItemCaseSensitive(j, "view"), &v, msg,
                                    sizeof msg) ||
                    rsv__get_vec3(j, "from", 1, from, msg, sizeof msg) ||
                    rsv__get_vec3(j, "to", 1, to, msg, sizeof msg) ||
                    rsv__get_number(j, "n", 2, 4096, 0, &n, msg, sizeof msg) ||
                    rsv__get_lattice(j, &hkl, ub, msg, sizeof msg);
    cJSON_Delete(j);
    if (bad) {
        rsv__respond_error(r, 400, "%s", msg);
        return;
    }
    if (from[0] == to[0] && from[1] == to[1] && from[2] == to[2]) {
        rsv__respond_error(r, 400, "'from' and 'to' are the same point: the line has no length");
        return;
    }
    if (hkl) { /* the ends given in h, k, l */
        double h[3];
        memcpy(h, from, sizeof h);
        rsv_hkl_to_q(ub, h, from);
        memcpy(h, to, sizeof h);
        rsv_hkl_to_q(ub, h, to);
    }
    rsv__cached_field *cf = field_or_error(s, &v, r);
    if (!cf)
        return;
    const int count = (int)n;
    double *sv = malloc((size_t)count * sizeof *sv), *val = malloc((size_t)count * sizeof *val);
    uint32_t *nb = malloc((size_t)count * sizeof *nb);
    rsv_status st = RSV_ERR_NOMEM;
    char why[RSV__ERROR_SIZE] = "out of memory for the profile";
    if (sv && val && nb) {
        pthread_mutex_lock(&s->slice_lock); /* (writes the shared field's error and counters) */
        st = rsv_field_profile(cf->field, from, to, count, sv, val, nb);
        if (st != RSV_OK)
            snprintf(why, sizeof why, "%s", rsv_field_error(cf->field));
        pthread_mutex_unlock(&s->slice_lock);
    }
    if (st == RSV_OK) {
        cJSON *out = cJSON_CreateObject();
        cJSON_AddItemToObject(out, "s", cJSON_CreateDoubleArray(sv, count));
        cJSON *vals = cJSON_AddArrayToObject(out, "value");
        cJSON *cnt = cJSON_AddArrayToObject(out, "neighbours");
        for (int i = 0; i < count; i++) {
            cJSON_AddItemToArray(vals, nb[i] ? cJSON_CreateNumber(val[i]) : cJSON_CreateNull());
            cJSON_AddItemToArray(cnt, cJSON_CreateNumber(nb[i]));
        }
        rsv__respond_json(r, 200, out);
    } else {
        rsv__respond_error(r, rsv__http_status(st), "%s", why);
    }
    free(sv);
    free(val);
    free(nb);
    rsv__field_release(s, cf);
}
