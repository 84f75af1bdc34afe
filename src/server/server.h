/* server.h — the viewer's server: sessions with their own render thread, a cache
 * of fields shared read-only by all sessions, and the request handlers (internal). */
#ifndef RSV_SERVER_SERVER_H
#define RSV_SERVER_SERVER_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>

/* The library's error record and one-line failures (rsv__error, rsv__fail, RSV__FAIL_IF):
 * the server is part of librsv and reports as every part of it does. Everything else it uses
 * of the library is the public API of rsv.h. */
#include "../core/error.h"
#include "rsv.h"

#define RSV__SESSION_ID_MAX 40
#define RSV__FIELD_CACHE 3
#define RSV__VIEW_MAX_SIDE 4096 /* 64 MiB of pixels a session at most */
/* The control points a view's transfer function may have: as many as an rsv_tf holds, so
 * that the server's own TF (from --tf) is always served whole; a request over it is a 400. */
#define RSV__VIEW_TF_MAX RSV_TF_MAX_POINTS

/* What selects a field: entries with equal keys are shared. */
typedef struct rsv__field_key {
    double threshold, radius, power;
    rsv_interp_method method;
} rsv__field_key;

typedef struct rsv__cached_field {
    rsv__field_key key;
    rsv_field *field;
    rsv_dataset *filtered; /* the samples above the key's threshold (rsv_dataset_copy); NULL:
                              the server's dataset itself */
    int users;
    uint64_t last_used;
} rsv__cached_field;

/* A requested view: camera, image, field and transfer function. */
typedef struct rsv__view {
    int width, height;
    double eye[3], forward[3], fov, step, background[3];
    rsv_render_mode mode;
    rsv__field_key key;
    int tf_n;
    double tf_x[RSV__VIEW_TF_MAX], tf_rgba[RSV__VIEW_TF_MAX][4]; /* rgba in [0, 1] */
} rsv__view;

typedef struct rsv__session {
    char id[RSV__SESSION_ID_MAX];
    struct rsv_server *server;
    pthread_t thread;
    int started, quit;
    pthread_mutex_t lock;
    pthread_cond_t changed;
    rsv__view pending;
    int has_pending;
    uint64_t seq;           /* the latest view asked for */
    rsv_renderer *renderer; /* used by the session's thread only (cancel from any) */
    /* the latest finished level */
    uint64_t result_seq;
    int result_level, result_stride, result_final;
    uint8_t *png;
    size_t png_len;
    double seconds;
    uint64_t rays, estimates;
    rsv_device device;   /* where the last view was rendered */
    double lo[3], hi[3]; /* the bounds and count of the samples the last view kept */
    size_t samples;
    int users;          /* requests holding the session (under the server's lock) */
    uint64_t error_seq; /* the view that failed, and why */
    char error[256];
    uint64_t last_used;
} rsv__session;

/* Deadlines of the connections (guard.c): a slot a connection, its stage and since when. */
#define RSV__GUARD_SLOTS 512
enum { RSV__WAIT_HEADERS, RSV__WAIT_BODY, RSV__HANDLING };
typedef struct rsv__guard_slot {
    int used, shut, stage, fd;
    double since;
} rsv__guard_slot;
typedef struct rsv__guard {
    pthread_mutex_t lock;
    pthread_cond_t wake;
    pthread_t thread;
    int running, stop;
    double header_deadline, body_deadline; /* seconds from a connection's start (or its last
                                              request's end) to its headers; headers to body */
    unsigned long closed;                  /* connections shut for a deadline */
    rsv__guard_slot slot[RSV__GUARD_SLOTS];
} rsv__guard;

struct MHD_Connection;
enum MHD_ConnectionNotificationCode;
/* 0, or the HTTP status (403, 415) with the reason in why, for a request refused for its
 * Host, Origin or Content-Type. */
int rsv__guard_refuse(const struct rsv_server *s, struct MHD_Connection *c, const char *method,
                      const char *url, char *why, size_t size);
/* libmicrohttpd's %HH decoding, except %00 (MHD_OPTION_UNESCAPE_CALLBACK). */
size_t rsv__guard_unescape(void *cls, struct MHD_Connection *c, char *text);
/* MHD_OPTION_NOTIFY_CONNECTION: a connection's slot taken and freed. */
void rsv__guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
                       enum MHD_ConnectionNotificationCode toe);
/* The connection's request is at `stage` from now on. */
void rsv__guard_stage(struct rsv_server *s, struct MHD_Connection *c, int stage);
int rsv__guard_start(struct rsv_server *s);
void rsv__guard_stop(struct rsv_server *s);

struct rsv_server {
    rsv_server_params params;
    const rsv_dataset *dataset;
    rsv_settings defaults;
    rsv_tf *tf;     /* the initial transfer function */
    char token[40]; /* "" when not required */
    char url[256];
    void *daemon;               /* struct MHD_Daemon * */
    char start_error[160];      /* libmicrohttpd's message while starting (else not kept) */
    atomic_int starting;        /* 1 during MHD_start_daemon; its threads log after, and read it */
    pthread_t starter;          /* the thread in MHD_start_daemon (its messages are the error) */
    pthread_mutex_t lock;       /* sessions and the field cache */
    pthread_mutex_t slice_lock; /* slices write the shared field's error and counters */
    rsv__session *sessions[64];
    int session_count;
    rsv__cached_field cache[RSV__FIELD_CACHE];
    uint64_t clock;
    double histogram[64]; /* rsv__server_histogram of every sample */
    size_t memory_used;   /* bytes the views' images hold now (under lock) */
    size_t memory_peak;   /* the most they held at once */
    pthread_cond_t memory_freed;
    int loopback; /* bound to a loopback address: Host and Origin are checked */
    int port;     /* the port listened on */
    rsv__guard guard;
};

/* Sessions (sessions.c). */
/* The session `id` (created if asked), with a reference taken: release it with
 * rsv__session_release(). NULL if absent, or if every session is busy. */
rsv__session *rsv__session_get(struct rsv_server *s, const char *id, int create);
void rsv__session_release(struct rsv_server *s, rsv__session *ss);
void rsv__session_view(rsv__session *ss, const rsv__view *v);
void rsv__sessions_free(struct rsv_server *s);

/* The field for key into *out, built if needed, with a reference taken; else *out NULL and
 * the status (RSV_ERR_UNSUPPORTED: every cached field is in use; a build's own failure, e.g.
 * RSV_ERR_NOMEM or RSV_ERR_EMPTY) with err set. */
rsv_status rsv__field_acquire(struct rsv_server *s, const rsv__field_key *key,
                              rsv__cached_field **out, rsv__error *err);
void rsv__field_release(struct rsv_server *s, rsv__cached_field *c);

/* Sets a renderer up for a view over a field, on the server's device (on the CPU with
 * `cpu`: a trace casts one ray, which a GPU would not speed up). */
rsv_status rsv__view_setup(struct rsv_server *s, rsv_renderer *r, rsv_tf *tf, rsv_field *f,
                           const rsv__view *v, int cpu, rsv__error *err);

/* The embedded static files (generated from web/ at build time). */
typedef struct rsv__static_file {
    const char *path, *content_type;
    const unsigned char *data;
    size_t length;
} rsv__static_file;
extern const rsv__static_file rsv__static_files[];

/* The histogram the transfer-function editor draws: the samples with I >= threshold in 64
 * bins of conventions §4's s = log I / log I_max (I_max of the whole dataset); returns their count. */
size_t rsv__server_histogram(const rsv_dataset *ds, double threshold, double out[64]);

#endif
