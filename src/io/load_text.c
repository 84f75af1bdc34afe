/* load_text.c — samples from text: numbers separated by commas, semicolons or whitespace,
 * '#' starting a comment, one header line of names allowed. Qx, Qy, Qz and I are the columns
 * --columns names (header names or 0-based numbers), else the header's names RSV knows (qx,
 * qy, qz, intensity/I/data/counts), else the four fields of a 4-field file. */
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dataset_internal.h"

#define LINE_MAX_CHARS 4096
#define MAX_FIELDS 256 /* fields a line */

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

/* Where Qx, Qy, Qz and I are among a line's fields, from the header (names[0..n), n 0 if
 * none) and the line of the first data (`fields` of them): --columns, the names RSV knows,
 * or a 4-field file in order. */
static rsv_status choose_columns(rsv_dataset *ds, const char *file, size_t line_no,
                                 char **names, int n, int fields, int pick[4], char *what,
                                 size_t what_size)
{
    const rsv__columns *c = &ds->columns;
    char header[320] = "";
    for (int i = 0; i < n && strlen(header) + 40 < sizeof header; i++)
        snprintf(header + strlen(header), sizeof header - strlen(header), "%s%.32s", i ? " " : "", names[i]);
    if (c->given) {
        for (int a = 0; a < 4; a++) {
            if (c->index[a] >= 0) {
                pick[a] = c->index[a];
                continue;
            }
            RSV__FAIL_IF(n == 0, &ds->err, RSV_ERR_FORMAT,
                         "%s: --columns names '%s', but the file has no header line of names: "
                         "give 0-based numbers (its lines have %d fields)",
                         file, c->name[a], fields);
            pick[a] = rsv__column_named((const char *const *)names, n, c->name[a]);
            RSV__FAIL_IF(pick[a] < 0, &ds->err, RSV_ERR_FORMAT,
                         "%s: --columns names '%s', which the header does not (it names: %s)", file,
                         c->name[a], header);
        }
        const int top = pick[0] > pick[1] ? pick[0] : pick[1];
        const int top2 = pick[2] > pick[3] ? pick[2] : pick[3];
        RSV__FAIL_IF((top > top2 ? top : top2) >= fields, &ds->err, RSV_ERR_FORMAT,
                     "%s: line %zu: --columns takes field %d (0-based), but the line has %d (0 to %d)",
                     file, line_no, top > top2 ? top : top2, fields, fields - 1);
        char given[4 * RSV__COLUMN_NAME + 8];
        rsv__columns_text(c, given, sizeof given);
        snprintf(what, what_size, "columns %s (--columns)", given);
        return RSV_OK;
    }
    int found = 0;
    for (int a = 0; n && a < 4; a++)
        found += (pick[a] = rsv__column_find((const char *const *)names, n, a, NULL)) >= 0;
    if (found == 4) {
        snprintf(what, what_size, "columns %s, %s, %s, %s", names[pick[0]], names[pick[1]],
                 names[pick[2]], names[pick[3]]);
        return RSV_OK;
    }
    if (fields == 4) {
        for (int a = 0; a < 4; a++)
            pick[a] = a;
        snprintf(what, what_size, "Qx Qy Qz I");
        return RSV_OK;
    }
    if (n)
        return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                         "%s: line %zu: %d fields, and the header (%s) does not name qx, qy, qz "
                         "and intensity: say which are Qx, Qy, Qz and I with --columns (header "
                         "names or 0-based numbers, e.g. --columns 0,1,2,3)",
                         file, line_no, fields, header);
    return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                     "%s: line %zu: %d fields; expected 4 (Qx Qy Qz I), or say which fields are "
                     "Qx, Qy, Qz and I with --columns (0-based numbers, e.g. --columns 0,1,2,3)",
                     file, line_no, fields);
}

rsv_status rsv__load_text(rsv_dataset *ds, const char *file)
{
    FILE *f = fopen(file, "rb");
    RSV__FAIL_IF(!f, &ds->err, RSV_ERR_IO, "%s: cannot open: %s", file, strerror(errno));
    const size_t batch = rsv__read_block(ds->options.batch_size, 1); /* the buffer */
    size_t limit = batch; /* this batch's size: the first, then the others */
    double *buf = malloc(batch * 4 * sizeof(double));
    char *line = malloc(LINE_MAX_CHARS + 1);
    char *header = malloc(LINE_MAX_CHARS + 1);
    char **tokens = malloc((MAX_FIELDS + 1) * sizeof *tokens);
    char **names = malloc((MAX_FIELDS + 1) * sizeof *names);
    line_reader *reader = malloc(sizeof *reader);
    rsv_status st = RSV_OK;
    if (!buf || !line || !header || !tokens || !names || !reader)
        st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory", file);
    else
        *reader = (line_reader){.f = f};
    const char *nm_note = ds->options.units == RSV_UNITS_NM ? "; Q in 1/nm (--units), converted to 1/angstrom" : "";
    snprintf(ds->source, sizeof ds->source, "%s (text: Qx Qy Qz I%s)", file, nm_note);

    size_t line_no = 0, pending = 0, data_lines = 0, consumed, first_line = 0;
    int n_names = 0, fields = -1, pick[4] = {0, 1, 2, 3};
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
                           "%s: line %zu: longer than %d characters; expected a line of numbers",
                           file, line_no, LINE_MAX_CHARS);
            break;
        }
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        size_t len = strlen(line);
        while (len && line[len - 1] == '\r')
            line[--len] = '\0';
        int n = split_tokens(line, tokens, MAX_FIELDS);
        if (n == 0)
            continue;
        if (n > MAX_FIELDS) {
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT, "%s: line %zu: more than %d fields", file,
                           line_no, MAX_FIELDS);
            break;
        }
        if (data_lines == 0) {
            int numeric = 0;
            double v;
            for (int t = 0; t < n; t++)
                numeric += parse_number(tokens[t], &v);
            data_lines++;
            if (numeric == 0) { /* a header of column names, kept for --columns */
                memcpy(header, line, len + 1); /* split already: the names point into it */
                for (int t = 0; t < n; t++)
                    names[t] = header + (tokens[t] - line);
                n_names = n;
                continue;
            }
        }
        data_lines++;
        if (fields < 0) {
            char what[4 * RSV__COLUMN_NAME + 64];
            st = choose_columns(ds, file, line_no, names, n_names, n, pick, what, sizeof what);
            if (st != RSV_OK)
                break;
            fields = n;
            first_line = line_no;
            snprintf(ds->source, sizeof ds->source, "%s (text: %s%s)", file, what, nm_note);
        }
        if (n != fields) {
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                           "%s: line %zu: %d fields, but line %zu has %d%s", file, line_no, n,
                           first_line, fields, fields == 4 ? " (Qx Qy Qz I)" : "");
            break;
        }
        double v[4];
        int bad = -1;
        for (int a = 0; a < 4 && bad < 0; a++)
            if (!parse_number(tokens[pick[a]], &v[a]))
                bad = pick[a];
        if (bad >= 0) {
            char shown[48];
            snprintf(shown, sizeof shown, "%s", tokens[bad]);
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT, "%s: line %zu: '%s%s' is not a number", file,
                           line_no, shown, strlen(tokens[bad]) >= sizeof shown ? "..." : "");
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
    free(header);
    free(tokens);
    free(names);
    free(reader);
    fclose(f);
    return st;
}
