/* routes.c — which handler answers a request: the body limit and the access token first,
 * then the table of {path, method, handler} for /api/ (an unknown path 404, a known one
 * asked with another method 405 with an Allow header), and the embedded static files for
 * every other path (GET only). */
#include <stdio.h>
#include <string.h>

#include "handlers.h"

typedef struct route {
    const char *path, *method;
    rsv__handler_fn handler;
} route;

/* docs/api.md describes each. */
static const route routes[] = {
    {"/api/info", "GET", rsv__handle_info},
    {"/api/histogram", "GET", rsv__handle_histogram},
    {"/api/view", "POST", rsv__handle_view},
    {"/api/frame", "GET", rsv__handle_frame},
    {"/api/trace", "POST", rsv__handle_trace},
    {"/api/slice", "POST", rsv__handle_slice},
    {"/api/grid", "POST", rsv__handle_grid},
    {"/api/profile", "POST", rsv__handle_profile},
    {"/api/lattice", "POST", rsv__handle_lattice},
    {"/api/settings/parse", "POST", rsv__handle_settings_parse},
    {"/api/settings/export", "POST", rsv__handle_settings_export},
};
#define ROUTE_COUNT (sizeof routes / sizeof *routes)

/* 405: `path` is served, but not for this method; Allow lists the methods it takes. */
static void method_not_allowed(const char *path, const char *allow, rsv_http_response *r)
{
    rsv__respond_error(r, 405, "%.200s takes %s", path, allow);
    snprintf(r->headers, sizeof r->headers, "Allow: %s\n", allow);
}

static void route_api(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    char allow[64] = ""; /* the methods the path takes, "GET, POST" */
    for (size_t i = 0; i < ROUTE_COUNT; i++) {
        if (strcmp(q->path, routes[i].path) != 0)
            continue;
        if (strcmp(q->method, routes[i].method) == 0) {
            routes[i].handler(s, q, r);
            return;
        }
        snprintf(allow + strlen(allow), sizeof allow - strlen(allow), "%s%s", allow[0] ? ", " : "",
                 routes[i].method);
    }
    if (allow[0])
        method_not_allowed(q->path, allow, r);
    else
        rsv__respond_error(r, 404, "no such API: %.200s", q->path);
}

static void serve_static(const char *path, rsv_http_response *r)
{
    if (strcmp(path, "/") == 0)
        path = "/index.html";
    for (const rsv__static_file *f = rsv__static_files; f->path; f++)
        if (strcmp(f->path, path) == 0) {
            rsv__respond(r, 200, f->content_type, f->data, f->length);
            snprintf(r->headers, sizeof r->headers, "Cache-Control: no-cache\n");
            return;
        }
    rsv__respond_error(r, 404, "no such page: %.200s", path);
}

void rsv_server_handle(rsv_server *s, const char *method, const char *path, const char *query,
                       const char *token, const uint8_t *body, size_t length, rsv_http_response *r)
{
    memset(r, 0, sizeof *r);
    if (length > s->params.max_body) {
        rsv__respond_error(r, 400, "the body is over the limit of %zu bytes", s->params.max_body);
        return;
    }
    if (strncmp(path, "/api/", 5) != 0) {
        if (strcmp(method, "GET") != 0) {
            rsv__respond_error(r, 405, "only GET for %.200s", path);
            snprintf(r->headers, sizeof r->headers, "Allow: GET\n");
        } else {
            serve_static(path, r);
        }
        return;
    }
    if (s->token[0] && (!token || strcmp(token, s->token) != 0)) {
        rsv__respond_error(r, 403, "this server needs its access token (printed when it started)");
        return;
    }
    const rsv__request q = {method, path, query, body, length};
    route_api(s, &q, r);
}
