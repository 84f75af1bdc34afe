/* cell_sort.c — the samples' order by cell, on every core: a stable sort of 64-bit keys
 * (linear cell numbers) that returns the sorted keys and the permutation.
 *
 * Two passes over the data whatever the keys' width: the first scatters the samples by the
 * keys' top 16 bits (each thread counts its own contiguous share, so equal keys keep their
 * order), the second sorts each of those buckets by the remaining bits on its own, while
 * it is in cache (LSD, 11 bits a pass; most buckets need one). The old sort made 16-bit LSD
 * passes over the whole array, each followed by a copy back (issue #24: 17 % of a set-up). */
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../core/share.h"
#include "cell_grid.h"

#define TOP_BITS 16
#define LOW_BITS 11

static int bit_length(uint64_t v)
{
    int b = 0;
    while (v >> b)
        b++;
    return b;
}

/* One stable counting pass of [0, m) by bits [shift, shift + LOW_BITS) of the keys. */
static void low_pass(const uint64_t *k_in, const uint32_t *v_in, uint64_t *k_out, uint32_t *v_out,
                     size_t m, int shift, size_t *count)
{
    const uint64_t mask = ((uint64_t)1 << LOW_BITS) - 1;
    memset(count, 0, ((size_t)1 << LOW_BITS) * sizeof *count);
    for (size_t i = 0; i < m; i++)
        count[k_in[i] >> shift & mask]++;
    size_t sum = 0;
    for (size_t b = 0; b < ((size_t)1 << LOW_BITS); b++) {
        const size_t c = count[b];
        count[b] = sum;
        sum += c;
    }
    for (size_t i = 0; i < m; i++) {
        const size_t d = count[k_in[i] >> shift & mask]++;
        k_out[d] = k_in[i];
        v_out[d] = v_in[i];
    }
}

int rsv__cell_sort(const uint64_t *keys, size_t n, uint64_t key_max, uint64_t *sorted,
                   uint32_t *order)
{
    const int bits = bit_length(key_max);
    const int top = bits < TOP_BITS ? bits : TOP_BITS, shift = bits - top;
    const size_t buckets = (size_t)1 << top;
    int threads = 1;
#ifdef _OPENMP
    if (n >= 65536)
        threads = omp_get_max_threads();
#endif
    uint64_t *tk = malloc(n * sizeof *tk);
    uint32_t *tv = malloc(n * sizeof *tv);
    size_t *hist = calloc((size_t)threads * buckets, sizeof *hist);
    size_t *bstart = malloc((buckets + 1) * sizeof *bstart); /* bucket d: [bstart[d], [d + 1]) */
    const int failed = !tk || !tv || !hist || !bstart;
    if (failed)
        goto done;

#pragma omp parallel num_threads(threads)
    {
        /* 1. each thread's counts of the top digit over its share, then every thread's
         * place in every bucket (bucket by bucket, thread by thread: stable) */
        size_t a, b;
        const int t = rsv__thread_share(n, threads, &a, &b);
        size_t *h = hist + (size_t)t * buckets;
        for (size_t i = a; i < b; i++)
            h[keys[i] >> shift]++;
#pragma omp barrier
#pragma omp single
        {
            size_t sum = 0;
            for (size_t d = 0; d < buckets; d++)
                for (int u = 0; u < threads; u++) {
                    const size_t c = hist[(size_t)u * buckets + d];
                    hist[(size_t)u * buckets + d] = sum;
                    sum += c;
                }
        }
        for (size_t i = a; i < b; i++) {
            const size_t d = h[keys[i] >> shift]++;
            tk[d] = keys[i];
            tv[d] = (uint32_t)i;
        }
    }
    /* 2. each bucket by its low bits, the buckets shared among the threads: after the
     * scatter, the last thread's place in bucket d is where bucket d ends */
    const int passes = (shift + LOW_BITS - 1) / LOW_BITS;
    bstart[0] = 0;
    for (size_t d = 0; d < buckets; d++)
        bstart[d + 1] = hist[(size_t)(threads - 1) * buckets + d];
#pragma omp parallel num_threads(threads)
    {
        size_t count[(size_t)1 << LOW_BITS]; /* a low pass's counts (16 KiB) */
#pragma omp for schedule(dynamic, 64)
        for (long d = 0; d < (long)buckets; d++) {
            const size_t s = bstart[d], m = bstart[d + 1] - s;
            if (m == 0)
                continue;
            if (passes == 0 || m == 1) {
                memcpy(sorted + s, tk + s, m * sizeof *sorted);
                memcpy(order + s, tv + s, m * sizeof *order);
                continue;
            }
            /* ping-pong between the scratch (tk, tv) and the output, ending in the output */
            uint64_t *ka = tk + s, *kb = sorted + s;
            uint32_t *va = tv + s, *vb = order + s;
            for (int p = 0; p < passes; p++) {
                low_pass(ka, va, kb, vb, m, p * LOW_BITS, count);
                uint64_t *k_swap = ka;
                uint32_t *v_swap = va;
                ka = kb;
                va = vb;
                kb = k_swap;
                vb = v_swap;
            }
            if (ka != sorted + s) { /* an even number of passes ends in the scratch */
                memcpy(sorted + s, ka, m * sizeof *sorted);
                memcpy(order + s, va, m * sizeof *order);
            }
        }
    }
done:
    free(tk);
    free(tv);
    free(hist);
    free(bstart);
    return failed ? -1 : 0;
}
