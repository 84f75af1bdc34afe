/* atomic_file.c — temporary file + rename; unnamed (O_TMPFILE) where the file system can. */
#define _GNU_SOURCE
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "atomic_file.h"

static const char fd_prefix[] = "/proc/self/fd/";

/* The descriptor of an unnamed temporary file, or -1 for a named one. */
static int unnamed_fd(const char *tmp)
{
    if (strncmp(tmp, fd_prefix, sizeof fd_prefix - 1) != 0)
        return -1;
    char *end;
    long fd = strtol(tmp + sizeof fd_prefix - 1, &end, 10);
    return *end == '\0' && fd >= 0 && fd < 1 << 20 ? (int)fd : -1;
}

/* "DIR/.NAME.rsv-tmp-PID-XXXXXX" for target "DIR/NAME": the PID lets a later write of the
 * same target remove what a killed process left. */
static rsv_status temp_name(rsv__error *err, const char *target, char *out, size_t size)
{
    const char *slash = strrchr(target, '/');
    int dir_len = slash ? (int)(slash - target + 1) : 0;
    const char *name = slash ? slash + 1 : target;
    RSV__FAIL_IF(!*name, err, RSV_ERR_ARGUMENT, "%s: output path names a directory", target);
    int n = snprintf(out, size, "%.*s.%s.rsv-tmp-%ld-XXXXXX", dir_len, target, name,
                     (long)getpid());
    RSV__FAIL_IF(n < 0 || (size_t)n >= size, err, RSV_ERR_ARGUMENT, "%s: output path too long",
                 target);
    return RSV_OK;
}

/* The directory of target ("." or "/" included) into dir; 0, or -1 if it does not fit. */
static int target_dir(const char *target, char *dir, size_t size)
{
    const char *slash = strrchr(target, '/');
    if (!slash)
        return snprintf(dir, size, ".") < (int)size ? 0 : -1;
    if (slash == target)
        return snprintf(dir, size, "/") < (int)size ? 0 : -1;
    return snprintf(dir, size, "%.*s", (int)(slash - target), target) < (int)size ? 0 : -1;
}

static int open_unnamed(const char *target, mode_t mode)
{
#ifdef O_TMPFILE
    char dir[4096];
    if (target_dir(target, dir, sizeof dir) != 0)
        return -1;
    /* Without O_CLOEXEC: an ffmpeg child writes the movie through the inherited descriptor. */
    return open(dir, O_TMPFILE | O_RDWR, mode);
#else
    (void)target;
    (void)mode;
    return -1;
#endif
}

/* Named temporary files of writes in progress, for rsv_discard_temporaries() (a signal
 * handler): fixed slots, claimed and released with atomics, no allocation. */
#define TEMP_SLOTS 8
static char temp_paths[TEMP_SLOTS][4200];
static atomic_int temp_used[TEMP_SLOTS];

static void remember(const char *tmp)
{
    if (strlen(tmp) >= sizeof temp_paths[0])
        return;
    for (int k = 0; k < TEMP_SLOTS; k++) {
        int expected = 0;
        if (atomic_compare_exchange_strong(&temp_used[k], &expected, 2)) {
            strcpy(temp_paths[k], tmp);
            atomic_store(&temp_used[k], 1); /* 1: a path the handler may remove */
            return;
        }
    }
}

static void forget(const char *tmp)
{
    for (int k = 0; k < TEMP_SLOTS; k++) {
        int expected = 1;
        if (strcmp(temp_paths[k], tmp) == 0 &&
            atomic_compare_exchange_strong(&temp_used[k], &expected, 2)) {
            temp_paths[k][0] = '\0';
            atomic_store(&temp_used[k], 0);
        }
    }
}

void rsv_discard_temporaries(void)
{
    for (int k = 0; k < TEMP_SLOTS; k++)
        if (atomic_load(&temp_used[k]) == 1)
            unlink(temp_paths[k]);
}

