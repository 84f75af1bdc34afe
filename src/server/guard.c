/* guard.c — who may talk to the server, and for how long (issue #22): the Host and Origin
 * of every request on a loopback server (DNS rebinding, cross-site requests), JSON bodies
 * only, URLs without NUL bytes, and deadlines for a request's headers and body (a client
 * that dribbles a byte every few seconds would otherwise hold a connection forever: the idle
 * timeout never fires). */
#include <math.h>
#include <microhttpd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "server.h"

/* ---- names: Host and Origin ----------------------------------------------------------- */

/* 1 if `host` (a Host header's value, or an Origin's host[:port]) is a loopback name:
 * 127.0.0.1, localhost or [::1], with a port or none (any port: an SSH tunnel's local port
 * is not ours, and DNS rebinding needs another name). */
static int our_name(const char *host, int port)
{
    (void)port;
    static const char *const names[] = {"127.0.0.1", "localhost", "[::1]"};
    for (size_t k = 0; k < sizeof names / sizeof *names; k++) {
        const size_t n = strlen(names[k]);
        if (strncasecmp(host, names[k], n) != 0)
            continue;
        if (host[n] == '\0')
            return 1;
        char *end;
        const long p = host[n] == ':' ? strtol(host + n + 1, &end, 10) : -1;
        if (p > 0 && p < 65536 && *end == '\0')
            return 1;
    }
    return 0;
}

int rsv__guard_refuse(const rsv_server *s, struct MHD_Connection *c, const char *method,
                      const char *url, char *why, size_t size)
{
    (void)url;
    const char *host = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Host");
    const char *origin = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Origin");
    if (s->loopback) {
        /* a page of another site, its name pointed at 127.0.0.1, may not read or drive us */
        if (!host || !our_name(host, s->port)) {
            snprintf(why, size,
                     "Host '%.60s' is not a name of this server (127.0.0.1:%d or "
                     "localhost:%d): refused, as a page of another site would send it",
                     host ? host : "", s->port, s->port);
            return 403;
        }
        if (origin && strcmp(origin, "null") != 0) {
            const char *p = strncmp(origin, "http://", 7) == 0 ? origin + 7 : NULL;
            if (!p || !our_name(p, s->port)) {
                snprintf(why, size,
                         "a request from the page of '%.60s' (its Origin) is refused: "
                         "only this server's own page may use the API",
                         origin);
                return 403;
            }
        }
    } else if (origin && host) { /* the token guards; a page of another origin still may not */
        const char *p = strncmp(origin, "http://", 7) == 0 ? origin + 7 : origin;
        if (strcasecmp(p, host) != 0) {
            snprintf(why, size,
                     "a request from the page of '%.60s' (its Origin) is refused: "
                     "only this server's own page may use the API",
                     origin);
            return 403;
        }
    }
    if (strcmp(method, "POST") == 0) { /* a form or a text/plain "simple request" is not JSON */
        const char *type = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type");
        if (!type || strncasecmp(type, "application/json", 16) != 0 ||
            (type[16] != '\0' && type[16] != ';' && type[16] != ' ')) {
            snprintf(why, size,
                     "a POST body must be JSON (Content-Type: application/json), "
                     "not '%.60s'",
                     type ? type : "(none)");
            return 415;
        }
    }
    return 0;
}

/* ---- the URL: %HH decoded, but never %00 ------------------------------------------------ */

static int hex(int ch)
{
    return ch >= '0' && ch <= '9'   ? ch - '0'
           : ch >= 'a' && ch <= 'f' ? ch - 'a' + 10
           : ch >= 'A' && ch <= 'F' ? ch - 'A' + 10
                                    : -1;
}

size_t rsv__guard_unescape(void *cls, struct MHD_Connection *c, char *text)
{
    (void)cls;
    (void)c;
    char *out = text;
    for (const char *p = text; *p; p++) {
        const int hi = p[0] == '%' ? hex((unsigned char)p[1]) : -1,
                  lo = hi >= 0 ? hex((unsigned char)p[2]) : -1;
        if (hi >= 0 && lo >= 0 &&
            (hi | lo) != 0) { /* %00 stays as it is: "/app.js%00.png" is not app.js */
            *out++ = (char)(16 * hi + lo);
            p += 2;
        } else if (*p == '+') {
            *out++ = ' ';
        } else {
            *out++ = *p;
        }
    }
    *out = '\0';
    return (size_t)(out - text);
}

/* ---- deadlines ---------------------------------------------------------------------------- */

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

void rsv__guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
                       enum MHD_ConnectionNotificationCode toe)
{
    rsv_server *s = cls;
    rsv__guard *g = &s->guard;
    pthread_mutex_lock(&g->lock);
    if (toe == MHD_CONNECTION_NOTIFY_STARTED) {
        const union MHD_ConnectionInfo *info =
            MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
        *socket_context = NULL;
        for (int k = 0; info && k < RSV__GUARD_SLOTS; k++)
            if (!g->slot[k].used) {
                g->slot[k] = (rsv__guard_slot){.used = 1,
                                               .fd = info->connect_fd,
                                               .since = now(),
                                               .stage = RSV__WAIT_HEADERS};
                *socket_context = &g->slot[k];
                break;
            }
    } else if (*socket_context) {
        ((rsv__guard_slot *)*socket_context)->used = 0;
        *socket_context = NULL;
    }
    pthread_mutex_unlock(&g->lock);
}

void rsv__guard_stage(rsv_server *s, struct MHD_Connection *c, int stage)
{
    const union MHD_ConnectionInfo *info =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
    rsv__guard_slot *slot = info ? info->socket_context : NULL;
    if (!slot)
        return;
    pthread_mutex_lock(&s->guard.lock);
    slot->stage = stage;
    slot->since = now();
    pthread_mutex_unlock(&s->guard.lock);
}

/* Every half second: a connection past its stage's deadline is shut down (its thread in
 * libmicrohttpd then sees the end of the stream and closes it). */
static void *watch(void *arg)
{
    rsv_server *s = arg;
    rsv__guard *g = &s->guard;
    pthread_mutex_lock(&g->lock);
    while (!g->stop) {
        const double t = now();
        for (int k = 0; k < RSV__GUARD_SLOTS; k++) {
            rsv__guard_slot *q = &g->slot[k];
            const double limit = q->stage == RSV__WAIT_HEADERS ? g->header_deadline
                                 : q->stage == RSV__WAIT_BODY  ? g->body_deadline
                                                               : INFINITY;
            if (q->used && !q->shut && t - q->since > limit) {
                shutdown(q->fd, SHUT_RDWR);
                q->shut = 1;
                g->closed++;
            }
        }
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_nsec += 500000000L;
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec++;
            until.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&g->wake, &g->lock, &until);
    }
    pthread_mutex_unlock(&g->lock);
    return NULL;
}

int rsv__guard_start(rsv_server *s)
{
    rsv__guard *g = &s->guard;
    g->header_deadline = s->params.timeout < 10 ? s->params.timeout : 10;
    g->body_deadline = 6.0 * s->params.timeout;
    if (pthread_create(&g->thread, NULL, watch, s) != 0)
        return -1;
    g->running = 1;
    return 0;
}

void rsv__guard_stop(rsv_server *s)
{
    rsv__guard *g = &s->guard;
    if (!g->running)
        return;
    pthread_mutex_lock(&g->lock);
    g->stop = 1;
    pthread_cond_signal(&g->wake);
    pthread_mutex_unlock(&g->lock);
    pthread_join(g->thread, NULL);
    g->running = 0;
}
