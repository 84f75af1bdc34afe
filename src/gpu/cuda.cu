/* cuda.cu — the CUDA backend: the scene's arrays in device memory, one thread a pixel
 * running rsv__scene_pixel (scene.h, the code the CPU tests run), launches in bands so that
 * a cancel or a progress report lands between them, counters reduced a warp at a time.
 * Every CUDA call is checked; a failure names the call and CUDA's reason.
 *
 * The tests also compile this file as plain C++ over a host emulation of the runtime
 * (tests/gpu_mock/cuda_mock.cpp defines RSV_CUDA_MOCK and the calls used here): the same
 * code, but for the launch syntax and the warp's shuffles, runs without a GPU there. */
#ifndef RSV_CUDA_MOCK
#include <cuda_runtime.h>
#endif
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

extern "C" {
#include "gpu.h"
}

/* Checks a CUDA call; on failure records "CUDA: <call> failed: <reason>", clears the
 * runtime's last error (so that the next call's check is not answered with this one) and
 * returns. */
#define CUDA_TRY(err, call)                                                                        \
    do {                                                                                           \
        cudaError_t rsv_e_ = (call);                                                               \
        if (rsv_e_ != cudaSuccess) {                                                               \
            cudaGetLastError();                                                                    \
            return rsv__fail((err),                                                                \
                             rsv_e_ == cudaErrorMemoryAllocation ? RSV_ERR_NOMEM : RSV_ERR_DEVICE, \
                             "CUDA: %s failed: %s (%s:%d)", #call, cudaGetErrorString(rsv_e_),     \
                             __FILE__, __LINE__);                                                  \
        }                                                                                          \
    } while (0)

#define LEVEL_THREADS 128
#define COUNTERS 7

/* A launch of level_kernel<PATHS> on the renderer's stream (the emulation runs its threads
 * one after another). */
#ifdef RSV_CUDA_MOCK
#define LAUNCH_LEVEL(PATHS, blocks, ...)                                                           \
    rsv__mock_launch(blocks, LEVEL_THREADS, g->stream, [&] { level_kernel<PATHS>(__VA_ARGS__); })
#else
#define LAUNCH_LEVEL(PATHS, blocks, ...)                                                           \
    level_kernel<PATHS><<<blocks, LEVEL_THREADS, 0, g->stream>>>(__VA_ARGS__)
#endif

/* A device buffer that grows. */
typedef struct dbuf {
    void *p;
    size_t capacity;
} dbuf;

struct rsv__gpu_samples {
    dbuf x, y, z, v, start, first, slot_key, slot_cell, nodes;
    size_t bytes;
    double seconds;
};

struct rsv__gpu {
    cudaStream_t stream; /* a renderer's own: sessions of the viewer render concurrently */
    dbuf skip, coarse_skip, tf, image, counters, mask;
    uint64_t flags_gen; /* the generation of the skip flags in `skip` (0: none valid) */
    rsv__scene scene;   /* device pointers */
    cudaEvent_t e0, e1;
};

/* The scene goes to each launch by value, within CUDA's 4 KB of kernel parameters. */
static_assert(sizeof(rsv__scene) + 256 <= 4096, "rsv__scene outgrew the kernel parameters");

/* One thread a pixel of the level; counters summed over the warp, then one atomic each.
 * PATHS (RSV__SCENE_*) is a constant: the grid's IDW kernel carries neither kriging's
 * per-thread system nor the octree's stack. */
template <int PATHS>
__global__ void __launch_bounds__(LEVEL_THREADS)
    level_kernel(const rsv__scene sc, unsigned char *image, int width, int height, int stride,
                 int skip_coarser, long first, long end, unsigned long long *counters)
{
    const long n = first + (long)blockIdx.x * blockDim.x + threadIdx.x;
    rsv__ray_counts c = {0, 0, 0, 0, 0, 0, 0};
    if (n < end) {
        int i, j;
        if (rsv__level_pixel(width, height, stride, skip_coarser, n, &i, &j))
            rsv__scene_pixel(&sc, PATHS, i, j, image + 4 * ((size_t)j * (size_t)width + (size_t)i),
                             &c);
    }
    unsigned long long v[COUNTERS] = {c.rays,      c.estimates,  c.skipped,   c.terminated,
                                      c.fallbacks, c.candidates, c.neighbours};
#ifdef RSV_CUDA_MOCK
    /* one thread at a time: each adds its own (and the emulation checks the scene's memory) */
    if (n == first)
        rsv__mock_check_launch(&sc, image, (size_t)width * (size_t)height * 4, counters,
                               COUNTERS * sizeof *counters);
    for (int k = 0; k < COUNTERS; k++)
        if (v[k])
            atomicAdd(&counters[k], v[k]);
#else
    for (int k = 0; k < COUNTERS; k++) {
        for (int off = 16; off > 0; off /= 2)
            v[k] += __shfl_down_sync(0xffffffffu, v[k], off);
        if ((threadIdx.x & 31) == 0 && v[k])
            atomicAdd(&counters[k], v[k]);
    }
#endif
}

