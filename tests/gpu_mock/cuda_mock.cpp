/* cuda_mock.cpp — the CUDA backend (src/gpu/cuda.cu) compiled as plain C++ over a host
 * emulation of the runtime calls it makes, so that its host side (uploads, the scene's
 * device pointers, launches in bands, progress and cancel, counters, events, error
 * reporting) is tested without a GPU (issue #7). The kernels' per-pixel code is scene.h,
 * which test_gpu_scene compares with the CPU; here it runs through the backend's own path.
 *
 * The emulated device:
 * - memory is host memory from malloc, and every allocation is tracked: a copy, a set or an
 *   atomic add outside the allocation it addresses is a violation, and so is a scene handed
 *   to a kernel with a pointer that is not device memory of the right size, or a host-only
 *   pointer left in it (on a card either would read garbage or fault; here host memory
 *   would just work);
 * - a launch runs every thread of every block in turn on the calling thread;
 * - any checked call can be made to fail (rsv__mock_fail_call), to test that each failure
 *   comes back as an error naming the call and leaves nothing allocated; a failure is the
 *   thread's last error too, but never sticky (a card's kernel fault is: every later call
 *   would fail, and the same checks report them);
 * - streams are synchronous, events read the wall clock.
 * What it cannot show: host code reading device memory (here it is readable), a copy used
 * before its stream was synchronised, and the warp's shuffle reduction (compiled out).
 * Only the calls cuda.cu makes exist, with the runtime's signatures. */
#define RSV_CUDA_MOCK 1

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

extern "C" {
#include "../../src/gpu/gpu.h"
#include "mock_control.h"
}

/* ---- the runtime's types ---------------------------------------------------------------- */

enum cudaError_t {
    cudaSuccess = 0,
    cudaErrorMemoryAllocation = 2,
    cudaErrorInsufficientDriver = 35,
    cudaErrorNoDevice = 100,
    cudaErrorLaunchOutOfResources = 701,
    cudaErrorLaunchFailure = 719,
    cudaErrorUnknown = 999,
};
enum cudaMemcpyKind { cudaMemcpyHostToDevice = 1, cudaMemcpyDeviceToHost = 2 };
enum cudaLimit { cudaLimitStackSize = 0 };
#define cudaStreamNonBlocking 0x01

struct mock_stream {
    int unused;
};
struct mock_event {
    double t;
    int recorded;
};
typedef mock_stream *cudaStream_t;
typedef mock_event *cudaEvent_t;

struct cudaDeviceProp {
    char name[256];
    int major, minor;
    size_t totalGlobalMem;
};
struct cudaFuncAttributes {
    size_t localSizeBytes;
};

struct mock_dim3 {
    unsigned x, y, z;
};
/* the running "GPU thread" (per host thread: the viewer's sessions render concurrently) */
static thread_local mock_dim3 threadIdx, blockIdx, blockDim;

#define __global__
#define __launch_bounds__(n)

/* ---- the emulation's state ---------------------------------------------------------------- */

struct mock_alloc {
    char *p;
    size_t bytes;
};

static pthread_mutex_t mock_lock = PTHREAD_MUTEX_INITIALIZER;
static mock_alloc *allocs;
static size_t alloc_count, alloc_capacity;
static size_t streams_events;
static int device_count = 1;
static long calls, fail_at, launches, violations;
static size_t h2d_bytes; /* copied to the device so far */
static char last_violation[256];
static size_t stack_limit = 1024;
static const char *failed_call = ""; /* the last call made to fail */
static unsigned char *last_mask; /* the ray mask of the last launch (a copy) */
static size_t last_mask_bytes;
static thread_local cudaError_t pending; /* the last error, for cudaGetLastError (per thread, as
                                             the runtime keeps it) */

static void violation(const char *what, const void *p, size_t bytes)
{
    pthread_mutex_lock(&mock_lock);
    violations++;
    snprintf(last_violation, sizeof last_violation, "%s: %zu bytes at %p are not device memory",
             what, bytes, p);
    pthread_mutex_unlock(&mock_lock);
    fprintf(stderr, "cuda mock: %s: %zu bytes at %p are not device memory\n", what, bytes, p);
}

