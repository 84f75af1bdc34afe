/* lists.h — what the files of the image-order path share (internal to src/render/lists/):
 * the chosen samples and the renderer's cache of them (choose.c), a level's tiles and their
 * bins (bin.c), one tile's lists (tile_parts.h, compiled as tile.c and tile_avx512.c), and
 * the render of a level that runs them (lists.c). The path itself: ../ray_lists.h. */
#ifndef RSV_RENDER_LISTS_H
#define RSV_RENDER_LISTS_H

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "../ray_lists.h"
#include "../tf_lut.h"

#define LT                                                                                         \
    24 /* pixels a side of a tile: its lists are built and used by one thread (bench/RESULTS:
               24 against 16 and 32, film and the Au(111) close-up) */
#define LANES RSV__IDW_LANES /* the estimate's sums, kept per lane (estimate.h) */
#define MAX_BUCKETS ((size_t)1 << 26)
/* the parts of a tile's work, inlined into tile_c and tile_avx512 (compiled twice) */
#define TILE_PART static inline __attribute__((always_inline))
#define LISTS_KEEP_BYTES ((size_t)64 << 20) /* a thread's tile buffers kept between views */

/* The samples a render can need, in order of their distance from the eye (by buckets of
 * r / 8), with the disc (centre pi, pj, radius rp, in pixels) that holds every pixel whose
 * ray passes within r of them: the cache of one camera and marking. 32 bytes: the sort
 * scatters them, and the tiles read them in no order. */
typedef struct lists_sample {
    float x, y, z, v; /* the index's (the fill takes x - eye in double, as choose does) */
    float pi, pj, rp; /* the disc, rp widened past the roundings to float (rsv__lists_disc_float) */
    float pad;
} lists_sample;
_Static_assert(sizeof(lists_sample) == 32, "a sample of the lists is 32 bytes");

struct lists_tile;

/* The renderer's cache: the samples of the current view, and the memory of its renders,
 * kept from one to the next (grow only: a view's first touch of megabytes costs page
 * faults, and the viewer renders views one after another). */
struct rsv__lists {
    int valid;  /* for the renderer's current camera, set-up and marking */
    int usable; /* 0: this view needs the march (see choose) */
    size_t n;
    lists_sample *sm;
    double margin; /* the eye distance's bucket plus the most a ray's t can fall below it */
    size_t sm_cap, rho_cap, bucket_cap, first_cap, per_cap, items_cap, pick_cap, chosen_cap;
    unsigned char *pick; /* choose: 1 for each index sample chosen */
    uint32_t *chosen;    /* choose: the chosen samples' indices, in index order */
    double *rho;         /* choose: their eye distances */
    unsigned char
        *needed; /* exact skipping: the index samples an estimate may need (needed_samples) */
    size_t needed_cap;
    uint64_t needed_marking;   /* the renderer's marking they are for (0: none yet) */
    size_t needed_count;       /* how many of them are needed */
    uint32_t *bucket_first;    /* choose: the counting sort's offsets */
    uint32_t *first, *items;   /* bin: the tiles' samples */
    uint32_t *per;             /* bin: the threads' counts, then offsets */
    struct lists_tile **tiles; /* a tile's lists, one a thread */
    int tiles_n;
    rsv__tf_lut lut; /* DVR's colours of estimates (kept while the TF and I_max are) */
};
typedef struct rsv__lists lists_samples;

/* Makes *p hold at least `need` elements of `size` bytes, its capacity doubled from 1024 as
 * needed: the contents kept (realloc), or, `aligned`, not kept and at a 64-byte boundary (a
 * tile's lists, built anew each tile). Returns -1 out of memory. */
static inline int grow_as(void *p, size_t *cap, size_t need, size_t size, int aligned)
{
    if (need <= *cap)
        return 0;
    size_t c = *cap ? *cap : 1024;
    while (c < need)
        c *= 2;
    void *q;
    if (aligned) {
        free(*(void **)p);
        *(void **)p = NULL;
        *cap = 0;
        q = aligned_alloc(64, (c * size + 63) & ~(size_t)63);
    } else {
        q = realloc(*(void **)p, c * size);
    }
    if (!q)
        return -1;
    *(void **)p = q;
    *cap = c;
    return 0;
}

static inline int grow(void *p, size_t *cap, size_t need, size_t size)
{
    return grow_as(p, cap, need, size, 0);
}
static inline int grow_aligned(void *p, size_t *cap, size_t need, size_t size)
{
    return grow_as(p, cap, need, size, 1);
}

