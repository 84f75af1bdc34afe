/* test_gpu_mock.c — the CUDA backend's host side (src/gpu/cuda.cu) without a GPU: the
 * library's objects linked with cuda.cu compiled over a host emulation of the CUDA runtime
 * (tests/gpu_mock/cuda_mock.cpp), whose device memory is tracked host memory.
 *
 * Through the public API, with --device cuda: the images and counters equal the CPU
 * renderer's (IDW exactly, kriging to PSNR >= 45 dB: another solver) for the grid and the
 * octree, DVR / MIP / sum, exact / legacy / no skipping; progressive levels, a level in
 * several launches with progress after each, a cancel, a new camera (the ray mask sent
 * again), two renderers of one field on two threads; the upload's size; no copy, atomic or
 * kernel touches memory outside what was allocated for it, and no host pointer reaches a
 * kernel; each runtime call in turn made to fail gives an error naming the call, or with
 * AUTO the CPU and a note, and leaves nothing allocated. `nodevice` / `nodriver`: the
 * runtime's answers without a device or without a driver. Usage: test_gpu_mock [nodevice |
 * nodriver] */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/interp/field.h"
#include "../src/render/renderer.h"
#include "check.h"
#include "film_data.h"
#include "gpu_cases.h"
#include "gpu_mock/mock_control.h"
#include "rsv.h"

static const scene_case plain = {"idw1 grid dvr exact",
                                 RSV_INTERP_IDW,
                                 RSV_INDEX_GRID,
                                 0,
                                 1,
                                 0,
                                 RSV_MODE_DVR,
                                 RSV_SKIP_EXACT,
                                 0,
                                 16};

static rsv_render_params params(const scene_case *c, int width, int height, rsv_device device)
{
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = width;
    p.height = height;
    p.mode = c->mode;
    p.skip = c->skip;
    p.background[2] = 0.25;
    p.device = device;
    return p;
}

/* The bytes of the field's samples and index on the device, from the index itself. */
static size_t upload_bytes(const rsv_field *f)
{
    const rsv__index *ix = &f->ix;
    size_t b = 4 * ix->n * sizeof(float);
    if (ix->kind == RSV_INDEX_GRID) {
        const rsv__cell_grid *g = &ix->grid;
        if (g->first) /* the dense table's rows alone */
            b += (rsv__grid_box_cells(g) + 1) * sizeof *g->first;
        else
            b += (g->cells + 1) * sizeof *g->start +
                 (g->slot_mask + 1) * (sizeof *g->slot_key + sizeof *g->slot_cell);
    } else {
        b += ix->octree.node_count * sizeof *ix->octree.nodes;
    }
    return b;
}

static int same_counts(const rsv_render_stats *a, const rsv_render_stats *b)
{
    return a->rays == b->rays && a->estimates == b->estimates && a->skipped == b->skipped &&
           a->terminated == b->terminated && a->fallbacks == b->fallbacks &&
           a->candidates == b->candidates && a->neighbours == b->neighbours;
}

static void report_counts(const char *name, const rsv_render_stats *cpu,
                          const rsv_render_stats *gpu)
{
    CHECK_MSG(same_counts(cpu, gpu),
              "%s: counters differ: rays %llu/%llu estimates %llu/%llu skipped %llu/%llu "
              "terminated %llu/%llu fallbacks %llu/%llu candidates %llu/%llu neighbours %llu/%llu",
              name, (unsigned long long)cpu->rays, (unsigned long long)gpu->rays,
              (unsigned long long)cpu->estimates, (unsigned long long)gpu->estimates,
              (unsigned long long)cpu->skipped, (unsigned long long)gpu->skipped,
              (unsigned long long)cpu->terminated, (unsigned long long)gpu->terminated,
              (unsigned long long)cpu->fallbacks, (unsigned long long)gpu->fallbacks,
              (unsigned long long)cpu->candidates, (unsigned long long)gpu->candidates,
              (unsigned long long)cpu->neighbours, (unsigned long long)gpu->neighbours);
}

