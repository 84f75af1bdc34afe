/* sessions.c — one render thread per browser session: a new view cancels the render in
 * flight at once; the thread renders progressive levels and keeps only the latest one as a
 * PNG for the page to fetch. Never a queue of stale frames. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rsv.h"
#include "server.h"

/* ---- the field cache --------------------------------------------------------------------- */

static int same_key(const rsv__field_key *a, const rsv__field_key *b)
{
    return a->threshold == b->threshold && a->radius == b->radius && a->power == b->power &&
           a->method == b->method;
}

static void drop_cached(rsv__cached_field *c)
{
    rsv_field_free(c->field);
    rsv_dataset_free(c->filtered);
    memset(c, 0, sizeof *c);
}

/* A copy of the dataset's samples with I >= threshold, into c->filtered. */
static rsv_status filtered_copy(const rsv_dataset *ds, double threshold, rsv__cached_field *c,
                                rsv__error *err)
{
    c->filtered = rsv_dataset_create(NULL);
    RSV__FAIL_IF(!c->filtered, err, RSV_ERR_NOMEM, "out of memory");
    const rsv_status st = rsv_dataset_copy(c->filtered, ds, threshold);
    return st == RSV_OK ? RSV_OK : rsv__fail(err, st, "%s", rsv_dataset_error(c->filtered));
}

rsv_status rsv__field_acquire(struct rsv_server *s, const rsv__field_key *key,
                              rsv__cached_field **out, rsv__error *err)
{
    *out = NULL;
    pthread_mutex_lock(&s->lock);
    rsv__cached_field *hit = NULL, *victim = NULL;
    for (int i = 0; i < RSV__FIELD_CACHE; i++) {
        rsv__cached_field *c = &s->cache[i];
        if (c->field && same_key(&c->key, key))
            hit = c;
        else if (!c->field && !victim)
            victim = c;
    }
    if (!hit && !victim) /* evict the least recently used entry nobody holds */
        for (int i = 0; i < RSV__FIELD_CACHE; i++) {
            rsv__cached_field *c = &s->cache[i];
            if (c->users == 0 && (!victim || c->last_used < victim->last_used))
                victim = c;
        }
    if (!hit && !victim) {
        pthread_mutex_unlock(&s->lock);
        return rsv__fail(err, RSV_ERR_UNSUPPORTED, "every cached field is in use; try again");
    }
    if (!hit) { /* build while holding the lock: one build at a time, never twice */
        drop_cached(victim);
        victim->key = *key;
        rsv_status st = RSV_OK;
        const rsv_dataset *ds = s->dataset;
        if (key->threshold > s->defaults.load.threshold)
            st = filtered_copy(s->dataset, key->threshold, victim, err);
        if (st == RSV_OK) {
            if (victim->filtered)
                ds = victim->filtered;
            rsv_field_params p = s->defaults.field;
            p.radius = key->radius;
            p.method = key->method;
            p.power = key->power;
            p.threads = s->params.threads;
            victim->field = rsv_field_create();
            st = victim->field ? rsv_field_build(victim->field, ds, &p) : RSV_ERR_NOMEM;
            if (st != RSV_OK)
                rsv__fail(err, st, "%s",
                          victim->field ? rsv_field_error(victim->field) : "out of memory");
        }
        if (st != RSV_OK) {
            drop_cached(victim);
            pthread_mutex_unlock(&s->lock);
            return st;
        }
        hit = victim;
    }
    hit->users++;
    hit->last_used = ++s->clock;
    pthread_mutex_unlock(&s->lock);
    *out = hit;
    return RSV_OK;
}

void rsv__field_release(struct rsv_server *s, rsv__cached_field *c)
{
    if (!c)
        return;
    pthread_mutex_lock(&s->lock);
    c->users--;
    pthread_mutex_unlock(&s->lock);
}

