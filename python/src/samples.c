/* samples.c — rsv._rsv.Dataset: an rsv_dataset for Python (behind rsv.Samples): loaded from a
 * file, shared with numpy float32 arrays without a copy, or copied from any numeric arrays;
 * its bounds, report, info and the analysis of rsv_dataset_suggest, run once and kept. */
#include <string.h>

#include "pyrsv.h"

static PyObject *dataset_error(pyrsv_samples *s, rsv_status st)
{
    return pyrsv_raise(st, rsv_dataset_error(s->ds));
}

static int ds_init(pyrsv_samples *s, PyObject *args, PyObject *kw)
{
    static char *names[] = {"threshold", "units", "columns", "batch_size", NULL};
    PyObject *threshold = Py_None;
    const char *units = NULL, *columns = NULL;
    Py_ssize_t batch = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "|Ozzn", names, &threshold, &units, &columns,
                                     &batch))
        return -1;
    rsv_load_options o;
    rsv_load_options_init(&o);
    if (threshold != Py_None) {
        o.threshold = PyFloat_AsDouble(threshold);
        if (o.threshold == -1.0 && PyErr_Occurred())
            return -1;
        s->threshold_given = 1;
    }
    s->threshold = o.threshold;
    if (batch > 0)
        o.batch_size = (size_t)batch;
    else if (batch < 0) {
        pyrsv_raise(RSV_ERR_ARGUMENT, "batch_size: needs a positive number of samples");
        return -1;
    }
    if (units) {
        o.units = rsv_q_units_parse(units);
        if (o.units == RSV_UNITS_FILE) {
            PyErr_Format(pyrsv_ArgumentError, "units='%s': needs 1/angstrom or 1/nm", units);
            return -1;
        }
    }
    if (columns) {
        if (strlen(columns) >= sizeof o.columns) {
            pyrsv_raise(RSV_ERR_ARGUMENT, "columns: too long");
            return -1;
        }
        strcpy(o.columns, columns);
    }
    char why[400];
    if (rsv_load_options_check(&o, why, sizeof why) != RSV_OK) {
        pyrsv_raise(RSV_ERR_ARGUMENT, why);
        return -1;
    }
    if (s->ds) { /* __init__ called again */
        pyrsv_raise(RSV_ERR_ARGUMENT, "Dataset: already initialised");
        return -1;
    }
    s->ds = rsv_dataset_create(&o);
    s->lock = PyThread_allocate_lock();
    if (!s->ds || !s->lock) {
        PyErr_NoMemory();
        return -1;
    }
    return 0;
}

static void ds_dealloc(pyrsv_samples *s)
{
    rsv_dataset_free(s->ds);
    Py_XDECREF(s->owners);
    if (s->lock)
        PyThread_free_lock(s->lock);
    Py_TYPE(s)->tp_free((PyObject *)s);
}

static int ready(pyrsv_samples *s)
{
    if (s->ds)
        return 1;
    pyrsv_raise(RSV_ERR_ARGUMENT, "Dataset: not initialised");
    return 0;
}

static int empty_now(pyrsv_samples *s)
{
    if (rsv_dataset_count(s->ds) == 0 && !s->owners)
        return 1;
    pyrsv_raise(RSV_ERR_ARGUMENT, "Dataset: already holds samples");
    return 0;
}

/* load(path): the file's filtered samples (every layout rsv reads; FILE.h5:/path). */
static PyObject *ds_load(pyrsv_samples *s, PyObject *args)
{
    PyObject *path;
    if (!ready(s) || !PyArg_ParseTuple(args, "O&", PyUnicode_FSConverter, &path))
        return NULL;
    pyrsv_lock(s->lock);
    PyThreadState *ts = PyEval_SaveThread();
    const rsv_status st = rsv_dataset_load(s->ds, PyBytes_AS_STRING(path));
    PyEval_RestoreThread(ts);
    s->sug_state = 0;
    PyThread_release_lock(s->lock);
    Py_DECREF(path);
    if (st != RSV_OK)
        return dataset_error(s, st);
    Py_RETURN_NONE;
}

