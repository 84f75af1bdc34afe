/* load_hdf5.h — what the HDF5 loader's files share (internal to src/io): the state
 * of one file's load, the names found in the file, and each file's steps the others call.
 * load_hdf5.c chooses what to read; load_hdf5_objects.c lists the file and finds columns;
 * load_hdf5_open.c opens and checks a dataset; load_hdf5_rows.c reads rows of one;
 * load_hdf5_read.c reads a group of columns or an (N, M) dataset into the rsv_dataset. */
#ifndef RSV_IO_LOAD_HDF5_H
#define RSV_IO_LOAD_HDF5_H

#include "dataset.h"
#include "hdf5_util.h"

#define RSV__HDF5_NAME 512 /* an object's path or name */

/* An object of the file (rsv__hdf5_list_object). */
typedef struct rsv__hdf5_object {
    char path[RSV__HDF5_NAME];
    int is_group;
    int rank;
    hsize_t dims[3];
} rsv__hdf5_object;

/* The objects of a file; `items` is malloc'd by rsv__hdf5_list_object, the caller frees it. */
typedef struct rsv__hdf5_object_list {
    rsv__hdf5_object *items;
    size_t count, capacity;
} rsv__hdf5_object_list;

/* Names of the column datasets inside a group ("" when absent). */
typedef struct rsv__hdf5_column_names {
    char q[3][RSV__HDF5_NAME];
    char intensity[RSV__HDF5_NAME];
    char frame[RSV__HDF5_NAME];
} rsv__hdf5_column_names;

/* The names of a group's members, the first 256 (rsv__hdf5_collect_child). */
typedef struct rsv__hdf5_child_names {
    char names[256][RSV__HDF5_NAME];
    int count;
} rsv__hdf5_child_names;

/* One file's load (rsv__load_hdf5 owns it; nothing in it outlives the load). */
typedef struct rsv__hdf5_source {
    rsv_dataset *ds;
    const char *file;
    hid_t fid;
    hsize_t max_rows; /* rows read of each dataset: all ((hsize_t)-1) but in the probe's child */
    double q_scale;   /* the file's Q units to 1/angstrom (1, or 0.1 from 1/nm) */
    hsize_t align;    /* reads take multiples of this many rows (the columns' slices) */
    hsize_t width;    /* an (N, M) or (M, N) dataset: M, its columns */
    int transposed;   /* 1: (M, N), a column a row */
    int pick[4];      /* its columns that are Qx, Qy, Qz, I */
    int sorted[4];    /* those columns in file order, and each role's place among them */
    int rank[4];
    int in_order;     /* rank[a] == a: read straight into rows of (Qx, Qy, Qz, I) */
    int side_by_side; /* sorted[k] consecutive: one block (an (N, 4) dataset's case) */
    double *scratch;  /* 4 values a row of a batch, when not in_order or transposed
                        * (rsv__hdf5_matrix_plan allocates it, rsv__hdf5_matrix_plan_free frees) */
    char q_note[96];  /* what the conversion was, for the source line */
} rsv__hdf5_source;

/* ---- load_hdf5_objects.c: listing the file, finding the columns ------------------------- */

/* An H5Lvisit callback: appends each group and dataset to the rsv__hdf5_object_list `data`. */
herr_t rsv__hdf5_list_object(hid_t root, const char *name, const H5L_info_t *info, void *data);

/* "/path (10 x 4)", "/path (group)": an object for messages. */
void rsv__hdf5_describe_object(const rsv__hdf5_object *e, char *buf, size_t size);

/* Appends ", item" to a bounded list text. */
void rsv__hdf5_list_append(char *buf, size_t size, const char *item);

/* An H5Literate callback: the member's name into the rsv__hdf5_child_names `data`. */
herr_t rsv__hdf5_collect_child(hid_t group, const char *name, const H5L_info_t *info, void *data);

/* 1 if the group at `path` holds Qx, Qy, Qz and intensity datasets (fills *names). */
int rsv__hdf5_group_columns(hid_t fid, const rsv__columns *want, const char *path,
                            rsv__hdf5_column_names *names);

/* How an (a, b) dataset holds the samples; fills width/transposed/pick; 0 if it cannot. */
int rsv__hdf5_matrix_layout(const rsv__columns *want, const hsize_t dims[2], hsize_t *width,
                            int *transposed, int pick[4]);

/* ---- load_hdf5_open.c: opening and checking a dataset ---------------------------------- */

/* Fails with `what` and HDF5's innermost message; returns `status`. */
rsv_status rsv__hdf5_fail(rsv__hdf5_source *src, rsv_status status, const char *what);

/* Opens a numeric dataset of the expected rank (1: a column, 2: an (N, M) matrix, whose
 * layout goes into src) whose declared size its storage can hold; *out (the caller closes
 * it) and its rows. */
rsv_status rsv__hdf5_open_numeric(rsv__hdf5_source *src, const char *path, int want_rank,
                                  hid_t *out, hsize_t *rows);

/* ---- load_hdf5_rows.c: reading rows ----------------------------------------------------- */

/* Samples [start, start+n) of a column (raveled; whole slices of its first axis) into buf. */
rsv_status rsv__hdf5_read_rows(rsv__hdf5_source *src, hid_t d, const char *path, hsize_t start,
                               hsize_t n, hid_t mem_type, void *buf);

/* The read plan of an (N, M) dataset and its scratch for `batch` rows; ..._free gives the
 * scratch back (after a failed plan too). */
rsv_status rsv__hdf5_matrix_plan(rsv__hdf5_source *src, hsize_t batch);
void rsv__hdf5_matrix_plan_free(rsv__hdf5_source *src);

/* Samples [start, start+n) of an (N, M) dataset as rows of (Qx, Qy, Qz, I) into buf[4n]. */
rsv_status rsv__hdf5_read_matrix_rows(rsv__hdf5_source *src, hid_t d, const char *path,
                                      hsize_t start, hsize_t n, double *buf);

/* Sets the dataset's origin from the kept bounds of the first rows (cols 1: d[0..3] are
 * columns; 4: d[0] is the matrix); buf holds `batch` rows. */
rsv_status rsv__hdf5_prescan_origin(rsv__hdf5_source *src, const hid_t *d, const char *const *paths,
                                    hsize_t cols, hsize_t total, hsize_t batch, double *buf);

/* ---- load_hdf5_read.c: the samples into the dataset ------------------------------------ */

rsv_status rsv__hdf5_read_column_group(rsv__hdf5_source *src, const char *group,
                                       const rsv__hdf5_column_names *cn);
rsv_status rsv__hdf5_read_matrix(rsv__hdf5_source *src, const char *path);

#endif