extern "C" int rsv__gpu_probe(char *info, size_t size)
{
    int n = 0;
    cudaError_t e = cudaGetDeviceCount(&n);
    if (e != cudaSuccess) {
        cudaGetLastError(); /* clear it */
        void *driver = dlopen("libcuda.so.1", RTLD_LAZY | RTLD_LOCAL);
        if (!driver && e == cudaErrorInsufficientDriver) /* CUDA's wording suggests an old one */
            snprintf(info, size,
                     "no CUDA device: no NVIDIA driver is installed (libcuda.so.1 "
                     "not found)");
        else
            snprintf(info, size, "no CUDA device: %s", cudaGetErrorString(e));
        if (driver)
            dlclose(driver);
        return 0;
    }
    if (n == 0) {
        snprintf(info, size, "no CUDA device: the driver reports none");
        return 0;
    }
    int dev = 0;
    cudaDeviceProp p;
    e = cudaGetDevice(&dev);
    if (e == cudaSuccess)
        e = cudaGetDeviceProperties(&p, dev);
    if (e != cudaSuccess) {
        snprintf(info, size, "no usable CUDA device: %s", cudaGetErrorString(e));
        cudaGetLastError();
        return 0;
    }
    cudaFuncAttributes fa; /* this build's kernels can run on the card (sm_80 and later) */
    e = cudaFuncGetAttributes(&fa, level_kernel<0>);
    if (e != cudaSuccess) {
        cudaGetLastError();
        snprintf(info, size,
                 "no usable CUDA device: %s (sm_%d%d) cannot run this build's "
                 "kernels: %s",
                 p.name, p.major, p.minor, cudaGetErrorString(e));
        return 0;
    }
    snprintf(info, size, "%s (sm_%d%d, %.1f GiB)", p.name, p.major, p.minor,
             (double)p.totalGlobalMem / (1024.0 * 1024 * 1024));
    return 1;
}

extern "C" rsv_status rsv__gpu_open(rsv__gpu **out, rsv__error *err)
{
    *out = NULL;
    rsv__gpu *g = (rsv__gpu *)calloc(1, sizeof *g);
    RSV__FAIL_IF(!g, err, RSV_ERR_NOMEM, "out of memory for the GPU backend");
    int made = 0; /* stream, e0, e1 */
    const char *call = "cudaStreamCreateWithFlags";
    cudaError_t e = cudaStreamCreateWithFlags(&g->stream, cudaStreamNonBlocking);
    if (e == cudaSuccess) {
        made = 1;
        call = "cudaEventCreate";
        e = cudaEventCreate(&g->e0);
    }
    if (e == cudaSuccess) {
        made = 2;
        e = cudaEventCreate(&g->e1);
    }
    if (e != cudaSuccess) {
        /* teardown of what was made; its own errors have nowhere to go */
        if (made > 1)
            cudaEventDestroy(g->e0);
        if (made > 0)
            cudaStreamDestroy(g->stream);
        free(g);
        cudaGetLastError();
        return rsv__fail(err, e == cudaErrorMemoryAllocation ? RSV_ERR_NOMEM : RSV_ERR_DEVICE,
                         "CUDA: %s failed: %s (opening a stream and its events)", call,
                         cudaGetErrorString(e));
    }
    *out = g;
    return RSV_OK;
}

/* Teardown: errors of cudaFree / cudaEventDestroy / cudaStreamDestroy have nowhere to go
 * (the caller is freeing), and a failed free leaves nothing to retry. */
static void dbuf_free(dbuf *b)
{
    if (b->p)
        cudaFree(b->p);
    b->p = NULL;
    b->capacity = 0;
}

extern "C" void rsv__gpu_close(rsv__gpu *g)
{
    if (!g)
        return;
    dbuf *all[] = {&g->skip, &g->coarse_skip, &g->tf, &g->image, &g->counters, &g->mask};
    for (size_t i = 0; i < sizeof all / sizeof *all; i++)
        dbuf_free(all[i]);
    cudaEventDestroy(g->e0);
    cudaEventDestroy(g->e1);
    cudaStreamDestroy(g->stream);
    free(g);
}

