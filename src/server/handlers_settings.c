/* handlers_settings.c — the legacy files both ways: uploaded config.txt and color.txt text
 * read into view fields by the library's own parsers (POST /api/settings/parse), and a view
 * written out as those files (POST /api/settings/export). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "handlers.h"

/* config.txt + color.txt text -> view fields, through the library's own parsers. */
void rsv__handle_settings_parse(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    cJSON *j = rsv__parse_body(q, r);
    if (!j)
        return;
    const cJSON *config = cJSON_GetObjectItemCaseSensitive(j, "config");
    const cJSON *color = cJSON_GetObjectItemCaseSensitive(j, "color");
    if ((config && !cJSON_IsString(config)) || (color && !cJSON_IsString(color)) ||
        (!config && !color)) {
        cJSON_Delete(j);
        rsv__respond_error(r, 400,
                           "fields 'config' and/or 'color' must be strings (file contents)");
        return;
    }
    rsv_settings st = s->defaults;
    char why[1024] = "";
    rsv_status status = RSV_OK;
    if (config)
        status = rsv_settings_parse_config(&st, config->valuestring, strlen(config->valuestring),
                                           "config.txt", why, sizeof why);
    rsv_tf *tf = rsv_tf_create();
    if (status == RSV_OK && color && tf) {
        status = rsv_tf_parse(tf, color->valuestring, strlen(color->valuestring), "color.txt",
                              st.color_bands);
        if (status != RSV_OK)
            snprintf(why, sizeof why, "%s", rsv_tf_error(tf));
    }
    cJSON_Delete(j);
    if (status != RSV_OK || !tf) {
        rsv_tf_free(tf);
        rsv__respond_error(r, 400, "%s", why[0] ? why : "out of memory");
        return;
    }
    cJSON *v = cJSON_CreateObject();
    if (config)
        rsv__settings_view_json(v, &st, 1);
    if (color)
        cJSON_AddItemToObject(v, "tf", rsv__tf_json(tf));
    rsv_tf_free(tf);
    cJSON *out = cJSON_CreateObject();
    cJSON_AddItemToObject(out, "view", v);
    rsv__respond_json(r, 200, out);
}

#define LEGACY_BANDS 64 /* the bands of an exported legacy color.txt */

/* The legacy config.txt of a view into config[0..size); what it has no key for is said in
 * comments, not lost. */
static void config_text(const rsv__view *v, char *config, size_t size)
{
    /* INTERPOLATION_MODE: 0 kriging, 1 and 2 IDW's powers; any other power has no key */
    const int legacy_power = v->key.power == 1 || v->key.power == 2;
    char mode[96];
    if (v->key.method == RSV_INTERP_KRIGING || legacy_power)
        snprintf(mode, sizeof mode, "INTERPOLATION_MODE=%d\n",
                 v->key.method == RSV_INTERP_KRIGING ? 0 : (int)v->key.power);
    else
        snprintf(mode, sizeof mode,
                 "# interp idw:%.17g: the legacy config has no key for it (rsv render --interp "
                 "idw:%.17g)\n",
                 v->key.power, v->key.power);
    int used = snprintf(
        config, size,
        "# RSV viewer settings (legacy config.txt)\nINTERPOLATION_RADIUS=%.9g\nRESOLUTION=%dx%d\n"
        "%sSTEP_SIZE=%.9g\nEYE_INITIAL=%.9g %.9g %.9g\n"
        "FORWARD_INITIAL=%.9g %.9g %.9g\nFILTERING_THRESHOLD=%.9g\nCOLOR_BANDS=%d\n"
        "# field of view %.6g deg: the legacy config has no key for it (rsv render --fov %.6g)\n",
        v->key.radius, v->width, v->height, mode, v->step, v->eye[0], v->eye[1], v->eye[2],
        v->forward[0], v->forward[1], v->forward[2], v->key.threshold, LEGACY_BANDS, v->fov,
        v->fov);
    if (v->mode != RSV_MODE_DVR && used > 0 && (size_t)used < size)
        snprintf(config + used, size - (size_t)used,
                 "# mode %s: the legacy config has no key for it (rsv render --mode %s)\n",
                 rsv_render_mode_names()[v->mode], rsv_render_mode_names()[v->mode]);
}

/* The legacy color.txt of a view's TF, malloc'ed (NULL: out of memory): the form the 2012
 * tool reads, COLOR_BANDS lines 'r g b a' (0-255) at s = k / (n - 1), the TF sampled there;
 * its exact control points follow as comments (RSV reads both). */
static char *color_text(const rsv__view *v)
{
    const size_t size = (size_t)v->tf_n * 48 + LEGACY_BANDS * 24 + 512;
    char *color = malloc(size);
    rsv_tf *tf = rsv_tf_create();
    if (!color || !tf ||
        rsv_tf_set_points(tf, v->tf_n, v->tf_x, (const double(*)[4])v->tf_rgba) != RSV_OK) {
        free(color);
        rsv_tf_free(tf);
        return NULL;
    }
    size_t off = (size_t)
        snprintf(color, size,
                 "# legacy RSV color.txt: %d bands 'r g b a' (0-255) at evenly spaced "
                 "s = k/%d (COLOR_BANDS=%d):\n# the viewer's transfer function sampled "
                 "there. The bands cannot hold control points between them;\n# the exact "
                 "points are the '#' lines 'x r g b a' at the end (rsv render --tf takes\n"
                 "# them without the '# ').\n",
                 LEGACY_BANDS, LEGACY_BANDS - 1, LEGACY_BANDS);
    for (int k = 0; k < LEGACY_BANDS && off < size; k++) {
        double c[4];
        rsv_tf_eval(tf, (double)k / (LEGACY_BANDS - 1), c);
        off += (size_t)snprintf(color + off, size - off, "%d %d %d %d\n", (int)lround(255 * c[0]),
                                (int)lround(255 * c[1]), (int)lround(255 * c[2]),
                                (int)lround(255 * c[3]));
    }
    for (int k = 0; k < v->tf_n && off < size; k++)
        off += (size_t)snprintf(color + off, size - off, "# %.6f %.3f %.3f %.3f %.3f\n", v->tf_x[k],
                                255 * v->tf_rgba[k][0], 255 * v->tf_rgba[k][1],
                                255 * v->tf_rgba[k][2], 255 * v->tf_rgba[k][3]);
    rsv_tf_free(tf);
    return color;
}

/* View fields -> config.txt + color.txt text. */
void rsv__handle_settings_export(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    cJSON *j = rsv__parse_body(q, r);
    if (!j)
        return;
    char msg[400];
    rsv__view v;
    int bad = rsv__parse_view(s, j, &v, msg, sizeof msg);
    cJSON_Delete(j);
    if (bad) {
        rsv__respond_error(r, 400, "%s", msg);
        return;
    }
    char config[2048];
    config_text(&v, config, sizeof config);
    char *color = color_text(&v);
    if (!color) {
        rsv__respond_error(r, 500, "out of memory for the color.txt of %d points", v.tf_n);
        return;
    }
    cJSON *out = cJSON_CreateObject();
    cJSON_AddStringToObject(out, "config", config);
    cJSON_AddStringToObject(out, "color", color);
    free(color);
    rsv__respond_json(r, 200, out);
}
