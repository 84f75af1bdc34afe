/* view_file.c — `--view FILE`: a saved view's settings (docs/api.md's view object, as the
 * PNGs' rsv:view chunk and the viewer's "save view" hold it). */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "options.h"
#include "view_file.h"

#define VIEW_TEXT_MAX ((size_t)16 << 20)

/* The file's text: the PNG's chunk, or the whole file (a JSON view). NULL after printing. */
static char *read_view_text(const char *cmd, const char *path, int *rc)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "rsv %s: --view %s: cannot read: %s\n", cmd, path, strerror(errno));
        *rc = 1;
        return NULL;
    }
    unsigned char head[8] = {0};
    const size_t got = fread(head, 1, sizeof head, f);
    if (got == 8 && memcmp(head, "\x89PNG\r\n\x1a\n", 8) == 0) {
        fclose(f);
        char *text, why[600];
        rsv_status st = rsv_png_read_text(path, "rsv:view", &text, why, sizeof why);
        if (st != RSV_OK) {
            fprintf(stderr, "rsv %s: --view %s%s\n", cmd, why,
                    strstr(why, "has no") ? " (only PNGs that rsv render, movie or the viewer "
                                            "wrote carry their view)"
                                          : "");
            *rc = st == RSV_ERR_FORMAT ? EXIT_USAGE : 1;
            return NULL;
        }
        return text;
    }
    rewind(f);
    char *text = malloc(VIEW_TEXT_MAX + 1);
    size_t n = text ? fread(text, 1, VIEW_TEXT_MAX + 1, f) : 0;
    const int failed = ferror(f);
    fclose(f);
    if (!text || failed || n > VIEW_TEXT_MAX) {
        fprintf(stderr, "rsv %s: --view %s: %s\n", cmd, path,
                !text    ? "out of memory"
                : failed ? "a read error"
                         : "over 16 MB: not a view");
        free(text);
        *rc = 1;
        return NULL;
    }
    text[n] = '\0';
    if (memchr(text, '\0', n)) {
        fprintf(stderr, "rsv %s: --view %s: neither a PNG nor a JSON view (binary data)\n", cmd,
                path);
        free(text);
        *rc = EXIT_USAGE;
        return NULL;
    }
    return text;
}

typedef struct view_reader {
    const char *cmd, *path;
    const cJSON *root;
    int bad;
} view_reader;

static int fail(view_reader *v, const char *key, const char *what)
{
    if (!v->bad)
        fprintf(stderr, "rsv %s: --view %s: \"%s\": %s\n", v->cmd, v->path, key, what);
    v->bad = 1;
    return 0;
}

/* Member `key` as a number in [lo, hi] into *out; 1 if present and valid. */
static int get_number(view_reader *v, const char *key, double lo, double hi, double *out)
{
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(v->root, key);
    if (!m)
        return 0;
    if (!cJSON_IsNumber(m) || !isfinite(m->valuedouble))
        return fail(v, key, "is not a number");
    if (!(m->valuedouble >= lo && m->valuedouble <= hi)) {
        char why[128];
        snprintf(why, sizeof why, "%g is outside [%g, %g]", m->valuedouble, lo, hi);
        return fail(v, key, why);
    }
    *out = m->valuedouble;
    return 1;
}

/* Member `key` as an array of n finite numbers; 1 if present and valid. */
static int get_array(view_reader *v, const char *key, int n, double *out)
{
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(v->root, key);
    if (!m)
        return 0;
    char why[64];
    snprintf(why, sizeof why, "is not an array of %d numbers", n);
    if (!cJSON_IsArray(m) || cJSON_GetArraySize(m) != n)
        return fail(v, key, why);
    int k = 0;
    for (const cJSON *e = m->child; e; e = e->next, k++) {
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble))
            return fail(v, key, why);
        out[k] = e->valuedouble;
    }
    return 1;
}

static const char *get_string(view_reader *v, const char *key)
{
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(v->root, key);
    if (!m)
        return NULL;
    if (!cJSON_IsString(m)) {
        fail(v, key, "is not a string");
        return NULL;
    }
    return m->valuestring;
}

/* A choice among names (NULL-terminated); -1 if absent or bad. */
static int get_choice(view_reader *v, const char *key, const char *const *names)
{
    const char *s = get_string(v, key);
    if (!s)
        return -1;
    for (int i = 0; names[i]; i++)
        if (strcmp(s, names[i]) == 0)
            return i;
    char why[160];
    snprintf(why, sizeof why, "'%.60s' is not one of the choices (see --help)", s);
    fail(v, key, why);
    return -1;
}

