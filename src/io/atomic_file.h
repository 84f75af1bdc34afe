/* atomic_file.h — outputs are written to a temporary file beside the target and renamed
 * into place, so a failure never leaves a half-written or clobbered file (internal). */
#ifndef RSV_ATOMIC_FILE_H
#define RSV_ATOMIC_FILE_H

#include <stddef.h>

#include "../core/error_internal.h"

/* Creates an empty, uniquely named temporary file in the directory of `target`
 * (".NAME.rsv-tmp-XXXXXX") and writes its path into tmp[0..size). */
rsv_status rsv__temp_create(rsv__error *err, const char *target, char *tmp, size_t size);

/* Renames `tmp` onto `target` (atomic on POSIX file systems). Removes tmp on failure. */
rsv_status rsv__temp_commit(rsv__error *err, const char *tmp, const char *target);

/* Removes a temporary file after a failure. */
void rsv__temp_discard(const char *tmp);

#endif