/* 1 if [p, p + bytes) lies within one live allocation. */
static int in_device(const void *p, size_t bytes)
{
    const char *c = (const char *)p;
    int ok = 0;
    pthread_mutex_lock(&mock_lock);
    for (size_t i = 0; i < alloc_count && !ok; i++)
        ok = c >= allocs[i].p && bytes <= allocs[i].bytes && (size_t)(c - allocs[i].p) <= allocs[i].bytes - bytes;
    pthread_mutex_unlock(&mock_lock);
    return ok;
}

static void check_device(const char *what, const void *p, size_t bytes)
{
    if (!p || !in_device(p, bytes))
        violation(what, p, bytes);
}

static void check_null(const char *what, const void *p)
{
    if (p)
        violation(what, p, 0);
}

/* Counts a checked call; the error it is to fail with, or cudaSuccess. A failure is also the
 * thread's last error, as in the runtime. Unlike a card's, no failure is sticky: the
 * context stays usable, so that each failing call's own handling and clean-up are seen. */
static cudaError_t next_call(const char *name, cudaError_t failure)
{
    pthread_mutex_lock(&mock_lock);
    const int fail = ++calls == fail_at;
    if (fail)
        failed_call = name;
    pthread_mutex_unlock(&mock_lock);
    if (!fail)
        return cudaSuccess;
    pending = failure;
    return failure;
}

static double wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- the runtime's calls -------------------------------------------------------------------- */

static const char *cudaGetErrorString(cudaError_t e)
{
    switch (e) {
    case cudaSuccess: return "no error";
    case cudaErrorMemoryAllocation: return "out of memory (emulated)";
    case cudaErrorInsufficientDriver: return "CUDA driver version is insufficient (emulated)";
    case cudaErrorNoDevice: return "no CUDA-capable device is detected (emulated)";
    case cudaErrorLaunchFailure: return "unspecified launch failure (emulated)";
    case cudaErrorLaunchOutOfResources: return "too many resources requested for launch (emulated)";
    default: return "unknown error (emulated)";
    }
}

static cudaError_t cudaGetLastError(void)
{
    const cudaError_t e = pending;
    pending = cudaSuccess;
    return e;
}

static cudaError_t cudaGetDeviceCount(int *n)
{
    *n = 0;
    if (device_count == 0) /* the runtime's answers without a device, and without a driver */
        return pending = cudaErrorNoDevice;
    if (device_count < 0)
        return pending = cudaErrorInsufficientDriver;
    *n = device_count;
    return next_call("cudaGetDeviceCount", cudaErrorUnknown);
}

static cudaError_t cudaGetDevice(int *dev)
{
    *dev = 0;
    return next_call("cudaGetDevice", cudaErrorUnknown);
}

static cudaError_t cudaGetDeviceProperties(cudaDeviceProp *p, int dev)
{
    (void)dev;
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "RSV host emulation");
    p->major = 9;
    p->minor = 0;
    p->totalGlobalMem = (size_t)80 << 30;
    return next_call("cudaGetDeviceProperties", cudaErrorUnknown);
}

template <typename F> static cudaError_t cudaFuncGetAttributes(cudaFuncAttributes *a, F kernel)
{
    (void)kernel;
    a->localSizeBytes = 18 * 1024; /* about what the kriging kernels need on sm_90 */
    return next_call("cudaFuncGetAttributes", cudaErrorUnknown);
}

static cudaError_t cudaDeviceGetLimit(size_t *value, cudaLimit limit)
{
    (void)limit;
    pthread_mutex_lock(&mock_lock);
    *value = stack_limit;
    pthread_mutex_unlock(&mock_lock);
    return next_call("cudaDeviceGetLimit", cudaErrorUnknown);
}

static cudaError_t cudaDeviceSetLimit(cudaLimit limit, size_t value)
{
    (void)limit;
    const cudaError_t e = next_call("cudaDeviceSetLimit", cudaErrorUnknown);
    pthread_mutex_lock(&mock_lock);
    if (e == cudaSuccess)
        stack_limit = value;
    pthread_mutex_unlock(&mock_lock);
    return e;
}

