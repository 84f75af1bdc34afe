/* hdf5_util.h — HDF5 helpers shared by the loader and the simulator's writer (internal). */
#ifndef RSV_HDF5_UTIL_H
#define RSV_HDF5_UTIL_H

#include <hdf5.h>
#include <stddef.h>

#include "../core/error.h"

/* A dataset's shape as the messages write it: "10 x 4", "scalar" for rank 0. */
void rsv__hdf5_dims_text(const hsize_t *dims, int rank, char *buf, size_t size);

/* Turns off HDF5's printing of its error stack (RSV reports errors itself). */
void rsv__hdf5_quiet(void);

/* Writes the innermost message of HDF5's current error stack into buf ("" if none). */
void rsv__hdf5_detail(char *buf, size_t size);

/* Reads a string attribute `name` of `obj` into buf. Returns 1 if found and a string. */
int rsv__hdf5_read_string_attr(hid_t obj, const char *name, char *buf, size_t size);

/* Writes a string attribute (fixed length, UTF-8). Returns a negative value on failure. */
herr_t rsv__hdf5_write_string_attr(hid_t obj, const char *name, const char *value);

/* A new group `name` of parent with its NeXus NX_class attribute; negative on failure. */
hid_t rsv__hdf5_nx_group(hid_t parent, const char *name, const char *nx_class);

/* Runs body(arg) (the load of `file`'s metadata and first rows) in a child process first, with
 * a time budget (RSV_HDF5_PROBE_SECONDS, 30) and half the memory (at most 4 GiB):
 * RSV_ERR_FORMAT if it crashes or hangs there, RSV_OK otherwise (errors it meets are left to
 * the load). RSV_HDF5_PROBE=0 turns it off. */
rsv_status rsv__hdf5_probe(rsv__error *err, const char *file, void (*body)(void *), void *arg);

#endif