/* A level of the image: its pixels (a, b) are the image's (a stride, b stride), W x H of
 * them, in tiles of LT x LT. */
typedef struct lists_level {
    int stride, W, H, tiles_x, tiles_y;
    double inv; /* 1 / stride */
    int hit[4]; /* [hit[0], hit[1]] x [hit[2], hit[3]]: the level's pixels whose rays may meet
                   the bounds (those outside miss them) */
} lists_level;

/* Corner c (0 .. 7: bit a set, the upper bound along axis a) of the renderer's bounds. */
static inline void bounds_corner(const rsv_renderer *r, int c, double p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = c >> a & 1 ? r->hi[a] : r->lo[a];
}

/* A row of a sample's disc within a tile: pixels a .. b of row j (from the tile's corner),
 * and the sample k, in one word (one store in the counting pass): k | j << 32 | a << 40 | b
 * << 48. */
typedef uint64_t disc_span;
#define SPAN(k, j, a, b)                                                                           \
    ((uint64_t)(k) | (uint64_t)(j) << 32 | (uint64_t)(a) << 40 | (uint64_t)(b) << 48)
#define SPAN_K(s) ((uint32_t)(s))
#define SPAN_J(s) ((int)((s) >> 32 & 0xFF))
#define SPAN_A(s) ((int)((s) >> 40 & 0xFF))
#define SPAN_B(s) ((int)((s) >> 48 & 0xFF))
_Static_assert(LT <= 255, "a disc span's row and columns take 8 bits");

/* One tile's lists: pixel p's entries are start[p] .. fill[p] of t (the sample's parameter
 * along the pixel's ray), h2 (the square of its distance from the ray) and v. */
struct lists_tile {
    double dx[LT * LT], dy[LT * LT], dz[LT * LT]; /* the pixels' ray directions */
    double t0[LT * LT];    /* where each pixel's ray enters the bounds (rsv__ray_begin) */
    int32_t npts[LT * LT]; /* its lattice points (rsv__ray_end), -1 if it misses them */
    uint32_t start[LT * LT + 1], fill[LT * LT];
    int32_t rows[LT][LT + 1];  /* build_tile's counts, as differences */
    uint32_t nbright[LT * LT]; /* the entries of each list above `clear` */
    size_t cap, h2_cap, v_cap;
    double *t, *h2;
    float *v;
    size_t span_cap;
    disc_span *span;
    size_t diff_cap;
    int32_t *diff; /* per lattice point of the pixel's ray: where runs of points to estimate
                      begin and end (mark_needed); zero between pixels */
};
typedef struct lists_tile lists_tile;

/* What every tile of a level's render shares. */
typedef struct tile_job {
    const lists_level *lv;
    const uint32_t *first, *items; /* bin's */
    uint8_t *rgba;
    int skip_coarser, all, simd; /* simd: the estimates' (estimate_avx512) */
    double clear;
    const rsv__tf_lut *lut;
    uint8_t missed[4], dark[4]; /* the pixels of a ray that misses the bounds, and of one whose
                                   every point is skipped */
} tile_job;

/* The level's pixels whose rays may meet the bounds (bin.c). */
void rsv__lists_level_hits(const rsv_renderer *r, lists_level *lv);

/* The samples of the current view, chosen into s (choose.c); 0, or -1 out of memory. */
int rsv__lists_choose(const rsv_renderer *r, int exact, double clear, int threads,
                      lists_samples *s);

/* The tiles each chosen sample's disc touches (bin.c); 0, 1 when the view must be marched, or
 * -1 out of memory. */
int rsv__lists_bin(lists_samples *s, int threads, int stride, int W, int H, int tiles_x,
                   int tiles_y);

/* Builds tile t's lists and renders its pixels: portable (tile.c) and AVX-512F
 * (tile_avx512.c), the same pixels. */
int rsv__lists_tile_c(const rsv_renderer *r, const lists_samples *s, const tile_job *job, long t,
                      lists_tile *tb, rsv__ray_counts *mine);
#if RSV__HAVE_AVX512
int rsv__lists_tile_avx512(const rsv_renderer *r, const lists_samples *s, const tile_job *job,
                           long t, lists_tile *tb, rsv__ray_counts *mine);
#endif

/* A thread's tile buffers, freed (lists.c). */
void rsv__lists_free_tile(lists_tile *tb);

#endif
