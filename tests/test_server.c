/* test_server.c — the viewer's request handlers without a socket: every bad request gets
 * 400 with a message naming the field, unknown paths 404, the token is enforced off
 * loopback, static files come only from the embedded set, and two sessions never mix their
 * images. Also one real HTTP round trip on a free loopback port. */
#include <arpa/inet.h>
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "../src/server/handlers.h"
#include "check.h"
#include "rsv.h"

static rsv_dataset *make_dataset(void)
{
    enum { N = 4000 };
    static double x[N], y[N], z[N], v[N];
    for (int i = 0; i < N; i++) {
        x[i] = (i % 20) * 0.001;
        y[i] = ((i / 20) % 20) * 0.001;
        z[i] = (i / 400) * 0.001;
        double dx = x[i] - 0.01, dy = y[i] - 0.01, dz = z[i] - 0.005;
        v[i] = 1 + 1e4 * exp(-(dx * dx + dy * dy + dz * dz) / 2e-5);
    }
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, N, x, y, z, v, NULL) == RSV_OK);
    return ds;
}

/* The settings the tests' servers start from: the radius of make_dataset's lattice, the
 * server's defaults. */
static void test_settings(rsv_settings *set, rsv_server_params *p)
{
    rsv_settings_init(set);
    set->field.radius = 0.0025;
    rsv_server_params_init(p);
}

static int call(rsv_server *s, const char *method, const char *path, const char *query,
                const char *token, const char *body, rsv_http_response *r)
{
    rsv_server_handle(s, method, path, query, token, (const uint8_t *)body, body ? strlen(body) : 0,
                      r);
    return r->status;
}

/* 1 if the body (not NUL-terminated) holds part. */
static int body_has(const rsv_http_response *r, const char *part)
{
    const size_t n = strlen(part);
    for (size_t i = 0; r->body && i + n <= r->length; i++)
        if (memcmp(r->body + i, part, n) == 0)
            return 1;
    return 0;
}

static int error_has(rsv_http_response *r, const char *part)
{
    int ok = body_has(r, part);
    if (!ok)
        fprintf(stderr, "  response %d: %.*s\n", r->status, (int)r->length,
                r->body ? (char *)r->body : "");
    return ok;
}

static const char *view_sized(const char *session, int w, int h, const char *extra, char *buf,
                              size_t size)
{
    snprintf(buf, size,
             "{\"session\":\"%s\",\"eye\":[0.06,-0.04,0.04],\"forward\":[-1,0.8,-0.5],\"width\":%d,"
             "\"height\":%d%s}",
             session, w, h, extra);
    return buf;
}

static const char *view(const char *session, const char *extra, char *buf, size_t size)
{
    return view_sized(session, 40, 30, extra, buf, size);
}

/* Waits for the final frame of a session's view; returns the response (caller frees). */
static int final_frame(rsv_server *s, const char *session, long seq, rsv_http_response *r)
{
    char q[128];
    long level = -1;
    for (int tries = 0; tries < 50; tries++) {
        snprintf(q, sizeof q, "session=%s&seq=%ld&level=%ld", session, seq, level);
        call(s, "GET", "/api/frame", q, NULL, NULL, r);
        if (r->status == 200 && strstr(r->headers, "X-RSV-Final: 1"))
            return 200;
        if (r->status == 200) {
            const char *l = strstr(r->headers, "X-RSV-Level: ");
            level = l ? strtol(l + 13, NULL, 10) : level;
        }
        rsv_http_response_free(r);
    }
    return 0;
}

/* The route table: a path it has, asked with another method, is a 405 whose Allow header
 * names the method the path takes; a path it has not is a 404, whatever the method. */
static void routing(rsv_server *s)
{
    static const struct {
        const char *method, *path, *allow;
    } wrong[] = {
        {"GET", "/api/view", "POST"},
        {"PUT", "/api/view", "POST"},
        {"POST", "/api/info", "GET"},
        {"DELETE", "/api/info", "GET"},
        {"POST", "/api/frame", "GET"},
        {"GET", "/api/trace", "POST"},
        {"GET", "/api/slice", "POST"},
        {"GET", "/api/settings/parse", "POST"},
        {"GET", "/api/settings/export", "POST"},
        {"POST", "/api/histogram", "GET"},
        {"POST", "/index.html", "GET"},
        {"PUT", "/", "GET"},
    };
    rsv_http_response r;
    for (size_t i = 0; i < sizeof wrong / sizeof *wrong; i++) {
        char header[64];
        snprintf(header, sizeof header, "Allow: %s\n", wrong[i].allow);
        const int st = call(s, wrong[i].method, wrong[i].path, NULL, NULL, "{}", &r);
        CHECK_MSG(st == 405 && strcmp(r.headers, header) == 0 && error_has(&r, wrong[i].allow) &&
                      strcmp(r.content_type, "application/json") == 0,
                  "%s %s: %d, headers '%s'", wrong[i].method, wrong[i].path, st, r.headers);
        rsv_http_response_free(&r);
    }
    static const char *const unknown[] = {"/api/",       "/api/info/",    "/api/Info",
                                          "/api/view/x", "/api/settings", "/api/frame?session=a"};
    for (size_t i = 0; i < sizeof unknown / sizeof *unknown; i++)
        for (int m = 0; m < 2; m++) {
            const int st = call(s, m ? "POST" : "GET", unknown[i], NULL, NULL, "{}", &r);
            CHECK_MSG(st == 404 && error_has(&r, "no such API") && !strstr(r.headers, "Allow"),
                      "%s %s: %d", m ? "POST" : "GET", unknown[i], st);
            rsv_http_response_free(&r);
        }
}