/* The ray mask the device's last launch read is the renderer's own (it is not when a new
 * one was not sent after a new camera). */
static void check_mask(const char *name, const rsv_renderer *r)
{
    const unsigned char *dev = NULL;
    const size_t bytes = rsv__mock_last_mask(&dev);
    const size_t want = r->mask.live ? (size_t)r->mask.tiles_x * (size_t)r->mask.tiles_y : 0;
    CHECK_MSG(bytes == want && (!bytes || memcmp(dev, r->mask.live, bytes) == 0),
              "%s: the device's ray mask (%zu tiles) is not the renderer's (%zu tiles)", name,
              bytes, want);
}

/* The picture is not empty (two blank images would prove nothing). */
static size_t lit_pixels(const uint8_t *rgba, size_t bytes)
{
    size_t lit = 0;
    for (size_t i = 0; i < bytes; i += 4)
        lit += rgba[i] > 0;
    return lit;
}

/* The same image from the CPU and from the emulated GPU, and the same counters. */
static void compare_case(rsv_dataset *ds, const rsv_tf *tf, const scene_case *c)
{
    rsv_field *f = build_field(ds, c);
    const rsv_render_params pc = params(c, 96, 72, RSV_DEVICE_CPU),
                            pg = params(c, 96, 72, RSV_DEVICE_CUDA);
    const size_t bytes = (size_t)pc.width * (size_t)pc.height * 4;
    uint8_t *cpu = malloc(bytes), *gpu = malloc(bytes);
    rsv_renderer *rc = rsv_renderer_create(), *rg = rsv_renderer_create();
    if (rc)
        rc->debug.lists = 0; /* the march, which the GPU mirrors */
    rsv_render_stats sc, sg;
    CHECK(rsv_renderer_setup(rc, f, tf, &pc) == RSV_OK);
    CHECK(rsv_renderer_render(rc, cpu, &sc, NULL, NULL) == RSV_OK);
    CHECK_MSG(rsv_renderer_setup(rg, f, tf, &pg) == RSV_OK, "%s: %s", c->name,
              rsv_renderer_error(rg));
    rsv_device_info d;
    rsv_renderer_device_info(rg, &d);
    CHECK_MSG(d.device == RSV_DEVICE_CUDA && strstr(d.name, "RSV host emulation") && d.note[0] == 0,
              "%s: device %d '%s' note '%s'", c->name, (int)d.device, d.name, d.note);
    CHECK_MSG(d.upload_bytes == upload_bytes(f), "%s: %zu bytes uploaded, the index has %zu",
              c->name, d.upload_bytes, upload_bytes(f));
    memset(gpu, 0x33, bytes);
    const long launches = rsv__mock_launches();
    CHECK_MSG(rsv_renderer_render(rg, gpu, &sg, NULL, NULL) == RSV_OK, "%s: %s", c->name,
              rsv_renderer_error(rg));
    CHECK(rsv__mock_launches() == launches + 1); /* 6912 pixels: one band */
    check_mask(c->name, rg);
    CHECK_MSG((c->skip == RSV_SKIP_EXACT) == (rg->mask.live != NULL), "%s: %s ray mask", c->name,
              rg->mask.live ? "a" : "no");
    CHECK(sg.device_seconds > 0 && sg.device_seconds < 60); /* events around the launches */
    report_counts(c->name, &sc, &sg);
    const int worst = max_diff(cpu, gpu, bytes);
    const double db = psnr(cpu, gpu, bytes);
    if (c->method == RSV_INTERP_IDW)
        CHECK_MSG(worst == 0, "%s: the emulated GPU differs by up to %d", c->name, worst);
    else
        CHECK_MSG(db >= 45, "%s: PSNR %.1f dB < 45 (max difference %d)", c->name, db, worst);
    const size_t lit = lit_pixels(cpu, bytes);
    CHECK_MSG(lit > 50, "%s: only %zu lit pixels", c->name, lit);
    printf("%-26s max diff %d, PSNR %.1f dB, %llu estimates, %zu lit pixels, %zu bytes uploaded\n",
           c->name, worst, db, (unsigned long long)sg.estimates, lit, d.upload_bytes);
    rsv_renderer_free(rc);
    rsv_renderer_free(rg);
    free(cpu);
    free(gpu);
    rsv_field_free(f);
}

