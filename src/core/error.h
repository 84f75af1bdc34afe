/* error.h — per-handle error detail and one-line error paths (internal). */
#ifndef RSV_CORE_ERROR_H
#define RSV_CORE_ERROR_H

#include "rsv.h"

#define RSV__ERROR_SIZE 1024

/* The detail of a handle's last failure. Embedded in every handle. */
typedef struct rsv__error {
    char message[RSV__ERROR_SIZE];
} rsv__error;

/* Formats the detail into *err and returns `status`, so a failure is one line:
 *     return rsv__fail(&ds->err, RSV_ERR_FORMAT, "%s: line %zu: ...", path, line); */
rsv_status rsv__fail(rsv__error *err, rsv_status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Returns `status` after copying `src`'s message into *err (for errors passed up). */
rsv_status rsv__fail_copy(rsv__error *err, rsv_status status, const rsv__error *src);

void rsv__error_clear(rsv__error *err);

/* Returns from the calling function if `expr` is not RSV_OK. */
#define RSV__TRY(expr)                                                                             \
    do {                                                                                           \
        rsv_status rsv__st_ = (expr);                                                              \
        if (rsv__st_ != RSV_OK)                                                                    \
            return rsv__st_;                                                                       \
    } while (0)

/* Returns a formatted failure from the calling function when `cond` holds. */
#define RSV__FAIL_IF(cond, err, status, ...)                                                       \
    do {                                                                                           \
        if (cond)                                                                                  \
            return rsv__fail((err), (status), __VA_ARGS__);                                        \
    } while (0)

/* Monotonic wall clock in seconds. */
double rsv__now(void);

#endif
