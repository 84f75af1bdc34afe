/* skip_reach.c — how far the provably transparent space around each macrocell reaches. */
#include <stdlib.h>
#include <string.h>

#include "renderer_internal.h"

/* One pass along an axis: dst = min over |d| < cap of max(|d|, src at d cells along the
 * axis), over the cells inside the grid. Lines of x are contiguous, so every inner loop
 * runs along x (the compiler vectorises the byte-wise min and max). */
static void reach_pass(const unsigned char *src, unsigned char *dst, const int dims[3], int axis,
                       int cap)
{
    const size_t X = (size_t)dims[0], Y = (size_t)dims[1], Z = (size_t)dims[2];
    for (size_t z = 0; z < Z; z++)
        for (size_t y = 0; y < Y; y++) {
            unsigned char *t = dst + (z * Y + y) * X;
            memset(t, cap, X);
            for (int d = -(cap - 1); d <= cap - 1; d++) {
                const unsigned char a = (unsigned char)(d < 0 ? -d : d);
                if (axis == 0) {
                    const unsigned char *s = src + (z * Y + y) * X;
                    const long lo = d < 0 ? -d : 0, hi = (long)X - (d > 0 ? d : 0);
                    for (long x = lo; x < hi; x++) {
                        const unsigned char v = s[x + d] > a ? s[x + d] : a;
                        t[x] = v < t[x] ? v : t[x];
                    }
                    continue;
                }
                const long yy = (long)y + (axis == 1 ? d : 0), zz = (long)z + (axis == 2 ? d : 0);
                if (yy < 0 || yy >= (long)Y || zz < 0 || zz >= (long)Z)
                    continue;
                const unsigned char *s = src + ((size_t)zz * Y + (size_t)yy) * X;
                for (size_t x = 0; x < X; x++) {
                    const unsigned char v = s[x] > a ? s[x] : a;
                    t[x] = v < t[x] ? v : t[x];
                }
            }
        }
}

int rsv__skip_reach(unsigned char *skip, const int dims[3], int cap)
{
    const size_t total = (size_t)dims[0] * (size_t)dims[1] * (size_t)dims[2];
    unsigned char *tmp = malloc(total);
    if (!tmp)
        return -1;
    for (size_t c = 0; c < total; c++)
        skip[c] = skip[c] ? (unsigned char)cap : 0;
    reach_pass(skip, tmp, dims, 0, cap);
    reach_pass(tmp, skip, dims, 1, cap);
    reach_pass(skip, tmp, dims, 2, cap);
    memcpy(skip, tmp, total);
    free(tmp);
    return 0;
}
