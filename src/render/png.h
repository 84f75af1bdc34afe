/* png.h — 8-bit PNG output through libpng, written atomically (internal). */
#ifndef RSV_PNG_H
#define RSV_PNG_H

#include <stddef.h>
#include <stdint.h>

#include "../core/error.h"

/* Pixel layouts: `channels` is 3 (RGB), 4 (RGBA) or RSV__PNG_RGBX: RGBA rows written as an
 * RGB image (the fourth byte dropped by libpng while it writes, without a copy). */
#define RSV__PNG_RGBX 5

/* The iTXt chunk (UTF-8 text, uncompressed) a PNG carries: keyword and text, or NULL. */
typedef struct rsv__png_text {
    const char *key, *text;
} rsv__png_text;

/* Writes width x height pixels of `channels` bytes, rows `stride` bytes apart, to `path`
 * through a temporary file renamed into place, with the chunk `text` (may be NULL). */
rsv_status rsv__png_write(rsv__error *err, const char *path, int width, int height, int channels,
                          const uint8_t *pixels, size_t stride, const rsv__png_text *text);

/* Encodes the image as PNG in memory at zlib `level` (1 fast ... 9 small); *out is
 * malloc'ed. */
rsv_status rsv__png_encode(rsv__error *err, int width, int height, int channels,
                           const uint8_t *pixels, size_t stride, int level,
                           const rsv__png_text *text, uint8_t **out, size_t *len);

#endif
