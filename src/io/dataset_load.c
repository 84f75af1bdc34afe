/* dataset_load.c — rsv_dataset_load(): the input path ("FILE", "FILE.h5:/object") parsed
 * and checked, the loader chosen (text by extension, HDF5 otherwise), an empty result refused
 * and a failed load rolled back. */
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "dataset.h"

/* Text files by extension; everything else is tried as HDF5. */
static int has_text_extension(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return 0;
    static const char *const text_ext[] = {".csv", ".txt", ".xyz", ".dat", ".tsv"};
    for (size_t i = 0; i < sizeof text_ext / sizeof *text_ext; i++)
        if (strcasecmp(dot, text_ext[i]) == 0)
            return 1;
    return 0;
}

rsv_status rsv_dataset_load(rsv_dataset *ds, const char *path)
{
    rsv__error_clear(&ds->err);
    RSV__FAIL_IF(!path || !*path, &ds->err, RSV_ERR_ARGUMENT, "no input file named");
    RSV__TRY(rsv__dataset_check_options(ds));
    RSV__FAIL_IF(ds->borrowed, &ds->err, RSV_ERR_ARGUMENT,
                 "cannot load into a dataset that borrows the caller's arrays");

    /* "FILE.h5:/object" names an object, unless the whole string is an existing file. */
    char file[4096];
    const char *object = NULL;
    RSV__FAIL_IF(strlen(path) >= sizeof file, &ds->err, RSV_ERR_ARGUMENT,
                 "input path is too long (%zu characters)", strlen(path));
    strcpy(file, path);
    FILE *probe = fopen(path, "rb");
    if (probe) {
        fclose(probe);
    } else {
        char *sep = strstr(file, ":/");
        for (char *next = sep; next; next = strstr(next + 1, ":/"))
            sep = next;
        if (sep) {
            *sep = '\0';
            object = path + (sep - file) + 1;
        } else if ((sep = strrchr(file, ':')) && sep[1]) {
            /* "FILE.h5:entry/data": an object path without its leading '/' */
            *sep = '\0';
            struct stat whole;
            RSV__FAIL_IF(!has_text_extension(file) && stat(file, &whole) == 0 &&
                             S_ISREG(whole.st_mode),
                         &ds->err, RSV_ERR_ARGUMENT,
                         "%s: no such file; %s is one: an object in it is named from its root, "
                         "as %s:/%s",
                         path, file, file, sep + 1);
            *sep = ':';
        }
    }

    struct stat kind;
    if (stat(file, &kind) == 0) {
        RSV__FAIL_IF(S_ISDIR(kind.st_mode), &ds->err, RSV_ERR_ARGUMENT,
                     "%s: is a directory, not a data file: name a file in it (or give the "
                     "directory as DEFAULT_FOLDER in a config to read every data file in it)",
                     file);
        /* HDF5 seeks: a pipe or a device is read as text only */
        RSV__FAIL_IF(!S_ISREG(kind.st_mode) && (object || !has_text_extension(file)), &ds->err,
                     RSV_ERR_ARGUMENT, "%s: not a regular file (a %s): HDF5 input must be a file",
                     file,
                     S_ISCHR(kind.st_mode)    ? "character device"
                     : S_ISFIFO(kind.st_mode) ? "pipe"
                     : S_ISBLK(kind.st_mode)  ? "block device"
                                              : "socket");
    }

    rsv__dataset_mark mark;
    rsv__dataset_mark_take(ds, &mark);
    double t0 = rsv__now();
    rsv_status st;
    if (!object && has_text_extension(file))
        st = rsv__load_text(ds, file);
    else
        st = rsv__load_hdf5(ds, file, object);
    if (st == RSV_OK && ds->count == mark.count && ds->report.read > mark.report.read) {
        rsv_load_report r = ds->report;
        st = rsv__fail(&ds->err, RSV_ERR_EMPTY,
                       "%s: no sample left after filtering (read %llu: %llu below threshold %g, "
                       "%llu NaN/Inf)",
                       path, (unsigned long long)(r.read - mark.report.read),
                       (unsigned long long)(r.dropped_threshold - mark.report.dropped_threshold),
                       ds->options.threshold,
                       (unsigned long long)(r.dropped_nonfinite - mark.report.dropped_nonfinite));
    } else if (st == RSV_OK && ds->report.read == mark.report.read) {
        st = rsv__fail(&ds->err, RSV_ERR_EMPTY, "%s: the input holds no samples", path);
    }
    if (st != RSV_OK) {
        rsv__dataset_rollback(ds, &mark);
        return st;
    }
    ds->report.seconds += rsv__now() - t0;
    rsv__dataset_shrink_to_fit(ds);
    return RSV_OK;
}