rsv_status rsv__view_setup(struct rsv_server *s, rsv_renderer *r, rsv_tf *tf, rsv_field *f,
                           const rsv__view *v, int cpu, rsv__error *err)
{
    if (rsv_tf_set_points(tf, v->tf_n, v->tf_x, (const double(*)[4])v->tf_rgba) != RSV_OK)
        return rsv__fail(err, RSV_ERR_ARGUMENT, "%s", rsv_tf_error(tf));
    rsv_render_params p = s->defaults.render;
    p.width = v->width;
    p.height = v->height;
    p.camera_set = 1;
    memcpy(p.eye, v->eye, sizeof p.eye);
    memcpy(p.forward, v->forward, sizeof p.forward);
    p.fov_deg = v->fov;
    p.step = v->step;
    p.mode = v->mode;
    memcpy(p.background, v->background, sizeof p.background);
    p.transparent = 0;
    p.threads = s->params.threads;
    if (cpu)
        p.device = RSV_DEVICE_CPU;
    rsv_status st = rsv_renderer_setup(r, f, tf, &p);
    if (st != RSV_OK)
        return rsv__fail(err, st, "%s", rsv_renderer_error(r));
    return RSV_OK;
}

/* ---- sessions ---------------------------------------------------------------------------- */

typedef struct level_ctx {
    rsv__session *ss;
    uint64_t seq;
    int width, height;
    uint8_t *small;
    double t0;
    rsv_renderer *r;
    int encode_failed;
} level_ctx;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Keeps a finished level as a PNG (coarse levels at their own resolution); cancels when a
 * newer view is waiting. */
static int on_level(void *user, int level, int stride, const uint8_t *rgba)
{
    level_ctx *c = user;
    const int w = (c->width + stride - 1) / stride, h = (c->height + stride - 1) / stride;
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++)
            memcpy(c->small + 3 * ((size_t)j * w + i),
                   rgba + 4 * ((size_t)j * stride * c->width + (size_t)i * stride), 3);
    uint8_t *png = NULL;
    size_t len = 0;
    char *view = stride == 1 ? rsv_renderer_view(c->r) : NULL; /* the final image's view */
    rsv_status st = stride != 1 || view
                        ? rsv_png_encode(w, h, 3, c->small, (size_t)w * 3, 1, RSV_VIEW_PNG_KEY,
                                         view, &png, &len, NULL, 0)
                        : RSV_ERR_NOMEM;
    free(view);
    if (st != RSV_OK) {
        c->encode_failed = 1;
        return 1;
    }
    rsv__session *ss = c->ss;
    pthread_mutex_lock(&ss->lock);
    int stale = ss->seq != c->seq || ss->quit;
    if (!stale) {
        free(ss->png);
        ss->png = png;
        ss->png_len = len;
        ss->result_seq = c->seq;
        ss->result_level = level;
        ss->result_stride = stride;
        ss->result_final = stride == 1;
        ss->seconds = now() - c->t0;
        if (stride == 1) /* every ray has been cast once by the final level */
            ss->rays = (uint64_t)c->width * (uint64_t)c->height;
        png = NULL;
        pthread_cond_broadcast(&ss->changed);
    }
    pthread_mutex_unlock(&ss->lock);
    free(png);
    return stale;
}

/* A view's images: the RGBA image, its RGB preview and the PNG of a level (at most about 3
 * bytes a pixel), 10 bytes a pixel together. */
#define VIEW_BYTES_PER_PIXEL 10

/* Takes `need` bytes of the server's memory budget, waiting while other views hold it; 0 if
 * the session quits or gets a newer view meanwhile (the wait is then given up). A view larger
 * than the whole budget runs alone. */