static PyArrayObject *column(PyObject *o, int type, npy_intp n, const char *what)
{
    if (!PyArray_Check(o) || PyArray_TYPE((PyArrayObject *)o) != type ||
        PyArray_NDIM((PyArrayObject *)o) != 1 || !PyArray_IS_C_CONTIGUOUS((PyArrayObject *)o) ||
        (n >= 0 && PyArray_DIM((PyArrayObject *)o, 0) != n)) {
        PyErr_Format(pyrsv_ArgumentError, "%s: needs a 1-D C-contiguous array of %s%s", what,
                     type == NPY_FLOAT    ? "float32"
                     : type == NPY_DOUBLE ? "float64"
                                          : "int32",
                     n >= 0 ? " of the others' length" : "");
        return NULL;
    }
    return (PyArrayObject *)o;
}

/* share(x, y, z, intensity, origin=None): borrows four float32 1-D C-contiguous arrays (kept
 * alive by the dataset): no copy; sample i at origin + (x, y, z)[i]. Every value must be
 * finite. */
static PyObject *ds_share(pyrsv_samples *s, PyObject *args)
{
    PyObject *o[4], *origin_o = Py_None;
    double origin[3] = {0, 0, 0};
    if (!ready(s) || !PyArg_ParseTuple(args, "OOOO|O", &o[0], &o[1], &o[2], &o[3], &origin_o) ||
        !empty_now(s) || (origin_o != Py_None && pyrsv_vec(origin_o, 3, "origin", origin) < 0))
        return NULL;
    static const char *const what[4] = {"qx", "qy", "qz", "intensity"};
    npy_intp n = -1;
    for (int k = 0; k < 4; k++) {
        if (!column(o[k], NPY_FLOAT, n, what[k]))
            return NULL;
        n = PyArray_DIM((PyArrayObject *)o[k], 0);
    }
    const float *c[4];
    for (int k = 0; k < 4; k++)
        c[k] = PyArray_DATA((PyArrayObject *)o[k]);
    pyrsv_lock(s->lock);
    PyThreadState *ts = PyEval_SaveThread();
    const rsv_status st = rsv_dataset_share_f32(s->ds, (size_t)n, origin, c[0], c[1], c[2], c[3]);
    PyEval_RestoreThread(ts);
    if (st == RSV_OK)
        s->owners = PyTuple_Pack(4, o[0], o[1], o[2], o[3]);
    PyThread_release_lock(s->lock);
    if (st != RSV_OK)
        return dataset_error(s, st);
    Py_RETURN_NONE;
}

/* append(qx, qy, qz, intensity, frame): copies float64 1-D C-contiguous arrays (frame: int32
 * or None), filtered with the dataset's threshold, NaN and Inf dropped and counted. */
static PyObject *ds_append(pyrsv_samples *s, PyObject *args)
{
    PyObject *o[5];
    if (!ready(s) || !PyArg_ParseTuple(args, "OOOOO", &o[0], &o[1], &o[2], &o[3], &o[4]))
        return NULL;
    static const char *const what[5] = {"qx", "qy", "qz", "intensity", "frame"};
    npy_intp n = -1;
    for (int k = 0; k < 4; k++) {
        if (!column(o[k], NPY_DOUBLE, n, what[k]))
            return NULL;
        n = PyArray_DIM((PyArrayObject *)o[k], 0);
    }
    if (o[4] != Py_None && !column(o[4], NPY_INT32, n, what[4]))
        return NULL;
    const double *c[4];
    for (int k = 0; k < 4; k++)
        c[k] = PyArray_DATA((PyArrayObject *)o[k]);
    const int32_t *frame = o[4] == Py_None ? NULL : PyArray_DATA((PyArrayObject *)o[4]);
    pyrsv_lock(s->lock);
    PyThreadState *ts = PyEval_SaveThread();
    const rsv_status st = rsv_dataset_append(s->ds, (size_t)n, c[0], c[1], c[2], c[3], frame);
    PyEval_RestoreThread(ts);
    s->sug_state = 0;
    PyThread_release_lock(s->lock);
    if (st != RSV_OK)
        return dataset_error(s, st);
    Py_RETURN_NONE;
}