typedef struct progress_log {
    int calls, stop_at;
    double last;
    int increasing;
} progress_log;

static int on_progress(void *user, double fraction)
{
    progress_log *l = user;
    l->calls++;
    l->increasing &= fraction >= l->last && fraction <= 1;
    l->last = fraction;
    return l->stop_at && l->calls >= l->stop_at;
}

typedef struct level_log {
    int levels;
    int strides[8];
    uint8_t *images[8];
    size_t bytes;
} level_log;

static int on_level(void *user, int level, int stride, const uint8_t *rgba)
{
    level_log *l = user;
    if (level < 8 && l->levels == level) {
        l->strides[level] = stride;
        l->images[level] = malloc(l->bytes);
        memcpy(l->images[level], rgba, l->bytes);
    }
    l->levels++;
    return 0;
}

static void free_levels(level_log *l)
{
    for (int i = 0; i < 8 && i < l->levels; i++)
        free(l->images[i]);
}

/* Levels, bands, progress, cancel and a new camera, against the CPU. */
static void levels_and_bands(rsv_dataset *ds, const rsv_tf *tf)
{
    rsv_field *f = build_field(ds, &plain);
    const int W = 512, H = 256; /* 131,072 pixels: two launches of 65,536 */
    const rsv_render_params pc = params(&plain, W, H, RSV_DEVICE_CPU),
                            pg = params(&plain, W, H, RSV_DEVICE_CUDA);
    const size_t bytes = (size_t)W * H * 4;
    uint8_t *cpu = malloc(bytes), *gpu = malloc(bytes);
    rsv_renderer *rc = rsv_renderer_create(), *rg = rsv_renderer_create();
    if (rc)
        rc->debug.lists = 0; /* the march, which the GPU mirrors */
    CHECK(rsv_renderer_setup(rc, f, tf, &pc) == RSV_OK);
    CHECK(rsv_renderer_setup(rg, f, tf, &pg) == RSV_OK);

    /* progressive: each level's image as the CPU's */
    level_log lc = {.bytes = bytes}, lg = {.bytes = bytes};
    rsv_render_stats sc, sg;
    CHECK(rsv_renderer_render_progressive(rc, cpu, 16, on_level, &lc, &sc) == RSV_OK);
    CHECK(rsv_renderer_render_progressive(rg, gpu, 16, on_level, &lg, &sg) == RSV_OK);
    CHECK_MSG(lc.levels == 5 && lg.levels == 5, "levels: CPU %d, GPU %d", lc.levels, lg.levels);
    for (int i = 0; i < 5 && i < lc.levels && i < lg.levels; i++)
        CHECK_MSG(lg.strides[i] == lc.strides[i] &&
                      max_diff(lc.images[i], lg.images[i], bytes) == 0,
                  "level %d (stride %d/%d): the emulated GPU differs by up to %d", i, lc.strides[i],
                  lg.strides[i], max_diff(lc.images[i], lg.images[i], bytes));
    free_levels(&lc);
    free_levels(&lg);
    CHECK(max_diff(cpu, gpu, bytes) == 0);
    report_counts("progressive", &sc, &sg);
    CHECK(lit_pixels(cpu, bytes) > 500);

    /* one level in two launches: progress after each (1/2, 1), then the render's own 1 */
    progress_log pl = {0, 0, 0, 1};
    long launches = rsv__mock_launches();
    memset(gpu, 0, bytes);
    CHECK(rsv_renderer_render(rg, gpu, &sg, on_progress, &pl) == RSV_OK);
    CHECK_MSG(rsv__mock_launches() - launches == 2, "%ld launches",
              rsv__mock_launches() - launches);
    CHECK_MSG(pl.calls == 3 && pl.increasing && pl.last == 1, "progress: %d calls, last %g",
              pl.calls, pl.last);
    CHECK(max_diff(cpu, gpu, bytes) == 0);

    /* a cancel after the first launch: no second one; the next render is whole again */
    progress_log stop = {0, 1, 0, 1};
    launches = rsv__mock_launches();
    CHECK(rsv_renderer_render(rg, gpu, &sg, on_progress, &stop) == RSV_ERR_CANCELLED);
    CHECK_MSG(stop.calls == 1 && rsv__mock_launches() - launches == 1,
              "cancel: %d calls, %ld launches", stop.calls, rsv__mock_launches() - launches);
    memset(gpu, 0, bytes);
    CHECK(rsv_renderer_render(rg, gpu, &sg, NULL, NULL) == RSV_OK);
    CHECK(max_diff(cpu, gpu, bytes) == 0);

    /* a new camera, turned a third of the view: a new ray mask goes to the device */
    double eye[3], fwd[3], fov;
    rsv_renderer_camera(rc, eye, fwd, &fov);
    const double turned[3] = {fwd[0] + 0.18 * fwd[1], fwd[1] - 0.18 * fwd[0], fwd[2]};
    CHECK(rsv_renderer_set_camera(rc, eye, turned, fov) == RSV_OK);
    CHECK(rsv_renderer_set_camera(rg, eye, turned, fov) == RSV_OK);
    uint8_t *before = malloc(bytes);
    memcpy(before, cpu, bytes);
    CHECK(rsv_renderer_render(rc, cpu, &sc, NULL, NULL) == RSV_OK);
    CHECK(rsv_renderer_render(rg, gpu, &sg, NULL, NULL) == RSV_OK);
    CHECK_MSG(max_diff(before, cpu, bytes) > 100, "the turn did not move the picture");
    CHECK_MSG(max_diff(cpu, gpu, bytes) == 0,
              "after a new camera the emulated GPU differs by up to %d", max_diff(cpu, gpu, bytes));
    check_mask("new camera", rg);
    report_counts("new camera", &sc, &sg);
    free(before);
    rsv_renderer_free(rc);
    rsv_renderer_free(rg);
    free(cpu);
    free(gpu);
    rsv_field_free(f);
}