static int memory_take(rsv__session *ss, size_t need)
{
    rsv_server *s = ss->server;
    pthread_mutex_lock(&s->lock);
    for (;;) {
        if (s->memory_used == 0 || s->memory_used + need <= s->params.max_memory)
            break;
        pthread_mutex_lock(&ss->lock);
        const int give_up = ss->quit || ss->has_pending;
        pthread_mutex_unlock(&ss->lock);
        if (give_up) {
            pthread_mutex_unlock(&s->lock);
            return 0;
        }
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_nsec += 100000000L; /* (re-checks the session's news every 0.1 s) */
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec++;
            until.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&s->memory_freed, &s->lock, &until);
    }
    s->memory_used += need;
    s->memory_peak = s->memory_used > s->memory_peak ? s->memory_used : s->memory_peak;
    pthread_mutex_unlock(&s->lock);
    return 1;
}

static void memory_give(rsv_server *s, size_t need)
{
    pthread_mutex_lock(&s->lock);
    s->memory_used -= need;
    pthread_cond_broadcast(&s->memory_freed);
    pthread_mutex_unlock(&s->lock);
}

static void *session_main(void *arg)
{
    rsv__session *ss = arg;
    rsv_tf *tf = rsv_tf_create();
    for (;;) {
        pthread_mutex_lock(&ss->lock);
        while (!ss->quit && !ss->has_pending)
            pthread_cond_wait(&ss->changed, &ss->lock);
        if (ss->quit) {
            pthread_mutex_unlock(&ss->lock);
            break;
        }
        rsv__view v = ss->pending;
        uint64_t seq = ss->seq;
        ss->has_pending = 0;
        pthread_mutex_unlock(&ss->lock);

        rsv__error err = {""};
        /* room in the server's memory budget for this view's images first: a view waits
         * (or gives way to a newer one) rather than take more than max_memory together */
        const size_t need = (size_t)v.width * (size_t)v.height * VIEW_BYTES_PER_PIXEL;
        if (!memory_take(ss, need))
            continue; /* superseded or quitting while it waited */
        rsv__cached_field *cf = NULL;
        if (tf)
            rsv__field_acquire(ss->server, &v.key, &cf, &err);
        uint8_t *rgba = malloc((size_t)v.width * v.height * 4);
        uint8_t *small = malloc((size_t)v.width * v.height * 3);
        rsv_status status = RSV_ERR_NOMEM;
        rsv_render_stats st = {0};
        if (cf && rgba && small &&
            (status = rsv__view_setup(ss->server, ss->renderer, tf, cf->field, &v, 0, &err)) ==
                RSV_OK) {
            rsv_device_info di;
            rsv_renderer_device_info(ss->renderer, &di);
            const rsv_dataset *kept = cf->filtered ? cf->filtered : ss->server->dataset;
            pthread_mutex_lock(&ss->lock);
            ss->device = di.device;
            rsv_dataset_bounds(kept, ss->lo, ss->hi); /* the box the viewer draws */
            ss->samples = rsv_dataset_count(kept);
            pthread_mutex_unlock(&ss->lock);
            char note[64]; /* what the saved PNG's view needs beyond the renderer's settings */
            snprintf(note, sizeof note, "{\"threshold\":%.17g}", v.key.threshold);
            rsv_renderer_set_view_note(ss->renderer, note);
            level_ctx c = {ss, seq, v.width, v.height, small, now(), ss->renderer, 0};
            status = rsv_renderer_render_progressive(ss->renderer, rgba, 16, on_level, &c, &st);
            if (c.encode_failed) {
                status = RSV_ERR_NOMEM;
                rsv__fail(&err, status, "out of memory encoding a %dx%d PNG", v.width, v.height);
            }
        }
        pthread_mutex_lock(&ss->lock);
        if (status == RSV_OK && ss->result_seq == seq) {
            ss->estimates = st.estimates;
        } else if (status == RSV_ERR_CANCELLED && ss->seq == seq && !ss->has_pending && !ss->quit) {
            /* cancelled although no newer view came (a cancel meant for the previous render
             * arrived after this one started): render this view again */
            ss->pending = v;
            ss->has_pending = 1;
        } else if (status != RSV_OK && status != RSV_ERR_CANCELLED) {
            ss->error_seq = seq; /* the page gets the reason instead of waiting */
            snprintf(ss->error, sizeof ss->error, "%s",
                     err.message[0] ? err.message : "out of memory");
            pthread_cond_broadcast(&ss->changed);
        }
        pthread_mutex_unlock(&ss->lock);
        rsv__field_release(ss->server, cf);
        free(rgba);
        free(small);
        memory_give(ss->server, need);
    }
    rsv_tf_free(tf);
    return NULL;
}