/* copy(threshold) -> Dataset: its own copy of the samples with I >= threshold. */
static PyObject *ds_copy(pyrsv_samples *s, PyObject *args)
{
    double t;
    if (!ready(s) || !PyArg_ParseTuple(args, "d", &t))
        return NULL;
    pyrsv_samples *c = (pyrsv_samples *)PyObject_CallNoArgs((PyObject *)&pyrsv_SamplesType);
    if (!c)
        return NULL;
    pyrsv_lock(s->lock);
    PyThreadState *ts = PyEval_SaveThread();
    const rsv_status st = rsv_dataset_copy(c->ds, s->ds, t);
    PyEval_RestoreThread(ts);
    PyThread_release_lock(s->lock);
    if (st != RSV_OK) {
        pyrsv_raise(st, rsv_dataset_error(c->ds));
        Py_DECREF(c);
        return NULL;
    }
    c->threshold = t > s->threshold ? t : s->threshold;
    c->threshold_given = 1;
    return (PyObject *)c;
}

const rsv_suggestion *pyrsv_samples_suggestion(pyrsv_samples *s)
{
    if (s->sug_state == 0) {
        if (rsv_dataset_count(s->ds) < 2) {
            snprintf(s->sug_error, sizeof s->sug_error, "%zu sample(s): too few to analyse",
                     rsv_dataset_count(s->ds));
            s->sug_state = -1;
        } else {
            PyThreadState *ts = PyEval_SaveThread();
            const rsv_status st = rsv_dataset_suggest(s->ds, 0, &s->sug);
            PyEval_RestoreThread(ts);
            s->sug_state = st == RSV_OK ? 1 : -1;
            if (st != RSV_OK)
                snprintf(s->sug_error, sizeof s->sug_error, "%s", rsv_dataset_error(s->ds));
        }
    }
    return s->sug_state == 1 ? &s->sug : NULL;
}

static PyObject *vec3(const double v[3]) { return Py_BuildValue("(ddd)", v[0], v[1], v[2]); }

/* suggest() -> dict: the settings chosen from the data (rsv_suggestion's members). */
static PyObject *ds_suggest(pyrsv_samples *s, PyObject *args)
{
    (void)args;
    if (!ready(s))
        return NULL;
    pyrsv_lock(s->lock);
    const rsv_suggestion *g = pyrsv_samples_suggestion(s);
    PyThread_release_lock(s->lock);
    if (!g)
        return pyrsv_raise(RSV_ERR_EMPTY, s->sug_error);
    const rsv_spacing *sp = &g->spacing;
    return Py_BuildValue(
        "{s:d,s:d,s:(dd),s:d,s:n,s:d,s:{s:d,s:d,s:d,s:d,s:s,s:n},s:d,s:d,s:(ddd),s:d,s:d,"
        "s:(NN),s:n,s:d}",
        "background", g->background, "background_sigma", g->background_sigma, "frame_background",
        g->frame_background[0], g->frame_background[1], "threshold", g->threshold, "signal",
        (Py_ssize_t)g->signal, "bright", g->bright, "spacing", "in_layer", sp->in_layer,
        "between_layer", sp->between_layer, "suggested_radius", sp->suggested_radius,
        "suggested_step", sp->suggested_step, "method",
        sp->method == RSV_SPACING_FRAMES ? "frames" : "knn", "probes", (Py_ssize_t)sp->probes,
        "radius", g->radius, "step", g->step, "tf_range", g->tf_low, g->tf_high, g->feature_steps,
        "feature_size", g->feature_size, "feature_steps", g->feature_steps, "signal_bounds",
        vec3(g->lo), vec3(g->hi), "examined", (Py_ssize_t)g->examined, "seconds", g->seconds);
}

