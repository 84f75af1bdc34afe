/* png.h — 8-bit PNG output through libpng, written atomically (internal). */
#ifndef RSV_PNG_H
#define RSV_PNG_H

#include <stddef.h>
#include <stdint.h>

#include "../core/error_internal.h"

/* Writes width x height pixels of `channels` (3 RGB or 4 RGBA) bytes, rows `stride` bytes
 * apart, to `path` through a temporary file renamed into place. */
rsv_status rsv__png_write(rsv__error *err, const char *path, int width, int height, int channels,
                          const uint8_t *pixels, size_t stride);

#endif
