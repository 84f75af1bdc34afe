/* load_text.c — samples from text: numbers separated by commas, semicolons or whitespace,
 * '#' starting a comment, one header line of names allowed. Qx, Qy, Qz and I are the columns
 * --columns names (header names or 0-based numbers), else the header's names RSV knows (qx,
 * qy, qz, intensity/I/data/counts), else the four fields of a 4-field file. */
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dataset.h"

#define LINE_MAX_CHARS 4096
#define MAX_FIELDS 256 /* fields a line */

/* A field's text without the blanks and the quotes ("qx" or 'qx') around it. */
static char *unquote(char *p)
{
    while (*p == ' ' || *p == '\t')
        p++;
    size_t len = strlen(p);
    while (len && (p[len - 1] == ' ' || p[len - 1] == '\t'))
        p[--len] = '\0';
    if (len >= 2 && (p[0] == '"' || p[0] == '\'') && p[len - 1] == p[0]) {
        p[len - 1] = '\0';
        p++;
    }
    return p;
}

/* Splits a line into at most `max` fields (in place): at commas if it has one, else at
 * semicolons if it has one, else at runs of blanks; so that a CSV header's names may hold
 * spaces ("qx [1/A]", "intensity (counts)"). Returns the field count, or max+1 if there are
 * more. */