extern "C" void rsv__gpu_samples_free(rsv__gpu_samples *s)
{
    if (!s)
        return;
    dbuf *all[] = {&s->x,     &s->y,        &s->z,         &s->v,    &s->start,
                   &s->first, &s->slot_key, &s->slot_cell, &s->nodes};
    for (size_t i = 0; i < sizeof all / sizeof *all; i++)
        dbuf_free(all[i]);
    free(s);
}

/* Makes b hold at least `bytes` (contents not kept). */
static rsv_status dbuf_reserve(dbuf *b, rsv__error *err, size_t bytes, const char *what)
{
    if (bytes <= b->capacity && b->p)
        return RSV_OK;
    dbuf_free(b);
    cudaError_t e = cudaMalloc(&b->p, bytes ? bytes : 1);
    if (e != cudaSuccess) {
        b->p = NULL;
        cudaGetLastError();
        return rsv__fail(err, e == cudaErrorMemoryAllocation ? RSV_ERR_NOMEM : RSV_ERR_DEVICE,
                         "CUDA: cudaMalloc of %zu bytes for %s failed: %s", bytes, what,
                         cudaGetErrorString(e));
    }
    b->capacity = bytes ? bytes : 1;
    return RSV_OK;
}

/* Copies `bytes` from host src into b (grown as needed), on `stream`; done when it returns
 * (pageable host memory). */
static rsv_status upload(dbuf *b, rsv__error *err, const void *src, size_t bytes, const char *what,
                         size_t *total, cudaStream_t stream)
{
    RSV__TRY(dbuf_reserve(b, err, bytes, what));
    if (bytes) {
        CUDA_TRY(err, cudaMemcpyAsync(b->p, src, bytes, cudaMemcpyHostToDevice, stream));
        CUDA_TRY(err, cudaStreamSynchronize(stream));
    }
    *total += bytes;
    return RSV_OK;
}

extern "C" rsv_status rsv__gpu_samples_upload(rsv__gpu_samples **out, rsv__error *err,
                                              const rsv__index *ix)
{
    *out = NULL;
    rsv__gpu_samples *s = (rsv__gpu_samples *)calloc(1, sizeof *s);
    RSV__FAIL_IF(!s, err, RSV_ERR_NOMEM, "out of memory for the GPU backend");
    const double t0 = rsv__now();
    const size_t n = ix->n;
    size_t bytes = 0;
    rsv_status st = upload(&s->x, err, ix->x, n * sizeof(float), "sample x", &bytes, 0);
    if (st == RSV_OK)
        st = upload(&s->y, err, ix->y, n * sizeof(float), "sample y", &bytes, 0);
    if (st == RSV_OK)
        st = upload(&s->z, err, ix->z, n * sizeof(float), "sample z", &bytes, 0);
    if (st == RSV_OK)
        st = upload(&s->v, err, ix->v, n * sizeof(float), "intensities", &bytes, 0);
    if (st == RSV_OK && ix->kind == RSV_INDEX_GRID) {
        const rsv__cell_grid *gr = &ix->grid;
        if (gr->first) /* the dense table: the rows need nothing else */
            st = upload(&s->first, err, gr->first,
                        (rsv__grid_box_cells(gr) + 1) * sizeof *gr->first, "grid rows", &bytes, 0);
        else {
            st = upload(&s->start, err, gr->start, (gr->cells + 1) * sizeof *gr->start,
                        "grid cells", &bytes, 0);
            if (st == RSV_OK)
                st = upload(&s->slot_key, err, gr->slot_key,
                            (gr->slot_mask + 1) * sizeof *gr->slot_key, "grid hash keys", &bytes,
                            0);
            if (st == RSV_OK)
                st = upload(&s->slot_cell, err, gr->slot_cell,
                            (gr->slot_mask + 1) * sizeof *gr->slot_cell, "grid hash cells", &bytes,
                            0);
        }
    } else if (st == RSV_OK) {
        st = upload(&s->nodes, err, ix->octree.nodes,
                    ix->octree.node_count * sizeof *ix->octree.nodes, "octree nodes", &bytes, 0);
    }
    if (st != RSV_OK) {
        rsv__gpu_samples_free(s);
        return st;
    }
    s->bytes = bytes;
    s->seconds = rsv__now() - t0;
    *out = s;
    return RSV_OK;
}

extern "C" void rsv__gpu_samples_stats(const rsv__gpu_samples *s, size_t *bytes, double *seconds)
{
    *bytes = s ? s->bytes : 0;
    *seconds = s ? s->seconds : 0;
}