typedef struct thread_job {
    rsv_field *field;
    const rsv_tf *tf;
    const uint8_t *want;
    int bad;
} thread_job;

static void *render_thread(void *arg)
{
    thread_job *j = arg;
    const rsv_render_params p = params(&plain, 96, 72, RSV_DEVICE_CUDA);
    const size_t bytes = (size_t)p.width * p.height * 4;
    uint8_t *img = malloc(bytes);
    rsv_renderer *r = rsv_renderer_create();
    if (r)
        r->debug.lists = 0; /* the march, which the GPU mirrors */
    j->bad = rsv_renderer_setup(r, j->field, j->tf, &p) != RSV_OK;
    for (int k = 0; k < 3 && !j->bad; k++)
        j->bad = rsv_renderer_render(r, img, NULL, NULL, NULL) != RSV_OK ||
                 memcmp(img, j->want, bytes) != 0;
    rsv_renderer_free(r);
    free(img);
    return NULL;
}

/* Two renderers of one field on two threads (the viewer's sessions): the field's one copy
 * of the samples, and each its own stream and buffers. */
static void two_threads(rsv_dataset *ds, const rsv_tf *tf)
{
    rsv_field *f = build_field(ds, &plain);
    const rsv_render_params pc = params(&plain, 96, 72, RSV_DEVICE_CPU);
    uint8_t *want = malloc((size_t)pc.width * pc.height * 4);
    rsv_renderer *rc = rsv_renderer_create();
    if (rc)
        rc->debug.lists = 0; /* the march, which the GPU mirrors */
    CHECK(rsv_renderer_setup(rc, f, tf, &pc) == RSV_OK);
    CHECK(rsv_renderer_render(rc, want, NULL, NULL, NULL) == RSV_OK);
    thread_job jobs[2] = {{f, tf, want, 0}, {f, tf, want, 0}};
    pthread_t t[2];
    for (int i = 0; i < 2; i++)
        CHECK(pthread_create(&t[i], NULL, render_thread, &jobs[i]) == 0);
    for (int i = 0; i < 2; i++) {
        pthread_join(t[i], NULL);
        CHECK_MSG(!jobs[i].bad, "thread %d: a render failed or differs from the CPU", i);
    }
    rsv_renderer_free(rc);
    free(want);
    rsv_field_free(f);
}