/* Removes ".NAME.rsv-tmp-PID-*" files beside target whose process no longer exists. */
#define STALE_SECONDS 60
static void sweep_stale(const char *target)
{
    char dir[4096], prefix[1100];
    const char *slash = strrchr(target, '/');
    const char *name = slash ? slash + 1 : target;
    if (target_dir(target, dir, sizeof dir) != 0)
        return;
    if (snprintf(prefix, sizeof prefix, ".%s.rsv-tmp-", name) >= (int)sizeof prefix)
        return;
    DIR *d = opendir(dir);
    if (!d)
        return;
    const size_t plen = strlen(prefix);
    for (struct dirent *e; (e = readdir(d));) {
        if (strncmp(e->d_name, prefix, plen) != 0)
            continue;
        char *end;
        long pid = strtol(e->d_name + plen, &end, 10);
        if (end == e->d_name + plen || *end != '-' || pid <= 0 || pid == (long)getpid())
            continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH)
            continue; /* alive (or not ours to judge) */
        char path[4200 + 256];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        /* A writer in another PID namespace or on another host sharing the directory would
         * still be changing its file: only one untouched for STALE_SECONDS is removed. */
        struct stat st;
        if (stat(path, &st) == 0 && time(NULL) - st.st_mtime >= STALE_SECONDS)
            unlink(path);
    }
    closedir(d);
}

rsv_status rsv__output_check(rsv__error *err, const char *target)
{
    struct stat st;
    if (lstat(target, &st) != 0)
        return RSV_OK; /* a new file */
    /* an output replaces its file whole (a temporary renamed over it): a link would become a
     * file, a device or a pipe a PNG, so these are refused rather than replaced */
    RSV__FAIL_IF(S_ISLNK(st.st_mode), err, RSV_ERR_IO,
                 "%s: is a symbolic link: RSV replaces an output whole, which would replace the "
                 "link; name the file it points to",
                 target);
    RSV__FAIL_IF(!S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode), err, RSV_ERR_IO,
                 "%s: is a %s, not a regular file: RSV writes regular files only", target,
                 S_ISCHR(st.st_mode)    ? "character device"
                 : S_ISBLK(st.st_mode)  ? "block device"
                 : S_ISFIFO(st.st_mode) ? "pipe (FIFO)"
                                        : "socket");
    return RSV_OK;
}

static rsv_status create(rsv__error *err, const char *target, char *tmp, size_t size, int unnamed)
{
    char named[4200];
    RSV__TRY(temp_name(err, target, named, sizeof named));
    struct stat st;
    RSV__FAIL_IF(stat(target, &st) == 0 && S_ISDIR(st.st_mode), err, RSV_ERR_IO,
                 "%s: is a directory", target);
    RSV__TRY(rsv__output_check(err, target));
    int fd = unnamed ? open_unnamed(target, 0666) : -1; /* the kernel applies the umask */
    if (fd >= 0) {
        int n = snprintf(tmp, size, "%s%d", fd_prefix, fd);
        if (n > 0 && (size_t)n < size && access(tmp, W_OK) == 0) /* /proc may be missing */
            return RSV_OK;
        close(fd);
    }
    mode_t mask = umask(0); /* (process-wide for an instant: only on this fallback path) */
    umask(mask);
    RSV__FAIL_IF(strlen(named) >= size, err, RSV_ERR_ARGUMENT, "%s: output path too long", target);
    strcpy(tmp, named);
    sweep_stale(target);
    fd = mkstemp(tmp);
    RSV__FAIL_IF(fd < 0, err, RSV_ERR_IO, "%s: cannot create a file in that directory: %s", target,
                 strerror(errno));
    fchmod(fd, 0666 & ~mask); /* mkstemp makes 0600 files; outputs get the usual permissions */
    close(fd);
    remember(tmp);
    return RSV_OK;
}

rsv_status rsv__temp_create(rsv__error *err, const char *target, char *tmp, size_t size)
{
    return create(err, target, tmp, size, 1);
}

rsv_status rsv__temp_create_named(rsv__error *err, const char *target, char *tmp, size_t size)
{
    return create(err, target, tmp, size, 0);
}

/* Gives an unnamed temporary file a unique name beside target (into named); a named one
 * keeps its own. Returns 0, or an errno value. */
static int name_it(const char *tmp, const char *target, char *named, size_t size)
{
    int fd = unnamed_fd(tmp);
    if (fd < 0) {
        snprintf(named, size, "%s", tmp);
        int f = open(tmp, O_RDONLY);
        if (f < 0)
            return errno;
        const int e = fsync(f) != 0 ? errno : 0; /* on disk before it takes the name */
        close(f);
        return e;
    }
    if (fsync(fd) != 0)
        return errno;
    rsv__error ignored;
    if (temp_name(&ignored, target, named, size) != RSV_OK)
        return ENAMETOOLONG;
    size_t len = strlen(named);
    for (unsigned attempt = 0; attempt < 100; attempt++) {
        snprintf(named + len - 6, 7, "%06x",
                 (unsigned)((getpid() * 7919u + attempt * 104729u + (unsigned)fd) & 0xffffff));
        if (linkat(AT_FDCWD, tmp, AT_FDCWD, named, AT_SYMLINK_FOLLOW) == 0)
            return 0;
        if (errno != EEXIST)
            return errno;
    }
    return EEXIST;
}