/* info_json(spacing, probes, threads) -> str: what `rsv info --json` prints. */
static PyObject *ds_info_json(pyrsv_samples *s, PyObject *args)
{
    int spacing = 1, threads = 0;
    Py_ssize_t probes = 0;
    if (!ready(s) || !PyArg_ParseTuple(args, "|pni", &spacing, &probes, &threads))
        return NULL;
    if (probes < 0 || threads < 0)
        return pyrsv_raise(RSV_ERR_ARGUMENT, "info: probes and threads must be >= 0");
    pyrsv_lock(s->lock);
    rsv_intensity_stats stats;
    rsv_spacing sp;
    int have_sp = 0;
    PyThreadState *ts = PyEval_SaveThread();
    rsv_status st = rsv_dataset_intensity_stats(s->ds, &stats);
    if (st == RSV_OK && spacing && rsv_dataset_count(s->ds) >= 2) {
        st = rsv_dataset_spacing(s->ds, (size_t)probes, threads, &sp);
        have_sp = st == RSV_OK;
    }
    PyEval_RestoreThread(ts);
    const rsv_suggestion *g = st == RSV_OK && have_sp ? pyrsv_samples_suggestion(s) : NULL;
    if (st == RSV_OK && have_sp && !g)
        st = RSV_ERR_EMPTY;
    char *text = st == RSV_OK ? rsv_dataset_info_json(s->ds, &stats, have_sp ? &sp : NULL, g)
                              : NULL;
    PyObject *out = NULL;
    if (st != RSV_OK)
        pyrsv_raise(st, g || s->sug_state != -1 ? rsv_dataset_error(s->ds) : s->sug_error);
    else if (!text)
        PyErr_NoMemory();
    else
        out = PyUnicode_FromString(text);
    free(text);
    PyThread_release_lock(s->lock);
    return out;
}

static PyObject *ds_bounds(pyrsv_samples *s, PyObject *args)
{
    (void)args;
    if (!ready(s))
        return NULL;
    double lo[3], hi[3];
    rsv_dataset_bounds(s->ds, lo, hi);
    return Py_BuildValue("(NN)", vec3(lo), vec3(hi));
}

static PyObject *ds_intensity_range(pyrsv_samples *s, PyObject *args)
{
    (void)args;
    if (!ready(s))
        return NULL;
    double lo, hi;
    rsv_dataset_intensity_range(s->ds, &lo, &hi);
    return Py_BuildValue("(dd)", lo, hi);
}

static PyObject *ds_report(pyrsv_samples *s, PyObject *args)
{
    (void)args;
    if (!ready(s))
        return NULL;
    rsv_load_report r;
    rsv_dataset_report(s->ds, &r);
    return Py_BuildValue("{s:K,s:K,s:K,s:K,s:K,s:K,s:d}", "read", (unsigned long long)r.read,
                         "kept", (unsigned long long)r.kept, "dropped_threshold",
                         (unsigned long long)r.dropped_threshold, "dropped_nonfinite",
                         (unsigned long long)r.dropped_nonfinite, "dropped_median",
                         (unsigned long long)r.dropped_median, "bytes_read",
                         (unsigned long long)r.bytes_read, "seconds", r.seconds);
}

/* columns() -> (x, y, z, intensity, origin): read-only float32 views of the kept samples
 * (coordinates relative to origin), alive as long as they are. */
static PyObject *ds_columns(pyrsv_samples *s, PyObject *args)
{
    (void)args;
    if (!ready(s))
        return NULL;
    const float *c[4];
    double origin[3];
    rsv_dataset_columns(s->ds, &c[0], &c[1], &c[2], &c[3]);
    rsv_dataset_origin(s->ds, origin);
    npy_intp n = (npy_intp)rsv_dataset_count(s->ds);
    PyObject *t = PyTuple_New(5);
    for (int k = 0; t && k < 4; k++) {
        static const float none = 0;
        PyObject *a = PyArray_New(&PyArray_Type, 1, &n, NPY_FLOAT, NULL,
                                  (void *)(c[k] ? c[k] : &none), 0, NPY_ARRAY_C_CONTIGUOUS, NULL);
        if (!a) {
            Py_DECREF(t);
            return NULL;
        }
        Py_INCREF(s);
        if (PyArray_SetBaseObject((PyArrayObject *)a, (PyObject *)s) < 0) {
            Py_DECREF(a);
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, k, a);
    }
    if (t)
        PyTuple_SET_ITEM(t, 4, vec3(origin));
    return t;
}