/* The viewer's next view (a new camera, the same field, TF and mode) sends no skip flags:
 * only the transfer function and the ray mask; a TF with other alphas sends them again.
 * Each image as the CPU's. */
static void flags_sent_once(rsv_dataset *ds, const rsv_tf *tf)
{
    rsv_field *f = build_field(ds, &plain);
    rsv_render_params pc = params(&plain, 96, 72, RSV_DEVICE_CPU),
                      pg = params(&plain, 96, 72, RSV_DEVICE_CUDA);
    const size_t bytes = (size_t)pc.width * pc.height * 4;
    uint8_t *cpu = malloc(bytes), *gpu = malloc(bytes);
    rsv_renderer *rc = rsv_renderer_create(), *rg = rsv_renderer_create();
    if (rc)
        rc->debug.lists = 0; /* the march, which the GPU mirrors */
    CHECK(rsv_renderer_setup(rg, f, tf, &pg) == RSV_OK &&
          rsv_renderer_render(rg, gpu, NULL, NULL, NULL) == RSV_OK);
    const size_t cells = (size_t)rg->mc.dims[0] * rg->mc.dims[1] * rg->mc.dims[2];
    rsv_tf *other = rsv_tf_create();
    const double x[3] = {0, 0.5, 1}, rgba[3][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}, {1, 1, 1, 1}};
    CHECK(rsv_tf_set_points(other, 3, x, rgba) == RSV_OK);
    for (int view = 0; view < 3; view++) {
        const rsv_tf *t = view == 2 ? other : tf;
        pc.camera_set = pg.camera_set = 1; /* a view of its own, as the viewer sends */
        const double eye[3][3] = {{0.3, -0.3, 3.4}, {-0.3, -0.2, 3.6}, {0.2, 0.3, 3.3}};
        for (int a = 0; a < 3; a++) {
            pc.eye[a] = pg.eye[a] = eye[view][a];
            pc.forward[a] = pg.forward[a] = (a == 2 ? 3.1 : 0) - eye[view][a];
        }
        const size_t before = rsv__mock_h2d_bytes();
        CHECK(rsv_renderer_setup(rg, f, t, &pg) == RSV_OK &&
              rsv_renderer_render(rg, gpu, NULL, NULL, NULL) == RSV_OK);
        const size_t sent = rsv__mock_h2d_bytes() - before;
        CHECK(rsv_renderer_setup(rc, f, t, &pc) == RSV_OK &&
              rsv_renderer_render(rc, cpu, NULL, NULL, NULL) == RSV_OK);
        CHECK_MSG(max_diff(cpu, gpu, bytes) == 0, "view %d: the emulated GPU differs by up to %d",
                  view, max_diff(cpu, gpu, bytes));
        if (view < 2)
            CHECK_MSG(sent < cells,
                      "view %d: %zu bytes sent for a new camera (the skip flags are %zu)", view,
                      sent, cells);
        else
            CHECK_MSG(sent >= cells,
                      "a TF with other alphas: %zu bytes sent, the new skip flags are %zu", sent,
                      cells);
    }
    rsv_tf_free(other);
    rsv_renderer_free(rc);
    rsv_renderer_free(rg);
    free(cpu);
    free(gpu);
    rsv_field_free(f);
}

/* Set-up and one render of a fresh field on `device`; returns the status of the first step
 * that failed, with its message. */
