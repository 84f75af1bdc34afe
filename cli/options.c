/* options.c — option value parsing for the CLI. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "options.h"

const char *volatile cli_input_in_progress;

rsv_status cli_load(rsv_dataset *ds, const char *input)
{
    cli_input_in_progress = input;
    rsv_status st = rsv_dataset_load(ds, input);
    cli_input_in_progress = NULL;
    return st;
}

int usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "rsv %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n(see 'rsv %s --help')\n", cmd);
    va_end(ap);
    return EXIT_USAGE;
}

int opt_choice(const char *cmd, const char *flag, const char *text, const char *const *names,
               int *out)
{
    int count = 0;
    for (; names[count]; count++)
        if (strcmp(text, names[count]) == 0) {
            *out = count;
            return 0;
        }
    fprintf(stderr, "rsv %s: %s: '%s' is not ", cmd, flag, text);
    for (int i = 0; i < count; i++)
        fprintf(stderr, "%s%s", i == 0 ? "" : i + 1 < count ? ", " : " or ", names[i]);
    fputc('\n', stderr);
    return -1;
}

int opt_double(const char *cmd, const char *flag, const char *text, double lo, double hi,
               double *out)
{
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (end == text || *end != '\0' || isnan(v)) {
        fprintf(stderr, "rsv %s: %s: '%s' is not a number\n", cmd, flag, text);
        return -1;
    }
    if (!isfinite(v)) { /* inf, or strtod's overflow: 1e400 */
        fprintf(stderr, "rsv %s: %s: %s is not a finite number\n", cmd, flag, text);
        return -1;
    }
    if (errno == ERANGE) { /* underflow: 1e-400 */
        fprintf(stderr, "rsv %s: %s: %s is too close to 0 for a double\n", cmd, flag, text);
        return -1;
    }
    if (v < lo || v > hi) {
        /* a lower bound of 1e-300 means "positive" */
        if (lo > 0 && lo <= 1e-300 && v <= 0)
            fprintf(stderr, "rsv %s: %s: %s must be greater than 0\n", cmd, flag, text);
        else
            fprintf(stderr, "rsv %s: %s: %s is out of range [%g, %g]\n", cmd, flag, text, lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_integer(const char *cmd, const char *flag, const char *text, long long lo,
                         long long hi, long long *out)
{
    char *end;
    errno = 0;
    long long v = strtoll(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE) {
        /* Accept 1e7-style counts when they are whole numbers. */
        double d = strtod(text, &end);
        if (end == text || *end != '\0' || !isfinite(d) || d != floor(d) || fabs(d) > 9e18) {
            fprintf(stderr, "rsv %s: %s: '%s' is not a whole number\n", cmd, flag, text);
            return -1;
        }
        v = (long long)d;
    }
    if (v < lo || v > hi) {
        fprintf(stderr, "rsv %s: %s: %s is out of range [%lld, %lld]\n", cmd, flag, text, lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}

int opt_int(const char *cmd, const char *flag, const char *text, long lo, long hi, int *out)
{
    long long v;
    if (parse_integer(cmd, flag, text, lo, hi, &v) != 0)
        return -1;
    *out = (int)v;
    return 0;
}

int opt_size(const char *cmd, const char *flag, const char *text, size_t lo, size_t hi, size_t *out)
{
    long long v;
    if (parse_integer(cmd, flag, text, (long long)lo, (long long)hi, &v) != 0)
        return -1;
    *out = (size_t)v;
    return 0;
}

int opt_u64(const char *cmd, const char *flag, const char *text, uint64_t *out)
{
    char *end;
    errno = 0;
    if (text[0] == '-') {
        fprintf(stderr, "rsv %s: %s: '%s' must not be negative\n", cmd, flag, text);
        return -1;
    }
    unsigned long long v = strtoull(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE) {
        fprintf(stderr, "rsv %s: %s: '%s' is not a whole number\n", cmd, flag, text);
        return -1;
    }
    *out = v;
    return 0;
}

int opt_wxh(const char *cmd, const char *flag, const char *text, int lo, int hi, int *w, int *h)
{
    char *end;
    errno = 0;
    long a = strtol(text, &end, 10), b;
    if (end != text && *end == '\0' && errno != ERANGE) { /* N: N x N, as RESOLUTION=N */
        b = a;
    } else if (end == text || (*end != 'x' && *end != 'X')) {
        fprintf(stderr, "rsv %s: %s: '%s' is not N or WIDTHxHEIGHT (e.g. 512 or 1024x768)\n", cmd,
                flag, text);
        return -1;
    } else {
        const char *rest = end + 1;
        b = strtol(rest, &end, 10);
        if (end == rest || *end != '\0' || errno == ERANGE) {
            fprintf(stderr, "rsv %s: %s: '%s' is not N or WIDTHxHEIGHT (e.g. 512 or 1024x768)\n",
                    cmd, flag, text);
            return -1;
        }
    }
    if (a < lo || a > hi || b < lo || b > hi) {
        fprintf(stderr, "rsv %s: %s: %s: each side must be %d to %d\n", cmd, flag, text, lo, hi);
        return -1;
    }
    *w = (int)a;
    *h = (int)b;
    return 0;
}

const char *opt_rejected(int argc, char **argv)
{
    int i = optind - 1;
    return (i >= 1 && i < argc) ? argv[i] : "?";
}

int opt_vec(const char *cmd, const char *flag, const char *text, int count, double *out)
{
    double got[16]; /* out changes only on success */
    if (count < 1 || count > 16)
        return -1;
    const char *p = text;
    for (int i = 0; i < count; i++) {
        while (*p == ' ' || (i > 0 && *p == ','))
            p++;
        char *end;
        errno = 0;
        double v = strtod(p, &end);
        if (end == p || errno == ERANGE || !isfinite(v)) {
            fprintf(stderr, "rsv %s: %s: '%s' is not %d numbers separated by commas\n", cmd, flag,
                    text, count);
            return -1;
        }
        got[i] = v;
        p = end;
        while (*p == ' ')
            p++;
        if (i + 1 < count && *p != ',' && *p != ' ' && *p != '\0') {
            fprintf(stderr, "rsv %s: %s: '%s' is not %d numbers separated by commas\n", cmd, flag,
                    text, count);
            return -1;
        }
    }
    if (*p != '\0') {
        fprintf(stderr, "rsv %s: %s: '%s' has more than %d numbers\n", cmd, flag, text, count);
        return -1;
    }
    memcpy(out, got, (size_t)count * sizeof *out);
    return 0;
}

int command_input(const char *cmd, int argc, char **argv, int required, const char **input)
{
    *input = optind < argc ? argv[optind] : NULL;
    if (optind + 1 < argc)
        return usage_error(cmd, "one INPUT expected, got '%s' too", argv[optind + 1]);
    if (required && !*input)
        return usage_error(cmd, "no INPUT named");
    return 0;
}

int check_output(const char *cmd, const char *flag, const char *path)
{
    char dir[4096];
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else if (slash == path)
        snprintf(dir, sizeof dir, "/");
    else
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    struct stat st;
    const char *why = NULL;
    if (strcmp(path, "-") == 0) { /* standard output: render's and slice's PNG */
        if (strcmp(flag, "-o") == 0 && (strcmp(cmd, "render") == 0 || strcmp(cmd, "slice") == 0)) {
            fflush(stdout);
            stdout = stderr; /* what the command says goes to stderr; the PNG to fd 1 */
            return 0;
        }
        fprintf(stderr,
                "rsv %s: %s -: standard output takes the PNG of render and slice only "
                "(nothing was read)\n",
                cmd, flag);
        return 1;
    }
    if (!path[0] || path[strlen(path) - 1] == '/')
        why = "names a directory, not a file";
    else if (stat(dir, &st) != 0)
        why = errno == ENOENT ? "its directory does not exist" : strerror(errno);
    else if (!S_ISDIR(st.st_mode))
        why = "its directory is not a directory";
    else if (access(dir, W_OK | X_OK) != 0)
        why = errno == EROFS ? "its directory is on a read-only file system"
                             : "its directory is not writable";
    else if (lstat(path, &st) == 0 && S_ISLNK(st.st_mode))
        why = "is a symbolic link (an output replaces its file whole, which would replace the "
              "link): name the file it points to";
    else if (lstat(path, &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode))
        why = S_ISCHR(st.st_mode)    ? "is a character device, not a regular file"
              : S_ISFIFO(st.st_mode) ? "is a pipe (FIFO), not a regular file"
                                     : "is not a regular file";
    if (!why)
        return 0;
    const int about_dir = strncmp(why, "its directory", 13) == 0;
    fprintf(stderr, "rsv %s: %s %s: %s%s%s (nothing was read)\n", cmd, flag, path, why,
            about_dir ? ": " : "", about_dir ? dir : "");
    return 1;
}

int opt_columns(const char *cmd, const char *text, rsv_load_options *load)
{
    rsv_load_options trial = *load;
    if (strlen(text) >= sizeof trial.columns) {
        fprintf(stderr, "rsv %s: --columns: too long\n", cmd);
        return -1;
    }
    strcpy(trial.columns, text);
    char why[300];
    if (rsv_load_options_check(&trial, why, sizeof why) != RSV_OK) {
        fprintf(stderr, "rsv %s: %s\n", cmd, why);
        return -1;
    }
    *load = trial;
    return 0;
}

int opt_units(const char *cmd, const char *text, rsv_q_units *out)
{
    const rsv_q_units u = rsv_q_units_parse(text);
    if (u == RSV_UNITS_FILE) {
        fprintf(stderr, "rsv %s: --units: '%s' is not 1/angstrom or 1/nm\n", cmd, text);
        return -1;
    }
    *out = u;
    return 0;
}
