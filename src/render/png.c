/* png.c — PNG files through libpng. */
#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../io/atomic_file.h"
#include "png.h"

typedef struct png_failure {
    char message[256];
} png_failure;

static void on_png_error(png_structp png, png_const_charp msg)
{
    png_failure *f = png_get_error_ptr(png);
    snprintf(f->message, sizeof f->message, "%s", msg);
    png_longjmp(png, 1);
}

static void on_png_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

typedef struct png_memory {
    uint8_t *data;
    size_t len, cap;
    int failed;
} png_memory;

static void memory_write(png_structp png, png_bytep data, png_size_t len)
{
    png_memory *m = png_get_io_ptr(png);
    if (m->failed)
        return;
    if (m->len + len > m->cap) {
        size_t cap = m->cap ? m->cap : 65536;
        while (cap < m->len + len)
            cap *= 2;
        uint8_t *p = realloc(m->data, cap);
        if (!p) {
            m->failed = 1;
            return;
        }
        m->data = p;
        m->cap = cap;
    }
    memcpy(m->data + m->len, data, len);
    m->len += len;
}

static void memory_flush(png_structp png) { (void)png; }

/* Writes the image to an open file (or, with out NULL, to *memory) at zlib `level`;
 * returns 0 or -1 with failure->message set. */
/* libpng's own file writer says "Write Error" whatever the cause: this one says it (a full
 * disk: "No space left on device"). */
static void file_write(png_structp png, png_bytep data, size_t len)
{
    FILE *f = png_get_io_ptr(png);
    errno = 0;
    if (fwrite(data, 1, len, f) != len)
        png_error(png, strerror(errno ? errno : EIO));
}

static void file_flush(png_structp png)
{
    FILE *f = png_get_io_ptr(png);
    if (fflush(f) != 0)
        png_error(png, strerror(errno));
}

static int write_stream(FILE *out, png_memory *memory, int level, int width, int height,
                        int channels, const uint8_t *pixels, size_t stride,
                        const rsv__png_text *text, png_failure *failure)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, failure, on_png_error,
                                              on_png_warning);
    if (!png) {
        snprintf(failure->message, sizeof failure->message, "libpng: out of memory");
        return -1;
    }
    png_infop info = png_create_info_struct(png);
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, info ? &info : NULL);
        if (!failure->message[0])
            snprintf(failure->message, sizeof failure->message, "libpng: out of memory");
        return -1;
    }
    if (out)
        png_set_write_fn(png, out, file_write, file_flush);
    else
        png_set_write_fn(png, memory, memory_write, memory_flush);
    png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8,
                 channels == 4 ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, level);
    if (text && text->key && text->text) {
        png_text t = {0};
        t.compression = PNG_ITXT_COMPRESSION_NONE;
        t.key = (png_charp)text->key;
        t.text = (png_charp)text->text;
        t.itxt_length = strlen(text->text);
        png_set_text(png, info, &t, 1);
    }
    if (level <= 1)
        png_set_filter(png, 0, PNG_FILTER_SUB); /* fast: for frames sent to the viewer */
    png_write_info(png, info);
    if (channels == RSV__PNG_RGBX)
        png_set_filler(png, 0, PNG_FILLER_AFTER); /* on writing: strips the 4th byte */
    for (int y = 0; y < height; y++)
        png_write_row(png, (png_const_bytep)(pixels + (size_t)y * stride));
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return 0;
}

/* The image's size and channels as a PNG holds them (`where` names it in the message):
 * 1 to 65535 a side, 3 or 4 channels (or RSV__PNG_RGBX where rgbx allows). */
static rsv_status check_image(rsv__error *err, const char *where, int width, int height,
                              int channels, int rgbx)
{
    RSV__FAIL_IF(width < 1 || height < 1 || width > 65535 || height > 65535, err, RSV_ERR_ARGUMENT,
                 "%s: image size %dx%d is not 1 to 65535 a side", where, width, height);
    RSV__FAIL_IF(channels != 3 && channels != 4 && !(rgbx && channels == RSV__PNG_RGBX), err,
                 RSV_ERR_ARGUMENT, "%s: %d channels (3: RGB, 4: RGBA)", where, channels);
    return RSV_OK;
}

