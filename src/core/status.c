/* status.c — status names, version, error buffers, clock. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "error.h"

const char *rsv_status_string(rsv_status status)
{
    switch (status) {
    case RSV_OK: return "ok";
    case RSV_ERR_ARGUMENT: return "invalid argument";
    case RSV_ERR_NOMEM: return "out of memory";
    case RSV_ERR_IO: return "input/output error";
    case RSV_ERR_FORMAT: return "unreadable file content";
    case RSV_ERR_EMPTY: return "no samples";
    case RSV_ERR_UNSUPPORTED: return "not supported";
    case RSV_ERR_CANCELLED: return "cancelled";
    case RSV_ERR_INTERNAL: return "internal error";
    case RSV_ERR_DEVICE: return "GPU error";
    }
    return "unknown status";
}

const char *rsv_version_string(void) { return RSV_VERSION_STRING; }

unsigned rsv_version_number(void) { return RSV_VERSION_NUMBER; }

rsv_status rsv__fail(rsv__error *err, rsv_status status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    return status;
}

rsv_status rsv__fail_copy(rsv__error *err, rsv_status status, const rsv__error *src)
{
    if (err != src)
        memcpy(err->message, src->message, sizeof err->message);
    return status;
}

void rsv__error_clear(rsv__error *err) { err->message[0] = '\0'; }

double rsv__now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