static cudaError_t cudaStreamCreateWithFlags(cudaStream_t *s, unsigned flags)
{
    (void)flags;
    const cudaError_t e = next_call("cudaStreamCreateWithFlags", cudaErrorUnknown);
    if (e != cudaSuccess)
        return e;
    *s = (cudaStream_t)calloc(1, sizeof **s);
    pthread_mutex_lock(&mock_lock);
    streams_events++;
    pthread_mutex_unlock(&mock_lock);
    return cudaSuccess;
}

static cudaError_t cudaStreamDestroy(cudaStream_t s)
{
    free(s);
    pthread_mutex_lock(&mock_lock);
    streams_events--;
    pthread_mutex_unlock(&mock_lock);
    return cudaSuccess;
}

static cudaError_t cudaStreamSynchronize(cudaStream_t s)
{
    (void)s;
    return next_call("cudaStreamSynchronize", cudaErrorLaunchFailure); /* where a kernel's fault shows */
}

static cudaError_t cudaEventCreate(cudaEvent_t *e)
{
    const cudaError_t st = next_call("cudaEventCreate", cudaErrorUnknown);
    if (st != cudaSuccess)
        return st;
    *e = (cudaEvent_t)calloc(1, sizeof **e);
    pthread_mutex_lock(&mock_lock);
    streams_events++;
    pthread_mutex_unlock(&mock_lock);
    return cudaSuccess;
}

static cudaError_t cudaEventDestroy(cudaEvent_t e)
{
    free(e);
    pthread_mutex_lock(&mock_lock);
    streams_events--;
    pthread_mutex_unlock(&mock_lock);
    return cudaSuccess;
}

static cudaError_t cudaEventRecord(cudaEvent_t e, cudaStream_t s)
{
    (void)s;
    const cudaError_t st = next_call("cudaEventRecord", cudaErrorUnknown);
    if (st == cudaSuccess) {
        e->t = wall();
        e->recorded = 1;
    }
    return st;
}

static cudaError_t cudaEventSynchronize(cudaEvent_t e)
{
    (void)e;
    return next_call("cudaEventSynchronize", cudaErrorLaunchFailure);
}

static cudaError_t cudaEventElapsedTime(float *ms, cudaEvent_t a, cudaEvent_t b)
{
    const cudaError_t st = next_call("cudaEventElapsedTime", cudaErrorUnknown);
    if (st != cudaSuccess)
        return st;
    if (!a->recorded || !b->recorded)
        violation("cudaEventElapsedTime of an event never recorded", NULL, 0);
    *ms = (float)(1e3 * (b->t - a->t));
    return cudaSuccess;
}

static cudaError_t cudaMalloc(void **p, size_t bytes)
{
    *p = NULL;
    const cudaError_t e = next_call("cudaMalloc", cudaErrorMemoryAllocation);
    if (e != cudaSuccess)
        return e;
    void *v = NULL; /* aligned as the runtime's (256 bytes) */
    if (posix_memalign(&v, 256, bytes ? bytes : 1) != 0)
        return pending = cudaErrorMemoryAllocation;
    char *m = (char *)v;
    memset(m, 0xa5, bytes); /* device memory starts as garbage: nothing may rely on zeros */
    pthread_mutex_lock(&mock_lock);
    if (alloc_count == alloc_capacity) {
        const size_t cap = alloc_capacity ? 2 * alloc_capacity : 64;
        mock_alloc *grown = (mock_alloc *)realloc(allocs, cap * sizeof *allocs);
        if (!grown) {
            pthread_mutex_unlock(&mock_lock);
            free(m);
            return cudaErrorMemoryAllocation;
        }
        allocs = grown;
        alloc_capacity = cap;
    }
    allocs[alloc_count].p = m;
    allocs[alloc_count].bytes = bytes;
    alloc_count++;
    pthread_mutex_unlock(&mock_lock);
    *p = m;
    return cudaSuccess;
}

static cudaError_t cudaFree(void *p)
{
    if (!p)
        return cudaSuccess;
    pthread_mutex_lock(&mock_lock);
    size_t i = 0;
    while (i < alloc_count && allocs[i].p != p)
        i++;
    const int found = i < alloc_count;
    if (found)
        allocs[i] = allocs[--alloc_count];
    pthread_mutex_unlock(&mock_lock);
    if (!found) {
        violation("cudaFree of a pointer cudaMalloc did not give", p, 0);
        return pending = cudaErrorUnknown;
    }
    free(p);
    return cudaSuccess;
}