/* A transfer function of n points as the API's JSON member ",\"tf\":[...]" (malloc'ed). */
static char *tf_member(int n)
{
    const size_t size = (size_t)n * 40 + 16;
    char *text = malloc(size);
    size_t used = (size_t)snprintf(text, size, ",\"tf\":[");
    for (int k = 0; k < n; k++)
        used += (size_t)snprintf(text + used, size - used, "%s[%.6f,10,20,30,%d]", k ? "," : "",
                                 (double)k / n, k % 256);
    snprintf(text + used, size - used, "]");
    return text;
}

/* The TF's cap: a request over it is refused naming the count and the cap (it was once cut
 * to 256 points without a word); the server's own TF is served whole. */
static void tf_cap(rsv_dataset *ds)
{
    rsv_settings set;
    rsv_server_params p;
    test_settings(&set, &p);
    /* the server's own TF: 300 points, more than the old cut */
    enum { OWN = 300 };
    static double x[OWN], rgba[OWN][4];
    for (int k = 0; k < OWN; k++) {
        x[k] = (double)k / (OWN - 1);
        rgba[k][0] = rgba[k][1] = rgba[k][2] = x[k];
        rgba[k][3] = k % 2 ? 0.5 : 0.25;
    }
    rsv_tf *tf = rsv_tf_create();
    CHECK(rsv_tf_set_points(tf, OWN, x, (const double(*)[4])rgba) == RSV_OK);
    char why[256], buf[512];
    rsv_server *s = rsv_server_create(ds, &set, tf, &p, why, sizeof why);
    rsv_tf_free(tf);
    CHECK_MSG(s != NULL, "%s", why);
    rsv_http_response r;
    CHECK(call(s, "GET", "/api/info", NULL, NULL, NULL, &r) == 200);
    cJSON *j = cJSON_ParseWithLength((const char *)r.body, r.length);
    CHECK_MSG(cJSON_GetArraySize(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "view"), "tf")) == OWN,
              "the start-up view's TF has %d points",
              cJSON_GetArraySize(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "view"), "tf")));
    cJSON_Delete(j);
    rsv_http_response_free(&r);
    /* a view without a TF renders with all of it: the exported color.txt lists 300 points */
    CHECK(call(s, "POST", "/api/settings/export", NULL, NULL, view("T", "", buf, sizeof buf), &r) ==
          200);
    j = cJSON_ParseWithLength((const char *)r.body, r.length);
    const char *color = cJSON_GetStringValue(cJSON_GetObjectItem(j, "color"));
    int points = 0;
    for (const char *line = color; line && *line;
         line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
        double px, c[4];
        points += sscanf(line, "# %lf %lf %lf %lf %lf", &px, &c[0], &c[1], &c[2], &c[3]) == 5;
    }
    CHECK_MSG(points == OWN, "the exported color.txt has %d of the TF's %d points", points, OWN);
    cJSON_Delete(j);
    rsv_http_response_free(&r);
    /* a request at the cap is taken; over it, refused with the count and the cap */
    for (int n = RSV_TF_MAX_POINTS; n <= RSV_TF_MAX_POINTS + 1; n++) {
        char *member = tf_member(n);
        const size_t size = strlen(member) + 512;
        char *body = malloc(size);
        const int over = n > RSV_TF_MAX_POINTS;
        char want[96];
        snprintf(want, sizeof want, "field 'tf' has %d points, over the cap of %d", n,
                 RSV_TF_MAX_POINTS);
        CHECK_MSG(call(s, "POST", "/api/view", NULL, NULL, view("T", member, body, size), &r) ==
                          (over ? 400 : 200) &&
                      (!over || error_has(&r, want)),
                  "a view of %d TF points: %d", n, r.status);
        rsv_http_response_free(&r);
        snprintf(body, size,
                 "{\"eye\":[0.06,-0.04,0.04],\"forward\":[-1,0.8,-0.5],\"width\":8,"
                 "\"height\":8,\"pixel\":[4,4]%s}",
                 member);
        CHECK_MSG(call(s, "POST", "/api/trace", NULL, NULL, body, &r) == (over ? 400 : 200) &&
                      (!over || error_has(&r, want)),
                  "a trace of %d TF points: %d", n, r.status);
        rsv_http_response_free(&r);
        free(body);
        free(member);
    }
    rsv_server_free(s);
}

/* /api/info lists the library's colormaps, in its order: the viewer's menu is built from it. */
static void colormaps(rsv_server *s)
{
    rsv_http_response r;
    CHECK(call(s, "GET", "/api/info", NULL, NULL, NULL, &r) == 200);
    cJSON *j = cJSON_ParseWithLength((const char *)r.body, r.length);
    const cJSON *names = cJSON_GetObjectItem(j, "colormap_names");
    const cJSON *maps = cJSON_GetObjectItem(j, "colormaps");
    CHECK(cJSON_GetArraySize(names) == rsv_colormap_count() &&
          cJSON_GetArraySize(maps) == rsv_colormap_count());
    const cJSON *map = maps ? maps->child : NULL;
    for (int i = 0; i < rsv_colormap_count(); i++, map = map ? map->next : NULL) {
        const char *name = cJSON_GetStringValue(cJSON_GetArrayItem(names, i));
        CHECK_MSG(name && strcmp(name, rsv_colormap_name(i)) == 0 && map &&
                      strcmp(map->string, rsv_colormap_name(i)) == 0,
                  "colormap %d: '%s', '%s', the library's '%s'", i, name ? name : "",
                  map ? map->string : "", rsv_colormap_name(i));
    }
    cJSON_Delete(j);
    rsv_http_response_free(&r);
}

/* A server whose field is IDW with u = 1.5: /api/info's view says idw:1.5, and a view that
 * names no interpolation keeps it (the API once read it back as idw1). */