static void session_free(rsv__session *ss)
{
    if (ss->started) {
        pthread_mutex_lock(&ss->lock);
        ss->quit = 1;
        pthread_cond_broadcast(&ss->changed);
        pthread_mutex_unlock(&ss->lock);
        rsv_renderer_cancel(ss->renderer);
        pthread_join(ss->thread, NULL);
    }
    rsv_renderer_free(ss->renderer);
    pthread_mutex_destroy(&ss->lock);
    pthread_cond_destroy(&ss->changed);
    free(ss->png);
    free(ss);
}

rsv__session *rsv__session_get(struct rsv_server *s, const char *id, int create)
{
    pthread_mutex_lock(&s->lock);
    rsv__session *found = NULL;
    for (int i = 0; i < s->session_count && !found; i++)
        if (strcmp(s->sessions[i]->id, id) == 0)
            found = s->sessions[i];
    if (found || !create) {
        if (found) {
            found->last_used = ++s->clock;
            found->users++;
        }
        pthread_mutex_unlock(&s->lock);
        return found;
    }
    rsv__session *old = NULL;
    if (s->session_count >= s->params.max_sessions) {
        /* the least recently used session that no request holds goes */
        int oldest = -1;
        for (int i = 0; i < s->session_count; i++)
            if (s->sessions[i]->users == 0 &&
                (oldest < 0 || s->sessions[i]->last_used < s->sessions[oldest]->last_used))
                oldest = i;
        if (oldest < 0) {
            pthread_mutex_unlock(&s->lock);
            return NULL;
        }
        old = s->sessions[oldest];
        s->sessions[oldest] = s->sessions[--s->session_count];
    }
    rsv__session *ss = calloc(1, sizeof *ss);
    if (ss) {
        snprintf(ss->id, sizeof ss->id, "%s", id);
        ss->server = s;
        ss->renderer = rsv_renderer_create();
        pthread_mutex_init(&ss->lock, NULL);
        pthread_cond_init(&ss->changed, NULL);
        ss->last_used = ++s->clock;
        if (ss->renderer && pthread_create(&ss->thread, NULL, session_main, ss) == 0) {
            ss->started = 1;
            ss->users = 1;
            s->sessions[s->session_count++] = ss;
        } else {
            session_free(ss);
            ss = NULL;
        }
    }
    pthread_mutex_unlock(&s->lock);
    if (old)
        session_free(old); /* outside the lock: it may wait for a field build */
    return ss;
}

void rsv__session_release(struct rsv_server *s, rsv__session *ss)
{
    if (!ss)
        return;
    pthread_mutex_lock(&s->lock);
    ss->users--;
    pthread_mutex_unlock(&s->lock);
}

void rsv__session_view(rsv__session *ss, const rsv__view *v)
{
    pthread_mutex_lock(&ss->lock);
    ss->pending = *v;
    ss->has_pending = 1;
    ss->seq++;
    pthread_cond_broadcast(&ss->changed);
    pthread_mutex_unlock(&ss->lock);
    rsv_renderer_cancel(ss->renderer); /* the render in flight stops at once */
}

void rsv__sessions_free(struct rsv_server *s)
{
    for (int i = 0; i < s->session_count; i++)
        session_free(s->sessions[i]);
    s->session_count = 0;
    for (int i = 0; i < RSV__FIELD_CACHE; i++)
        drop_cached(&s->cache[i]);
}
