/* http.c — the server's life and its HTTP glue (libmicrohttpd): one thread per connection
 * (long polls block), connection limits and timeouts, request bodies collected up to the
 * limit, the access token for non-loopback addresses. */
#include <arpa/inet.h>
#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <microhttpd.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rsv.h"
#include "server.h"

void rsv_server_params_init(rsv_server_params *p)
{
    memset(p, 0, sizeof *p);
    p->host = "127.0.0.1";
    p->port = 8080;
    p->max_body = 1 << 20;
    p->max_sessions = 16;
    p->frame_wait = 10;
    p->timeout = 30;
    p->max_memory = (size_t)1 << 30;
}

static int is_loopback(const char *host)
{
    return strcmp(host, "127.0.0.1") == 0 || strcmp(host, "localhost") == 0 ||
           strcmp(host, "::1") == 0 || strncmp(host, "127.", 4) == 0;
}

static int random_token(char *out, size_t size)
{
    unsigned char bytes[16];
    int fd = open("/dev/urandom", O_RDONLY);
    if (fd < 0 || read(fd, bytes, sizeof bytes) != (ssize_t)sizeof bytes) {
        if (fd >= 0)
            close(fd);
        return -1;
    }
    close(fd);
    for (size_t i = 0; i < sizeof bytes && 2 * i + 2 < size; i++)
        snprintf(out + 2 * i, 3, "%02x", bytes[i]);
    return 0;
}

rsv_server *rsv_server_create(const rsv_dataset *ds, const rsv_settings *defaults, const rsv_tf *tf,
                              const rsv_server_params *params, char *error, size_t size)
{
    rsv_server *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(error, size, "out of memory");
        return NULL;
    }
    if (params)
        s->params = *params;
    else
        rsv_server_params_init(&s->params);
    if (!s->params.host)
        s->params.host = "127.0.0.1";
    if (s->params.max_sessions < 1 || s->params.max_sessions > 64)
        s->params.max_sessions = 16;
    if (s->params.max_body == 0)
        s->params.max_body = 1 << 20;
    if (s->params.timeout < 1 || s->params.timeout > 3600)
        s->params.timeout = 30;
    if (!(s->params.frame_wait > 0) || s->params.frame_wait > 3600)
        s->params.frame_wait = 10; /* a zero-filled struct: the default, not a busy poll */
    if (s->params.max_memory == 0)
        s->params.max_memory = (size_t)1 << 30;
    if (s->params.hkl && rsv_ub_check(s->params.ub, NULL, 0) != RSV_OK)
        s->params.hkl = 0; /* (rsv_server_params_check names it) */
    pthread_cond_init(&s->memory_freed, NULL);
    s->dataset = ds;
    s->defaults = *defaults;
    pthread_mutex_init(&s->lock, NULL);
    pthread_mutex_init(&s->slice_lock, NULL);
    pthread_mutex_init(&s->guard.lock, NULL);
    pthread_cond_init(&s->guard.wake, NULL);
    s->loopback = is_loopback(s->params.host);
    s->tf = rsv_tf_create();
    int copied = s->tf != NULL;
    if (copied && tf) { /* copy the caller's transfer function point by point */
        double x[RSV_TF_MAX_POINTS], rgba[RSV_TF_MAX_POINTS][4];
        int n = rsv_tf_count(tf);
        for (int k = 0; k < n; k++)
            rsv_tf_point(tf, k, &x[k], rgba[k]);
        copied = rsv_tf_set_points(s->tf, n, x, (const double(*)[4])rgba) == RSV_OK;
    }
    if (!copied) {
        snprintf(error, size, "out of memory");
        rsv_server_free(s);
        return NULL;
    }
    if (!ds || rsv_dataset_count(ds) == 0 || !(s->defaults.field.radius > 0)) {
        snprintf(error, size, "the server needs a loaded dataset and an interpolation radius");
        rsv_server_free(s);
        return NULL;
    }
    if (!is_loopback(s->params.host) && random_token(s->token, sizeof s->token) != 0) {
        snprintf(error, size, "cannot read /dev/urandom for the access token");
        rsv_server_free(s);
        return NULL;
    }
    rsv__server_histogram(ds, -INFINITY, s->histogram); /* what the TF editor draws */
    /* the initial camera: the default one of conventions §5 unless the settings give one */
    if (!s->defaults.render.camera_set) {
        double lo[3], hi[3];
        rsv_dataset_bounds(ds, lo, hi);
        rsv_default_camera(lo, hi, s->defaults.render.fov_deg, s->defaults.render.width,
                           s->defaults.render.height, s->defaults.render.eye,
                           s->defaults.render.forward);
        s->defaults.render.camera_set = 1;
    }
    return s;
}