static rsv_status run_once(rsv_dataset *ds, const rsv_tf *tf, const scene_case *c,
                           rsv_device device, char *msg, size_t size, rsv_device_info *d,
                           uint8_t *img)
{
    rsv_field *f = build_field(ds, c);
    const rsv_render_params p = params(c, 32, 24, device);
    rsv_renderer *r = rsv_renderer_create();
    if (r)
        r->debug.lists = 0; /* the march, which the GPU mirrors */
    rsv_status st = rsv_renderer_setup(r, f, tf, &p);
    rsv_renderer_device_info(r, d);
    if (st == RSV_OK)
        st = rsv_renderer_render(r, img, NULL, NULL, NULL);
    snprintf(msg, size, "%s", st == RSV_OK ? "" : rsv_renderer_error(r));
    rsv_renderer_free(r);
    rsv_field_free(f);
    return st;
}

/* Each runtime call of a set-up and a render made to fail in turn: CUDA gives an error that
 * names the call and the runtime's reason; AUTO renders on the CPU with a note when the
 * set-up failed; nothing stays allocated either way. */
static void each_call_fails(rsv_dataset *ds, const rsv_tf *tf, const scene_case *c)
{
    const size_t bytes = 32 * 24 * 4;
    uint8_t want[32 * 24 * 4], img[32 * 24 * 4];
    char msg[512];
    rsv_device_info d;
    CHECK(run_once(ds, tf, c, RSV_DEVICE_CPU, msg, sizeof msg, &d, want) == RSV_OK);
    const size_t live = rsv__mock_live();
    const long before = rsv__mock_calls();
    CHECK(run_once(ds, tf, c, RSV_DEVICE_CUDA, msg, sizeof msg, &d, img) == RSV_OK);
    CHECK_MSG(max_diff(want, img, bytes) == 0, "%s: the emulated GPU differs", c->name);
    const long calls = rsv__mock_calls() - before;
    CHECK_MSG(calls > 20, "%s: only %ld runtime calls", c->name, calls);
    int in_setup = 0, in_render = 0;
    for (long k = 1; k <= calls; k++) {
        rsv__mock_fail_call(k);
        const rsv_status st = run_once(ds, tf, c, RSV_DEVICE_CUDA, msg, sizeof msg, &d, img);
        const int setup = d.device != RSV_DEVICE_CUDA; /* the set-up failed */
        in_setup += setup;
        in_render += !setup;
        const char *call = rsv__mock_failed_call();
        CHECK_MSG((st == RSV_ERR_DEVICE || st == RSV_ERR_NOMEM) && strstr(msg, "CUDA: ") &&
                      strstr(msg, "(emulated)") && call[0] && strstr(msg, call) &&
                      !strstr(msg, "(/"), /* a place relative to the project, whatever its path */
                  "%s, call %ld of %ld (%s) failing: status %d, '%s'", c->name, k, calls, call,
                  (int)st, msg);
        CHECK_MSG(!setup || strstr(msg, "cannot render on the GPU: "), "%s, call %ld: '%s'",
                  c->name, k, msg);
        CHECK_MSG(rsv__mock_live() == live, "%s, call %ld failing: %zu device objects left",
                  c->name, k, rsv__mock_live() - live);
        /* AUTO: a set-up that fails on the GPU renders on the CPU, and says why */
        rsv__mock_fail_call(k);
        const rsv_status sa = run_once(ds, tf, c, RSV_DEVICE_AUTO, msg, sizeof msg, &d, img);
        if (setup)
            CHECK_MSG(sa == RSV_OK && d.device == RSV_DEVICE_CPU && strstr(d.note, "(emulated)") &&
                          strstr(d.note, "rendering on the CPU") && max_diff(want, img, bytes) == 0,
                      "%s, call %ld failing, AUTO: status %d, device %d, note '%s'", c->name, k,
                      (int)sa, (int)d.device, d.note);
        else /* a device failure mid-render stays one: the frame is not made up elsewhere */
            CHECK_MSG(sa == st && strstr(msg, call),
                      "%s, call %ld failing in a render, AUTO: %d, '%s'", c->name, k, (int)sa, msg);
        CHECK(rsv__mock_live() == live);
    }
    rsv__mock_fail_call(0);
    CHECK_MSG(in_setup > 10 && in_render > 5, "%s: %d failures in set-up, %d in rendering", c->name,
              in_setup, in_render);
    printf("%-26s each of %ld runtime calls failed in turn: %d in set-up, %d in rendering\n",
           c->name, calls, in_setup, in_render);
}

