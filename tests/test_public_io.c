/* test_public_io.c — the public functions a program on librsv needs to serve data without the
 * library's internals (the viewer's server is one), each against an independent computation:
 * rsv_dataset_copy against filtering the input here, rsv_png_encode decoded by libpng,
 * rsv_field_slice_png_encode against the file rsv_field_slice_png writes, the parsers of
 * config.txt and color.txt text against the same files read from disk, and the colormap
 * names against what rsv_tf_set_colormap accepts. */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "rsv.h"

enum { N = 3000 };
static double qx[N], qy[N], qz[N], in[N];
static int32_t frame[N];

static rsv_dataset *make_dataset(void)
{
    for (int i = 0; i < N; i++) {
        qx[i] = 2.0 + 0.001 * (i % 15) + 1e-5 * (i % 7);
        qy[i] = -1.0 + 0.001 * (i / 15 % 20);
        qz[i] = 0.001 * (i / 300);
        in[i] = 1 + (i * 7919 % 1000);
        frame[i] = i / 300; /* 10 frames, in order */
    }
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, N, qx, qy, qz, in, frame) == RSV_OK);
    return ds;
}

static void test_copy(const rsv_dataset *ds)
{
    const double threshold = 600.5;
    rsv_dataset *c = rsv_dataset_create(NULL);
    CHECK_MSG(rsv_dataset_copy(c, ds, threshold) == RSV_OK, "%s", rsv_dataset_error(c));
    /* the samples kept, in order, filtered here from the input */
    double origin[3], lo[3] = {INFINITY, INFINITY, INFINITY},
                      hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double imin = INFINITY, imax = -INFINITY;
    rsv_dataset_origin(ds, origin);
    const float *x, *y, *z, *v, *sx, *sy, *sz;
    rsv_dataset_columns(c, &x, &y, &z, &v);
    rsv_dataset_columns(ds, &sx, &sy, &sz, NULL);
    size_t k = 0;
    int bad = 0;
    for (size_t i = 0; i < N; i++) {
        if (!(in[i] >= threshold))
            continue;
        const double p[3] = {origin[0] + sx[i], origin[1] + sy[i], origin[2] + sz[i]};
        if (k < rsv_dataset_count(c)) {
            const double got[3] = {origin[0] + x[k], origin[1] + y[k], origin[2] + z[k]};
            for (int a = 0; a < 3; a++)
                bad += got[a] != p[a];
            bad += v[k] != (float)in[i] || rsv_dataset_frame(c, k) != frame[i];
        }
        for (int a = 0; a < 3; a++) {
            lo[a] = fmin(lo[a], p[a]);
            hi[a] = fmax(hi[a], p[a]);
        }
        imin = fmin(imin, (float)in[i]);
        imax = fmax(imax, (float)in[i]);
        k++;
    }
    CHECK_MSG(rsv_dataset_count(c) == k && bad == 0, "%zu samples (%zu wanted), %d differ",
              rsv_dataset_count(c), k, bad);
    double corigin[3], clo[3], chi[3], cmin, cmax;
    rsv_dataset_origin(c, corigin);
    rsv_dataset_bounds(c, clo, chi);
    rsv_dataset_intensity_range(c, &cmin, &cmax);
    CHECK(memcmp(corigin, origin, sizeof origin) == 0);
    for (int a = 0; a < 3; a++)
        CHECK(clo[a] == lo[a] && chi[a] == hi[a]);
    CHECK(cmin == imin && cmax == imax);
    CHECK(rsv_dataset_has_frames(c));
    CHECK(strcmp(rsv_dataset_units(c), rsv_dataset_units(ds)) == 0 &&
          strcmp(rsv_dataset_source(c), rsv_dataset_source(ds)) == 0);
    rsv_load_report rep;
    rsv_dataset_report(c, &rep);
    CHECK(rep.read == N && rep.kept == k && rep.dropped_threshold == N - k);
    /* not into a dataset that holds samples, nor with a NaN threshold */
    CHECK(rsv_dataset_copy(c, ds, 0) == RSV_ERR_ARGUMENT &&
          strstr(rsv_dataset_error(c), "already holds samples"));
    rsv_dataset_free(c);
    c = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_copy(c, ds, NAN) == RSV_ERR_ARGUMENT && strstr(rsv_dataset_error(c), "NaN"));
    CHECK(rsv_dataset_copy(c, c, 0) == RSV_ERR_ARGUMENT);
    /* nothing passes: EMPTY, the dataset still empty, and a copy after it works */
    CHECK(rsv_dataset_copy(c, ds, 1e9) == RSV_ERR_EMPTY &&
          strstr(rsv_dataset_error(c), "no sample has I >= 1e+09") && rsv_dataset_count(c) == 0);
    CHECK(rsv_dataset_copy(c, ds, -INFINITY) == RSV_OK && rsv_dataset_count(c) == N);
    rsv_dataset_free(c);
}

