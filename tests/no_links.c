/* no_links.c — an LD_PRELOAD shim that makes this machine's file system behave like one
 * without hard links or unnamed temporary files (vfat, some network file systems): link()
 * and linkat() fail with EPERM, open(dir, O_TMPFILE) with EOPNOTSUPP. test_internal runs
 * under it (`no-links`) to cover the atomic writes' fallbacks. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <sys/types.h>

typedef int (*open_fn)(const char *, int, ...);

static int forward(const char *name, const char *path, int flags, mode_t mode)
{
#ifdef O_TMPFILE
    if ((flags & O_TMPFILE) == O_TMPFILE) {
        errno = EOPNOTSUPP;
        return -1;
    }
#endif
    open_fn real = (open_fn)dlsym(RTLD_NEXT, name);
    if (!real) {
        errno = ENOSYS;
        return -1;
    }
    return real(path, flags, mode);
}

static mode_t mode_of(int flags, va_list ap)
{
    int wants = (flags & O_CREAT) != 0;
#ifdef O_TMPFILE
    wants |= (flags & O_TMPFILE) == O_TMPFILE;
#endif
    return wants ? (mode_t)va_arg(ap, int) : 0;
}

int open(const char *path, int flags, ...)
{
    va_list ap;
    va_start(ap, flags);
    const mode_t mode = mode_of(flags, ap);
    va_end(ap);
    return forward("open", path, flags, mode);
}

/* glibc's large-file name for the same call (off_t is 64-bit on x86-64 anyway) */
int open64(const char *path, int flags, ...) __attribute__((alias("open")));

int link(const char *from, const char *to)
{
    (void)from;
    (void)to;
    errno = EPERM;
    return -1;
}

int linkat(int fromfd, const char *from, int tofd, const char *to, int flags)
{
    (void)fromfd;
    (void)from;
    (void)tofd;
    (void)to;
    (void)flags;
    errno = EPERM;
    return -1;
}
