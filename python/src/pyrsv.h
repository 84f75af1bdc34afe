/* pyrsv.h — what the files of the Python extension `rsv._rsv` share: the exceptions of the
 * library's statuses, the samples object, the settings dictionary and the numpy helpers. */
#ifndef PYRSV_H
#define PYRSV_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#define PY_ARRAY_UNIQUE_SYMBOL pyrsv_ARRAY_API
#ifndef PYRSV_MODULE_FILE
#define NO_IMPORT_ARRAY
#endif
#include <numpy/arrayobject.h>
#include <pythread.h>

#include "rsv.h"

/* ---- errors (module.c) ------------------------------------------------------------------- */

/* rsv.Error and its subclasses, created at import. */
extern PyObject *pyrsv_Error, *pyrsv_ArgumentError, *pyrsv_FileError, *pyrsv_FormatError,
    *pyrsv_EmptyError, *pyrsv_MemoryError, *pyrsv_DeviceError;

/* Raises the exception of status with message; returns NULL. */
PyObject *pyrsv_raise(rsv_status status, const char *message);

/* ---- locks: one call at a time on an object whose calls release the GIL ------------------ */

/* Takes lock, waiting without the GIL if another thread holds it. */
void pyrsv_lock(PyThread_type_lock lock);

/* ---- samples (samples.c) ----------------------------------------------------------------- */

typedef struct pyrsv_samples {
    PyObject_HEAD rsv_dataset *ds;
    PyObject *owners;    /* the numpy arrays a shared dataset borrows (a tuple), or NULL */
    double threshold;    /* the threshold the samples were filtered with */
    int threshold_given; /* it was given (load or constructor): renders do not choose one */
    rsv_suggestion sug;  /* the analysis (rsv_dataset_suggest), once run (sug_state 1) */
    int sug_state;       /* 0 not yet, 1 done, -1 failed (sug_error says why) */
    char sug_error[400];
    PyThread_type_lock lock;
} pyrsv_samples;

extern PyTypeObject pyrsv_SamplesType;

/* The analysis of the samples, run once (under the samples' lock, which the caller holds):
 * NULL when it failed (why in s->sug_error; nothing raised) or there are < 2 samples. */
const rsv_suggestion *pyrsv_samples_suggestion(pyrsv_samples *s);

/* ---- settings (settings.c) --------------------------------------------------------------- */

/* What a Python call asks beyond rsv_settings: the camera given and the transfer function. */
typedef struct pyrsv_view {
    double eye[3], forward[3], look_at[3];
    int eye_set, forward_set, look_at_set;
    char tf_path[4096]; /* a color.txt ("": none) */
    int tf_n;           /* TF control points given (0: none) */
    double tf_x[RSV_TF_MAX_POINTS], tf_rgba[RSV_TF_MAX_POINTS][4];
    char colormap[32];  /* a named colormap ("": none given) */
    double tf_range[3]; /* in counts (tf_range_set) */
    int tf_range_set;
} pyrsv_view;

/* Fills *s (from rsv_settings_init) and *v from the keyword dictionary kw (may be NULL),
 * whose keys are docs/python.md's (radius, interp, size, eye, colormap, ...). Raises
 * ArgumentError naming the key for an unknown key or a bad value and returns -1; 0 if fine.
 * render: 0 refuses the render-only keys. */
int pyrsv_settings_from_dict(PyObject *kw, int render, rsv_settings *s, pyrsv_view *v);

/* The keywords pyrsv_settings_from_dict reads (render 0: the field's only), as a list. */
PyObject *pyrsv_setting_names(int render);

/* Reads a 3-vector (any sequence of 3 numbers) into out; -1 with ArgumentError naming `what`. */
int pyrsv_vec(PyObject *o, int n, const char *what, double *out);

#endif