/* The runtime's answers without a device (`nodevice`) or without a driver (`nodriver`):
 * CUDA says so, AUTO renders on the CPU with a note. */
static int no_device(rsv_dataset *ds, const rsv_tf *tf, int driver)
{
    rsv__mock_set_devices(driver ? 0 : -1);
    char info[256];
    CHECK(rsv_cuda_available(info, sizeof info) == 0);
    /* without a driver the probe looks for libcuda itself: a machine may have one */
    const int ok =
        driver ? strcmp(info, "no CUDA device: no CUDA-capable device is detected (emulated)") == 0
               : strcmp(info,
                        "no CUDA device: no NVIDIA driver is installed (libcuda.so.1 not found)") ==
                         0 ||
                     strcmp(info,
                            "no CUDA device: CUDA driver version is insufficient (emulated)") == 0;
    CHECK_MSG(ok, "'%s'", info);
    uint8_t img[32 * 24 * 4];
    char msg[512], want[512];
    rsv_device_info d;
    CHECK(run_once(ds, tf, &plain, RSV_DEVICE_CUDA, msg, sizeof msg, &d, img) ==
          RSV_ERR_UNSUPPORTED);
    snprintf(want, sizeof want, "cannot render on the GPU: %s", info);
    CHECK_MSG(strcmp(msg, want) == 0, "'%s'", msg);
    CHECK(run_once(ds, tf, &plain, RSV_DEVICE_AUTO, msg, sizeof msg, &d, img) == RSV_OK);
    snprintf(want, sizeof want, "%s; rendering on the CPU", info);
    CHECK_MSG(d.device == RSV_DEVICE_CPU && strcmp(d.note, want) == 0, "note '%s'", d.note);
    CHECK(rsv__mock_live() == 0);
    return check_report(driver ? "test_gpu_mock nodevice" : "test_gpu_mock nodriver");
}

/* AUTO checks the GPU once a process: a small view on both backends. With a kernel that
 * gets a byte wrong (`faulty`), AUTO renders on the CPU and its note names the first pixel
 * that differs, for this renderer and every later one; CUDA asked for by name is not checked.
 * Without the fault, AUTO renders on the GPU. */
static int cross_check(rsv_dataset *ds, const rsv_tf *tf, int faulty)
{
    uint8_t want[32 * 24 * 4], img[32 * 24 * 4];
    char msg[512];
    rsv_device_info d;
    CHECK(run_once(ds, tf, &plain, RSV_DEVICE_CPU, msg, sizeof msg, &d, want) == RSV_OK);
    if (faulty)
        rsv__mock_corrupt_output(4 * (64 * 20 + 30) +
                                 1); /* pixel 30,20 of the 64x48 check: green */
    for (int round = 0; round < 2; round++) {
        CHECK(run_once(ds, tf, &plain, RSV_DEVICE_AUTO, msg, sizeof msg, &d, img) == RSV_OK);
        if (faulty)
            CHECK_MSG(d.device == RSV_DEVICE_CPU &&
                          strstr(d.note, "differs from the CPU's at pixel 30,20") &&
                          strstr(d.note, "rendering on the CPU") &&
                          max_diff(want, img, sizeof img) == 0,
                      "round %d, a faulty GPU under AUTO: device %d, note '%s'", round,
                      (int)d.device, d.note);
        else
            CHECK_MSG(d.device == RSV_DEVICE_CUDA && max_diff(want, img, sizeof img) == 0,
                      "round %d, a sound GPU under AUTO: device %d, note '%s'", round,
                      (int)d.device, d.note);
    }
    CHECK(run_once(ds, tf, &plain, RSV_DEVICE_CUDA, msg, sizeof msg, &d, img) == RSV_OK);
    CHECK_MSG(d.device == RSV_DEVICE_CUDA, "--device cuda is not checked: device %d",
              (int)d.device);
    rsv__mock_corrupt_output(-1);
    CHECK_MSG(rsv__mock_live() == 0, "%zu device objects left", rsv__mock_live());
    return check_report(faulty ? "test_gpu_mock crosscheck faulty" : "test_gpu_mock crosscheck");
}

