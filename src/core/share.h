/* share.h — a thread's contiguous share of an array (internal, CPU only). */
#ifndef RSV_SHARE_H
#define RSV_SHARE_H

#include <stddef.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* The calling thread's share [*a, *b) of n items split among `threads` in order: thread t's
 * items come before thread t + 1's (what a stable counting sort needs). Returns t. */
static inline int rsv__thread_share(size_t n, int threads, size_t *a, size_t *b)
{
    int t = 0;
#ifdef _OPENMP
    t = omp_get_thread_num();
#endif
    *a = n * (size_t)t / (size_t)threads;
    *b = n * (size_t)(t + 1) / (size_t)threads;
    return t;
}

#endif
