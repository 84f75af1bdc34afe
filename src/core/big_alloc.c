/* big_alloc.c — huge pages for the arrays of samples, where the system offers them. */
#define _GNU_SOURCE
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#ifdef __linux__
#include <sys/mman.h>
#endif

#include "big_alloc.h"

#define HUGE_PAGE ((size_t)2 << 20)

void *rsv__alloc_big(size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= 4 * HUGE_PAGE) {
        void *p = NULL;
        if (posix_memalign(&p, HUGE_PAGE, bytes) != 0)
            return NULL;
        (void)madvise(p, bytes, MADV_HUGEPAGE); /* a hint: without it, 4 KiB pages */
        return p;
    }
#endif
    return malloc(bytes ? bytes : 1);
}

void *rsv__calloc_big(size_t count, size_t size)
{
    if (size && count > SIZE_MAX / size)
        return NULL;
    void *p = rsv__alloc_big(count * size);
    if (p)
        memset(p, 0, count * size);
    return p;
}
