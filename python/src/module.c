/* module.c — the extension module rsv._rsv: the exceptions of the library's statuses, the
 * module's functions (version, colormaps, PNG encoding, atomic writes) and its types
 * (Dataset: samples.c; Scene: scene.c). The Python package rsv (python/rsv) is built on it. */
#define PYRSV_MODULE_FILE
#include "pyrsv.h"

PyObject *pyrsv_Error, *pyrsv_ArgumentError, *pyrsv_FileError, *pyrsv_FormatError,
    *pyrsv_EmptyError, *pyrsv_MemoryError, *pyrsv_DeviceError;

extern PyTypeObject pyrsv_SceneType;

PyObject *pyrsv_raise(rsv_status status, const char *message)
{
    PyObject *type = status == RSV_ERR_ARGUMENT ? pyrsv_ArgumentError
                     : status == RSV_ERR_IO     ? pyrsv_FileError
                     : status == RSV_ERR_FORMAT ? pyrsv_FormatError
                     : status == RSV_ERR_EMPTY  ? pyrsv_EmptyError
                     : status == RSV_ERR_NOMEM  ? pyrsv_MemoryError
                     : status == RSV_ERR_UNSUPPORTED || status == RSV_ERR_DEVICE ? pyrsv_DeviceError
                                                                                 : pyrsv_Error;
    PyErr_SetString(type, message && message[0] ? message : rsv_status_string(status));
    return NULL;
}

void pyrsv_lock(PyThread_type_lock lock)
{
    if (PyThread_acquire_lock(lock, NOWAIT_LOCK))
        return;
    PyThreadState *ts = PyEval_SaveThread();
    PyThread_acquire_lock(lock, WAIT_LOCK);
    PyEval_RestoreThread(ts);
}

static PyObject *m_version(PyObject *self, PyObject *args)
{
    (void)self;
    (void)args;
    return PyUnicode_FromString(rsv_version_string());
}

static PyObject *m_colormaps(PyObject *self, PyObject *args)
{
    (void)self;
    (void)args;
    const int n = rsv_colormap_count();
    PyObject *t = PyTuple_New(n);
    for (int k = 0; t && k < n; k++)
        PyTuple_SET_ITEM(t, k, PyUnicode_FromString(rsv_colormap_name(k)));
    return t;
}

static PyObject *m_cuda(PyObject *self, PyObject *args)
{
    (void)self;
    (void)args;
    char info[400];
    const int ok = rsv_cuda_available(info, sizeof info);
    return Py_BuildValue("(Os)", ok ? Py_True : Py_False, info);
}

/* png_encode(pixels, channels, view) -> bytes: an H x W x 4 uint8 C-contiguous array as the
 * PNG rsv render writes (zlib level 6; channels 3 drops alpha), with the view in its
 * "rsv:view" chunk (None: no chunk). */
static PyObject *m_png_encode(PyObject *self, PyObject *args)
{
    (void)self;
    PyArrayObject *a;
    int channels;
    const char *view;
    if (!PyArg_ParseTuple(args, "O!iz", &PyArray_Type, &a, &channels, &view))
        return NULL;
    if (PyArray_TYPE(a) != NPY_UINT8 || PyArray_NDIM(a) != 3 || PyArray_DIM(a, 2) != 4 ||
        !PyArray_IS_C_CONTIGUOUS(a) || PyArray_DIM(a, 0) > 65535 || PyArray_DIM(a, 1) > 65535)
        return pyrsv_raise(RSV_ERR_ARGUMENT, "png_encode: needs an H x W x 4 uint8 C-contiguous "
                                             "array, at most 65535 a side");
    const int H = (int)PyArray_DIM(a, 0), W = (int)PyArray_DIM(a, 1);
    const uint8_t *src = PyArray_DATA(a);
    uint8_t *rgb = NULL, *png = NULL;
    size_t len = 0;
    char why[300] = "";
    rsv_status st = RSV_OK;
    PyThreadState *ts = PyEval_SaveThread();
    if (channels == 3) { /* RGB rows: the bytes libpng's filler would hand zlib from RGBX */
        rgb = malloc((size_t)W * (size_t)H * 3 + 1);
        if (rgb)
            for (size_t i = 0; i < (size_t)W * (size_t)H; i++)
                memcpy(rgb + 3 * i, src + 4 * i, 3);
    }
    if (channels == 3 && !rgb)
        st = RSV_ERR_NOMEM;
    else
        st = rsv_png_encode(W, H, channels, channels == 3 ? rgb : src, (size_t)W * (size_t)channels,
                            6, view ? RSV_VIEW_PNG_KEY : NULL, view, &png, &len, why, sizeof why);
    free(rgb);
    PyEval_RestoreThread(ts);
    if (st != RSV_OK)
        return pyrsv_raise(st, why);
    PyObject *out = PyBytes_FromStringAndSize((const char *)png, (Py_ssize_t)len);
    free(png);
    return out;
}

