/* handlers.h — what the viewer's request handlers share (internal): a request, the
 * responses (respond.c), the checks of a request's fields and the view it asks for
 * (request.c), and the handlers that the route table of routes.c dispatches to. */
#ifndef RSV_SERVER_HANDLERS_H
#define RSV_SERVER_HANDLERS_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>

#include "server.h"

/* One request, as rsv_server_handle gets it (body not NUL-terminated; may be NULL). */
typedef struct rsv__request {
    const char *method, *path, *query;
    const uint8_t *body;
    size_t length;
} rsv__request;

/* ---- responses (respond.c) ----------------------------------------------------------------- */

/* The response `status` with a copy of body[0..len) of `type` (a static string). */
void rsv__respond(rsv_http_response *r, int status, const char *type, const void *body, size_t len);
/* The response `status` with json as its body (bytes not valid UTF-8 replaced by '?'); json is
 * freed. A 500 if it cannot be printed. */
void rsv__respond_json(rsv_http_response *r, int status, cJSON *json);
/* The HTTP status of a library failure: 500 for what the server could not do (out of
 * memory, I/O, the device, a cancel by its own limits, a bug), 503 for RSV_ERR_UNSUPPORTED
 * (every cached field in use: try again), 400 for what the request asked (a bad argument,
 * no sample left). */
int rsv__http_status(rsv_status st);
/* The response `status` with the body {"error": "<the message>"}. */
void rsv__respond_error(rsv_http_response *r, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* ---- a request's fields (request.c) -------------------------------------------------------- */

/* A number field in [lo, hi]: 0, or -1 with msg naming the field and what is wrong. Absent: -1
 * if `required`, else 0 with *out kept (its default). */
int rsv__get_number(const cJSON *obj, const char *name, double lo, double hi, int required,
                    double *out, char *msg, size_t size);
/* A field of n (or 3) finite numbers, likewise. */
int rsv__get_vec(const cJSON *obj, const char *name, int n, int required, double *out, char *msg,
                 size_t size);
int rsv__get_vec3(const cJSON *obj, const char *name, int required, double *out, char *msg,
                  size_t size);
/* The optional field "ub" (a UB matrix, 9 numbers row-major, rsv_ub_check'ed): *hkl 1 with
 * it in ub, or *hkl 0 when absent; -1 with msg set when bad. */
int rsv__get_lattice(const cJSON *obj, int *hkl, double ub[9], char *msg, size_t size);

/* The lattice's JSON for the viewer: {"ub": UB, "m": 2 pi UB (h, k, l to Q), "minv": its
 * inverse (Q to h, k, l)}, each row-major, and "lo", "hi": the smallest box in h, k, l
 * around the server's samples (rsv_dataset_hkl_bounds: the box the viewer draws). */
cJSON *rsv__lattice_json(const rsv_server *s, const double ub[9]);
/* A field that must be one of names[0..count): its index into *out (absent: kept). */
int rsv__get_choice(const cJSON *obj, const char *name, const char *const *names, int count,
                    int *out, char *msg, size_t size);

/* The view a request's object asks for: the server's defaults overridden by its fields (its
 * transfer function: at most RSV__VIEW_TF_MAX points). 0, or -1 with msg set. */
int rsv__parse_view(const rsv_server *s, const cJSON *obj, rsv__view *v, char *msg, size_t size);

/* The request's JSON body, or NULL with the 400 answered (no body, malformed). */
cJSON *rsv__parse_body(const rsv__request *q, rsv_http_response *r);

/* The value of `key` in a query string (copied into out, cut to size); 0 if absent. */
int rsv__query_value(const char *query, const char *key, char *out, size_t size);

/* The session the request names ("session" in obj, else in the query) with a reference taken
 * (rsv__session_release), created if asked; NULL with the 400, 404 or 503 answered. */
rsv__session *rsv__session_of(rsv_server *s, const cJSON *obj, const char *query, int create,
                              rsv_http_response *r);

/* A transfer function as the API writes it: [[x, r, g, b, a], ...], channels 0-255. */
cJSON *rsv__tf_json(const rsv_tf *tf);

/* The view of settings as POST /api/view takes it: all of it, with the step resolved (the
 * start-up view), or with only_given what a config.txt gave (POST /api/settings/parse). */
void rsv__settings_view_json(cJSON *v, const rsv_settings *st, int only_given);

/* ---- the handlers: each answers the route routes.c gives it -------------------------------- */

typedef void (*rsv__handler_fn)(rsv_server *s, const rsv__request *q, rsv_http_response *r);

void rsv__handle_info(rsv_server *s, const rsv__request *q, rsv_http_response *r);      /* data */
void rsv__handle_histogram(rsv_server *s, const rsv__request *q, rsv_http_response *r); /* data */
void rsv__handle_slice(rsv_server *s, const rsv__request *q, rsv_http_response *r);     /* data */
void rsv__handle_grid(rsv_server *s, const rsv__request *q, rsv_http_response *r);      /* data */
void rsv__handle_profile(rsv_server *s, const rsv__request *q, rsv_http_response *r);   /* data */
void rsv__handle_lattice(rsv_server *s, const rsv__request *q, rsv_http_response *r); /* lattice */
void rsv__handle_view(rsv_server *s, const rsv__request *q, rsv_http_response *r);    /* view */
void rsv__handle_frame(rsv_server *s, const rsv__request *q, rsv_http_response *r);   /* view */
void rsv__handle_trace(rsv_server *s, const rsv__request *q, rsv_http_response *r);   /* view */
void rsv__handle_settings_parse(rsv_server *s, const rsv__request *q, rsv_http_response *r);
void rsv__handle_settings_export(rsv_server *s, const rsv__request *q, rsv_http_response *r);

#endif