/* The selection behind rsv_dataset_copy and rsv_dataset_threshold on frames that come back
 * (0, 1, 0, 2, 0, ...: the frames between two runs of frame 0 are dropped, and the runs of
 * 0 join): every sample keeps its frame; and a copy of a dataset without frames has none. */
static void test_select_frames(void)
{
    enum { M = 400 };
    double x[M], y[M], z[M], v[M];
    int32_t f[M];
    for (int i = 0; i < M; i++) {
        x[i] = 0.01 * i;
        y[i] = 0.02 * (i % 9);
        z[i] = 0.03 * (i % 5);
        f[i] = i / 20 % 2 ? i / 40 + 1 : 0;   /* runs of 20: 0, 1, 0, 2, 0, 3, ... */
        v[i] = f[i] ? 1 + i % 3 : 10 + i % 7; /* the odd runs all below 5 */
    }
    rsv_dataset *ds = rsv_dataset_create(NULL), *c = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, M, x, y, z, v, f) == RSV_OK);
    CHECK(rsv_dataset_copy(c, ds, 2.5) == RSV_OK); /* keeps a third of the odd runs too */
    CHECK(rsv_dataset_threshold(ds, 5) == RSV_OK && rsv_dataset_count(ds) == M / 2);
    int bad_copy = 0, bad_threshold = 0;
    size_t k = 0, kc = 0;
    for (int i = 0; i < M; i++) {
        if (v[i] >= 2.5)
            bad_copy += rsv_dataset_frame(c, kc++) != f[i];
        if (v[i] >= 5)
            bad_threshold += rsv_dataset_frame(ds, k++) != f[i];
    }
    CHECK_MSG(bad_copy == 0 && bad_threshold == 0 && kc == rsv_dataset_count(c),
              "frames after the selection: %d wrong in the copy, %d after the threshold", bad_copy,
              bad_threshold);
    rsv_dataset_free(c);
    rsv_dataset_free(ds);
    ds = rsv_dataset_create(NULL);
    c = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, M, x, y, z, v, NULL) == RSV_OK);
    CHECK(rsv_dataset_copy(c, ds, 5) == RSV_OK && rsv_dataset_count(c) == M / 2 &&
          !rsv_dataset_has_frames(c) && rsv_dataset_frame(c, 0) == -1);
    rsv_dataset_free(c);
    rsv_dataset_free(ds);
}

/* libpng's decoding of a PNG in memory into RGBA, malloc'ed; NULL if it fails. */
static uint8_t *decode(const uint8_t *png, size_t len, int *w, int *h)
{
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&img, png, len))
        return NULL;
    img.format = PNG_FORMAT_RGBA;
    uint8_t *out = malloc(PNG_IMAGE_SIZE(img));
    if (!out || !png_image_finish_read(&img, NULL, out, 0, NULL)) {
        free(out);
        png_image_free(&img);
        return NULL;
    }
    *w = (int)img.width;
    *h = (int)img.height;
    return out;
}