/* write_file(path, data): data (bytes) into path through a temporary and a rename. */
static PyObject *m_write_file(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *path;
    Py_buffer data;
    if (!PyArg_ParseTuple(args, "O&y*", PyUnicode_FSConverter, &path, &data))
        return NULL;
    char why[600] = "";
    rsv_status st;
    PyThreadState *ts = PyEval_SaveThread();
    st = rsv_write_file(PyBytes_AS_STRING(path), data.buf, (size_t)data.len, why, sizeof why);
    PyEval_RestoreThread(ts);
    PyBuffer_Release(&data);
    Py_DECREF(path);
    if (st != RSV_OK)
        return pyrsv_raise(st, why);
    Py_RETURN_NONE;
}

static PyObject *m_setting_names(PyObject *self, PyObject *args)
{
    (void)self;
    int render = 1;
    if (!PyArg_ParseTuple(args, "|p", &render))
        return NULL;
    return pyrsv_setting_names(render);
}

/* ub_from_cell(cell, orientation) -> 9 floats: UB = U B (rsv_ub_from_cell). */
static PyObject *m_ub_from_cell(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *cell_o, *u_o = Py_None;
    if (!PyArg_ParseTuple(args, "O|O", &cell_o, &u_o))
        return NULL;
    double cell[6], u[9], ub[9];
    if (pyrsv_vec(cell_o, 6, "cell", cell) < 0 ||
        (u_o != Py_None && pyrsv_vec(u_o, 9, "orientation", u) < 0))
        return NULL;
    char why[200];
    if (rsv_ub_from_cell(cell, u_o != Py_None ? u : NULL, ub, why, sizeof why) != RSV_OK)
        return pyrsv_raise(RSV_ERR_ARGUMENT, why);
    return Py_BuildValue("(ddddddddd)", ub[0], ub[1], ub[2], ub[3], ub[4], ub[5], ub[6], ub[7],
                         ub[8]);
}

static PyMethodDef methods[] = {
    {"ub_from_cell", m_ub_from_cell, METH_VARARGS, "UB of a cell (and an orientation)."},
    {"setting_names", m_setting_names, METH_VARARGS, "The settings' keywords (render: all)."},
    {"version", m_version, METH_NOARGS, "The library's version."},
    {"colormaps", m_colormaps, METH_NOARGS, "The named colormaps."},
    {"cuda_available", m_cuda, METH_NOARGS, "(usable, info): the CUDA backend and its GPU."},
    {"png_encode", m_png_encode, METH_VARARGS, "PNG bytes of an H x W x 4 uint8 image."},
    {"write_file", m_write_file, METH_VARARGS, "Writes bytes to a path atomically."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT,
                                    "_rsv",
                                    "The C extension behind the rsv package (librsv).",
                                    -1,
                                    methods,
                                    NULL,
                                    NULL,
                                    NULL,
                                    NULL};

static PyObject *new_error(PyObject *m, const char *name, PyObject *bases, const char *doc)
{
    char full[64];
    snprintf(full, sizeof full, "rsv.%s", name);
    PyObject *e = PyErr_NewExceptionWithDoc(full, doc, bases, NULL);
    Py_XDECREF(bases);
    if (e && PyModule_AddObjectRef(m, name, e) < 0) {
        Py_DECREF(e);
        return NULL;
    }
    return e;
}

PyMODINIT_FUNC PyInit__rsv(void)
{
    import_array();
    if (PyType_Ready(&pyrsv_SamplesType) < 0 || PyType_Ready(&pyrsv_SceneType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m)
        return NULL;
    pyrsv_Error = new_error(m, "Error", NULL,
                            "An error of the RSV library: its message says what "
                            "and where.");
    if (!pyrsv_Error)
        return NULL;
    pyrsv_ArgumentError = new_error(m, "ArgumentError",
                                    PyTuple_Pack(2, pyrsv_Error, PyExc_ValueError),
                                    "A setting or argument out of range or malformed.");
    pyrsv_FileError = new_error(m, "FileError", PyTuple_Pack(2, pyrsv_Error, PyExc_OSError),
                                "A file that cannot be opened, read or written.");
    pyrsv_FormatError = new_error(m, "FormatError", PyTuple_Pack(2, pyrsv_Error, PyExc_ValueError),
                                  "A file whose content RSV cannot read.");
    pyrsv_EmptyError = new_error(m, "EmptyError", PyTuple_Pack(2, pyrsv_Error, PyExc_ValueError),
                                 "No samples (e.g. none left after filtering).");
    pyrsv_MemoryError = new_error(m, "OutOfMemory", PyTuple_Pack(2, pyrsv_Error, PyExc_MemoryError),
                                  "An allocation of the library failed.");
    pyrsv_DeviceError = new_error(m, "DeviceError",
                                  PyTuple_Pack(2, pyrsv_Error, PyExc_RuntimeError),
                                  "A GPU asked for that this build or machine cannot serve, or "
                                  "that failed.");
    if (!pyrsv_ArgumentError || !pyrsv_FileError || !pyrsv_FormatError || !pyrsv_EmptyError ||
        !pyrsv_MemoryError || !pyrsv_DeviceError)
        return NULL;
    if (PyModule_AddObjectRef(m, "Dataset", (PyObject *)&pyrsv_SamplesType) < 0 ||
        PyModule_AddObjectRef(m, "Scene", (PyObject *)&pyrsv_SceneType) < 0)
        return NULL;
    return m;
}
