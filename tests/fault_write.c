/* fault_write.c — an LD_PRELOAD shim for tests: the disk filling up. pwrite/pwrite64/write
 * to rsv's temporaries (".NAME.rsv-tmp-*", or unnamed O_TMPFILE ones) fail with ENOSPC once RSV_FAULT_WRITE_BYTES
 * bytes have gone to them; every other descriptor writes as usual. fsync fails with EIO when
 * RSV_FAULT_FSYNC is set. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

static long long budget = -1;

/* 1 if fd is one of rsv's named temporaries on disk; the bytes n count against the budget,
 * and 1 is returned when they exceed it (the write must fail). */
static int must_fail(int fd, size_t n)
{
    char link[64], target[512];
    snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
    const ssize_t len = readlink(link, target, sizeof target - 1);
    if (len <= 0)
        return 0;
    target[len] = '\0';
    /* a named temporary, or an unnamed one (O_TMPFILE: "/dir/#1234 (deleted)") */
    if (target[0] != '/' ||
        (!strstr(target, ".rsv-tmp-") && !(strstr(target, "/#") && strstr(target, " (deleted)"))))
        return 0;
    if (budget < 0) {
        const char *e = getenv("RSV_FAULT_WRITE_BYTES");
        budget = e ? atoll(e) : LLONG_MAX;
    }
    if ((long long)n > budget) {
        budget = 0; /* full: every later write fails too */
        return n > 0;
    }
    budget -= (long long)n;
    return 0;
}

#define WRAP(name, args, call, fd, n)                                                              \
    ssize_t name args                                                                              \
    {                                                                                              \
        static ssize_t(*real) args;                                                                \
        if (!real)                                                                                 \
            *(void **)&real = dlsym(RTLD_NEXT, #name);                                             \
        if (must_fail(fd, n)) {                                                                    \
            errno = ENOSPC;                                                                        \
            return -1;                                                                             \
        }                                                                                          \
        return real call;                                                                          \
    }

WRAP(pwrite, (int fd, const void *buf, size_t n, off_t off), (fd, buf, n, off), fd, n)
WRAP(pwrite64, (int fd, const void *buf, size_t n, off64_t off), (fd, buf, n, off), fd, n)
WRAP(write, (int fd, const void *buf, size_t n), (fd, buf, n), fd, n)

/* fsync and fdatasync fail with EIO when RSV_FAULT_FSYNC is set: an output must then not be
 * renamed into place. */
static int sync_fails(void) { return getenv("RSV_FAULT_FSYNC") != NULL; }

#define SYNC_WRAP(name)                                                                            \
    int name(int fd)                                                                               \
    {                                                                                              \
        static int (*real)(int);                                                                   \
        if (!real)                                                                                 \
            *(void **)&real = dlsym(RTLD_NEXT, #name);                                             \
        if (sync_fails()) {                                                                        \
            errno = EIO;                                                                           \
            return -1;                                                                             \
        }                                                                                          \
        return real(fd);                                                                           \
    }

SYNC_WRAP(fsync)
SYNC_WRAP(fdatasync)

/* stdio's writes go to the kernel inside libc, past the wrappers above: fwrite is wrapped
 * too (a PNG is written through it). */
size_t fwrite(const void *buf, size_t size, size_t n, FILE *f)
{
    static size_t (*real)(const void *, size_t, size_t, FILE *);
    if (!real)
        *(void **)&real = dlsym(RTLD_NEXT, "fwrite");
    if (must_fail(fileno(f), size * n)) {
        errno = ENOSPC;
        return 0;
    }
    return real(buf, size, n, f);
}