static void read_tf(view_reader *v, render_options *ro)
{
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(v->root, "tf");
    if (!m)
        return;
    const int n = cJSON_GetArraySize(m);
    if (cJSON_IsArray(m) && n > RSV_TF_MAX_POINTS) { /* said, never cut to the cap */
        char why[96];
        snprintf(why, sizeof why, "has %d points, over the cap of %d", n, RSV_TF_MAX_POINTS);
        fail(v, "tf", why);
        return;
    }
    if (!cJSON_IsArray(m) || n < 1) {
        fail(v, "tf", "is not a list of 1 to 1024 [x, r, g, b, a] points");
        return;
    }
    int k = 0;
    for (const cJSON *p = m->child; p; p = p->next, k++) {
        double row[5];
        int ok = cJSON_IsArray(p) && cJSON_GetArraySize(p) == 5;
        int c = 0;
        for (const cJSON *e = ok ? p->child : NULL; e; e = e->next, c++)
            ok &= cJSON_IsNumber(e) && isfinite(e->valuedouble) && (row[c] = e->valuedouble, 1);
        ok = ok && row[0] >= 0 && row[0] <= 1 && (k == 0 || row[0] > ro->view_tf_x[k - 1]);
        for (c = 1; ok && c < 5; c++)
            ok = row[c] >= 0 && row[c] <= 255;
        if (!ok) {
            char why[160];
            snprintf(why, sizeof why,
                     "point %d is not [x, r, g, b, a] with x in [0, 1] above the "
                     "last point's and channels 0-255",
                     k + 1);
            fail(v, "tf", why);
            return;
        }
        ro->view_tf_x[k] = row[0];
        for (c = 0; c < 4; c++)
            ro->view_tf_rgba[k][c] = row[c + 1] / 255;
    }
    ro->view_tf_n = n;
}

static void read_field(view_reader *v, field_options *fo)
{
    rsv_settings *s = &fo->s;
    rsv_field_params *fp = &s->field;
    if (get_number(v, "radius", 1e-300, 1e300, &fp->radius))
        s->radius_set = 1;
    if (get_number(v, "threshold", -1e300, 1e300, &s->load.threshold))
        s->threshold_set = 1;
    const char *interp = get_string(v, "interp");
    if (interp) {
        char why[160];
        if (rsv_interp_parse(fp, interp, why, sizeof why) != RSV_OK)
            fail(v, "interp", why);
    }
    get_number(v, "variogram_radius", 0, 1e300, &fp->variogram_radius);
    double k;
    if (get_number(v, "kriging_max", 1, RSV_KRIGING_MAX, &k))
        fp->kriging_max = (int)k;
    get_array(v, "aniso", 9, fp->aniso);
    static const char *const indexes[] = {"grid", "octree", NULL}, *const nb[] = {"radius", "leaf",
                                                                                  NULL};
    const int ix = get_choice(v, "index", indexes), leaf = get_choice(v, "neighbours", nb);
    if (ix >= 0)
        fp->index = ix ? RSV_INDEX_OCTREE : RSV_INDEX_GRID;
    if (leaf >= 0)
        fp->leaf_mode = leaf;
    const cJSON *med = cJSON_GetObjectItemCaseSensitive(v->root, "median");
    if (cJSON_IsObject(med)) {
        const cJSON *r = cJSON_GetObjectItemCaseSensitive(med, "radius");
        const cJSON *sg = cJSON_GetObjectItemCaseSensitive(med, "sigma");
        if (!cJSON_IsNumber(r) || !(r->valuedouble >= 0) || !cJSON_IsNumber(sg) ||
            !(sg->valuedouble >= 0))
            fail(v, "median", "is not {\"radius\": R >= 0, \"sigma\": S >= 0}");
        else {
            s->median = 1;
            s->median_radius = r->valuedouble;
            s->median_sigma = sg->valuedouble;
        }
    } else if (med && !cJSON_IsFalse(med) && !cJSON_IsNull(med)) {
        fail(v, "median", "is not an object or false");
    }
}