static void interp_power(rsv_dataset *ds)
{
    rsv_settings set;
    rsv_settings_init(&set);
    set.field.radius = 0.0025;
    set.field.power = 1.5;
    rsv_server_params p;
    rsv_server_params_init(&p);
    char why[256];
    rsv_server *s = rsv_server_create(ds, &set, NULL, &p, why, sizeof why);
    CHECK_MSG(s != NULL, "%s", why);
    rsv_http_response r;
    CHECK(call(s, "GET", "/api/info", NULL, NULL, NULL, &r) == 200 &&
          error_has(&r, "\"interp\":\"idw:1.5\""));
    rsv_http_response_free(&r);
    CHECK(call(s, "POST", "/api/view", NULL, NULL,
               "{\"session\":\"p\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"interp\":\"idw:1.5\"}",
               &r) == 200);
    rsv_http_response_free(&r);
    static rsv__view v; /* (large) */
    char msg[256];
    const char *bodies[3] = {"{\"eye\":[0,0,1],\"forward\":[1,0,0]}",
                             "{\"eye\":[0,0,1],\"forward\":[1,0,0],\"interp\":\"idw2\"}",
                             "{\"eye\":[0,0,1],\"forward\":[1,0,0],\"interp\":\"kriging\"}"};
    const double want[3] = {1.5, 2, 1.5};
    for (int k = 0; k < 3; k++) {
        cJSON *j = cJSON_Parse(bodies[k]);
        CHECK_MSG(rsv__parse_view(s, j, &v, msg, sizeof msg) == 0 && v.key.power == want[k] &&
                      v.key.method == (k == 2 ? RSV_INTERP_KRIGING : RSV_INTERP_IDW),
                  "view %d: power %g method %d (%s)", k, v.key.power, (int)v.key.method, msg);
        cJSON_Delete(j);
    }
    /* the legacy config.txt has INTERPOLATION_MODE for kriging, idw1 and idw2 only: u = 1.5
     * is said in a comment, not written as a mode it is not (or one config.txt refuses) */
    CHECK(call(s, "POST", "/api/settings/export", NULL, NULL,
               "{\"eye\":[0,0,1],\"forward\":[1,0,0]}", &r) == 200 &&
          !body_has(&r, "INTERPOLATION_MODE") &&
          error_has(&r, "# interp idw:1.5: the legacy config has no key for it"));
    rsv_http_response_free(&r);
    CHECK(call(s, "POST", "/api/settings/export", NULL, NULL,
               "{\"eye\":[0,0,1],\"forward\":[1,0,0],\"interp\":\"idw2\"}", &r) == 200 &&
          error_has(&r, "INTERPOLATION_MODE=2") && !body_has(&r, "# interp"));
    rsv_http_response_free(&r);
    rsv_server_free(s);
    /* a library failure's HTTP status: the request's fault 400, the server's 500, busy 503 */
    CHECK(rsv__http_status(RSV_ERR_ARGUMENT) == 400 && rsv__http_status(RSV_ERR_EMPTY) == 400 &&
          rsv__http_status(RSV_ERR_FORMAT) == 400 && rsv__http_status(RSV_ERR_NOMEM) == 500 &&
          rsv__http_status(RSV_ERR_CANCELLED) == 500 && rsv__http_status(RSV_ERR_IO) == 500 &&
          rsv__http_status(RSV_ERR_UNSUPPORTED) == 503);
}

