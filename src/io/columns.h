/* columns.h — which input columns are Qx, Qy, Qz and I: the names RSV knows and a
 * --columns choice (names or 0-based numbers), shared by the text and HDF5 loaders. */
#ifndef RSV_COLUMNS_H
#define RSV_COLUMNS_H

#include "../core/error.h"

#define RSV__COLUMN_NAME 64

/* The roles of the columns. */
enum { RSV__COL_QX, RSV__COL_QY, RSV__COL_QZ, RSV__COL_I, RSV__COL_FRAME, RSV__COL_ROLES };

/* A --columns choice: for each of Qx, Qy, Qz, I a 0-based number (index >= 0) or a name
 * (index -1). `given` 0: none, the loaders find the columns by their names. */
typedef struct rsv__columns {
    int given;
    int index[4];
    char name[4][RSV__COLUMN_NAME];
} rsv__columns;

/* Parses "qx,qy,qz,I" or "0,1,2,5" (mixed is allowed; "" or NULL: none given). */
rsv_status rsv__columns_parse(const char *text, rsv__columns *out, rsv__error *err);

/* 1 if any column is chosen by name; the highest chosen number (-1 if none). */
int rsv__columns_any_named(const rsv__columns *c);
int rsv__columns_max_index(const rsv__columns *c);

/* Among names[0..count), the one of `role` RSV knows ("qx", ...; "intensity", "I", "data",
 * "counts"; "frame", ...): an exact match of the first name it knows first, then the same
 * ignoring case; `signal` (may be NULL: NeXus's attribute) comes before the intensity names.
 * The index, or -1. */
int rsv__column_find(const char *const *names, int count, int role, const char *signal);

/* The index of `want` among names[0..count) (exact, then ignoring case), or -1. */
int rsv__column_named(const char *const *names, int count, const char *want);

/* "qx, qy, qz, I" or "2, 3, 4, 0": the choice as the user gave it. */
void rsv__columns_text(const rsv__columns *c, char *buf, size_t size);

#endif
