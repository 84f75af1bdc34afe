/* columns.c — the names RSV knows for Qx, Qy, Qz, I and frames, and --columns choices. */
#include "columns.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char *const role_names[RSV__COL_ROLES][5] = {
    {"qx", NULL},
    {"qy", NULL},
    {"qz", NULL},
    {"intensity", "I", "data", "counts", NULL},
    {"frame", "frames", "frame_index", NULL},
};
static const char *const role_labels[4] = {"Qx", "Qy", "Qz", "I"};

static void trim(char *s)
{
    size_t len = strlen(s), start = 0;
    while (len && isspace((unsigned char)s[len - 1]))
        s[--len] = '\0';
    while (s[start] && isspace((unsigned char)s[start]))
        start++;
    memmove(s, s + start, len - start + 1);
}

rsv_status rsv__columns_parse(const char *text, rsv__columns *out, rsv__error *err)
{
    memset(out, 0, sizeof *out);
    if (!text || !text[0])
        return RSV_OK;
    char copy[4 * RSV__COLUMN_NAME + 8];
    RSV__FAIL_IF(strlen(text) >= sizeof copy, err, RSV_ERR_ARGUMENT,
                 "--columns '%.40s...': too long", text);
    strcpy(copy, text);
    int n = 0;
    for (char *p = copy, *next; p && n <= 4; p = next) {
        next = strchr(p, ',');
        if (next)
            *next++ = '\0';
        if (n == 4) {
            n++;
            break;
        }
        trim(p);
        RSV__FAIL_IF(!p[0], err, RSV_ERR_ARGUMENT,
                     "--columns '%s': the %s column is empty; expected four names or 0-based "
                     "numbers, as qx,qy,qz,I or 0,1,2,3",
                     text, role_labels[n]);
        RSV__FAIL_IF(strlen(p) >= RSV__COLUMN_NAME, err, RSV_ERR_ARGUMENT,
                     "--columns: the name '%.20s...' is too long", p);
        char *end;
        const long v = strtol(p, &end, 10);
        if (*end == '\0') {
            RSV__FAIL_IF(v < 0 || v > 9999, err, RSV_ERR_ARGUMENT,
                         "--columns '%s': %ld is not a column number (0-based, 0 to 9999)", text,
                         v);
            out->index[n] = (int)v;
        } else {
            out->index[n] = -1;
            strcpy(out->name[n], p);
        }
        n++;
    }
    RSV__FAIL_IF(n != 4, err, RSV_ERR_ARGUMENT,
                 "--columns '%s': %s; expected four, Qx, Qy, Qz and I (names or 0-based numbers, "
                 "as qx,qy,qz,I or 0,1,2,3)",
                 text,
                 n > 4    ? "more than four columns"
                 : n == 1 ? "one column"
                 : n == 2 ? "two columns"
                          : "three columns");
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < a; b++) {
            const int same = out->index[a] >= 0
                                 ? out->index[a] == out->index[b]
                                 : out->index[b] < 0 && strcasecmp(out->name[a], out->name[b]) == 0;
            RSV__FAIL_IF(same, err, RSV_ERR_ARGUMENT,
                         "--columns '%s': %s and %s are the same column", text, role_labels[b],
                         role_labels[a]);
        }
    out->given = 1;
    return RSV_OK;
}

int rsv__columns_any_named(const rsv__columns *c)
{
    for (int a = 0; c->given && a < 4; a++)
        if (c->index[a] < 0)
            return 1;
    return 0;
}

int rsv__columns_max_index(const rsv__columns *c)
{
    int m = -1;
    for (int a = 0; c->given && a < 4; a++)
        if (c->index[a] > m)
            m = c->index[a];
    return m;
}

int rsv__column_named(const char *const *names, int count, const char *want)
{
    for (int pass = 0; pass < 2; pass++)
        for (int i = 0; i < count; i++)
            if (pass == 0 ? strcmp(names[i], want) == 0 : strcasecmp(names[i], want) == 0)
                return i;
    return -1;
}

int rsv__column_find(const char *const *names, int count, int role, const char *signal)
{
    if (role == RSV__COL_I && signal && signal[0]) {
        const int i = rsv__column_named(names, count, signal);
        if (i >= 0)
            return i;
    }
    for (int k = 0; role_names[role][k]; k++) {
        const int i = rsv__column_named(names, count, role_names[role][k]);
        if (i >= 0)
            return i;
    }
    return -1;
}

void rsv__columns_text(const rsv__columns *c, char *buf, size_t size)
{
    buf[0] = '\0';
    for (int a = 0; a < 4; a++) {
        const size_t len = strlen(buf);
        if (c->index[a] >= 0)
            snprintf(buf + len, size - len, "%s%d", a ? ", " : "", c->index[a]);
        else
            snprintf(buf + len, size - len, "%s%s", a ? ", " : "", c->name[a]);
    }
}