typedef struct request_state {
    uint8_t *body;
    size_t len, cap;
    int too_big;
} request_state;

static void add_headers(struct MHD_Response *resp, const char *headers)
{
    char line[256];
    for (const char *p = headers; p && *p;) {
        const char *nl = strchr(p, '\n');
        size_t len = nl ? (size_t)(nl - p) : strlen(p);
        if (len < sizeof line) {
            memcpy(line, p, len);
            line[len] = '\0';
            char *colon = strchr(line, ':');
            if (colon) {
                *colon = '\0';
                MHD_add_response_header(resp, line, colon + 1 + (colon[1] == ' '));
            }
        }
        p = nl ? nl + 1 : p + len;
    }
}

typedef struct query_build {
    char buf[1024];
    size_t len;
} query_build;

static enum MHD_Result collect_arg(void *cls, enum MHD_ValueKind kind, const char *key,
                                   const char *value)
{
    (void)kind;
    query_build *q = cls;
    int n = snprintf(q->buf + q->len, sizeof q->buf - q->len, "%s%s=%s", q->len ? "&" : "", key,
                     value ? value : "");
    if (n > 0 && q->len + (size_t)n < sizeof q->buf)
        q->len += (size_t)n;
    return MHD_YES;
}

/* `status` with a JSON error {"error": why}; the connection is closed after it. */
static enum MHD_Result queue_error(struct MHD_Connection *c, int status, const char *why)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "error", why);
    char *text = o ? cJSON_PrintUnformatted(o) : NULL;
    cJSON_Delete(o);
    if (!text)
        return MHD_NO;
    struct MHD_Response *resp = MHD_create_response_from_buffer(strlen(text), text,
                                                                MHD_RESPMEM_MUST_COPY);
    cJSON_free(text);
    if (!resp)
        return MHD_NO;
    MHD_add_response_header(resp, "Content-Type", "application/json");
    MHD_add_response_header(resp, "Connection", "close");
    enum MHD_Result ret = MHD_queue_response(c, (unsigned)status, resp);
    MHD_destroy_response(resp);
    return ret;
}