static void close_unnamed(const char *tmp)
{
    int fd = unnamed_fd(tmp);
    if (fd >= 0)
        close(fd);
}

rsv_status rsv__temp_commit_with_backup(rsv__error *err, const char *tmp, const char *target,
                                        const char *backup)
{
    char named[4200];
    int e = name_it(tmp, target, named, sizeof named);
    const int was_unnamed = unnamed_fd(tmp) >= 0;
    close_unnamed(tmp);
    if (e != 0) {
        forget(tmp);
        return rsv__fail(err, RSV_ERR_IO, "%s: cannot finish writing: %s", target, strerror(e));
    }
    if (was_unnamed)
        remember(named); /* named now: a signal before the rename removes it */
    if (backup && access(target, F_OK) == 0) {
        /* A second name for the previous version, then moved over the older backup; where
         * hard links are refused (vfat, some network file systems, protected_hardlinks),
         * the previous version is renamed instead (not atomic, but kept). */
        char link_name[4200];
        e = snprintf(link_name, sizeof link_name, "%s.rsv-prev", named) >= (int)sizeof link_name
                ? ENAMETOOLONG
                : 0;
        if (e == 0 && link(target, link_name) != 0)
            e = errno;
        if (e == 0 && rename(link_name, backup) != 0) {
            e = errno;
            unlink(link_name);
        }
        if ((e == EPERM || e == EXDEV || e == EMLINK || e == ENOTSUP || e == EOPNOTSUPP) &&
            rename(target, backup) == 0)
            e = 0;
        if (e != 0) {
            unlink(named);
            forget(named);
            forget(tmp);
            return rsv__fail(err, RSV_ERR_IO, "%s: cannot keep the previous version as %s: %s",
                             target, backup, strerror(e));
        }
    }
    if (rename(named, target) != 0) {
        e = errno;
        unlink(named);
        forget(named);
        forget(tmp);
        return rsv__fail(err, RSV_ERR_IO, "%s: cannot move the finished file into place: %s",
                         target, strerror(e));
    }
    forget(named);
    forget(tmp);
    return RSV_OK;
}

rsv_status rsv__temp_commit(rsv__error *err, const char *tmp, const char *target)
{
    return rsv__temp_commit_with_backup(err, tmp, target, NULL);
}

void rsv__temp_discard(const char *tmp)
{
    if (unnamed_fd(tmp) >= 0) {
        close_unnamed(tmp);
    } else {
        unlink(tmp);
        forget(tmp);
    }
}

rsv_status rsv__temp_open(rsv__error *err, const char *target, char *tmp, size_t size,
                          const char *mode, FILE **out)
{
    *out = NULL;
    RSV__TRY(rsv__temp_create(err, target, tmp, size));
    *out = fopen(tmp, mode);
    if (!*out) {
        rsv__temp_discard(tmp);
        return rsv__fail(err, RSV_ERR_IO, "%s: cannot write: %s", target, strerror(errno));
    }
    return RSV_OK;
}

rsv_status rsv__temp_close(rsv__error *err, FILE *out, rsv_status st, const char *tmp,
                           const char *target, const char *backup)
{
    const int bad = ferror(out) | (fclose(out) != 0);
    if (st == RSV_OK && bad)
        st = rsv__fail(err, RSV_ERR_IO, "%s: writing failed (disk full?)", target);
    if (st != RSV_OK) {
        rsv__temp_discard(tmp);
        return st;
    }
    return backup ? rsv__temp_commit_with_backup(err, tmp, target, backup)
                  : rsv__temp_commit(err, tmp, target);
}

rsv_status rsv_write_file(const char *path, const void *data, size_t len, char *error, size_t size)
{
    rsv__error err = {""};
    char tmp[4200];
    FILE *f;
    rsv_status st = rsv__temp_open(&err, path, tmp, sizeof tmp, "wb", &f);
    if (st == RSV_OK) {
        st = len && fwrite(data, 1, len, f) != len
                 ? rsv__fail(&err, RSV_ERR_IO, "%s: writing failed (disk full?)", path)
                 : RSV_OK;
        st = rsv__temp_close(&err, f, st, tmp, path, NULL);
    }
    if (st != RSV_OK && error && size)
        snprintf(error, size, "%s", err.message);
    return st;
}
