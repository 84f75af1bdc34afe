/* config.c — settings and the legacy config.txt (conventions §7). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "rsv.h"
#include "settings.h"

void rsv_settings_init(rsv_settings *s)
{
    memset(s, 0, sizeof *s);
    rsv_load_options_init(&s->load);
    rsv_field_params_init(&s->field);
    rsv_render_params_init(&s->render);
    s->median_sigma = 15;
}

typedef enum key_kind {
    K_DOUBLE,
    K_POSITIVE,
    K_INT,
    K_BOOL,
    K_VEC3,
    K_VEC9,
    K_RESOLUTION,
    K_FOLDER,
    K_INTERP,
    K_STRUCTURE,
    K_NEIGHBOURS,
    K_SIZE
} key_kind;

typedef struct config_key {
    const char *name;
    key_kind kind;
} config_key;

static const config_key keys[] = {
    {"DEFAULT_FOLDER", K_FOLDER},
    {"INTERPOLATION_RADIUS", K_POSITIVE},
    {"RESOLUTION", K_RESOLUTION},
    {"INTERPOLATION_MODE", K_INTERP},
    {"NEIGHBOUR_MODE", K_NEIGHBOURS},
    {"STEP_SIZE", K_POSITIVE},
    {"ANISO_MATRIX", K_VEC9},
    {"EYE_INITIAL", K_VEC3},
    {"FORWARD_INITIAL", K_VEC3},
    {"GRID_BASE", K_VEC3},
    {"GRID_SPACING", K_POSITIVE},
    {"VERBOSE", K_INT},
    {"FILTERING_THRESHOLD", K_DOUBLE},
    {"MEDIAN_FILTERING", K_BOOL},
    {"NUM_THREADS", K_INT},
    {"COLOR_BANDS", K_INT},
    {"DATA_STRUCTURE", K_STRUCTURE},
    {"STEP_FACTOR", K_DOUBLE},
    {"STEP_LIMIT", K_DOUBLE},
    {"OPACITY_THRESHOLD", K_DOUBLE},
    {"THRESHOLD_MEDIAN_FILTER", K_DOUBLE},
    {"VARIOGRAM_RADIUS", K_POSITIVE},
    {"BATCH_SIZE", K_SIZE},
    {"MEDIAN_RADIUS", K_POSITIVE},
};

const char *rsv_config_keys(void)
{
    static char all[1024];
    if (!all[0])
        for (size_t i = 0; i < sizeof keys / sizeof *keys; i++) {
            strcat(all, keys[i].name);
            if (i + 1 < sizeof keys / sizeof *keys)
                strcat(all, " ");
        }
    return all;
}

/* Edit distance, ignoring case, for "did you mean". */
static int distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > 63 || lb > 63)
        return 99;
    int row[64];
    for (size_t j = 0; j <= lb; j++)
        row[j] = (int)j;
    for (size_t i = 1; i <= la; i++) {
        int diag = row[0];
        row[0] = (int)i;
        for (size_t j = 1; j <= lb; j++) {
            int up = row[j];
            int cost = toupper((unsigned char)a[i - 1]) != toupper((unsigned char)b[j - 1]);
            int best = diag + cost;
            if (row[j] + 1 < best)
                best = row[j] + 1;
            if (row[j - 1] + 1 < best)
                best = row[j - 1] + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[lb];
}

static const char *nearest_key(const char *name)
{
    const char *best = keys[0].name;
    int best_d = 1 << 30;
    for (size_t i = 0; i < sizeof keys / sizeof *keys; i++) {
        int d = distance(name, keys[i].name);
        if (d < best_d) {
            best_d = d;
            best = keys[i].name;
        }
    }
    return best;
}

/* Parses exactly n numbers separated by spaces or commas. */
static int parse_numbers(const char *text, double *out, int n)
{
    const char *p = text;
    for (int i = 0; i < n; i++) {
        while (isspace((unsigned char)*p) || *p == ',')
            p++;
        char *end;
        errno = 0;
        out[i] = strtod(p, &end);
        if (end == p || errno == ERANGE || !isfinite(out[i]))
            return 0;
        p = end;
    }
    while (isspace((unsigned char)*p))
        p++;
    return *p == '\0';
}

static int parse_resolution(const char *text, int *w, int *h)
{
    char *end;
    long a = strtol(text, &end, 10);
    if (end == text)
        return 0;
    while (isspace((unsigned char)*end))
        end++;
    if (*end == '\0') {
        if (a < 1 || a > RSV_MAX_IMAGE_SIDE)
            return 0; /* the settings keep their size */
        *w = *h = (int)a;
        return 1;
    }
    if (*end != 'x' && *end != 'X' && !isdigit((unsigned char)*end))
        return 0;
    const char *rest = (*end == 'x' || *end == 'X') ? end + 1 : end;
    long b = strtol(rest, &end, 10);
    while (isspace((unsigned char)*end))
        end++;
    if (end == rest || *end != '\0' || a < 1 || b < 1 || a > RSV_MAX_IMAGE_SIDE ||
        b > RSV_MAX_IMAGE_SIDE)
        return 0;
    *w = (int)a;
    *h = (int)b;
    return 1;
}

/* Applies one key; returns NULL or what is wrong with the value. */
static const char *apply(rsv_settings *s, const config_key *k, const char *value)
{
    double v[9];
    const char *name = k->name;
    switch (k->kind) {
    case K_FOLDER:
        if (strlen(value) >= sizeof s->default_folder)
            return "the path is too long";
        strcpy(s->default_folder, value);
        return NULL;
    case K_RESOLUTION:
        if (!parse_resolution(value, &s->render.width, &s->render.height))
            return "expected N or WxH with sides 1 to 16384";
        s->resolution_set = 1;
        return NULL;
    case K_VEC3:
        if (!parse_numbers(value, v, 3))
            return "expected 3 numbers";
        if (strcmp(name, "EYE_INITIAL") == 0) {
            memcpy(s->render.eye, v, 3 * sizeof *v);
            s->eye_set = 1;
        } else if (strcmp(name, "FORWARD_INITIAL") == 0) {
            memcpy(s->render.forward, v, 3 * sizeof *v);
            s->forward_set = 1;
        } else {
            memcpy(s->grid_base, v, 3 * sizeof *v);
            s->grid_base_set = 1;
        }
        s->render.camera_set = s->eye_set && s->forward_set;
        return NULL;
    case K_VEC9:
        if (!parse_numbers(value, v, 9))
            return "expected 9 numbers (a11 a12 ... a33)";
        memcpy(s->field.aniso, v, 9 * sizeof *v);
        return NULL;
    default: break;
    }
    if (!parse_numbers(value, v, 1))
        return "not a number";
    const double x = v[0];
    const int whole = x == floor(x) && fabs(x) < 2e9;
    switch (k->kind) {
    case K_POSITIVE:
        if (!(x > 0))
            return "must be greater than 0";
        if (strcmp(name, "INTERPOLATION_RADIUS") == 0) {
            s->field.radius = x;
            s->radius_set = 1;
        } else if (strcmp(name, "STEP_SIZE") == 0)
            s->render.step = x;
        else if (strcmp(name, "GRID_SPACING") == 0)
            s->grid_spacing = x;
        else if (strcmp(name, "VARIOGRAM_RADIUS") == 0)
            s->field.variogram_radius = x;
        else
            s->median_radius = x;
        return NULL;
    case K_DOUBLE:
        if (strcmp(name, "FILTERING_THRESHOLD") == 0) {
            s->load.threshold = x;
            s->threshold_set = 1;
        } else if (strcmp(name, "STEP_FACTOR") == 0) {
            if (x < 1)
                return "must be at least 1";
            s->render.step_factor = x;
        } else if (strcmp(name, "STEP_LIMIT") == 0) {
            if (x < 1)
                return "must be at least 1";
            s->render.step_limit = x;
        } else if (strcmp(name, "OPACITY_THRESHOLD") == 0) {
            if (!(x > 0 && x <= 1))
                return "must be in (0, 1]";
            s->render.opacity_threshold = x;
        } else {
            if (x < 0)
                return "must be at least 0";
            s->median_sigma = x;
        }
        return NULL;
    case K_INT:
        if (!whole)
            return "not a whole number";
        if (strcmp(name, "VERBOSE") == 0)
            s->verbose = (int)x;
        else if (strcmp(name, "NUM_THREADS") == 0) {
            if (x < 0 || x > 4096)
                return "must be 0 (all cores) to 4096";
            s->field.threads = s->render.threads = (int)x;
        } else {
            if (x < 0 || x > RSV_TF_MAX_POINTS)
                return "must be 0 to 1024";
            s->color_bands = (int)x;
        }
        return NULL;
    case K_SIZE:
        if (x != floor(x) || x < 1 || x > 17179869184.0)
            return "must be a whole number from 1 to 17179869184";
        s->load.batch_size = (size_t)x;
        return NULL;
    case K_BOOL:
        if (x != 0 && x != 1)
            return "must be 0 or 1";
        s->median = (int)x;
        return NULL;
    case K_INTERP:
        if (x == 0)
            s->field.method = RSV_INTERP_KRIGING;
        else if (x == 1 || x == 2) {
            s->field.method = RSV_INTERP_IDW;
            s->field.power = x;
        } else
            return "must be 0 (kriging), 1 (IDW p=1) or 2 (IDW p=2)";
        return NULL;
    case K_STRUCTURE:
        if (x != 0 && x != 1)
            return "must be 0 (octree) or 1 (grid)";
        s->field.index = x == 0 ? RSV_INDEX_OCTREE : RSV_INDEX_GRID;
        return NULL;
    case K_NEIGHBOURS:
        if (x != 0 && x != 1)
            return "must be 0 (octree leaf) or 1 (within the radius)";
        s->field.leaf_mode = x == 0;
        return NULL;
    default: return "unsupported key";
    }
}

static char *trim(char *p)
{
    while (isspace((unsigned char)*p))
        p++;
    size_t n = strlen(p);
    while (n && isspace((unsigned char)p[n - 1]))
        p[--n] = '\0';
    return p;
}

rsv_status rsv__settings_read_stream(rsv_settings *s, FILE *f, const char *path, char *error,
                                     size_t size)
{
#define FAIL(status, ...)                                                                          \
    do {                                                                                           \
        if (error && size)                                                                         \
            snprintf(error, size, __VA_ARGS__);                                                    \
        return status;                                                                             \
    } while (0)
    char line[4096];
    size_t line_no = 0;
    while (fgets(line, sizeof line, f)) {
        line_no++;
        if (!strchr(line, '\n') && !feof(f))
            FAIL(RSV_ERR_FORMAT, "%s: line %zu: longer than %zu characters", path, line_no,
                 sizeof line - 2);
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        char *text = trim(line);
        if (!*text)
            continue;
        char *eq = strchr(text, '=');
        if (!eq)
            FAIL(RSV_ERR_FORMAT, "%s: line %zu: expected NAME=value, got '%.40s'", path, line_no,
                 text);
        *eq = '\0';
        char *name = trim(text), *value = trim(eq + 1);
        const config_key *k = NULL;
        for (size_t i = 0; i < sizeof keys / sizeof *keys && !k; i++)
            if (strcasecmp(name, keys[i].name) == 0)
                k = &keys[i];
        if (!k)
            FAIL(RSV_ERR_FORMAT, "%s: line %zu: unknown key %s (did you mean %s?)", path, line_no,
                 name, nearest_key(name));
        if (!*value)
            FAIL(RSV_ERR_FORMAT, "%s: line %zu: %s has no value", path, line_no, k->name);
        const char *why = apply(s, k, value);
        if (why)
            FAIL(RSV_ERR_FORMAT, "%s: line %zu: %s = '%.40s': %s", path, line_no, k->name, value,
                 why);
    }
    return RSV_OK;
#undef FAIL
}

rsv_status rsv_settings_read_config(rsv_settings *s, const char *path, char *error, size_t size)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        if (error && size)
            snprintf(error, size, "%s: cannot open: %s", path, strerror(errno));
        return RSV_ERR_IO;
    }
    rsv_status st = rsv__settings_read_stream(s, f, path, error, size);
    fclose(f);
    return st;
}

rsv_status rsv_settings_parse_config(rsv_settings *s, const char *text, size_t length,
                                     const char *name, char *error, size_t size)
{
    if (!name)
        name = "config.txt";
    FILE *f = length ? fmemopen((void *)text, length, "r") : NULL;
    if (length && !f) {
        if (error && size)
            snprintf(error, size, "%s: cannot read the text: %s", name, strerror(errno));
        return RSV_ERR_NOMEM;
    }
    if (!f) /* empty: no line, nothing set */
        return RSV_OK;
    rsv_status st = rsv__settings_read_stream(s, f, name, error, size);
    fclose(f);
    return st;
}