static long corrupt_byte = -1; /* rsv__mock_corrupt_output */

static cudaError_t cudaMemcpyAsync(void *dst, const void *src, size_t bytes, cudaMemcpyKind kind,
                                   cudaStream_t s)
{
    (void)s;
    const cudaError_t e = next_call("cudaMemcpyAsync", cudaErrorUnknown);
    if (e != cudaSuccess)
        return e;
    if (kind == cudaMemcpyHostToDevice) {
        check_device("cudaMemcpyAsync to the device", dst, bytes);
        pthread_mutex_lock(&mock_lock);
        h2d_bytes += bytes;
        pthread_mutex_unlock(&mock_lock);
    } else {
        check_device("cudaMemcpyAsync from the device", src, bytes);
    }
    memcpy(dst, src, bytes);
    if (kind == cudaMemcpyDeviceToHost && corrupt_byte >= 0 && (size_t)corrupt_byte < bytes)
        ((unsigned char *)dst)[corrupt_byte] ^= 0x40; /* a planted kernel fault */
    return cudaSuccess;
}

static cudaError_t cudaMemsetAsync(void *p, int value, size_t bytes, cudaStream_t s)
{
    (void)s;
    const cudaError_t e = next_call("cudaMemsetAsync", cudaErrorUnknown);
    if (e != cudaSuccess)
        return e;
    check_device("cudaMemsetAsync", p, bytes);
    memset(p, value, bytes);
    return cudaSuccess;
}

static unsigned long long atomicAdd(unsigned long long *p, unsigned long long v)
{
    check_device("atomicAdd", p, sizeof *p);
    const unsigned long long old = *p; /* one thread at a time */
    *p = old + v;
    return old;
}

/* A kernel launch: every thread of every block in turn. A failure is seen, as on a card, by
 * the cudaGetLastError after it. */
template <typename F>
static void rsv__mock_launch(unsigned blocks, unsigned threads, cudaStream_t s, F body)
{
    (void)s;
    if (next_call("the launch of the level kernel", cudaErrorLaunchOutOfResources) != cudaSuccess)
        return; /* (the thread's last error says so) */
    pthread_mutex_lock(&mock_lock);
    launches++;
    pthread_mutex_unlock(&mock_lock);
    blockDim.x = threads;
    blockDim.y = blockDim.z = 1;
    for (unsigned b = 0; b < blocks; b++)
        for (unsigned t = 0; t < threads; t++) {
            blockIdx.x = b;
            threadIdx.x = t;
            body();
        }
}

/* What a kernel is handed: every pointer of the scene device memory of the size the kernel
 * reads, and no host-only pointer left in it. */