static PyObject *ds_frames(pyrsv_samples *s, PyObject *args)
{
    (void)args;
    if (!ready(s))
        return NULL;
    if (!rsv_dataset_has_frames(s->ds))
        Py_RETURN_NONE;
    npy_intp n = (npy_intp)rsv_dataset_count(s->ds);
    PyArrayObject *a = (PyArrayObject *)PyArray_SimpleNew(1, &n, NPY_INT32);
    if (!a)
        return NULL;
    int32_t *f = PyArray_DATA(a);
    for (npy_intp i = 0; i < n; i++)
        f[i] = rsv_dataset_frame(s->ds, (size_t)i);
    return (PyObject *)a;
}

static Py_ssize_t ds_len(pyrsv_samples *s)
{
    return s->ds ? (Py_ssize_t)rsv_dataset_count(s->ds) : 0;
}

static PyObject *ds_get(pyrsv_samples *s, void *which)
{
    if (!ready(s))
        return NULL;
    switch ((int)(intptr_t)which) {
    case 0: return PyUnicode_FromString(rsv_dataset_source(s->ds));
    case 1: return PyUnicode_FromString(rsv_dataset_units(s->ds));
    case 2: return PyBool_FromLong(rsv_dataset_has_frames(s->ds));
    case 3: return PyLong_FromSize_t(rsv_dataset_memory(s->ds));
    case 4: return PyFloat_FromDouble(s->threshold);
    case 5: return PyBool_FromLong(s->threshold_given);
    default: return PyBool_FromLong(s->owners != NULL);
    }
}

static PyMethodDef ds_methods[] = {
    {"load", (PyCFunction)ds_load, METH_VARARGS, "load(path): appends the file's samples."},
    {"share", (PyCFunction)ds_share, METH_VARARGS, "share(x, y, z, i): borrows float32 arrays."},
    {"append", (PyCFunction)ds_append, METH_VARARGS, "append(qx, qy, qz, i, frame): copies."},
    {"copy", (PyCFunction)ds_copy, METH_VARARGS, "copy(threshold) -> Dataset."},
    {"suggest", (PyCFunction)ds_suggest, METH_NOARGS, "The settings chosen from the data."},
    {"info_json", (PyCFunction)ds_info_json, METH_VARARGS, "What rsv info --json prints."},
    {"bounds", (PyCFunction)ds_bounds, METH_NOARGS, "((lo), (hi)) of the kept samples."},
    {"intensity_range", (PyCFunction)ds_intensity_range, METH_NOARGS, "(min, max) intensity."},
    {"report", (PyCFunction)ds_report, METH_NOARGS, "The load report."},
    {"columns", (PyCFunction)ds_columns, METH_NOARGS, "(x, y, z, i, origin) float32 views."},
    {"frames", (PyCFunction)ds_frames, METH_NOARGS, "The frame of each sample, or None."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef ds_getset[] = {
    {"source", (getter)ds_get, NULL, "Where the samples came from.", (void *)0},
    {"units", (getter)ds_get, NULL, "The units of Q.", (void *)1},
    {"has_frames", (getter)ds_get, NULL, "Frame indices are known.", (void *)2},
    {"memory", (getter)ds_get, NULL, "Bytes the dataset holds for its samples.", (void *)3},
    {"threshold", (getter)ds_get, NULL, "The threshold the samples were filtered with.", (void *)4},
    {"threshold_given", (getter)ds_get, NULL, "A threshold was given.", (void *)5},
    {"shared", (getter)ds_get, NULL, "The samples are the caller's arrays (no copy).", (void *)6},
    {NULL, NULL, NULL, NULL, NULL}};

static PySequenceMethods ds_sequence = {.sq_length = (lenfunc)ds_len};

PyTypeObject pyrsv_SamplesType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "rsv._rsv.Dataset",
    .tp_basicsize = sizeof(pyrsv_samples),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "An rsv_dataset: the kept samples (Qx, Qy, Qz, I). Use rsv.Samples.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)ds_init,
    .tp_dealloc = (destructor)ds_dealloc,
    .tp_methods = ds_methods,
    .tp_getset = ds_getset,
    .tp_as_sequence = &ds_sequence,
};