static void handlers(rsv_dataset *ds)
{
    rsv_settings set;
    rsv_server_params p;
    test_settings(&set, &p);
    p.max_body = 4096;
    char why[256], buf[1024];
    rsv_server *s = rsv_server_create(ds, &set, NULL, &p, why, sizeof why);
    CHECK_MSG(s != NULL, "%s", why);
    rsv_http_response r;
    CHECK(call(s, "GET", "/api/info", NULL, NULL, NULL, &r) == 200 &&
          error_has(&r, "\"samples\":4000"));
    char gpu[256];
    CHECK(error_has(&r, rsv_cuda_available(gpu, sizeof gpu) ? "\"device\":\"GPU "
                                                            : "\"device\":\"CPU ("));
    rsv_http_response_free(&r);
    colormaps(s);
    /* the TF editor's histogram of what a threshold keeps */
    CHECK(call(s, "GET", "/api/histogram", NULL, NULL, NULL, &r) == 200 &&
          error_has(&r, "\"samples\":4000"));
    rsv_http_response_free(&r);
    CHECK(call(s, "GET", "/api/histogram", "threshold=1e30", NULL, NULL, &r) == 200 &&
          error_has(&r, "\"samples\":0"));
    rsv_http_response_free(&r);
    CHECK(call(s, "GET", "/api/histogram", "threshold=abc", NULL, NULL, &r) == 400 &&
          error_has(&r, "not a number"));
    rsv_http_response_free(&r);
    CHECK(call(s, "POST", "/api/histogram", NULL, NULL, "{}", &r) == 405);
    rsv_http_response_free(&r);
    static const struct {
        const char *method, *path, *body;
        int status;
        const char *part;
    } bad[] = {
        {"POST", "/api/view", "{\"session\":\"a\",", 400, "malformed JSON"},
        {"POST", "/api/view", NULL, 400, "needs a JSON body"},
        {"POST", "/api/view", "[1,2]", 400, "JSON object"},
        {"POST", "/api/view", "{\"session\":\"a\",\"forward\":[1,0,0]}", 400, "'eye' is missing"},
        {"POST", "/api/view", "{\"session\":\"a\",\"eye\":[0,0],\"forward\":[1,0,0]}", 400,
         "'eye' must be an array of 3"},
        {"POST", "/api/view", "{\"session\":\"a\",\"eye\":[0,0,\"x\"],\"forward\":[1,0,0]}", 400,
         "3 finite numbers"},
        {"POST", "/api/view", "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[0,0,0]}", 400,
         "zero vector"},
        {"POST", "/api/view", "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"width\":0}",
         400, "'width' = 0 is out of range"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"width\":99999}", 400, "'width'"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"fov\":\"wide\"}", 400,
         "'fov' must be a number"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"radius\":-1}", 400, "'radius'"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"mode\":\"xray\"}", 400,
         "'mode' must be one of dvr, mip, sum"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"interp\":\"spline\"}", 400,
         "'interp' 'spline' is not idw1, idw2, idw:U or kriging"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"interp\":\"idw:99\"}", 400,
         "idw:U needs a power U"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"interp\":2}", 400,
         "'interp' must be a string"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"tf\":[[0,0,0,0,0],[0,1,1,1,1]]}",
         400, "point 2: x = 0 is not greater"},
        {"POST", "/api/view",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"tf\":[[0,0,0,300,0]]}", 400,
         "[0, 255]"},
        {"POST", "/api/view", "{\"session\":\"../x\",\"eye\":[0,0,1],\"forward\":[1,0,0]}", 400,
         "'session'"},
        {"POST", "/api/view", "{\"eye\":[0,0,1],\"forward\":[1,0,0]}", 400, "'session'"},
        {"POST", "/api/trace",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"pixel\":[5]}", 400,
         "'pixel' must be [i, j]"},
        {"POST", "/api/trace",
         "{\"session\":\"a\",\"eye\":[0,0,1],\"forward\":[1,0,0],\"pixel\":[5000,1]}", 400,
         "outside"},
        {"POST", "/api/slice",
         "{\"origin\":[0,0,0],\"u\":[1,0,0],\"v\":[2,0,0],\"view\":{\"eye\":[0,0,1],\"forward\":[1,"
         "0,0]}}",
         400, "parallel"},
        /* the plane is checked before a field is built for it: a threshold no sample passes
         * would fail the build, but the parallel u, v are said first */
        {"POST", "/api/slice",
         "{\"origin\":[0,0,0],\"u\":[1,0,0],\"v\":[2,0,0],\"view\":{\"eye\":[0,0,1],\"forward\":[1,"
         "0,0],\"threshold\":1e29}}",
         400, "parallel"},
        {"POST", "/api/slice",
         "{\"origin\":[0,0,0],\"u\":[1,0,0],\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}", 400,
         "'v' is missing"},
        {"POST", "/api/grid", "{\"shape\":[0,4,4],\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}",
         400, "shape: needs [NX, NY, NZ]"},
        {"POST", "/api/grid", "{\"shape\":[4,4],\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}",
         400, "shape"},
        {"POST", "/api/grid",
         "{\"shape\":[300,4,4],\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}", 400, "1 to 256"},
        {"POST", "/api/profile",
         "{\"from\":[0,0,0],\"to\":[0,0,0],\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}", 400,
         "no length"},
        {"POST", "/api/profile",
         "{\"from\":[0,0,0],\"to\":[0,0,1],\"n\":1,\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,"
         "0]}}",
         400, "'n'"},
        {"POST", "/api/profile",
         "{\"from\":[0,0,0],\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}", 400,
         "'to' is missing"},
        {"POST", "/api/settings/parse", "{\"config\":\"STEP_SIZ=1\\n\"}", 400,
         "unknown key STEP_SIZ (did you mean STEP_SIZE?)"},
        {"POST", "/api/settings/parse", "{\"color\":\"0 0 0 0 0\\n0.5 1 1 1\\n\"}", 400,
         "do not mix"},
        {"POST", "/api/settings/parse", "{\"config\":5}", 400, "must be strings"},
        {"GET", "/api/view", NULL, 405, "POST"},
        {"POST", "/api/info", "{}", 405, "GET"},
        {"GET", "/api/nothing", NULL, 404, "no such API"},
        {"GET", "/../../etc/passwd", NULL, 404, "no such page"},
        {"GET", "/web/index.html", NULL, 404, "no such page"},
        {"POST", "/index.html", "{}", 405, "only GET"},
        {"GET", "/api/frame", NULL, 400, "'session'"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        int st = call(s, bad[i].method, bad[i].path, NULL, NULL, bad[i].body, &r);
        CHECK_MSG(st == bad[i].status && error_has(&r, bad[i].part), "%s %s %s: %d", bad[i].method,
                  bad[i].path, bad[i].body ? bad[i].body : "", st);
        rsv_http_response_free(&r);
    }
    routing(s);
    /* a body over the limit */
    char *big = malloc(8192);
    memset(big, ' ', 8191);
    big[8191] = '\0';
    CHECK(call(s, "POST", "/api/view", NULL, NULL, big, &r) == 400 &&
          error_has(&r, "over the limit"));
    rsv_http_response_free(&r);
    free(big);
    /* the frame of an unknown session */
    CHECK(call(s, "GET", "/api/frame", "session=ghost&seq=1&level=-1", NULL, NULL, &r) == 404);
    rsv_http_response_free(&r);
    /* static files */
    CHECK(call(s, "GET", "/", NULL, NULL, NULL, &r) == 200 && strstr(r.content_type, "text/html"));
    rsv_http_response_free(&r);
    CHECK(call(s, "GET", "/app.js", NULL, NULL, NULL, &r) == 200 &&
          strstr(r.content_type, "javascript"));
    rsv_http_response_free(&r);

    /* two sessions at once: each gets its own image */
    CHECK(call(s, "POST", "/api/view", NULL, NULL, view("A", ",\"mode\":\"mip\"", buf, sizeof buf),
               &r) == 200 &&
          error_has(&r, "\"seq\":1"));
    rsv_http_response_free(&r);
    CHECK(call(s, "POST", "/api/view", NULL, NULL,
               view_sized("B", 24, 24, ",\"mode\":\"dvr\"", buf, sizeof buf), &r) == 200);
    rsv_http_response_free(&r);
    rsv_http_response a, b;
    CHECK(final_frame(s, "A", 1, &a) == 200 && final_frame(s, "B", 1, &b) == 200);
    CHECK(a.length > 8 && memcmp(a.body + 1, "PNG", 3) == 0);
    CHECK(a.length != b.length || memcmp(a.body, b.body, a.length) != 0);
    /* PNG widths: A 40, B 24 */
    CHECK_MSG(a.length > 24 && b.length > 24 && a.body[19] == 40 && b.body[19] == 24,
              "widths %d and %d", a.length > 24 ? a.body[19] : -1, b.length > 24 ? b.body[19] : -1);
    rsv_http_response_free(&a);
    rsv_http_response_free(&b);
    /* a newer view replaces the old: its frames carry the newer seq */
    CHECK(call(s, "POST", "/api/view", NULL, NULL, view("A", ",\"mode\":\"sum\"", buf, sizeof buf),
               &r) == 200 &&
          error_has(&r, "\"seq\":2"));
    rsv_http_response_free(&r);
    CHECK(final_frame(s, "A", 2, &a) == 200 && strstr(a.headers, "X-RSV-Seq: 2"));
    CHECK(
        strstr(a.headers, rsv_cuda_available(NULL, 0) ? "X-RSV-Device: gpu" : "X-RSV-Device: cpu"));
    rsv_http_response_free(&a);
    /* a view that cannot be rendered: the frame request says why instead of waiting */
    CHECK(call(s, "POST", "/api/view", NULL, NULL, view("C", ",\"threshold\":1e9", buf, sizeof buf),
               &r) == 200);
    rsv_http_response_free(&r);
    CHECK(call(s, "GET", "/api/frame", "session=C&seq=1&level=-1", NULL, NULL, &r) == 400 &&
          error_has(&r, "no sample has I >= 1e+09"));
    rsv_http_response_free(&r);
    /* a step that would make endless rays is refused, not rendered forever */
    CHECK(call(s, "POST", "/api/view", NULL, NULL, view("E", ",\"step\":1e-12", buf, sizeof buf),
               &r) == 200);
    rsv_http_response_free(&r);
    CHECK(call(s, "GET", "/api/frame", "session=E&seq=1&level=-1", NULL, NULL, &r) == 400 &&
          error_has(&r, "too small"));
    rsv_http_response_free(&r);
    /* many views in a row: the last one always arrives (stale cancels never stick) */
    for (int k = 0; k < 20; k++) {
        CHECK(call(s, "POST", "/api/view", NULL, NULL,
                   view("D", k % 2 ? ",\"mode\":\"mip\"" : "", buf, sizeof buf), &r) == 200);
        rsv_http_response_free(&r);
    }
    CHECK(final_frame(s, "D", 20, &a) == 200 && strstr(a.headers, "X-RSV-Seq: 20"));
    rsv_http_response_free(&a);
    /* trace, slice, settings */
    snprintf(buf, sizeof buf,
             "{\"session\":\"A\",\"eye\":[0.06,-0.04,0.04],\"forward\":[-1,0.8,-0.5],"
             "\"width\":40,\"height\":30,\"pixel\":[20,15]}");
    CHECK(call(s, "POST", "/api/trace", NULL, NULL, buf, &r) == 200 &&
          error_has(&r, "\"points\":[[") && error_has(&r, "\"hit\":"));
    rsv_http_response_free(&r);
    CHECK(
        call(s, "POST", "/api/slice", NULL, NULL,
             "{\"origin\":[0,0,0.005],\"u\":[0.02,0,0],\"v\":[0,0.02,0],\"width\":32,\"height\":32,"
             "\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}",
             &r) == 200 &&
        strcmp(r.content_type, "image/png") == 0);
    rsv_http_response_free(&r);
    /* a profile of 5 points: its distances from 0 to the line's length (0.01) */
    CHECK(call(s, "POST", "/api/profile", NULL, NULL,
               "{\"from\":[0,0,0],\"to\":[0,0,0.01],\"n\":5,\"view\":{\"eye\":[0,0,1],"
               "\"forward\":[1,0,0]}}",
               &r) == 200 &&
          error_has(&r, "\"s\":[0,0.0025,0.005,0.0075,0.01]") && error_has(&r, "\"neighbours\":["));
    rsv_http_response_free(&r);
    /* a volume: the .npy of an 8 x 6 x 4 grid (header, then 4 bytes a voxel) */
    CHECK(call(s, "POST", "/api/grid", NULL, NULL,
               "{\"shape\":[8,6,4],\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}", &r) == 200 &&
          r.length > 10 && memcmp(r.body + 1, "NUMPY", 5) == 0 &&
          r.length == 10 + (size_t)(r.body[8] | r.body[9] << 8) + 4 * 8 * 6 * 4 &&
          body_has(&r, "(8, 6, 4)"));
    rsv_http_response_free(&r);
    CHECK(call(s, "POST", "/api/settings/parse", NULL, NULL,
               "{\"config\":\"INTERPOLATION_RADIUS=0.003\\nRESOLUTION=64\\n\",\"color\":\"0 0 0 "
               "0\\n255 255 255 255\\n\"}",
               &r) == 200 &&
          error_has(&r, "\"radius\":0.003") && error_has(&r, "\"width\":64") &&
          error_has(&r, "[1,255,255,255,255]"));
    rsv_http_response_free(&r);
    CHECK(call(s, "POST", "/api/settings/export", NULL, NULL, view("A", "", buf, sizeof buf), &r) ==
              200 &&
          error_has(&r, "INTERPOLATION_RADIUS=0.0025") && error_has(&r, "RESOLUTION=40x30") &&
          !body_has(&r, "# mode"));
    /* what the 2012 tool reads: COLOR_BANDS bands of 'r g b a'; the field of view said */
    CHECK(error_has(&r, "COLOR_BANDS=64") &&
          error_has(&r, "# field of view 30 deg: the legacy config has no key"));
    {
        cJSON *j = cJSON_ParseWithLength((const char *)r.body, r.length);
        const char *color = cJSON_GetStringValue(cJSON_GetObjectItem(j, "color"));
        int bands = 0, comments = 0, fields_ok = 1;
        for (const char *line = color; line && *line;) {
            const char *end = strchr(line, '\n');
            if (line[0] == '#')
                comments++;
            else {
                int c[4], used = 0;
                fields_ok &= sscanf(line, "%d %d %d %d%n", &c[0], &c[1], &c[2], &c[3], &used) ==
                                 4 &&
                             (line[used] == '\n' || line[used] == '\0');
                bands++;
            }
            line = end ? end + 1 : NULL;
        }
        CHECK_MSG(bands == 64 && fields_ok && comments > 4, "%d bands, %d comment lines", bands,
                  comments);
        /* and RSV reads the bands back (the '#' lines left out: the test server takes 4 KB
         * bodies): a legacy TF of 64 points */
        char parse[16384], bands_only[4096];
        size_t kept = 0;
        for (const char *line = color; line && *line;) {
            const char *end = strchr(line, '\n');
            const size_t len = end ? (size_t)(end - line) + 1 : strlen(line);
            if (line[0] != '#' && kept + len < sizeof bands_only) {
                memcpy(bands_only + kept, line, len);
                kept += len;
            }
            line = end ? end + 1 : NULL;
        }
        bands_only[kept] = '\0';
        cJSON *req = cJSON_CreateObject();
        cJSON_AddStringToObject(req, "config",
                                cJSON_GetStringValue(cJSON_GetObjectItem(j, "config")));
        cJSON_AddStringToObject(req, "color", bands_only);
        char *text = cJSON_PrintUnformatted(req);
        snprintf(parse, sizeof parse, "%s", text);
        free(text);
        cJSON_Delete(req);
        cJSON_Delete(j);
        rsv_http_response_free(&r);
        CHECK_MSG(call(s, "POST", "/api/settings/parse", NULL, NULL, parse, &r) == 200, "%.*s",
                  (int)r.length, (const char *)r.body);
        j = cJSON_ParseWithLength((const char *)r.body, r.length);
        const cJSON *tf = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "view"), "tf");
        CHECK_MSG(cJSON_GetArraySize(tf) == 64, "the parsed legacy TF has %d points",
                  cJSON_GetArraySize(tf));
        cJSON_Delete(j);
    }
    rsv_http_response_free(&r);
    /* a setting the legacy file cannot hold is said in it, not dropped silently */
    CHECK(call(s, "POST", "/api/settings/export", NULL, NULL,
               view("A", ",\"mode\":\"mip\"", buf, sizeof buf), &r) == 200 &&
          error_has(&r, "# mode mip: the legacy config has no key for it"));
    rsv_http_response_free(&r);
    CHECK(call(s, "POST", "/api/settings/export", NULL, NULL,
               view("A", ",\"mode\":\"sum\"", buf, sizeof buf), &r) == 200 &&
          error_has(&r, "# mode sum: the legacy config has no key for it (rsv render --mode sum)"));
    rsv_http_response_free(&r);
    rsv_server_free(s);

    /* off loopback: the API needs the token */
    p.host = "0.0.0.0";
    p.port = 0; /* any free port */
    s = rsv_server_create(ds, &set, NULL, &p, why, sizeof why);
    CHECK(s != NULL);
    CHECK(call(s, "GET", "/api/info", NULL, NULL, NULL, &r) == 403 && error_has(&r, "token"));
    rsv_http_response_free(&r);
    CHECK(call(s, "GET", "/api/info", NULL, "wrong", NULL, &r) == 403);
    rsv_http_response_free(&r);
    CHECK_MSG(rsv_server_start(s, why, sizeof why) == RSV_OK, "%s", why);
    const char *url = rsv_server_url(s), *tok = strstr(url, "?token=");
    CHECK_MSG(tok != NULL && strlen(tok + 7) == 32, "url %s", url);
    if (tok) {
        CHECK(call(s, "GET", "/api/info", NULL, tok + 7, NULL, &r) == 200);
        rsv_http_response_free(&r);
    }
    rsv_server_free(s);
}

