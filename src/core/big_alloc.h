/* big_alloc.h — allocations of whole arrays of samples (internal). */
#ifndef RSV_BIG_ALLOC_H
#define RSV_BIG_ALLOC_H

#include <stddef.h>

/* malloc() for an array of many megabytes: where the system offers transparent huge pages
 * on request, it asks for them, so that the first touch of the array costs one page fault
 * in 512 (in a virtual machine, a page fault's clearing and mapping took 16 % of a set-up:
 * issue #24). Freed with free(); NULL if out of memory. */
void *rsv__alloc_big(size_t bytes);

/* The same for count items of `size` bytes, zeroed (NULL also when the product overflows). */
void *rsv__calloc_big(size_t count, size_t size);

#endif
