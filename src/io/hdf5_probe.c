/* hdf5_probe.c — an untrusted HDF5 file read first in a child process with a time and
 * memory budget (issue #22): a file crafted against libhdf5 can crash or hang it while it
 * parses the metadata or the first chunks; in the child that is a clear error, not a dead or
 * stuck rsv. The parent then reads the file as usual. */
#include <errno.h>
#include <hdf5.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "hdf5_util.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define RSV__PROBE_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) ||                         \
    __has_feature(memory_sanitizer)
#define RSV__PROBE_SANITIZED 1
#endif
#endif
#ifndef RSV__PROBE_SANITIZED
#define RSV__PROBE_SANITIZED 0
#endif

static void child(void (*body)(void *), void *arg, double seconds)
{
    const int deadly[] = {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL};
    for (size_t k = 0; k < sizeof deadly / sizeof *deadly; k++)
        signal(deadly[k], SIG_DFL); /* the child dies of them; the parent says so */
    const char *fault = getenv("RSV_TEST_PROBE_FAULT"); /* tests: the crash or hang planted */
    struct rlimit cpu = {(rlim_t)seconds + 1, (rlim_t)seconds + 2};
    setrlimit(RLIMIT_CPU, &cpu);
#if !RSV__PROBE_SANITIZED /* (a sanitizer's shadow memory is address space: no limit there) */
    /* at most half the memory (4 GiB) more than the address space already in use */
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    rlim_t mem = pages > 0 && page > 0 ? (rlim_t)pages * (rlim_t)page / 2 : (rlim_t)4 << 30;
    mem = mem > ((rlim_t)4 << 30) ? (rlim_t)4 << 30 : mem;
    unsigned long long in_use = 0;
    FILE *statm = fopen("/proc/self/statm", "r");
    if (statm) {
        if (fscanf(statm, "%llu", &in_use) != 1)
            in_use = 0;
        fclose(statm);
    }
    if (page > 0)
        mem += (rlim_t)in_use * (rlim_t)page;
    struct rlimit as = {mem, mem};
    setrlimit(RLIMIT_AS, &as); /* (an allocation past it fails: HDF5 then reports an error) */
#endif
    if (fault && strcmp(fault, "segv") == 0)
        raise(SIGSEGV);
    if (fault && strcmp(fault, "exit") == 0)
        _exit(3); /* (as a sanitizer ends a process it reports on) */
    if (fault && strcmp(fault, "hang") == 0)
        for (;;)
            pause();
    body(arg);
    _exit(0);
}

rsv_status rsv__hdf5_probe(rsv__error *err, const char *file, void (*body)(void *), void *arg)
{
    const char *off = getenv("RSV_HDF5_PROBE");
    if (off && strcmp(off, "0") == 0)
        return RSV_OK;
    const char *budget = getenv("RSV_HDF5_PROBE_SECONDS");
    double seconds = budget ? atof(budget) : 30;
    seconds = seconds > 0 && seconds < 3600 ? seconds : 30;
    fflush(NULL);
    const pid_t pid = fork();
    if (pid < 0)
        return RSV_OK; /* no child to spare: read as before */
    if (pid == 0)
        child(body, arg, seconds);
    struct timespec t0, t;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int status = 0;
    for (;;) {
        const pid_t got = waitpid(pid, &status, WNOHANG);
        if (got == pid)
            break;
        if (got < 0 && errno != EINTR)
            return RSV_OK;
        clock_gettime(CLOCK_MONOTONIC, &t);
        if ((double)(t.tv_sec - t0.tv_sec) + 1e-9 * (double)(t.tv_nsec - t0.tv_nsec) > seconds) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            return rsv__fail(
                err, RSV_ERR_FORMAT,
                "%s: libhdf5 took over %.0f s to read the file's metadata and first "
                "rows (a damaged or hostile file; RSV_HDF5_PROBE_SECONDS sets the budget)",
                file, seconds);
        }
        const struct timespec nap = {0, 5000000};
        nanosleep(&nap, NULL);
    }
    if (WIFEXITED(status) && WEXITSTATUS(status) != 0) /* (the child ends with 0 by itself) */
        return rsv__fail(err, RSV_ERR_FORMAT,
                         "%s: reading the file's metadata and first rows failed in the check "
                         "(exit status %d): a damaged or hostile file; nothing was read",
                         file, WEXITSTATUS(status));
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        return rsv__fail(err, RSV_ERR_FORMAT,
                         "%s: libhdf5 %s reading the file's metadata and first rows (signal %d, "
                         "%s): a damaged or hostile file; nothing was read",
                         file,
                         sig == SIGXCPU || sig == SIGKILL ? "ran out of its budget" : "crashed",
                         sig, strsignal(sig));
    }
    return RSV_OK;
}