/* One HTTP round trip through libmicrohttpd on a free loopback port. */
static void over_http(rsv_dataset *ds)
{
    rsv_settings set;
    rsv_server_params p;
    test_settings(&set, &p);
    p.port = 0;
    char why[256];
    rsv_server *s = rsv_server_create(ds, &set, NULL, &p, why, sizeof why);
    CHECK(s && rsv_server_start(s, why, sizeof why) == RSV_OK);
    int port = 0;
    sscanf(rsv_server_url(s), "http://127.0.0.1:%d/", &port);
    CHECK(port > 0);
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in addr = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
    CHECK(connect(fd, (struct sockaddr *)&addr, sizeof addr) == 0);
    const char req[] =
        "POST /api/view HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
        "application/json\r\nContent-Length: 9\r\nConnection: close\r\n\r\n{\"bad\": }";
    CHECK(write(fd, req, sizeof req - 1) == (ssize_t)(sizeof req - 1));
    char resp[2048] = "";
    size_t got = 0;
    ssize_t n;
    while ((n = read(fd, resp + got, sizeof resp - 1 - got)) > 0)
        got += (size_t)n;
    close(fd);
    CHECK_MSG(strncmp(resp, "HTTP/1.1 400", 12) == 0 && strstr(resp, "malformed JSON"), "%s", resp);
    /* a wrong method: 405 with the Allow header on the wire */
    fd = socket(AF_INET, SOCK_STREAM, 0);
    CHECK(connect(fd, (struct sockaddr *)&addr, sizeof addr) == 0);
    const char req405[] = "GET /api/view HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    CHECK(write(fd, req405, sizeof req405 - 1) == (ssize_t)(sizeof req405 - 1));
    got = 0;
    memset(resp, 0, sizeof resp);
    while ((n = read(fd, resp + got, sizeof resp - 1 - got)) > 0)
        got += (size_t)n;
    close(fd);
    CHECK_MSG(strncmp(resp, "HTTP/1.1 405", 12) == 0 && strstr(resp, "\r\nAllow: POST\r\n") &&
                  strstr(resp, "/api/view takes POST"),
              "%s", resp);
    /* the address checked without a server, as rsv_server_start checks it */
    rsv_server_params bad_host = p, bad_port = p;
    bad_host.host = "999.1.1.1";
    bad_port.port = 70000;
    CHECK(rsv_server_params_check(&p, why, sizeof why) == RSV_OK && why[0] == 0);
    CHECK(rsv_server_params_check(&bad_host, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strcmp(why, "--host 999.1.1.1: not an IPv4 address") == 0);
    CHECK(rsv_server_params_check(&bad_port, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strcmp(why, "--port 70000: must be 0 to 65535") == 0);
    CHECK(rsv_server_params_check(&bad_port, NULL, 0) == RSV_ERR_ARGUMENT);
    /* a second server on the same port: one message, with libmicrohttpd's reason in it */
    rsv_server_params taken = p;
    taken.port = port;
    rsv_server *s2 = rsv_server_create(ds, &set, NULL, &taken, why, sizeof why);
    CHECK(s2 && rsv_server_start(s2, why, sizeof why) == RSV_ERR_IO);
    char want[64];
    snprintf(want, sizeof want, "cannot listen on 127.0.0.1:%d: ", port);
    CHECK_MSG(strncmp(why, want, strlen(want)) == 0 && strstr(why, "in use") && !strchr(why, '\n'),
              "'%s'", why);
    rsv_server_free(s2);
    rsv_server_free(s);
}

/* The numbers of array `name` in a JSON body (up to max); how many, -1 if none. */
static int body_numbers(const rsv_http_response *r, const char *path1, const char *name,
                        double *out, int max)
{
    cJSON *j = cJSON_ParseWithLength((const char *)r->body, r->length);
    const cJSON *o = path1 ? cJSON_GetObjectItemCaseSensitive(j, path1) : j;
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(o, name);
    int n = cJSON_IsArray(a) ? cJSON_GetArraySize(a) : -1;
    for (int k = 0; k < n && k < max; k++)
        out[k] = cJSON_GetArrayItem(a, k)->valuedouble;
    cJSON_Delete(j);
    return n;
}

/* The viewer's lattice: GET /api/info's (from rsv_server_params), POST /api/lattice's UB from
 * a cell or a UB and its errors, and h, k, l in the trace's hit, slices and profiles. With
 * UB = I / pi, 2 pi UB = 2 I: h, k, l = Q / 2. */
static void lattice(rsv_dataset *ds)
{
    rsv_settings set;
    rsv_server_params p;
    test_settings(&set, &p);
    char why[256], buf[1024];
    rsv_http_response r;
    rsv_server *s = rsv_server_create(ds, &set, NULL, &p, why, sizeof why);
    CHECK(call(s, "GET", "/api/info", NULL, NULL, NULL, &r) == 200 &&
          error_has(&r, "\"lattice\":null"));
    rsv_http_response_free(&r);
    rsv_server_free(s);
    p.hkl = 1;
    const double pi = 3.14159265358979323846;
    for (int k = 0; k < 9; k++)
        p.ub[k] = k % 4 == 0 ? 1 / pi : 0;
    CHECK(rsv_server_params_check(&p, why, sizeof why) == RSV_OK);
    s = rsv_server_create(ds, &set, NULL, &p, why, sizeof why);
    CHECK_MSG(s != NULL, "%s", why);
    double m[9], minv[9], hlo[3], hhi[3], qlo[3], qhi[3];
    CHECK(call(s, "GET", "/api/info", NULL, NULL, NULL, &r) == 200 &&
          body_numbers(&r, "lattice", "m", m, 9) == 9 &&
          body_numbers(&r, "lattice", "minv", minv, 9) == 9 &&
          body_numbers(&r, "lattice", "lo", hlo, 3) == 3 &&
          body_numbers(&r, "lattice", "hi", hhi, 3) == 3);
    rsv_dataset_bounds(ds, qlo, qhi); /* h, k, l = Q / 2: the samples' box halved */
    for (int a = 0; a < 3; a++)
        CHECK_MSG(fabs(hlo[a] - qlo[a] / 2) < 1e-9 && fabs(hhi[a] - qhi[a] / 2) < 1e-9,
                  "axis %d: h, k, l box [%g, %g], Q box [%g, %g]", a, hlo[a], hhi[a], qlo[a],
                  qhi[a]);
    for (int k = 0; k < 9; k++)
        CHECK_MSG(fabs(m[k] - (k % 4 == 0 ? 2 : 0)) < 1e-12 &&
                      fabs(minv[k] - (k % 4 == 0 ? 0.5 : 0)) < 1e-12,
                  "m[%d] = %g, minv[%d] = %g", k, m[k], k, minv[k]);
    rsv_http_response_free(&r);
    /* a cubic cell of side a: UB = I / a */
    double ub[9];
    CHECK(call(s, "POST", "/api/lattice", NULL, NULL, "{\"cell\":[4,4,4,90,90,90]}", &r) == 200 &&
          body_numbers(&r, NULL, "ub", ub, 9) == 9);
    for (int k = 0; k < 9; k++)
        CHECK_MSG(fabs(ub[k] - (k % 4 == 0 ? 0.25 : 0)) < 1e-15, "ub[%d] = %.17g", k, ub[k]);
    rsv_http_response_free(&r);
    static const struct {
        const char *path, *body, *part;
    } bad[] = {
        {"/api/lattice", "{}", "give one of"},
        {"/api/lattice", "{\"cell\":[4,4,4,90,90,90],\"ub\":[1,0,0,0,1,0,0,0,1]}", "give one of"},
        {"/api/lattice", "{\"cell\":[4,4]}", "'cell' must be an array of 6"},
        {"/api/lattice", "{\"cell\":[4,4,4,90,90,200]}", "(0, 180)"},
        {"/api/lattice", "{\"ub\":[1,0,0,1,0,0,0,0,1]}", "singular"},
        {"/api/lattice", "{\"ub\":[1,0,0,0,1,0,0,0,1],\"orientation\":[1,0,0,0,1,0,0,0,1]}",
         "goes with 'cell'"},
        {"/api/lattice", "{\"cell\":[4,4,4,90,90,90],\"orientation\":[1,0,0,0,2,0,0,0,1]}",
         "rotation"},
        {"/api/slice",
         "{\"origin\":[0,0,0],\"u\":[1,0,0],\"v\":[0,1,0],\"ub\":[0,0,0,0,0,0,0,0,0],"
         "\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}",
         "field 'ub': the UB matrix is singular"},
        {"/api/profile",
         "{\"from\":[0,0,0],\"to\":[0,0,1],\"ub\":[1,2],\"view\":{\"eye\":[0,0,1],\"forward\":[1,"
         "0,0]}}",
         "'ub' must be an array of 9"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        CHECK_MSG(call(s, "POST", bad[i].path, NULL, NULL, bad[i].body, &r) == 400 &&
                      error_has(&r, bad[i].part),
                  "%s %s", bad[i].path, bad[i].body);
        rsv_http_response_free(&r);
    }
    /* the trace's hit in h, k, l: Q / 2 */
    snprintf(buf, sizeof buf,
             "{\"session\":\"L\",\"eye\":[0.06,-0.04,0.04],\"forward\":[-1,0.8,-0.5],"
             "\"width\":40,\"height\":30,\"pixel\":[20,15],\"ub\":[%.17g,0,0,0,%.17g,0,0,0,%.17g]}",
             1 / pi, 1 / pi, 1 / pi);
    double q[3], h[3];
    CHECK(call(s, "POST", "/api/trace", NULL, NULL, buf, &r) == 200 &&
          body_numbers(&r, "hit", "q", q, 3) == 3 && body_numbers(&r, "hit", "hkl", h, 3) == 3);
    for (int a = 0; a < 3; a++)
        CHECK_MSG(fabs(h[a] - q[a] / 2) < 1e-12, "hkl %g for q %g", h[a], q[a]);
    rsv_http_response_free(&r);
    /* a profile from h, k, l = 0 to (0, 0, 0.005): Q from 0 to (0, 0, 0.01), 0.0025 apart */
    snprintf(buf, sizeof buf,
             "{\"from\":[0,0,0],\"to\":[0,0,0.005],\"n\":5,\"ub\":[%.17g,0,0,0,%.17g,0,0,0,%.17g],"
             "\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,0]}}",
             1 / pi, 1 / pi, 1 / pi);
    double sv[5];
    CHECK(call(s, "POST", "/api/profile", NULL, NULL, buf, &r) == 200 &&
          body_numbers(&r, NULL, "s", sv, 5) == 5);
    for (int k = 0; k < 5; k++)
        CHECK_MSG(fabs(sv[k] - 0.0025 * k) < 1e-15, "s[%d] = %.17g", k, sv[k]);
    rsv_http_response_free(&r);
    /* a slice in h, k, l (its values are tested by tests/python/test_hkl.py): a PNG */
    snprintf(buf, sizeof buf,
             "{\"origin\":[0,0,0.0025],\"u\":[0.01,0,0],\"v\":[0,0.01,0],\"width\":16,\"height\":"
             "16,\"ub\":[%.17g,0,0,0,%.17g,0,0,0,%.17g],\"view\":{\"eye\":[0,0,1],\"forward\":[1,0,"
             "0]}}",
             1 / pi, 1 / pi, 1 / pi);
    CHECK(call(s, "POST", "/api/slice", NULL, NULL, buf, &r) == 200 &&
          strcmp(r.content_type, "image/png") == 0 && r.length > 1000);
    rsv_http_response_free(&r);
    rsv_server_free(s);
    p.ub[4] = 0; /* a singular lattice: refused by the check, dropped by the server */
    CHECK(rsv_server_params_check(&p, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strstr(why, "lattice: the UB matrix is singular"));
}

int main(void)
{
    rsv_dataset *ds = make_dataset();
    handlers(ds);
    interp_power(ds);
    tf_cap(ds);
    over_http(ds);
    lattice(ds);
    rsv_dataset_free(ds);
    return check_report("test_server");
}