static void test_png_encode(const char *dir)
{
    enum { W = 7, H = 5, STRIDE = W * 4 + 3 };
    uint8_t pix[H * STRIDE];
    for (int i = 0; i < H * STRIDE; i++)
        pix[i] = (uint8_t)(i * 37 + 11);
    for (int channels = 3; channels <= 4; channels++) {
        uint8_t *png = NULL;
        size_t len = 0;
        char why[200];
        CHECK_MSG(rsv_png_encode(W, H, channels, pix, STRIDE, 6, RSV_VIEW_PNG_KEY, "{\"a\":1}",
                                 &png, &len, why, sizeof why) == RSV_OK &&
                      why[0] == 0,
                  "%s", why);
        int w = 0, h = 0, bad = 0;
        uint8_t *rgba = png ? decode(png, len, &w, &h) : NULL;
        CHECK(rgba && w == W && h == H);
        for (int y = 0; rgba && y < H; y++)
            for (int x = 0; x < W; x++)
                for (int c = 0; c < 4; c++)
                    bad += rgba[4 * (y * W + x) + c] !=
                           (c < channels ? pix[y * STRIDE + x * channels + c] : 255);
        CHECK_MSG(bad == 0, "%d channels: %d bytes differ after decoding", channels, bad);
        /* the chunk, as rsv_png_read_text finds it in a file */
        char path[600], *text = NULL;
        snprintf(path, sizeof path, "%s/encoded.png", dir);
        CHECK(rsv_write_file(path, png, len, why, sizeof why) == RSV_OK);
        CHECK(rsv_png_read_text(path, RSV_VIEW_PNG_KEY, &text, why, sizeof why) == RSV_OK && text &&
              strcmp(text, "{\"a\":1}") == 0);
        free(text);
        unlink(path);
        free(rgba);
        free(png);
    }
    uint8_t *png = (uint8_t *)1;
    size_t len = 1;
    char why[200];
    CHECK(rsv_png_encode(W, H, 2, pix, STRIDE, 6, NULL, NULL, &png, &len, why, sizeof why) ==
              RSV_ERR_ARGUMENT &&
          strstr(why, "2 channels") && png == NULL && len == 0);
    CHECK(rsv_png_encode(0, H, 3, pix, STRIDE, 6, NULL, NULL, &png, &len, why, sizeof why) ==
              RSV_ERR_ARGUMENT &&
          strstr(why, "0x5"));
    CHECK(rsv_png_encode(W, H, 4, pix, W * 4 - 1, 6, NULL, NULL, &png, &len, NULL, 0) ==
          RSV_ERR_ARGUMENT);
    CHECK(rsv_png_encode(W, H, 3, pix, STRIDE, 10, NULL, NULL, &png, &len, why, sizeof why) ==
              RSV_ERR_ARGUMENT &&
          strstr(why, "level 10"));
    /* no pixels, a side over 65535, and the writer's own RGBX layout (5) are refused too */
    CHECK(rsv_png_encode(W, H, 3, NULL, STRIDE, 6, NULL, NULL, &png, &len, why, sizeof why) ==
              RSV_ERR_ARGUMENT &&
          strstr(why, "rows") && png == NULL);
    CHECK(rsv_png_encode(W, 65536, 3, pix, STRIDE, 6, NULL, NULL, &png, &len, why, sizeof why) ==
              RSV_ERR_ARGUMENT &&
          strstr(why, "65535"));
    CHECK(rsv_png_encode(W, H, 5, pix, STRIDE, 6, NULL, NULL, &png, &len, why, sizeof why) ==
              RSV_ERR_ARGUMENT &&
          strstr(why, "5 channels"));
}

static uint8_t *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    *len = (size_t)ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *data = malloc(*len ? *len : 1);
    if (data && fread(data, 1, *len, f) != *len) {
        free(data);
        data = NULL;
    }
    fclose(f);
    return data;
}