static void rsv__mock_check_launch(const rsv__scene *sc, const void *image, size_t image_bytes,
                                   const void *counters, size_t counter_bytes)
{
    const rsv__index *ix = &sc->ix;
    const size_t n = ix->n;
    check_device("scene sample x", ix->x, n * sizeof(float));
    check_device("scene sample y", ix->y, n * sizeof(float));
    check_device("scene sample z", ix->z, n * sizeof(float));
    check_device("scene intensities", ix->v, n * sizeof(float));
    check_null("scene index order (host only)", ix->perm);
    check_null("scene interpolator's index (host only)", sc->in.ix);
    check_null("scene grid order (host only)", ix->grid.order);
    if (ix->kind == RSV_INDEX_GRID) {
        const rsv__cell_grid *g = &ix->grid;
        if (g->first) { /* the dense table: rows only */
            check_device("scene grid rows", g->first,
                         (rsv__grid_box_cells(g) + 1) * sizeof *g->first);
            check_null("scene grid cells (a dense grid)", g->start);
            check_null("scene grid hash (a dense grid)", g->slot_key);
        } else {
            check_device("scene grid cells", g->start, (g->cells + 1) * sizeof *g->start);
            check_device("scene grid hash keys", g->slot_key, (g->slot_mask + 1) * sizeof *g->slot_key);
            check_device("scene grid hash cells", g->slot_cell, (g->slot_mask + 1) * sizeof *g->slot_cell);
        }
        check_null("scene octree nodes (a grid scene)", ix->octree.nodes);
    } else {
        check_device("scene octree nodes", ix->octree.nodes, ix->octree.node_count * sizeof *ix->octree.nodes);
        check_null("scene grid cells (an octree scene)", ix->grid.start);
    }
    const rsv__macrocells *mc = &sc->mc;
    check_null("scene macrocell maxima (host only)", mc->vmax);
    check_device("scene macrocells", mc->skip, (size_t)mc->dims[0] * (size_t)mc->dims[1] * (size_t)mc->dims[2]);
    check_device("scene macrocell blocks", mc->coarse_skip, rsv__coarse_count(mc));
    check_device("scene TF positions", sc->comp.tf_x, (size_t)sc->comp.tf_n * sizeof(double));
    check_device("scene TF colours", sc->comp.tf_rgba, (size_t)sc->comp.tf_n * 4 * sizeof(double));
    size_t mask_bytes = 0;
    if (sc->mask) {
        const int tiles_y = (sc->cam.height + RSV__MASK_TILE - 1) / RSV__MASK_TILE;
        mask_bytes = (size_t)sc->mask_tiles_x * (size_t)tiles_y;
        check_device("scene ray mask", sc->mask, mask_bytes);
    }
    pthread_mutex_lock(&mock_lock); /* the mask this launch reads, for rsv__mock_last_mask */
    unsigned char *copy = mask_bytes ? (unsigned char *)realloc(last_mask, mask_bytes) : last_mask;
    if (copy) {
        last_mask = copy;
        last_mask_bytes = mask_bytes;
        if (mask_bytes)
            memcpy(last_mask, sc->mask, mask_bytes);
    }
    pthread_mutex_unlock(&mock_lock);
    check_device("the level's image", image, image_bytes);
    check_device("the level's counters", counters, counter_bytes);
}

/* ---- the backend, over the emulation -------------------------------------------------------- */

#include "../../src/gpu/cuda.cu"

/* ---- the tests' controls ---------------------------------------------------------------------- */

extern "C" void rsv__mock_set_devices(int count) { device_count = count; }

extern "C" void rsv__mock_corrupt_output(long byte) { corrupt_byte = byte; }

extern "C" void rsv__mock_fail_call(long k)
{
    pthread_mutex_lock(&mock_lock);
    fail_at = k > 0 ? calls + k : 0;
    pthread_mutex_unlock(&mock_lock);
}

extern "C" long rsv__mock_calls(void)
{
    pthread_mutex_lock(&mock_lock);
    const long c = calls;
    pthread_mutex_unlock(&mock_lock);
    return c;
}

extern "C" const char *rsv__mock_failed_call(void)
{
    pthread_mutex_lock(&mock_lock);
    const char *name = failed_call;
    pthread_mutex_unlock(&mock_lock);
    return name;
}

extern "C" size_t rsv__mock_h2d_bytes(void)
{
    pthread_mutex_lock(&mock_lock);
    const size_t b = h2d_bytes;
    pthread_mutex_unlock(&mock_lock);
    return b;
}

extern "C" long rsv__mock_launches(void)
{
    pthread_mutex_lock(&mock_lock);
    const long c = launches;
    pthread_mutex_unlock(&mock_lock);
    return c;
}

extern "C" size_t rsv__mock_live(void)
{
    pthread_mutex_lock(&mock_lock);
    const size_t c = alloc_count + streams_events;
    pthread_mutex_unlock(&mock_lock);
    return c;
}

extern "C" long rsv__mock_violations(char *last, size_t size)
{
    pthread_mutex_lock(&mock_lock);
    const long v = violations;
    if (last && size)
        snprintf(last, size, "%s", last_violation);
    pthread_mutex_unlock(&mock_lock);
    return v;
}

extern "C" size_t rsv__mock_last_mask(const unsigned char **mask)
{
    pthread_mutex_lock(&mock_lock);
    *mask = last_mask;
    const size_t b = last_mask_bytes;
    pthread_mutex_unlock(&mock_lock);
    return b;
}

extern "C" void rsv__mock_free(void)
{
    free(last_mask);
    last_mask = NULL;
    last_mask_bytes = 0;
    free(allocs);
    allocs = NULL;
    alloc_count = alloc_capacity = 0;
}
