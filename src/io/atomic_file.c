/* atomic_file.c — temporary file + rename. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "atomic_file.h"

rsv_status rsv__temp_create(rsv__error *err, const char *target, char *tmp, size_t size)
{
    const char *slash = strrchr(target, '/');
    int dir_len = slash ? (int)(slash - target + 1) : 0;
    const char *name = slash ? slash + 1 : target;
    RSV__FAIL_IF(!*name, err, RSV_ERR_ARGUMENT, "%s: output path names a directory", target);
    int n = snprintf(tmp, size, "%.*s.%s.rsv-tmp-XXXXXX", dir_len, target, name);
    RSV__FAIL_IF(n < 0 || (size_t)n >= size, err, RSV_ERR_ARGUMENT, "%s: output path too long",
                 target);
    struct stat st;
    RSV__FAIL_IF(stat(target, &st) == 0 && S_ISDIR(st.st_mode), err, RSV_ERR_IO,
                 "%s: is a directory", target);
    int fd = mkstemp(tmp);
    RSV__FAIL_IF(fd < 0, err, RSV_ERR_IO, "%s: cannot create a file in that directory: %s",
                 target, strerror(errno));
    /* mkstemp makes 0600 files; outputs get the usual permissions. */
    mode_t mask = umask(0);
    umask(mask);
    fchmod(fd, 0666 & ~mask);
    close(fd);
    return RSV_OK;
}

rsv_status rsv__temp_commit(rsv__error *err, const char *tmp, const char *target)
{
    if (rename(tmp, target) != 0) {
        int e = errno;
        unlink(tmp);
        return rsv__fail(err, RSV_ERR_IO, "%s: cannot move the finished file into place: %s",
                         target, strerror(e));
    }
    return RSV_OK;
}

void rsv__temp_discard(const char *tmp) { unlink(tmp); }