/* 400 with a JSON error for a body over the limit; the connection is closed after it. */
static enum MHD_Result queue_too_big(const rsv_server *s, struct MHD_Connection *c)
{
    char msg[128];
    int n = snprintf(msg, sizeof msg, "{\"error\":\"the body is over the limit of %zu bytes\"}",
                     s->params.max_body);
    struct MHD_Response *resp = MHD_create_response_from_buffer((size_t)n, msg,
                                                                MHD_RESPMEM_MUST_COPY);
    if (!resp)
        return MHD_NO;
    MHD_add_response_header(resp, "Content-Type", "application/json");
    MHD_add_response_header(resp, "Connection", "close");
    enum MHD_Result ret = MHD_queue_response(c, 400, resp); /* 400, as issue #5 asks (not 413) */
    MHD_destroy_response(resp);
    return ret;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version, const char *upload,
                                  size_t *upload_size, void **con_cls)
{
    (void)version;
    rsv_server *s = cls;
    request_state *st = *con_cls;
    if (!st) { /* the first call: headers only */
        st = calloc(1, sizeof *st);
        if (!st)
            return MHD_NO;
        *con_cls = st;
        char why[256];
        const int refused = rsv__guard_refuse(s, c, method, url, why, sizeof why);
        if (refused) {
            st->too_big = 2; /* answered: its body, if any, is dropped unread */
            return queue_error(c, refused, why);
        }
        rsv__guard_stage(s, c,
                         strcmp(method, "POST") == 0 || strcmp(method, "PUT") == 0 ? RSV__WAIT_BODY
                                                                                   : RSV__HANDLING);
        /* A declared body over the limit is refused before it is read. */
        const char *cl = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Length");
        if (cl && strtoull(cl, NULL, 10) > s->params.max_body) {
            st->too_big = 1;
            return queue_too_big(s, c);
        }
        return MHD_YES;
    }
    if (st->too_big && *upload_size) { /* already answered: drop the rest */
        *upload_size = 0;
        return MHD_YES;
    }
    if (*upload_size) { /* a piece of the body */
        if (st->len + *upload_size > s->params.max_body) {
            st->too_big = 1;
        } else {
            if (st->len + *upload_size > st->cap) {
                size_t cap = st->cap ? st->cap : 4096;
                while (cap < st->len + *upload_size)
                    cap *= 2;
                uint8_t *p = realloc(st->body, cap);
                if (!p)
                    return MHD_NO;
                st->body = p;
                st->cap = cap;
            }
            memcpy(st->body + st->len, upload, *upload_size);
            st->len += *upload_size;
        }
        *upload_size = 0;
        return MHD_YES;
    }
    if (st->too_big == 2)
        return MHD_YES;                    /* refused: answered */
    rsv__guard_stage(s, c, RSV__HANDLING); /* the body is in: a long poll may wait */
    query_build q = {"", 0};
    MHD_get_connection_values(c, MHD_GET_ARGUMENT_KIND, collect_arg, &q);
    const char *token = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "X-RSV-Token");
    if (!token)
        token = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "token");
    if (st->too_big)
        return queue_too_big(s, c);
    rsv_http_response r;
    rsv_server_handle(s, method, url, q.buf, token, st->body, st->len, &r);
    struct MHD_Response *resp = MHD_create_response_from_buffer(r.length, r.body,
                                                                MHD_RESPMEM_MUST_FREE);
    if (!resp) {
        free(r.body);
        return MHD_NO;
    }
    MHD_add_response_header(resp, "Content-Type", r.content_type ? r.content_type : "text/plain");
    MHD_add_response_header(resp, "X-Content-Type-Options", "nosniff");
    MHD_add_response_header(resp, "Access-Control-Expose-Headers",
                            "X-RSV-Seq, X-RSV-Level, X-RSV-Stride, X-RSV-Final, X-RSV-Seconds, "
                            "X-RSV-Rays, X-RSV-Device, X-RSV-Plot");
    add_headers(resp, r.headers);
    enum MHD_Result ret = MHD_queue_response(c, (unsigned)r.status, resp);
    MHD_destroy_response(resp);
    return ret;
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
    (void)toe;
    rsv__guard_stage(
        cls, c, RSV__WAIT_HEADERS); /* the next request's headers, on a kept-alive connection */
    request_state *st = *con_cls;
    if (st) {
        free(st->body);
        free(st);
    }
    *con_cls = NULL;
}

/* libmicrohttpd's own messages: those of the starting thread while it starts go into our
 * error (a failed start is then one line, not two); any other goes to stderr as
 * libmicrohttpd would print it, named (a connection limit reached, a thread not made). */
static void on_mhd_log(void *cls, const char *fmt, va_list ap)
{
    rsv_server *s = cls;
    if (!atomic_load(&s->starting) || !pthread_equal(pthread_self(), s->starter)) {
        fputs("rsv serve: libmicrohttpd: ", stderr);
        vfprintf(stderr, fmt, ap);
        return;
    }
    vsnprintf(s->start_error, sizeof s->start_error, fmt, ap);
    size_t n = strlen(s->start_error);
    while (n && (s->start_error[n - 1] == '\n' || s->start_error[n - 1] == '.'))
        s->start_error[--n] = '\0';
}