extern "C" rsv_status rsv__gpu_prepare(rsv__gpu *g, rsv__error *err, const rsv__scene *host,
                                       const rsv__gpu_samples *smp, uint64_t flags_gen)
{
    rsv__scene sc = *host;
    const int grid = host->ix.kind == RSV_INDEX_GRID;
    sc.ix.x = (float *)smp->x.p;
    sc.ix.y = (float *)smp->y.p;
    sc.ix.z = (float *)smp->z.p;
    sc.ix.v = (float *)smp->v.p;
    sc.ix.perm = NULL;
    sc.ix.grid.first = grid && host->ix.grid.first && smp->first.p ? (uint32_t *)smp->first.p
                                                                   : NULL;
    sc.ix.grid.order = NULL;
    sc.ix.grid.start = grid ? (size_t *)smp->start.p : NULL;
    sc.ix.grid.slot_key = grid ? (uint64_t *)smp->slot_key.p : NULL;
    sc.ix.grid.slot_cell = grid ? (uint32_t *)smp->slot_cell.p : NULL;
    sc.ix.octree.nodes = grid ? NULL : (rsv__octree_node *)smp->nodes.p;
    sc.in.ix = NULL;
    sc.mask = NULL; /* rsv__gpu_set_mask gives the device's copy before each level */
    /* the per-render parts: skip flags and the transfer function */
    const rsv__macrocells *mc = &host->mc;
    const size_t cells = (size_t)mc->dims[0] * (size_t)mc->dims[1] * (size_t)mc->dims[2];
    const size_t coarse = rsv__coarse_count(mc); /* blocks and super-blocks */
    size_t small = 0;
    if (flags_gen == 0 || g->flags_gen != flags_gen) {
        g->flags_gen = 0; /* (until both copies are made) */
        RSV__TRY(upload(&g->skip, err, mc->skip, cells, "macrocells", &small, g->stream));
        RSV__TRY(upload(&g->coarse_skip, err, mc->coarse_skip, coarse, "macrocell blocks", &small,
                        g->stream));
        g->flags_gen = flags_gen;
    }
    sc.mc.vmax = NULL;
    sc.mc.skip = (unsigned char *)g->skip.p;
    sc.mc.coarse_skip = (unsigned char *)g->coarse_skip.p;
    const int tf_n = host->comp.tf_n;
    const size_t tf_bytes = (size_t)tf_n * 5 * sizeof(double);
    double *tf = (double *)malloc(tf_bytes);
    RSV__FAIL_IF(!tf, err, RSV_ERR_NOMEM, "out of memory for the transfer function");
    memcpy(tf, host->comp.tf_x, (size_t)tf_n * sizeof(double));
    memcpy(tf + tf_n, host->comp.tf_rgba, (size_t)tf_n * 4 * sizeof(double));
    rsv_status st = upload(&g->tf, err, tf, tf_bytes, "the transfer function", &small, g->stream);
    free(tf);
    RSV__TRY(st);
    sc.comp.tf_x = (const double *)g->tf.p;
    sc.comp.tf_rgba = (const double(*)[4])((const double *)g->tf.p + tf_n);
    RSV__TRY(dbuf_reserve(&g->counters, err, COUNTERS * sizeof(unsigned long long), "counters"));
    /* what rendering will need, asked for now, so that a shortage shows at set-up (where
     * --device auto can still choose the CPU) and not in the middle of a render: the image,
     * and for kriging the kernels' local memory (~18.6 KB a thread, some GB a device) */
    RSV__TRY(dbuf_reserve(&g->image, err, (size_t)host->cam.width * (size_t)host->cam.height * 4,
                          "the image"));
    if (rsv__scene_paths(&sc) & RSV__SCENE_KRIGING) {
        cudaFuncAttributes fa;
        CUDA_TRY(err,
                 (rsv__scene_paths(&sc) & RSV__SCENE_TREE)
                     ? cudaFuncGetAttributes(&fa,
                                             level_kernel<RSV__SCENE_KRIGING | RSV__SCENE_TREE>)
                     : cudaFuncGetAttributes(&fa, level_kernel<RSV__SCENE_KRIGING>));
        size_t limit = 0;
        CUDA_TRY(err, cudaDeviceGetLimit(&limit, cudaLimitStackSize));
        if (limit < fa.localSizeBytes)
            CUDA_TRY(err, cudaDeviceSetLimit(cudaLimitStackSize, fa.localSizeBytes));
    }
    g->scene = sc;
    return RSV_OK;
}

extern "C" rsv_status rsv__gpu_set_camera(rsv__gpu *g, rsv__error *err, const rsv__camera *cam)
{
    (void)err;
    g->scene.cam = *cam; /* a kernel parameter: nothing to copy now */
    return RSV_OK;
}

