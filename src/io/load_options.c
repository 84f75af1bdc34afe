/* load_options.c — the load options: their defaults, their check (and the parse of
 * --columns they carry), and the names of the units of Q RSV knows. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dataset.h"

void rsv_load_options_init(rsv_load_options *options)
{
    options->threshold = 0.0;
    options->batch_size = 10000000;
    options->keep_frames = 1;
    options->units = RSV_UNITS_FILE;
    options->columns[0] = '\0';
}

rsv_q_units rsv_q_units_parse(const char *name)
{
    char k[64];
    size_t n = 0;
    for (const unsigned char *p = (const unsigned char *)name; p && *p && n + 4 < sizeof k; p++) {
        if (*p == ' ' || *p == '_' || *p == '(' || *p == ')')
            continue;
        if (p[0] == 0xC3 && (p[1] == 0xA5 || p[1] == 0x85)) { /* å, Å */
            k[n++] = 'a';
            p++;
        } else if (p[0] == 0xE2 && p[1] == 0x81 && p[2] == 0xBB) { /* superscript minus */
            k[n++] = '-';
            p += 2;
        } else if (p[0] == 0xC2 && p[1] == 0xB9) { /* superscript one */
            k[n++] = '1';
            p++;
        } else {
            k[n++] = (char)(*p >= 'A' && *p <= 'Z' ? *p - 'A' + 'a' : *p);
        }
    }
    k[n] = '\0';
    static const char *const angstrom[] = {
        "1/angstrom",         "1/angstroms",  "1/a",   "1/ang",  "angstrom^-1", "angstrom-1",
        "angstroms^-1",       "a^-1",         "a-1",   "ang^-1", "ang-1",       "inverseangstrom",
        "reciprocalangstrom", "angstrom**-1", "a**-1", NULL};
    static const char *const nm[] = {
        "1/nm",         "1/nanometer",  "1/nanometers",     "1/nanometre",         "nm^-1",  "nm-1",
        "nanometer^-1", "nanometre^-1", "inversenanometer", "reciprocalnanometer", "nm**-1", NULL};
    for (int i = 0; angstrom[i]; i++)
        if (strcmp(k, angstrom[i]) == 0)
            return RSV_UNITS_ANGSTROM;
    for (int i = 0; nm[i]; i++)
        if (strcmp(k, nm[i]) == 0)
            return RSV_UNITS_NM;
    return RSV_UNITS_FILE;
}

rsv_status rsv__dataset_check_options(rsv_dataset *ds)
{
    RSV__FAIL_IF(ds->options.batch_size == 0, &ds->err, RSV_ERR_ARGUMENT,
                 "BATCH_SIZE must be at least 1");
    RSV__FAIL_IF(ds->options.batch_size > ((size_t)1 << 34), &ds->err, RSV_ERR_ARGUMENT,
                 "BATCH_SIZE %zu is too large (at most 17179869184 samples)",
                 ds->options.batch_size);
    RSV__FAIL_IF(isnan(ds->options.threshold), &ds->err, RSV_ERR_ARGUMENT,
                 "FILTERING_THRESHOLD is not a number");
    RSV__FAIL_IF(ds->options.units < RSV_UNITS_FILE || ds->options.units > RSV_UNITS_NM, &ds->err,
                 RSV_ERR_ARGUMENT, "unknown units of Q (%d)", (int)ds->options.units);
    RSV__FAIL_IF(!memchr(ds->options.columns, '\0', sizeof ds->options.columns), &ds->err,
                 RSV_ERR_ARGUMENT, "the columns' choice is not a string");
    return rsv__columns_parse(ds->options.columns, &ds->columns, &ds->err);
}

rsv_status rsv_load_options_check(const rsv_load_options *options, char *error, size_t size)
{
    rsv_dataset probe = {0};
    probe.options = *options;
    const rsv_status st = rsv__dataset_check_options(&probe);
    if (error && size)
        snprintf(error, size, "%s", st == RSV_OK ? "" : probe.err.message);
    return st;
}
