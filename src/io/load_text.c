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

/* A buffered line reader that bounds the line length and notices binary content. */
typedef struct line_reader {
    FILE *f;
    char buf[1 << 16];
    size_t pos, end;
    int eof;
} line_reader;

typedef enum line_result { LINE_OK, LINE_EOF, LINE_TOO_LONG, LINE_BINARY, LINE_IO } line_result;

/* Reads the next line (without its newline) into line[0..LINE_MAX_CHARS]; *consumed gets the
 * bytes taken from the file. */
static line_result read_line(line_reader *r, char *line, size_t *consumed)
{
    size_t len = 0;
    int binary = 0;
    *consumed = 0;
    for (;;) {
        if (r->pos == r->end) {
            if (r->eof)
                break;
            r->end = fread(r->buf, 1, sizeof r->buf, r->f);
            r->pos = 0;
            if (r->end == 0) {
                r->eof = 1;
                if (ferror(r->f))
                    return LINE_IO;
                break;
            }
        }
        char *start = r->buf + r->pos;
        char *nl = memchr(start, '\n', r->end - r->pos);
        size_t chunk = nl ? (size_t)(nl - start) : r->end - r->pos;
        for (size_t i = 0; i < chunk && !binary; i++) {
            unsigned char c = (unsigned char)start[i];
            binary = c < 0x20 && c != '\t' && c != '\r';
        }
        if (len + chunk <= LINE_MAX_CHARS)
            memcpy(line + len, start, chunk);
        len += chunk;
        r->pos += chunk + (nl != NULL);
        *consumed += chunk + (nl != NULL);
        if (nl)
            break;
    }
    if (*consumed == 0 && r->eof)
        return LINE_EOF;
    if (binary)
        return LINE_BINARY;
    if (len > LINE_MAX_CHARS)
        return LINE_TOO_LONG;
    line[len] = '\0';
    return LINE_OK;
}

rsv_status rsv__load_text(rsv_dataset *ds, const char *file)
{
    FILE *f = fopen(file, "rb");
    RSV__FAIL_IF(!f, &ds->err, RSV_ERR_IO, "%s: cannot open: %s", file, strerror(errno));
    const size_t batch = rsv__read_block(ds->options.batch_size, 1); /* the buffer */
    size_t limit = batch; /* this batch's size: the first, then the others */
    double *buf = malloc(batch * 4 * sizeof(double));
    char *line = malloc(LINE_MAX_CHARS + 1);
    line_reader *reader = malloc(sizeof *reader);
    rsv_status st = RSV_OK;
    if (!buf || !line || !reader)
        st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory", file);
    else
        *reader = (line_reader){.f = f};
    snprintf(ds->source, sizeof ds->source, "%s (text: Qx Qy Qz I%s)", file,
             ds->options.units == RSV_UNITS_NM ? "; Q in 1/nm (--units), converted to 1/angstrom" : "");

    size_t line_no = 0, pending = 0, data_lines = 0, consumed;
    while (st == RSV_OK) {
        line_result lr = read_line(reader, line, &consumed);
        if (lr == LINE_EOF)
            break;
        line_no++;
        ds->report.bytes_read += consumed;
        if (lr == LINE_IO) {
            st = rsv__fail(&ds->err, RSV_ERR_IO, "%s: read error at line %zu: %s", file,
                           line_no, strerror(errno));
            break;
        }
        if (lr == LINE_BINARY) {
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                           "%s: line %zu: control characters: a binary file, not text", file,
                           line_no);
            break;
        }
        if (lr == LINE_TOO_LONG) {
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                           "%s: line %zu: longer than %d characters; expected 4 numbers", file,
                           line_no, LINE_MAX_CHARS);
            break;
        }
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        size_t len = strlen(line);
        while (len && line[len - 1] == '\r')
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
        if (ds->options.units == RSV_UNITS_NM) /* text says nothing of units: --units does */
            for (int a = 0; a < 3; a++)
                v[a] *= 0.1;
        memcpy(buf + 4 * pending, v, sizeof v);
        if (++pending == limit) {
            st = rsv__dataset_append_batch(ds, pending, 4, buf, buf + 1, buf + 2, buf + 3, NULL);
            ds->report.batches++;
            pending = 0;
            limit = rsv__read_block(ds->options.batch_size, 0);
        }
    }
    if (st == RSV_OK && pending) {
        st = rsv__dataset_append_batch(ds, pending, 4, buf, buf + 1, buf + 2, buf + 3, NULL);
        ds->report.batches++;
    }
    free(buf);
    free(line);
    free(reader);
    fclose(f);
    return st;
}
