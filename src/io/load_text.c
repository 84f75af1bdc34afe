/* load_text.c — samples from text: 4 numbers a line (Qx Qy Qz I), separated by commas,
 * semicolons or whitespace; '#' starts a comment; one header line of names is allowed. */
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dataset_internal.h"

#define LINE_MAX_CHARS 4096

static int is_separator(char c) { return c == ',' || c == ';' || c == ' ' || c == '\t'; }

/* Splits a line into at most `max` tokens (in place). Returns the token count, or max+1 if
 * there are more. */
static int split_tokens(char *line, char **tokens, int max)
{
    int n = 0;
    char *p = line;
    for (;;) {
        while (*p && is_separator(*p))
            p++;
        if (!*p)
            return n;
        if (n == max)
            return max + 1;
        tokens[n++] = p;
        while (*p && !is_separator(*p))
            p++;
        if (*p)
            *p++ = '\0';
    }
}

static int parse_number(const char *token, double *value)
{
    char *end;
    errno = 0;
    *value = strtod(token, &end);
    return end != token && *end == '\0';
}

rsv_status rsv__load_text(rsv_dataset *ds, const char *file)
{
    FILE *f = fopen(file, "rb");
    RSV__FAIL_IF(!f, &ds->err, RSV_ERR_IO, "%s: cannot open: %s", file, strerror(errno));
    const size_t batch = ds->options.batch_size < 1000000 ? ds->options.batch_size : 1000000;
    double *buf = malloc(batch * 4 * sizeof(double));
    char *line = malloc(LINE_MAX_CHARS + 2);
    rsv_status st = RSV_OK;
    if (!buf || !line)
        st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory", file);
    snprintf(ds->source, sizeof ds->source, "%s (text: Qx Qy Qz I)", file);

    size_t line_no = 0, pending = 0, data_lines = 0;
    while (st == RSV_OK && fgets(line, LINE_MAX_CHARS + 2, f)) {
        line_no++;
        size_t len = strlen(line);
        ds->report.bytes_read += len;
        if (len > LINE_MAX_CHARS || (len == LINE_MAX_CHARS + 1 && line[len - 1] != '\n')) {
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                           "%s: line %zu: longer than %d characters; expected 4 numbers", file,
                           line_no, LINE_MAX_CHARS);
            break;
        }
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        len = strlen(line);
        while (len && (line[len - 1] == '\n' || line[len - 1] == '\r'))
            line[--len] = '\0';
        char *tokens[5];
        int n = split_tokens(line, tokens, 4);
        if (n == 0)
            continue;
        double v[4];
        int numeric = 0, bad = -1;
        for (int t = 0; t < n && t < 4; t++) {
            if (parse_number(tokens[t], &v[t]))
                numeric++;
            else if (bad < 0)
                bad = t;
        }
        if (numeric == 0 && data_lines == 0 && n <= 4) {
            data_lines++; /* a header of column names */
            continue;
        }
        data_lines++;
        if (bad >= 0) {
            char shown[48];
            snprintf(shown, sizeof shown, "%s", tokens[bad]);
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT, "%s: line %zu: '%s%s' is not a number", file,
                           line_no, shown, strlen(tokens[bad]) >= sizeof shown ? "..." : "");
            break;
        }
        if (n != 4) {
            st = n > 4 ? rsv__fail(&ds->err, RSV_ERR_FORMAT,
                                   "%s: line %zu: expected 4 numbers (Qx Qy Qz I), found more",
                                   file, line_no)
                       : rsv__fail(&ds->err, RSV_ERR_FORMAT,
                                   "%s: line %zu: expected 4 numbers (Qx Qy Qz I), found %d",
                                   file, line_no, n);
            break;
        }
        memcpy(buf + 4 * pending, v, sizeof v);
        if (++pending == batch) {
            st = rsv__dataset_append_batch(ds, pending, 4, buf, buf + 1, buf + 2, buf + 3, NULL);
            ds->report.batches++;
            pending = 0;
        }
    }
    if (st == RSV_OK && ferror(f))
        st = rsv__fail(&ds->err, RSV_ERR_IO, "%s: read error after line %zu: %s", file, line_no,
                       strerror(errno));
    if (st == RSV_OK && pending) {
        st = rsv__dataset_append_batch(ds, pending, 4, buf, buf + 1, buf + 2, buf + 3, NULL);
        ds->report.batches++;
    }
    free(buf);
    free(line);
    fclose(f);
    return st;
}
