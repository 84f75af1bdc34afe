/* atomic_file.h — outputs are written to a temporary file beside the target and renamed
 * into place, so a failure never leaves a half-written or clobbered file (internal).
 *
 * Where the file system allows it (Linux O_TMPFILE), the temporary file has no name until it
 * is committed: its path is "/proc/self/fd/N", which the writer (fopen, HDF5, an ffmpeg
 * child that inherits the descriptor) opens like any file. A process killed mid-write then
 * leaves nothing behind. Elsewhere it is ".NAME.rsv-tmp-XXXXXX" beside the target. */
#ifndef RSV_ATOMIC_FILE_H
#define RSV_ATOMIC_FILE_H

#include <stddef.h>
#include <stdio.h>

#include "../core/error.h"

/* Creates an empty temporary file on the file system of `target` and writes the path to
 * open it with into tmp[0..size). */
/* RSV_OK if target may be written: absent or a regular file; a symbolic link, a device, a
 * pipe or a socket are refused (an output replaces its file whole). */
rsv_status rsv__output_check(rsv__error *err, const char *target);

rsv_status rsv__temp_create(rsv__error *err, const char *target, char *tmp, size_t size);

/* rsv__temp_create that always makes the named kind (for HDF5, which resolves the path of
 * the file it creates and so cannot open an unnamed one). */
rsv_status rsv__temp_create_named(rsv__error *err, const char *target, char *tmp, size_t size);

/* Flushes tmp to disk and moves it onto `target` atomically. Discards tmp on failure. */
rsv_status rsv__temp_commit(rsv__error *err, const char *tmp, const char *target);

/* rsv__temp_commit that first keeps an existing `target` as `backup` (replacing an older
 * backup); at every moment `target` names either the previous or the new version. */
rsv_status rsv__temp_commit_with_backup(rsv__error *err, const char *tmp, const char *target,
                                        const char *backup);

/* rsv__temp_create, then the temporary opened with fopen(mode) into *out: RSV_OK, or the
 * failure in err with nothing left behind. */
rsv_status rsv__temp_open(rsv__error *err, const char *target, char *tmp, size_t size,
                          const char *mode, FILE **out);

/* Closes a stream of rsv__temp_open and commits tmp onto target (backup: as
 * rsv__temp_commit_with_backup; NULL: none), or discards it where writing failed: st, the
 * writer's own status (its failure already in err), or a write error of the stream. */
rsv_status rsv__temp_close(rsv__error *err, FILE *out, rsv_status st, const char *tmp,
                           const char *target, const char *backup);

/* Removes a temporary file after a failure. */
void rsv__temp_discard(const char *tmp);

#endif