extern "C" rsv_status rsv__gpu_set_mask(rsv__gpu *g, rsv__error *err, const unsigned char *live,
                                        int tiles_x, size_t bytes)
{
    g->scene.mask = NULL;
    if (!live)
        return RSV_OK;
    size_t small = 0;
    RSV__TRY(upload(&g->mask, err, live, bytes, "the ray mask", &small, g->stream));
    g->scene.mask = (const unsigned char *)g->mask.p;
    g->scene.mask_tiles_x = tiles_x;
    return RSV_OK;
}

extern "C" rsv_status rsv__gpu_render_level(rsv__gpu *g, rsv__error *err, unsigned char *rgba,
                                            int width, int height, int stride, int skip_coarser,
                                            rsv__ray_counts *cnt, double *kernel_seconds,
                                            rsv__gpu_poll poll, void *ctx)
{
    /* the device image keeps the pixels of the levels before (nothing else writes it) */
    const size_t image_bytes = (size_t)width * (size_t)height * 4;
    RSV__TRY(dbuf_reserve(&g->image, err, image_bytes, "the image"));
    unsigned long long *counters = (unsigned long long *)g->counters.p;
    CUDA_TRY(err, cudaMemsetAsync(counters, 0, COUNTERS * sizeof *counters, g->stream));
    const long total = rsv__level_count(width, height, stride);
    /* about 16 launches a level, none under 64 Ki pixels: a cancel lands within ~1/16 of a
     * frame, and the launches cost nothing next to the rays */
    long band = (total + 15) / 16;
    band = band < 65536 ? 65536 : band;
    band = (band + LEVEL_THREADS - 1) / LEVEL_THREADS * LEVEL_THREADS;
    CUDA_TRY(err, cudaEventRecord(g->e0, g->stream));
    int stopped = 0;
    for (long first = 0; first < total && !stopped; first += band) {
        const long end = first + band < total ? first + band : total;
        const unsigned blocks = (unsigned)((end - first + LEVEL_THREADS - 1) / LEVEL_THREADS);
        unsigned char *image = (unsigned char *)g->image.p;
        switch (rsv__scene_paths(&g->scene)) {
        case 0:
            LAUNCH_LEVEL(0, blocks, g->scene, image, width, height, stride, skip_coarser, first,
                         end, counters);
            break;
        case RSV__SCENE_KRIGING:
            LAUNCH_LEVEL(RSV__SCENE_KRIGING, blocks, g->scene, image, width, height, stride,
                         skip_coarser, first, end, counters);
            break;
        case RSV__SCENE_TREE:
            LAUNCH_LEVEL(RSV__SCENE_TREE, blocks, g->scene, image, width, height, stride,
                         skip_coarser, first, end, counters);
            break;
        default:
            LAUNCH_LEVEL(RSV__SCENE_KRIGING | RSV__SCENE_TREE, blocks, g->scene, image, width,
                         height, stride, skip_coarser, first, end, counters);
            break;
        }
        const cudaError_t launched = cudaGetLastError();
        if (launched != cudaSuccess)
            return rsv__fail(
                err, RSV_ERR_DEVICE,
                "CUDA: the launch of the level kernel (%u blocks of %d threads) failed: %s", blocks,
                LEVEL_THREADS, cudaGetErrorString(launched));
        if (poll) {
            CUDA_TRY(err, cudaStreamSynchronize(g->stream));
            stopped = poll(ctx, (double)end / (double)total);
        }
    }
    CUDA_TRY(err, cudaEventRecord(g->e1, g->stream));
    CUDA_TRY(err, cudaEventSynchronize(g->e1));
    float ms = 0;
    CUDA_TRY(err, cudaEventElapsedTime(&ms, g->e0, g->e1));
    *kernel_seconds += ms / 1000.0;
    CUDA_TRY(err,
             cudaMemcpyAsync(rgba, g->image.p, image_bytes, cudaMemcpyDeviceToHost, g->stream));
    rsv__ray_counts got; /* the counters in the struct's order (the kernel's v[]) */
    static_assert(sizeof got == COUNTERS * sizeof(unsigned long long), "rsv__ray_counts layout");
    CUDA_TRY(err, cudaMemcpyAsync(&got, counters, sizeof got, cudaMemcpyDeviceToHost, g->stream));
    CUDA_TRY(err, cudaStreamSynchronize(g->stream));
    rsv__ray_counts_sum(cnt, &got);
    return stopped ? RSV_ERR_CANCELLED : RSV_OK;
}