rsv_status rsv__png_write(rsv__error *err, const char *path, int width, int height, int channels,
                          const uint8_t *pixels, size_t stride, const rsv__png_text *text)
{
    RSV__TRY(check_image(err, path, width, height, channels, 1));
    if (strcmp(path, "-") == 0) { /* standard output: a pipe, written as it comes */
        fflush(stdout);           /* what stdio holds goes first, not after the image */
        const int fd = dup(STDOUT_FILENO);
        FILE *so = fd >= 0 ? fdopen(fd, "wb") : NULL;
        if (!so) {
            if (fd >= 0)
                close(fd);
            return rsv__fail(err, RSV_ERR_IO, "standard output: cannot write: %s", strerror(errno));
        }
        png_failure failure = {""};
        const int rc = write_stream(so, NULL, 6, width, height, channels, pixels, stride, text,
                                    &failure);
        const int close_rc = fclose(so);
        RSV__FAIL_IF(rc != 0 || close_rc != 0, err, RSV_ERR_IO,
                     "standard output: writing the PNG failed: %s",
                     rc != 0 ? failure.message : strerror(errno));
        return RSV_OK;
    }
    char tmp[4200];
    RSV__TRY(rsv__temp_create(err, path, tmp, sizeof tmp));
    FILE *out = fopen(tmp, "wb");
    if (!out) {
        rsv__temp_discard(tmp);
        return rsv__fail(err, RSV_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
    }
    png_failure failure = {""};
    int rc = write_stream(out, NULL, 6, width, height, channels, pixels, stride, text, &failure);
    int close_rc = fclose(out);
    if (rc != 0 || close_rc != 0) {
        rsv__temp_discard(tmp);
        return rsv__fail(err, RSV_ERR_IO, "%s: writing the PNG failed: %s", path,
                         rc != 0 ? failure.message : strerror(errno));
    }
    return rsv__temp_commit(err, tmp, path);
}

rsv_status rsv__png_encode(rsv__error *err, int width, int height, int channels,
                           const uint8_t *pixels, size_t stride, int level,
                           const rsv__png_text *text, uint8_t **out, size_t *len)
{
    png_memory m = {0};
    png_failure failure = {""};
    int rc = write_stream(NULL, &m, level, width, height, channels, pixels, stride, text, &failure);
    if (rc != 0 || m.failed) {
        free(m.data);
        return rsv__fail(err, RSV_ERR_NOMEM, "PNG encoding failed: %s",
                         m.failed ? "out of memory" : failure.message);
    }
    *out = m.data;
    *len = m.len;
    return RSV_OK;
}

static rsv_status encode_checked(rsv__error *err, int width, int height, int channels,
                                 const uint8_t *pixels, size_t stride, int level, const char *key,
                                 const char *text, uint8_t **png, size_t *length)
{
    RSV__TRY(check_image(err, "PNG", width, height, channels, 0));
    RSV__FAIL_IF(!pixels || stride < (size_t)width * (size_t)channels, err, RSV_ERR_ARGUMENT,
                 "PNG: rows %zu bytes apart hold fewer than %d pixels", stride, width);
    RSV__FAIL_IF(level < 0 || level > 9, err, RSV_ERR_ARGUMENT, "PNG: zlib level %d is not 0 to 9",
                 level);
    const rsv__png_text chunk = {key, text};
    return rsv__png_encode(err, width, height, channels, pixels, stride, level,
                           key && text ? &chunk : NULL, png, length);
}

rsv_status rsv_png_encode(int width, int height, int channels, const uint8_t *pixels, size_t stride,
                          int level, const char *key, const char *text, uint8_t **png,
                          size_t *length, char *error, size_t size)
{
    rsv__error err;
    rsv__error_clear(&err);
    *png = NULL;
    *length = 0;
    const rsv_status st = encode_checked(&err, width, height, channels, pixels, stride, level, key,
                                         text, png, length);
    if (error && size)
        snprintf(error, size, "%s", st == RSV_OK ? "" : err.message);
    return st;
}

/* The text of chunk `key` among n, malloc'ed into *out; 1 if found. */
static int find_text(const png_text *t, int n, const char *key, char **out)
{
    for (int i = 0; i < n; i++) {
        if (strcmp(t[i].key, key) != 0)
            continue;
        const size_t len = t[i].compression >= PNG_ITXT_COMPRESSION_NONE ? t[i].itxt_length
                                                                         : t[i].text_length;
        *out = malloc(len + 1);
        if (*out) {
            memcpy(*out, t[i].text, len);
            (*out)[len] = '\0';
        }
        return 1;
    }
    return 0;
}

rsv_status rsv_png_read_text(const char *path, const char *key, char **text, char *error,
                             size_t size)
{
    *text = NULL;
    FILE *in = fopen(path, "rb");
    if (!in) {
        snprintf(error, size, "%s: cannot read: %s", path, strerror(errno));
        return RSV_ERR_IO;
    }
    unsigned char sig[8];
    if (fread(sig, 1, 8, in) != 8 || png_sig_cmp(sig, 0, 8) != 0) {
        fclose(in);
        snprintf(error, size, "%s: not a PNG file", path);
        return RSV_ERR_FORMAT;
    }
    png_failure failure = {""};
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &failure, on_png_error,
                                             on_png_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    png_infop end = png ? png_create_info_struct(png) : NULL;
    uint8_t *row = NULL;
    if (!png || !info || !end) {
        png_destroy_read_struct(png ? &png : NULL, info ? &info : NULL, end ? &end : NULL);
        fclose(in);
        snprintf(error, size, "%s: out of memory reading the PNG", path);
        return RSV_ERR_NOMEM;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, &end);
        free(row);
        free(*text);
        *text = NULL;
        fclose(in);
        snprintf(error, size, "%s: a damaged PNG: %s", path, failure.message);
        return RSV_ERR_FORMAT;
    }
    png_init_io(png, in);
    png_set_sig_bytes(png, 8);
    png_set_user_limits(png, 1u << 20, 1u << 20);
    png_set_chunk_malloc_max(png, (png_alloc_size_t)64 << 20);
    png_read_info(png, info);
    png_textp t;
    int n = 0, found = png_get_text(png, info, &t, &n) > 0 && find_text(t, n, key, text);
    if (!found) { /* a chunk after the image data: read the rows through, one at a time */
        row = malloc(png_get_rowbytes(png, info));
        const int passes = png_set_interlace_handling(png);
        const png_uint_32 h = png_get_image_height(png, info);
        for (int pass = 0; row && pass < passes; pass++)
            for (png_uint_32 y = 0; y < h; y++)
                png_read_row(png, row, NULL);
        if (row)
            png_read_end(png, end);
        found = row && png_get_text(png, end, &t, &n) > 0 && find_text(t, n, key, text);
    }
    png_destroy_read_struct(&png, &info, &end);
    free(row);
    fclose(in);
    if (found && !*text) {
        snprintf(error, size, "%s: out of memory for its %s chunk", path, key);
        return RSV_ERR_NOMEM;
    }
    if (!found) {
        snprintf(error, size, "%s: the PNG has no '%s' chunk", path, key);
        return RSV_ERR_FORMAT;
    }
    return RSV_OK;
}
