/* select.h — order statistics (internal). */
#ifndef RSV_SELECT_H
#define RSV_SELECT_H

#include <stddef.h>

/* Moves the k-th smallest of v[lo..hi] to v[k], smaller ones before it and larger after
 * (Hoare selection with a median-of-three pivot; expected linear time). */
void rsv__select_kth(float *v, size_t lo, size_t hi, size_t k);

#endif