static void read_render(view_reader *v, field_options *fo, render_options *ro)
{
    rsv_settings *s = &fo->s;
    rsv_render_params *p = &s->render;
    double w = 0, h = 0, f[3];
    int hw = get_number(v, "width", 1, RSV_MAX_IMAGE_SIDE, &w);
    int hh = get_number(v, "height", 1, RSV_MAX_IMAGE_SIDE, &h);
    if (!hw && !hh && get_number(v, "size", 1, RSV_MAX_IMAGE_SIDE, &w)) { /* an older viewer's */
        h = w;
        hw = hh = 1;
    }
    if (hw || hh) {
        if (w != floor(w) || h != floor(h))
            fail(v, hw ? "width" : "height", "is not a whole number of pixels");
        if (hw)
            p->width = (int)w;
        if (hh)
            p->height = (int)h;
        s->resolution_set = 1;
    }
    if (get_array(v, "eye", 3, p->eye))
        s->eye_set = 1;
    if (get_array(v, "forward", 3, f)) {
        if (f[0] == 0 && f[1] == 0 && f[2] == 0)
            fail(v, "forward", "is zero: the camera looks nowhere");
        memcpy(p->forward, f, sizeof f);
        s->forward_set = 1;
    }
    double fov;
    if (get_number(v, "fov", 1e-9, 180 - 1e-9, &fov))
        p->fov_deg = fov;
    get_number(v, "step", 1e-300, 1e300, &p->step);
    const char *const *modes = rsv_render_mode_names(), *const *skips = rsv_skip_method_names();
    const int mode = get_choice(v, "mode", modes), skip = get_choice(v, "skip", skips);
    if (mode >= 0)
        p->mode = (rsv_render_mode)mode;
    if (skip >= 0)
        p->skip = (rsv_skip_method)skip;
    get_number(v, "step_factor", 1, 1e6, &p->step_factor);
    get_number(v, "step_limit", 1, 1e6, &p->step_limit);
    get_number(v, "opacity_threshold", 1e-9, 1, &p->opacity_threshold);
    double bg[3];
    if (get_array(v, "background", 3, bg)) {
        for (int c = 0; c < 3; c++)
            if (!(bg[c] >= 0 && bg[c] <= 1))
                fail(v, "background", "channels must be in [0, 1]");
        memcpy(p->background, bg, sizeof bg);
    }
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(v->root, "transparent");
    if (t && !cJSON_IsBool(t))
        fail(v, "transparent", "is not true or false");
    else if (t)
        p->transparent = cJSON_IsTrue(t);
    double range[3];
    if (get_array(v, "tf_range", 3, range)) {
        if (!(range[0] >= 0 && range[0] < range[1] && range[2] >= 1 && range[2] <= 1e6))
            fail(v, "tf_range", "is not [LO, HI, STEPS] with 0 <= LO < HI and 1 <= STEPS <= 1e6");
        memcpy(ro->view_tf_range, range, sizeof range);
        ro->view_tf_range_set = 1;
    }
    const char *cmap = get_string(v, "colormap");
    if (cmap)
        snprintf(ro->view_colormap, sizeof ro->view_colormap, "%s", cmap);
    get_number(v, "intensity_max", -1e300, 1e300, &ro->view_i_max);
    read_tf(v, ro);
}

int view_file_apply(const char *cmd, const char *path, field_options *fo, render_options *ro)
{
    int rc = 0;
    char *text = read_view_text(cmd, path, &rc);
    if (!text)
        return rc;
    const char *where = NULL;
    cJSON *root = cJSON_ParseWithOpts(text, &where, 0);
    const char *rest = root && where ? where + strspn(where, " \t\r") : "";
    if (root && *rest && !(rest[0] == '\n' && rest[1 + strspn(rest + 1, " \t\r\n")] == '{')) {
        cJSON_Delete(root); /* one view; or a movie's views, a line each: the first */
        root = NULL;
        where = rest;
    }
    if (!cJSON_IsObject(root)) {
        const long at = root || !where ? -1 : (long)(where - text);
        if (at >= 0)
            fprintf(stderr, "rsv %s: --view %s: not a JSON view object (bad JSON at byte %ld)\n",
                    cmd, path, at);
        else
            fprintf(stderr, "rsv %s: --view %s: not a JSON view object\n", cmd, path);
        cJSON_Delete(root);
        free(text);
        return EXIT_USAGE;
    }
    view_reader v = {cmd, path, root, 0};
    read_field(&v, fo);
    read_render(&v, fo, ro);
    cJSON_Delete(root);
    free(text);
    if (v.bad)
        return EXIT_USAGE;
    if (fo->s.eye_set && fo->s.forward_set)
        fo->s.render.camera_set = 1;
    return 0;
}