static int split_tokens(char *line, char **tokens, int max)
{
    const char sep = strchr(line, ',') ? ',' : strchr(line, ';') ? ';' : 0;
    int n = 0;
    char *p = line;
    if (sep) {
        for (;;) {
            char *end = strchr(p, sep);
            if (end)
                *end = '\0';
            if (n == max)
                return max + 1;
            tokens[n++] = unquote(p);
            if (!end)
                break;
            p = end + 1;
        }
        while (n > 0 && !tokens[n - 1][0]) /* a separator at the end of the line */
            n--;
        return n;
    }
    for (;;) {
        while (*p == ' ' || *p == '\t')
            p++;
        if (!*p)
            return n;
        if (n == max)
            return max + 1;
        char *start = p;
        while (*p && *p != ' ' && *p != '\t')
            p++;
        if (*p)
            *p++ = '\0';
        tokens[n++] = unquote(start);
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
        if (nl || binary || len > LINE_MAX_CHARS)
            break; /* (a line too long or binary is an error: the rest is not read, so that
                      an endless source without a newline, /dev/zero, ends too) */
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
/* A header name's base and units: "qx [1/A]" or "qx (1/nm)" is qx in 1/A or 1/nm; base and
 * unit get at most size bytes. */
static void name_parts(const char *name, char *base, char *unit, size_t size)
{
    snprintf(base, size, "%s", name);
    unit[0] = '\0';
    size_t len = strlen(base);
    if (len < 3 || (base[len - 1] != ']' && base[len - 1] != ')'))
        return;
    char *open = strrchr(base, base[len - 1] == ']' ? '[' : '(');
    if (!open || open == base)
        return;
    base[len - 1] = '\0';
    snprintf(unit, size, "%s", open + 1);
    *open = '\0';
    for (len = strlen(base); len && (base[len - 1] == ' ' || base[len - 1] == '_'); len--)
        base[len - 1] = '\0';
}

/* The index of `want` among the header's names, or among their bases ("qx" of "qx [1/A]"). */
static int header_find(char **names, char **bases, int n, const char *want, int role)
{
    int k = want ? rsv__column_named((const char *const *)names, n, want)
                 : rsv__column_find((const char *const *)names, n, role, NULL);
    if (k < 0)
        k = want ? rsv__column_named((const char *const *)bases, n, want)
                 : rsv__column_find((const char *const *)bases, n, role, NULL);
    return k;
}

/* The units of Q from the header's Q names ("qx [1/nm]"): *scale 0.1 for 1/nm, 1 else, a
 * note for the source line; --units wins; units it does not know are an error. */
static rsv_status header_units(rsv_dataset *ds, const char *file, char units[][64],
                               const int pick[4], double *scale, char *note, size_t note_size)
{
    rsv_q_units u = RSV_UNITS_FILE;
    const char *said = NULL;
    for (int a = 0; a < 3; a++) {
        const char *t = units[pick[a]];
        if (!t[0])
            continue;
        const rsv_q_units ua = rsv_q_units_parse(t);
        RSV__FAIL_IF(ua == RSV_UNITS_FILE && ds->options.units == RSV_UNITS_FILE, &ds->err,
                     RSV_ERR_FORMAT,
                     "%s: the header gives Q the units '%s', neither 1/angstrom nor 1/nm: say "
                     "which they are with --units 1/angstrom or --units 1/nm",
                     file, t);
        RSV__FAIL_IF(u != RSV_UNITS_FILE && ua != u && ds->options.units == RSV_UNITS_FILE,
                     &ds->err, RSV_ERR_FORMAT, "%s: the header gives Q two units ('%s' and '%s')",
                     file, said, t);
        u = ua;
        said = t;
    }
    const rsv_q_units use = ds->options.units != RSV_UNITS_FILE ? ds->options.units : u;
    *scale = use == RSV_UNITS_NM ? 0.1 : 1;
    note[0] = '\0';
    if (use == RSV_UNITS_NM)
        snprintf(note, note_size, "; Q in 1/nm (%s), converted to 1/angstrom",
                 ds->options.units == RSV_UNITS_NM ? "--units" : "the header");
    else if (ds->options.units == RSV_UNITS_ANGSTROM && said && u != RSV_UNITS_ANGSTROM)
        snprintf(note, note_size, "; Q taken as 1/angstrom (--units; the header says '%.30s')",
                 said);
    return RSV_OK;
}

static rsv_status choose_named(rsv_dataset *ds, const char *file, size_t line_no, char **names,
                               char **bases, int n, int fields, const char *header, int pick[4],
                               char *what, size_t what_size);

static rsv_status choose_columns(rsv_dataset *ds, const char *file, size_t line_no, char **names,
                                 int n, int fields, int pick[4], char *what, size_t what_size,
                                 double *scale, char *note, size_t note_size)
{
    char header[320] = "";
    for (int i = 0; i < n && strlen(header) + 40 < sizeof header; i++)
        snprintf(header + strlen(header), sizeof header - strlen(header), "%s%.32s", i ? ", " : "",
                 names[i]);
    char(*base)[64] = n ? calloc((size_t)n, 64) : NULL,
    (*units)[64] = n ? calloc((size_t)n, 64) : NULL;
    char **bases = n ? calloc((size_t)n, sizeof *bases) : NULL;
    if (n && (!base || !units || !bases)) {
        free(base);
        free(units);
        free(bases);
        return rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory", file);
    }
    for (int i = 0; i < n; i++) {
        name_parts(names[i], base[i], units[i], 64);
        bases[i] = base[i];
    }
    rsv_status st = choose_named(ds, file, line_no, names, bases, n, fields, header, pick, what,
                                 what_size);
    if (st == RSV_OK && n) {
        st = header_units(ds, file, units, pick, scale, note, note_size);
    } else if (st == RSV_OK) { /* no header: only --units says */
        *scale = ds->options.units == RSV_UNITS_NM ? 0.1 : 1;
        snprintf(note, note_size, "%s",
                 *scale != 1 ? "; Q in 1/nm (--units), converted to 1/angstrom" : "");
    }
    free(base);
    free(units);
    free(bases);
    return st;
}

static rsv_status choose_named(rsv_dataset *ds, const char *file, size_t line_no, char **names,
                               char **bases, int n, int fields, const char *header, int pick[4],
                               char *what, size_t what_size)
{
    const rsv__columns *c = &ds->columns;
    RSV__FAIL_IF(n && n != fields, &ds->err, RSV_ERR_FORMAT,
                 "%s: the header names %d columns (%s), but line %zu has %d fields", file, n,
                 header, line_no, fields);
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
            pick[a] = header_find(names, bases, n, c->name[a], a);
            RSV__FAIL_IF(pick[a] < 0, &ds->err, RSV_ERR_FORMAT,
                         "%s: --columns names '%s', which the header does not (it names: %s)", file,
                         c->name[a], header);
        }
        static const char *const roles[4] = {"Qx", "Qy", "Qz", "I"};
        for (int a = 0; a < 4; a++)
            for (int b = 0; b < a; b++)
                RSV__FAIL_IF(pick[a] == pick[b], &ds->err, RSV_ERR_ARGUMENT,
                             "%s: --columns gives %s and %s the same field (%d, 0-based)", file,
                             roles[b], roles[a], pick[a]);
        const int top = pick[0] > pick[1] ? pick[0] : pick[1];
        const int top2 = pick[2] > pick[3] ? pick[2] : pick[3];
        RSV__FAIL_IF(
            (top > top2 ? top : top2) >= fields, &ds->err, RSV_ERR_FORMAT,
            "%s: line %zu: --columns takes field %d (0-based), but the line has %d (0 to %d)", file,
            line_no, top > top2 ? top : top2, fields, fields - 1);
        char given[4 * RSV__COLUMN_NAME + 8];
        rsv__columns_text(c, given, sizeof given);
        snprintf(what, what_size, "columns %s (--columns)", given);
        return RSV_OK;
    }
    int found = 0;
    for (int a = 0; n && a < 4; a++)
        found += (pick[a] = header_find(names, bases, n, NULL, a)) >= 0;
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
    snprintf(ds->source, sizeof ds->source, "%s (text: Qx Qy Qz I)", file);
    double scale = 1; /* Q's units to 1/angstrom */

    size_t line_no = 0, pending = 0, data_lines = 0, consumed, first_line = 0;
    int n_names = 0, fields = -1, pick[4] = {0, 1, 2, 3};
    while (st == RSV_OK) {
        line_result lr = read_line(reader, line, &consumed);
        if (lr == LINE_EOF)
            break;
        line_no++;
        ds->report.bytes_read += consumed;
        if (lr == LINE_IO) {
            st = rsv__fail(&ds->err, RSV_ERR_IO, "%s: read error at line %zu: %s", file, line_no,
                           strerror(errno));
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
            if (numeric == 0) {                /* a header of column names, kept for --columns */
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
            char note[128];
            st = choose_columns(ds, file, line_no, names, n_names, n, pick, what, sizeof what,
                                &scale, note, sizeof note);
            if (st != RSV_OK)
                break;
            fields = n;
            first_line = line_no;
            snprintf(ds->source, sizeof ds->source, "%s (text: %s%s)", file, what, note);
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
        if (scale != 1) /* the header's units, or --units */
            for (int a = 0; a < 3; a++)
                v[a] *= scale;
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
