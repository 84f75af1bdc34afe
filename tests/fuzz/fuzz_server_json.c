/* fuzz_server_json.c — the JSON request handlers of the viewer's server, called without a
 * socket (rsv_server_handle). The first byte picks the route and method, the rest is the
 * body (POST) or the query string (GET). Every answer has a known status and a content type;
 * every error is JSON {"error": "..."}; a 200 from a JSON route is valid JSON. */
#include <string.h>

#include <cjson/cJSON.h>

#include "fuzz.h"

static rsv_dataset *dataset;
static rsv_server *server;

/* A small server: 512 samples on a jittered 8x8x8 lattice, radius 1.5 cells. */
static void setup(void)
{
    rsv_load_options opt;
    rsv_load_options_init(&opt);
    dataset = rsv_dataset_create(&opt);
    FUZZ_CHECK(dataset != NULL);
    double x[512], y[512], z[512], in[512];
    for (int i = 0; i < 512; i++) {
        x[i] = 1 + 0.01 * (i % 8) + 1e-4 * (i % 7);
        y[i] = 0.01 * (i / 8 % 8);
        z[i] = 0.01 * (i / 64);
        in[i] = 1 + (i * 37 % 1000);
    }
    FUZZ_CHECK(rsv_dataset_append(dataset, 512, x, y, z, in, NULL) == RSV_OK);
    rsv_settings set;
    rsv_settings_init(&set);
    set.field.radius = 0.015;
    set.render.width = set.render.height = 16;
    rsv_server_params p;
    rsv_server_params_init(&p);
    p.max_body = 1 << 16;
    p.threads = 1;
    p.frame_wait = 0.05;
    char why[256];
    server = rsv_server_create(dataset, &set, NULL, &p, why, sizeof why);
    FUZZ_CHECK(server != NULL);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const struct {
        const char *method, *path;
        int json; /* the 200 answer is JSON */
    } routes[] = {{"POST", "/api/view", 1},
                  {"GET", "/api/frame", 0},
                  {"POST", "/api/trace", 1},
                  {"POST", "/api/slice", 0},
                  {"POST", "/api/settings/parse", 1},
                  {"POST", "/api/settings/export", 1},
                  {"GET", "/api/info", 1},
                  {"GET", "/index.html", 0},
                  {"POST", "/api/info", 1},
                  {"GET", "/api/nothing", 1}};
    if (size < 1)
        return 0;
    if (!server)
        setup();
    const int route = data[0] % (sizeof routes / sizeof *routes);
    /* Bodies go as they are (bytes, not a C string); queries end at a NUL. */
    char query[1024];
    size_t qn = size - 1 < sizeof query - 1 ? size - 1 : sizeof query - 1;
    memcpy(query, data + 1, qn);
    query[qn] = '\0';
    const int post = strcmp(routes[route].method, "POST") == 0;
    rsv_http_response r;
    rsv_server_handle(server, routes[route].method, routes[route].path, post ? NULL : query, NULL,
                      post ? data + 1 : NULL, post ? size - 1 : 0, &r);
    static const int known[] = {200, 204, 400, 404,
                                405, 500, 503}; /* what the handlers (src/server/) answer */
    int ok = 0;
    for (size_t k = 0; k < sizeof known / sizeof *known; k++)
        ok |= r.status == known[k];
    FUZZ_CHECK(ok);
    FUZZ_CHECK(r.content_type != NULL);
    FUZZ_CHECK(r.length == 0 || r.body != NULL);
    FUZZ_CHECK(memchr(r.headers, '\0', sizeof r.headers) != NULL);
    if (r.status == 204)
        FUZZ_CHECK(r.length == 0);
    else if (r.status != 200 || routes[route].json) {
        cJSON *j = cJSON_ParseWithLength((const char *)r.body, r.length);
        FUZZ_CHECK(j != NULL);
        if (r.status != 200) {
            const cJSON *e = cJSON_GetObjectItemCaseSensitive(j, "error");
            FUZZ_CHECK(cJSON_IsString(e) && e->valuestring[0] != '\0');
        }
        cJSON_Delete(j);
    }
    rsv_http_response_free(&r);
    return 0;
}