int main(int argc, char **argv)
{
    rsv_dataset *ds = film_data(6, 5, 1);
    rsv_tf *tf = rsv_tf_create();
    const double x[4] = {0, 0.3, 0.6, 1};
    const double rgba[4][4] = {{0, 0, 0, 0},
                               {0.1, 0.2, 0.9, 0.05},
                               {0.9, 0.5, 0.1, 0.3},
                               {1, 1, 0.8, 0.9}};
    CHECK(rsv_tf_set_points(tf, 4, x, rgba) == RSV_OK);
    int status;
    if (argc > 1 && strcmp(argv[1], "crosscheck") == 0) {
        status = cross_check(ds, tf, argc > 2 && strcmp(argv[2], "faulty") == 0);
    } else if (argc > 1 && (strcmp(argv[1], "nodevice") == 0 || strcmp(argv[1], "nodriver") == 0)) {
        status = no_device(ds, tf, strcmp(argv[1], "nodevice") == 0);
    } else {
        /* AUTO's one check of the GPU a process is tested by `crosscheck`: here AUTO must
         * behave as without it (its runtime calls would shift those made to fail) */
        setenv("RSV_GPU_CHECK", "0", 1);
        char info[256];
        CHECK(rsv_cuda_available(info, sizeof info) == 1);
        CHECK_MSG(strcmp(info, "RSV host emulation (sm_90, 80.0 GiB)") == 0, "'%s'", info);
        const scene_case cases[] = {
            plain,
            {"idw2 grid mip none", RSV_INTERP_IDW, RSV_INDEX_GRID, 0, 2, 0, RSV_MODE_MIP,
             RSV_SKIP_NONE, 0, 16},
            {"idw1.5 grid sum exact", RSV_INTERP_IDW, RSV_INDEX_GRID, 0, 1.5, 0, RSV_MODE_SUM,
             RSV_SKIP_EXACT, 0, 16},
            {"idw1 octree dvr legacy", RSV_INTERP_IDW, RSV_INDEX_OCTREE, 0, 1, 0, RSV_MODE_DVR,
             RSV_SKIP_LEGACY, 0, 16},
            {"kriging16 grid dvr exact", RSV_INTERP_KRIGING, RSV_INDEX_GRID, 0, 1, 0, RSV_MODE_DVR,
             RSV_SKIP_EXACT, 0, 16},
            {"kriging8 octree sum", RSV_INTERP_KRIGING, RSV_INDEX_OCTREE, 0, 1, 0, RSV_MODE_SUM,
             RSV_SKIP_NONE, 0, 8},
        };
        for (size_t i = 0; i < sizeof cases / sizeof *cases; i++)
            compare_case(ds, tf, &cases[i]);
        levels_and_bands(ds, tf);
        two_threads(ds, tf);
        flags_sent_once(ds, tf);
        each_call_fails(ds, tf, &cases[0]); /* the grid */
        each_call_fails(ds, tf, &cases[3]); /* the octree */
        each_call_fails(ds, tf, &cases[4]); /* kriging: the kernels' stack */
        CHECK_MSG(rsv__mock_live() == 0, "%zu device objects left", rsv__mock_live());
        char last[256];
        const long v = rsv__mock_violations(last, sizeof last);
        CHECK_MSG(v == 0, "%ld misuses of device memory; the last: %s", v, last);
        status = check_report("test_gpu_mock");
    }
    rsv_tf_free(tf);
    rsv_dataset_free(ds);
    rsv__mock_free();
    return status;
}