/* The socket address of params; RSV_ERR_ARGUMENT with the reason if it is not one. */
static rsv_status server_address(const rsv_server_params *p, struct sockaddr_in *addr, char *error,
                                 size_t size)
{
    memset(addr, 0, sizeof *addr);
    addr->sin_family = AF_INET;
    const char *host = p->host && strcmp(p->host, "localhost") == 0 ? "127.0.0.1" : p->host;
    if (!host || inet_pton(AF_INET, host, &addr->sin_addr) != 1) {
        if (error && size)
            snprintf(error, size, "--host %s: not an IPv4 address", p->host ? p->host : "(none)");
        return RSV_ERR_ARGUMENT;
    }
    if (p->port < 0 || p->port > 65535) {
        if (error && size)
            snprintf(error, size, "--port %d: must be 0 to 65535", p->port);
        return RSV_ERR_ARGUMENT;
    }
    addr->sin_port = htons((uint16_t)p->port);
    if (error && size)
        error[0] = '\0';
    return RSV_OK;
}

rsv_status rsv_server_params_check(const rsv_server_params *p, char *error, size_t size)
{
    struct sockaddr_in addr;
    char why[160];
    if (p->hkl && rsv_ub_check(p->ub, why, sizeof why) != RSV_OK) {
        if (error && size)
            snprintf(error, size, "the lattice: %s", why);
        return RSV_ERR_ARGUMENT;
    }
    return server_address(p, &addr, error, size);
}

rsv_status rsv_server_start(rsv_server *s, char *error, size_t size)
{
    struct sockaddr_in addr;
    RSV__TRY(server_address(&s->params, &addr, error, size));
    s->starter = pthread_self();
    s->start_error[0] = '\0';
    atomic_store(&s->starting, 1);
    struct MHD_Daemon *d = MHD_start_daemon(
        MHD_USE_THREAD_PER_CONNECTION | MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_ERROR_LOG,
        (uint16_t)s->params.port, NULL, NULL, on_request, s, MHD_OPTION_EXTERNAL_LOGGER, on_mhd_log,
        s, MHD_OPTION_SOCK_ADDR, &addr, MHD_OPTION_NOTIFY_COMPLETED, on_completed, s,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)s->params.timeout, MHD_OPTION_CONNECTION_LIMIT,
        (unsigned)256,
        /* off loopback, one address may hold a quarter of the connections (on loopback every
         * client is 127.0.0.1: the deadlines guard there) */
        MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned)(s->loopback ? 0 : 64),
        MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)65536, MHD_OPTION_NOTIFY_CONNECTION,
        rsv__guard_notify, s, MHD_OPTION_UNESCAPE_CALLBACK, rsv__guard_unescape, s, MHD_OPTION_END);
    const int saved = errno;
    atomic_store(&s->starting, 0); /* (from here on, every message goes to stderr) */
    if (!d) {
        snprintf(error, size, "cannot listen on %s:%d: %s", s->params.host, s->params.port,
                 s->start_error[0] ? s->start_error : strerror(saved));
        return RSV_ERR_IO;
    }
    s->daemon = d;
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(d, MHD_DAEMON_INFO_BIND_PORT);
    int port = info ? info->port : s->params.port;
    s->port = port;
    if (rsv__guard_start(s) != 0) {
        snprintf(error, size, "cannot start the thread that keeps the connections' deadlines");
        return RSV_ERR_IO;
    }
    /* every address: a browser needs one of them (the machine's name) */
    char name[128] = "";
    const char *shown = s->params.host;
    if (addr.sin_addr.s_addr == htonl(INADDR_ANY) && gethostname(name, sizeof name - 1) == 0 &&
        name[0])
        shown = name;
    snprintf(s->url, sizeof s->url, "http://%s:%d/%s%s", shown, port, s->token[0] ? "?token=" : "",
             s->token);
    return RSV_OK;
}

const char *rsv_server_url(const rsv_server *s) { return s->url; }

void rsv_server_free(rsv_server *s)
{
    if (!s)
        return;
    if (s->daemon)
        MHD_stop_daemon(s->daemon);
    rsv__guard_stop(s);
    pthread_mutex_destroy(&s->guard.lock);
    pthread_cond_destroy(&s->guard.wake);
    pthread_cond_destroy(&s->memory_freed);
    rsv__sessions_free(s);
    rsv_tf_free(s->tf);
    pthread_mutex_destroy(&s->lock);
    pthread_mutex_destroy(&s->slice_lock);
    free(s);
}
