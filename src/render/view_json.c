/* view_json.c — a render's view as JSON (the `rsv:view` chunk of the PNGs RSV writes): the
 * viewer's view object of docs/api.md, with every setting that shapes the image. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "renderer.h"
#include "view_json.h"

/* A number that reads back as the same double (cJSON's own printing rounds to 15 digits
 * where that compares equal within an epsilon, which moves the camera by an ulp). */
static cJSON *exact(double v)
{
    char text[40];
    if (!isfinite(v))
        return cJSON_CreateNull();                  /* JSON has no NaN or infinity */
    for (int digits = 15; digits <= 17; digits++) { /* the shortest that reads back the same */
        snprintf(text, sizeof text, "%.*g", digits, v);
        if (strtod(text, NULL) == v)
            break;
    }
    return cJSON_CreateRaw(text);
}

static void add_num(cJSON *o, const char *key, double v)
{
    cJSON_AddItemToObject(o, key, exact(v));
}

static cJSON *exact_array(const double *v, int n)
{
    cJSON *a = cJSON_CreateArray();
    for (int k = 0; a && k < n; k++)
        cJSON_AddItemToArray(a, exact(v[k]));
    return a;
}

/* A deep copy of m whose numbers print exactly. */
static cJSON *exact_copy(const cJSON *m)
{
    if (cJSON_IsNumber(m))
        return exact(m->valuedouble);
    if (!cJSON_IsArray(m) && !cJSON_IsObject(m))
        return cJSON_Duplicate(m, 1);
    cJSON *c = cJSON_IsArray(m) ? cJSON_CreateArray() : cJSON_CreateObject();
    for (const cJSON *e = m->child; c && e; e = e->next) {
        if (cJSON_IsArray(m))
            cJSON_AddItemToArray(c, exact_copy(e));
        else
            cJSON_AddItemToObject(c, e->string, exact_copy(e));
    }
    return c;
}

static void add_vec(cJSON *o, const char *key, const double *v, int n)
{
    cJSON_AddItemToObject(o, key, exact_array(v, n));
}

static void add_interp(cJSON *o, const rsv_field_params *p)
{
    char name[40];
    rsv_interp_format(p, name, sizeof name);
    cJSON_AddStringToObject(o, "interp", name);
    if (p->method == RSV_INTERP_KRIGING) {
        add_num(o, "variogram_radius", p->variogram_radius);
        cJSON_AddNumberToObject(o, "kriging_max", p->kriging_max);
    }
}

char *rsv__view_json(const rsv_renderer *r, const int offset[2], const int figure[2],
                     const cJSON *annotation)
{
    if (!r->ready)
        return NULL;
    const char *const *modes = rsv_render_mode_names(), *const *skips = rsv_skip_method_names();
    const rsv_field_params *fp = &r->field->params;
    cJSON *o = cJSON_CreateObject();
    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "rsv_version", RSV_VERSION_STRING);
    add_vec(o, "eye", r->eye, 3);
    add_vec(o, "forward", r->forward_given, 3);
    add_num(o, "fov", r->p.fov_deg);
    cJSON_AddNumberToObject(o, "width", r->p.width);
    cJSON_AddNumberToObject(o, "height", r->p.height);
    if (offset) { /* the rendered view inside an annotated figure */
        const double off[2] = {offset[0], offset[1]}, fig[2] = {figure[0], figure[1]};
        add_vec(o, "offset", off, 2);
        add_vec(o, "figure", fig, 2);
    }
    if (annotation)
        cJSON_AddItemToObject(o, "annotation", cJSON_Duplicate(annotation, 1));
    add_num(o, "radius", fp->radius);
    add_num(o, "step", r->step);
    add_interp(o, fp);
    add_vec(o, "aniso", fp->aniso, 9);
    cJSON_AddStringToObject(o, "index", fp->index == RSV_INDEX_OCTREE ? "octree" : "grid");
    cJSON_AddStringToObject(o, "neighbours", fp->leaf_mode ? "leaf" : "radius");
    cJSON_AddStringToObject(o, "mode", modes[r->p.mode]);
    cJSON_AddStringToObject(o, "skip", skips[r->p.skip]);
    if (r->p.skip == RSV_SKIP_LEGACY) {
        add_num(o, "step_factor", r->p.step_factor);
        add_num(o, "step_limit", r->p.step_limit);
    }
    add_num(o, "opacity_threshold", r->p.opacity_threshold);
    add_vec(o, "background", r->p.background, 3);
    cJSON_AddBoolToObject(o, "transparent", r->p.transparent);
    cJSON *tf = cJSON_AddArrayToObject(o, "tf");
    for (int k = 0; tf && k < r->tf->n; k++) {
        const double row[5] = {r->tf->x[k], 255 * r->tf->rgba[k][0], 255 * r->tf->rgba[k][1],
                               255 * r->tf->rgba[k][2], 255 * r->tf->rgba[k][3]};
        cJSON_AddItemToArray(tf, exact_array(row, 5));
    }
    add_num(o, "intensity_max", r->field->i_max);
    cJSON_AddStringToObject(o, "units", r->field->units);
    if (r->view_note) { /* the caller's members: the threshold, the colormap's range, ... */
        cJSON *note = cJSON_Parse(r->view_note);
        for (cJSON *m = note ? note->child : NULL; m; m = m->next) {
            cJSON_DeleteItemFromObject(o, m->string);
            cJSON_AddItemToObject(o, m->string, exact_copy(m));
        }
        cJSON_Delete(note);
    }
    char *text = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    return text;
}

char *rsv_renderer_view(const rsv_renderer *r)
{
    char *text = rsv__view_json(r, NULL, NULL, NULL);
    if (!text)
        return NULL;
    char *out = malloc(strlen(text) + 1); /* the caller frees it with free() */
    if (out)
        strcpy(out, text);
    cJSON_free(text);
    return out;
}

rsv_status rsv_renderer_set_view_note(rsv_renderer *r, const char *json)
{
    rsv__error_clear(&r->err);
    if (json) {
        cJSON *note = cJSON_Parse(json);
        const int object = cJSON_IsObject(note);
        cJSON_Delete(note);
        RSV__FAIL_IF(!object, &r->err, RSV_ERR_ARGUMENT, "the view note is not a JSON object");
    }
    char *copy = json ? strdup(json) : NULL;
    RSV__FAIL_IF(json && !copy, &r->err, RSV_ERR_NOMEM, "out of memory for the view note");
    free(r->view_note);
    r->view_note = copy;
    return RSV_OK;
}

rsv_status rsv_renderer_note_inputs(rsv_renderer *r, const rsv_dataset *ds,
                                    const struct rsv_settings *s, const char *colormap,
                                    const double tf_range[3])
{
    cJSON *o = cJSON_CreateObject();
    RSV__FAIL_IF(!o, &r->err, RSV_ERR_NOMEM, "out of memory for the view note");
    add_num(o, "threshold", s->load.threshold);
    if (s->median) {
        cJSON *m = cJSON_AddObjectToObject(o, "median");
        add_num(m, "radius", s->median_radius);
        add_num(m, "sigma", s->median_sigma);
    }
    if (colormap) {
        cJSON_AddStringToObject(o, "colormap", colormap);
        add_vec(o, "tf_range", tf_range, 3);
    }
    cJSON_AddStringToObject(o, "input", rsv_dataset_source(ds));
    char *text = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    RSV__FAIL_IF(!text, &r->err, RSV_ERR_NOMEM, "out of memory for the view note");
    rsv_status st = rsv_renderer_set_view_note(r, text);
    cJSON_free(text);
    return st;
}
