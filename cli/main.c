/* main.c — the rsv command: a table of subcommands over the public API. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"
#include "options.h"
#include "rsv.h"

typedef struct command {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} command;

static const command commands[] = {
    {"info", cmd_info, "samples, bounds, intensity statistics and spacing of an input"},
    {"simulate", cmd_simulate, "write a realistic synthetic experiment (NeXus HDF5)"},
    {"probe", cmd_probe, "the field estimate at given points"},
    {"slice", cmd_slice, "the field on a plane patch as a PNG figure (and CSV)"},
    {"profile", cmd_profile, "the field along a line: CSV, a log plot (PNG), JSON"},
    {"roi", cmd_roi, "the samples in a box or ball, and the field's integral over it"},
    {"grid", cmd_grid, "the field on a grid of voxels: NeXus HDF5, .npy or .vti (ParaView)"},
    {"render", cmd_render, "one image of the samples (ray casting, DVR / MIP / sum)"},
    {"movie", cmd_movie, "frames along a camera path or an orbit, as an MP4 (ffmpeg)"},
    {"serve", cmd_serve, "the interactive viewer in the browser"},
};

static void print_help(FILE *out)
{
    fprintf(out,
            "rsv %s — direct volume rendering of reciprocal space maps\n\n"
            "usage: rsv SUBCOMMAND [options]   (rsv SUBCOMMAND --help for its options)\n\n",
            rsv_version_string());
    for (size_t i = 0; i < sizeof commands / sizeof *commands; i++)
        fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\n  --version  print the version\n");
}

/* Ctrl-C, a kill or a file-size limit (ulimit -f: SIGXFSZ) while an output is written: its
 * named temporary goes too (unnamed ones vanish by themselves), then the default action
 * (rsv serve installs its own handler). */
static void on_fatal_signal(int sig)
{
    rsv_discard_temporaries();
    signal(sig, SIG_DFL);
    raise(sig);
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define RSV_CLI_ASAN 1 /* the sanitizers report crashes themselves */
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define RSV_CLI_ASAN 1
#endif
#endif

#ifndef RSV_CLI_ASAN
/* A crash while an input is read is most likely the HDF5 library's on a corrupted file
 * (HDF5 1.10 crashes on some, docs/reliability.md): say so and which file, then die by the
 * signal as before. Only write(2) and strlen: async-signal-safe. */
static void on_crash(int sig)
{
    const char *in = cli_input_in_progress;
    if (in) {
        static const char
            a[] = "rsv: crashed while reading ",
            b[] = ": a corrupted file? (the HDF5 library does not survive some; check it with "
                  "h5dump, and report it if h5dump reads it)\n";
        if (write(STDERR_FILENO, a, sizeof a - 1) < 0 || write(STDERR_FILENO, in, strlen(in)) < 0 ||
            write(STDERR_FILENO, b, sizeof b - 1) < 0)
            (void)0;
    }
    rsv_discard_temporaries();
    signal(sig, SIG_DFL);
    raise(sig);
}
#endif

int main(int argc, char **argv)
{
    const int fatal[] = {SIGINT, SIGTERM, SIGHUP, SIGXFSZ};
    for (int k = 0; k < 4; k++) { /* signals ignored by whoever started us stay ignored */
        struct sigaction old;
        if (sigaction(fatal[k], NULL, &old) == 0 && old.sa_handler != SIG_IGN)
            signal(fatal[k], on_fatal_signal);
    }
#ifndef RSV_CLI_ASAN
    signal(SIGSEGV, on_crash);
    signal(SIGBUS, on_crash);
    signal(SIGFPE, on_crash);
#endif
    if (rsv_version_number() != RSV_VERSION_NUMBER) {
        fprintf(stderr, "rsv: library version %s does not match the tool (%s)\n",
                rsv_version_string(), RSV_VERSION_STRING);
        return 1;
    }
    if (argc < 2) {
        print_help(stderr);
        return EXIT_USAGE;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0 || strcmp(name, "help") == 0) {
        print_help(stdout);
        return 0;
    }
    if (strcmp(name, "--version") == 0 || strcmp(name, "version") == 0) {
        char gpu[256];
        const int have = rsv_cuda_available(gpu, sizeof gpu);
        printf("rsv %s\n", rsv_version_string());
        printf("CPU: %ld cores, %s candidate loop\n", sysconf(_SC_NPROCESSORS_ONLN),
               rsv_cpu_simd());
        if (have)
            printf("GPU: %s\n", gpu);
        else
            printf("GPU: none (%s)\n", gpu);
        return 0;
    }
    for (size_t i = 0; i < sizeof commands / sizeof *commands; i++)
        if (strcmp(name, commands[i].name) == 0)
            return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "rsv: unknown subcommand '%s'\n\n", name);
    print_help(stderr);
    return EXIT_USAGE;
}