static void test_slice_encode(const rsv_dataset *ds, const char *dir)
{
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.002;
    rsv_field *f = rsv_field_create();
    CHECK(rsv_field_build(f, ds, &fp) == RSV_OK);
    rsv_slice_params sp;
    rsv_slice_params_init(&sp);
    sp.origin[0] = 2.0, sp.origin[1] = -1.0, sp.origin[2] = 0.004;
    sp.u[0] = 0.015, sp.v[1] = 0.02;
    sp.width = 30, sp.height = 40;
    sp.colormap = "cividis";
    double *values = malloc(30 * 40 * sizeof *values);
    uint32_t *nb = malloc(30 * 40 * sizeof *nb);
    CHECK(rsv_field_slice(f, &sp, values, nb) == RSV_OK);
    char path[600];
    snprintf(path, sizeof path, "%s/slice.png", dir);
    CHECK(rsv_field_slice_png(f, &sp, values, nb, path) == RSV_OK);
    size_t file_len = 0, len = 0;
    uint8_t *file = read_all(path, &file_len), *png = NULL;
    CHECK(rsv_field_slice_png_encode(f, &sp, values, nb, &png, &len) == RSV_OK);
    CHECK_MSG(file && png && len == file_len && memcmp(png, file, len) == 0,
              "the encoded slice (%zu bytes) is not the file (%zu bytes)", len, file_len);
    free(png);
    free(file);
    unlink(path);
    sp.v[0] = 0.03, sp.v[1] = 0; /* parallel to u */
    png = (uint8_t *)1;
    CHECK(rsv_field_slice_png_encode(f, &sp, values, nb, &png, &len) == RSV_ERR_ARGUMENT &&
          png == NULL && strstr(rsv_field_error(f), "parallel"));
    free(values);
    free(nb);
    rsv_field_free(f);
    /* a field never built: said, nothing encoded */
    rsv_field *unbuilt = rsv_field_create();
    double v1 = 0;
    uint32_t n1 = 0;
    png = (uint8_t *)1;
    len = 1;
    rsv_slice_params one;
    rsv_slice_params_init(&one);
    one.u[0] = one.v[1] = 1;
    one.width = one.height = 1;
    CHECK(rsv_field_slice_png_encode(unbuilt, &one, &v1, &n1, &png, &len) == RSV_ERR_ARGUMENT &&
          png == NULL && len == 0 && strstr(rsv_field_error(unbuilt), "not built"));
    rsv_field_free(unbuilt);
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    CHECK(f != NULL);
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

static void test_parsers(const char *dir)
{
    const char config[] = "INTERPOLATION_RADIUS=0.003\nRESOLUTION=64x48\nEYE_INITIAL=1 2 3\n"
                          "STEP_SIZ=1\n"; /* the last line lies beyond the length given */
    const size_t good = strlen(config) - strlen("STEP_SIZ=1\n");
    char path[600], why[300], why_file[300];
    snprintf(path, sizeof path, "%s/config.txt", dir);
    char head[sizeof config];
    memcpy(head, config, good);
    head[good] = '\0';
    write_text(path, head);
    rsv_settings from_text, from_file;
    rsv_settings_init(&from_text);
    rsv_settings_init(&from_file);
    CHECK(rsv_settings_parse_config(&from_text, config, good, NULL, why, sizeof why) == RSV_OK);
    CHECK(rsv_settings_read_config(&from_file, path, why_file, sizeof why_file) == RSV_OK);
    CHECK(from_text.field.radius == 0.003 && from_text.render.width == 64 &&
          from_text.render.height == 48 && from_text.eye_set && from_text.render.eye[2] == 3);
    CHECK(memcmp(&from_text, &from_file, sizeof from_text) == 0);
    /* its errors name the text's name and line, as a file's do */
    CHECK(rsv_settings_parse_config(&from_text, config, strlen(config), "upload", why,
                                    sizeof why) == RSV_ERR_FORMAT &&
          strcmp(why, "upload: line 4: unknown key STEP_SIZ (did you mean STEP_SIZE?)") == 0);
    rsv_settings before = from_file;
    CHECK(rsv_settings_parse_config(&from_file, "", 0, NULL, why, sizeof why) == RSV_OK &&
          memcmp(&before, &from_file, sizeof before) == 0);

    const char color[] = "0 0 0 0 0\n0.5 10 20 30 40 # a comment\n1 255 255 255 255\n";
    snprintf(path, sizeof path, "%s/color.txt", dir);
    write_text(path, color);
    rsv_tf *a = rsv_tf_create(), *b = rsv_tf_create();
    CHECK(rsv_tf_parse(a, color, strlen(color), NULL, 0) == RSV_OK);
    CHECK(rsv_tf_load(b, path, 0) == RSV_OK);
    CHECK(rsv_tf_count(a) == 3 && rsv_tf_count(b) == 3);
    for (int k = 0; k < 3; k++) {
        double xa, xb, ca[4], cb[4];
        rsv_tf_point(a, k, &xa, ca);
        rsv_tf_point(b, k, &xb, cb);
        CHECK(xa == xb && memcmp(ca, cb, sizeof ca) == 0);
    }
    CHECK(rsv_tf_parse(a, "0 0 0 0 0\n0.4 1 1 1\n", 20, "up.txt", 0) == RSV_ERR_FORMAT &&
          strstr(rsv_tf_error(a), "up.txt: line 2:") && strstr(rsv_tf_error(a), "do not mix"));
    CHECK(rsv_tf_parse(a, "", 0, NULL, 0) == RSV_ERR_FORMAT &&
          strcmp(rsv_tf_error(a), "color.txt: no colour lines") == 0);
    /* over the cap: said, never cut */
    size_t size = (RSV_TF_MAX_POINTS + 1) * 40, used = 0;
    char *big = malloc(size);
    for (int k = 0; k <= RSV_TF_MAX_POINTS; k++)
        used += (size_t)snprintf(big + used, size - used, "%.6f 1 2 3 4\n",
                                 (double)k / (RSV_TF_MAX_POINTS + 1));
    CHECK(rsv_tf_parse(a, big, used, NULL, 0) == RSV_ERR_FORMAT &&
          strstr(rsv_tf_error(a), "more than 1024 control points"));
    free(big);
    rsv_tf_free(a);
    rsv_tf_free(b);
}

/* The names of the modes and skip methods, by value, and the default step rule. */
static void test_render_names(void)
{
    const char *const *m = rsv_render_mode_names(), *const *k = rsv_skip_method_names();
    CHECK(strcmp(m[RSV_MODE_DVR], "dvr") == 0 && strcmp(m[RSV_MODE_MIP], "mip") == 0 &&
          strcmp(m[RSV_MODE_SUM], "sum") == 0 && m[RSV_MODE_SUM + 1] == NULL);
    CHECK(strcmp(k[RSV_SKIP_EXACT], "exact") == 0 && strcmp(k[RSV_SKIP_LEGACY], "legacy") == 0 &&
          strcmp(k[RSV_SKIP_NONE], "none") == 0 && k[RSV_SKIP_NONE + 1] == NULL);
    CHECK(rsv_render_step(0, 0.01) == 0.005 && rsv_render_step(0.002, 0.01) == 0.002 &&
          rsv_render_step(-1, 0.01) == 0.005);
}

static void test_colormaps(void)
{
    const int n = rsv_colormap_count();
    CHECK(n == 6);
    char joined[256] = "";
    rsv_tf *tf = rsv_tf_create();
    for (int i = 0; i < n; i++) {
        const char *name = rsv_colormap_name(i);
        CHECK(name != NULL && rsv_tf_set_colormap(tf, name) == RSV_OK);
        snprintf(joined + strlen(joined), sizeof joined - strlen(joined), "%s%s", i ? ", " : "",
                 name);
    }
    CHECK(strcmp(rsv_colormap_name(0), "viridis") == 0);
    CHECK(rsv_colormap_name(-1) == NULL && rsv_colormap_name(n) == NULL);
    CHECK_MSG(strcmp(joined, rsv_colormap_names()) == 0, "'%s' vs '%s'", joined,
              rsv_colormap_names());
    CHECK(rsv_tf_set_colormap(tf, "jet") == RSV_ERR_ARGUMENT &&
          strstr(rsv_tf_error(tf), rsv_colormap_names()));
    rsv_tf_free(tf);
}

/* The interpolations' names: every power written by rsv_interp_format reads back exactly,
 * the short forms mean what --interp says, and a bad name is refused naming the forms. */
static void test_interp_names(void)
{
    const double powers[] = {1, 2, 1.5, 0.1, 1.0 / 3.0, 64, 1e-6, 2.0000000000000004};
    for (size_t k = 0; k < sizeof powers / sizeof *powers; k++) {
        rsv_field_params p, q;
        rsv_field_params_init(&p);
        rsv_field_params_init(&q);
        p.power = powers[k];
        char name[40], why[160];
        CHECK(rsv_interp_format(&p, name, sizeof name) > 0);
        CHECK_MSG(rsv_interp_parse(&q, name, why, sizeof why) == RSV_OK &&
                      q.method == RSV_INTERP_IDW && q.power == p.power,
                  "power %.17g: '%s' read back as %.17g", p.power, name, q.power);
        CHECK_MSG(powers[k] == 1   ? strcmp(name, "idw1") == 0
                  : powers[k] == 2 ? strcmp(name, "idw2") == 0
                                   : strncmp(name, "idw:", 4) == 0,
                  "power %.17g named '%s'", powers[k], name);
    }
    rsv_field_params p;
    rsv_field_params_init(&p);
    p.method = RSV_INTERP_KRIGING;
    char name[40], why[160];
    CHECK(rsv_interp_format(&p, name, sizeof name) == 7 && strcmp(name, "kriging") == 0);
    /* too small a buffer: the name cut to fit, the length it needs returned */
    char small[4];
    CHECK(rsv_interp_format(&p, small, sizeof small) == 7 && strcmp(small, "kri") == 0);
    rsv_field_params_init(&p);
    CHECK(rsv_interp_parse(&p, "kriging", why, sizeof why) == RSV_OK &&
          p.method == RSV_INTERP_KRIGING);
    CHECK(rsv_interp_parse(&p, "idw", why, sizeof why) == RSV_OK && p.method == RSV_INTERP_IDW &&
          p.power == 1);
    CHECK(rsv_interp_parse(&p, "idw2", why, sizeof why) == RSV_OK && p.power == 2);
    const char *bad[] = {"spline", "idw3",   "IDW1",   "",       "idw:",
                         "idw:0",  "idw:65", "idw:2x", "idw:nan"};
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        rsv_field_params_init(&p);
        p.power = 7;
        CHECK_MSG(rsv_interp_parse(&p, bad[k], why, sizeof why) == RSV_ERR_ARGUMENT &&
                      strstr(why, "idw:U") && p.power == 7 && p.method == RSV_INTERP_IDW,
                  "'%s' accepted or unnamed: %s", bad[k], why);
    }
}

int main(void)
{
    char dir[] = "/tmp/rsv-test-public-io-XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    rsv_dataset *ds = make_dataset();
    test_copy(ds);
    test_png_encode(dir);
    test_slice_encode(ds, dir);
    test_parsers(dir);
    test_colormaps();
    test_render_names();
    test_select_frames();
    test_interp_names();
    rsv_dataset_free(ds);
    rmdir(dir);
    return check_report("test_public_io");
}
