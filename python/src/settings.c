/* settings.c — the keyword arguments of rsv.render, rsv.Renderer, rsv.Field, rsv.probe and
 * rsv.slice, read into the library's rsv_settings (docs/python.md lists them). None means
 * "not given": the value is then chosen from the data or defaulted, as the CLI does. */
#include <math.h>
#include <string.h>

#include "pyrsv.h"

static int bad(const char *key, const char *fmt, PyObject *value)
{
    PyErr_Format(pyrsv_ArgumentError, "%s=%R: %s", key, value, fmt);
    return -1;
}

int pyrsv_vec(PyObject *o, int n, const char *what, double *out)
{
    PyObject *seq = PySequence_Fast(o, "");
    if (!seq || PySequence_Fast_GET_SIZE(seq) != n) {
        Py_XDECREF(seq);
        PyErr_Clear();
        PyErr_Format(pyrsv_ArgumentError, "%s=%R: needs %d numbers", what, o, n);
        return -1;
    }
    for (int k = 0; k < n; k++) {
        out[k] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, k));
        if (out[k] == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            Py_DECREF(seq);
            PyErr_Format(pyrsv_ArgumentError, "%s=%R: needs %d numbers", what, o, n);
            return -1;
        }
    }
    Py_DECREF(seq);
    return 0;
}

static int get_double(PyObject *v, const char *key, double lo, double hi, double *out)
{
    double d = PyFloat_AsDouble(v);
    if (d == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        return bad(key, "needs a number", v);
    }
    if (isnan(d))
        return bad(key, "needs a number, not NaN", v);
    if (!(d >= lo && d <= hi)) { /* (PyErr_Format has no %g) */
        char range[120];
        if (lo > 0 && lo < 1e-200)
            snprintf(range, sizeof range, "a number > 0%s", hi < 1e300 ? "" : ", finite");
        else
            snprintf(range, sizeof range, "a number in [%g, %g]", lo, hi);
        PyErr_Format(pyrsv_ArgumentError, "%s=%R: needs %s", key, v, range);
        return -1;
    }
    *out = d;
    return 0;
}

static int get_int(PyObject *v, const char *key, long lo, long hi, int *out)
{
    if (PyBool_Check(v) || !PyLong_Check(v))
        return bad(key, "needs an integer", v);
    long n = PyLong_AsLong(v);
    if ((n == -1 && PyErr_Occurred()) || n < lo || n > hi) {
        PyErr_Clear();
        PyErr_Format(pyrsv_ArgumentError, "%s=%R: needs an integer from %ld to %ld", key, v, lo,
                     hi);
        return -1;
    }
    *out = (int)n;
    return 0;
}

static int get_bool(PyObject *v, const char *key, int *out)
{
    if (!PyBool_Check(v) && !(PyLong_Check(v) && (PyLong_AsLong(v) == 0 || PyLong_AsLong(v) == 1)))
        return bad(key, "needs True or False", v);
    *out = PyObject_IsTrue(v);
    return 0;
}

static int get_text(PyObject *v, const char *key, char *out, size_t size)
{
    if (PyBytes_Check(v) || PyByteArray_Check(v)) /* a path as bytes */
        v = PyUnicode_DecodeFSDefault(PyBytes_Check(v) ? PyBytes_AS_STRING(v)
                                                       : PyByteArray_AS_STRING(v));
    else if (PyUnicode_Check(v))
        Py_INCREF(v);
    else {
        PyObject *p = PyOS_FSPath(v); /* pathlib.Path */
        if (!p) {
            PyErr_Clear();
            return bad(key, "needs a string", v);
        }
        v = p;
        if (!PyUnicode_Check(v)) {
            Py_DECREF(v);
            return bad(key, "needs a string", v);
        }
    }
    if (!v)
        return -1;
    Py_ssize_t n;
    const char *t = PyUnicode_AsUTF8AndSize(v, &n);
    if (!t || (size_t)n >= size || strlen(t) != (size_t)n) {
        PyErr_Clear();
        PyErr_Format(pyrsv_ArgumentError, "%s=%R: needs a string of at most %zu bytes", key, v,
                     size - 1);
        Py_DECREF(v);
        return -1;
    }
    memcpy(out, t, (size_t)n + 1);
    Py_DECREF(v);
    return 0;
}

/* One of names[] (NULL-terminated) into *out. */
static int get_choice(PyObject *v, const char *key, const char *const *names, int *out)
{
    char text[64];
    if (get_text(v, key, text, sizeof text) == 0)
        for (int k = 0; names[k]; k++)
            if (strcmp(text, names[k]) == 0) {
                *out = k;
                return 0;
            }
    PyErr_Clear();
    char list[200] = "";
    for (int k = 0; names[k]; k++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s'%s'", k ? ", " : "",
                 names[k]);
    PyErr_Format(pyrsv_ArgumentError, "%s=%R: needs one of %s", key, v, list);
    return -1;
}

/* The transfer function's points: rows (x, r, g, b, a), x in [0, 1], channels 0-255 (as
 * color.txt and the view's "tf" write them). */
static int get_tf_points(PyObject *v, pyrsv_view *w)
{
    PyObject *a = PyArray_FROMANY(v, NPY_DOUBLE, 2, 2,
                                  NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_FORCECAST);
    if (!a || PyArray_DIM((PyArrayObject *)a, 1) != 5 || PyArray_DIM((PyArrayObject *)a, 0) < 1 ||
        PyArray_DIM((PyArrayObject *)a, 0) > RSV_TF_MAX_POINTS) {
        Py_XDECREF(a);
        PyErr_Clear();
        PyErr_Format(pyrsv_ArgumentError,
                     "tf: needs a path to a color.txt or rows (x, r, g, b, a) of numbers "
                     "(channels 0-255), 1 to %d of them",
                     RSV_TF_MAX_POINTS);
        return -1;
    }
    const double *d = PyArray_DATA((PyArrayObject *)a);
    w->tf_n = (int)PyArray_DIM((PyArrayObject *)a, 0);
    for (int k = 0; k < w->tf_n; k++) {
        w->tf_x[k] = d[5 * k];
        for (int c = 0; c < 4; c++)
            w->tf_rgba[k][c] = d[5 * k + 1 + c] / 255.0;
    }
    Py_DECREF(a);
    return 0;
}

static const char *const index_names[] = {"grid", "octree", NULL};
static const char *const device_names[] = {"auto", "cpu", "cuda", NULL};
static const char *const field_keys[] = {
    "threshold", "radius",  "interp", "aniso",         "variogram_radius", "kriging_max", "index",
    "leaf",      "threads", "median", "median_radius", "median_sigma",     NULL};
static const char *const render_keys[] = {
    "size",       "fov",         "step",       "mode",
    "skip",       "step_factor", "step_limit", "opacity_threshold",
    "background", "transparent", "device",     "eye",
    "forward",    "look_at",     "tf",         "colormap",
    "tf_range",   NULL};

static int known(const char *key, const char *const *keys)
{
    for (int k = 0; keys[k]; k++)
        if (strcmp(key, keys[k]) == 0)
            return 1;
    return 0;
}

static int one(const char *key, PyObject *v, rsv_settings *s, pyrsv_view *w)
{
    rsv_field_params *f = &s->field;
    rsv_render_params *p = &s->render;
    const double big = 1e300;
    int n;
    if (!strcmp(key, "threshold")) {
        s->threshold_set = 1;
        return get_double(v, key, -INFINITY, INFINITY, &s->load.threshold);
    }
    if (!strcmp(key, "radius")) {
        s->radius_set = 1;
        return get_double(v, key, 1e-300, big, &f->radius);
    }
    if (!strcmp(key, "interp")) {
        char name[64], why[200];
        if (get_text(v, key, name, sizeof name))
            return -1;
        if (rsv_interp_parse(f, name, why, sizeof why) != RSV_OK)
            return bad(key, why, v);
        return 0;
    }
    if (!strcmp(key, "aniso")) {
        PyObject *a = PyArray_FROMANY(v, NPY_DOUBLE, 1, 2,
                                      NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_FORCECAST);
        if (!a || PyArray_SIZE((PyArrayObject *)a) != 9) {
            Py_XDECREF(a);
            PyErr_Clear();
            return bad(key, "needs a 3x3 matrix (or 9 numbers, row-major)", v);
        }
        memcpy(f->aniso, PyArray_DATA((PyArrayObject *)a), sizeof f->aniso);
        Py_DECREF(a);
        return 0;
    }
    if (!strcmp(key, "variogram_radius"))
        return get_double(v, key, 0, big, &f->variogram_radius);
    if (!strcmp(key, "kriging_max"))
        return get_int(v, key, 1, RSV_KRIGING_MAX, &f->kriging_max);
    if (!strcmp(key, "index")) {
        if (get_choice(v, key, index_names, &n))
            return -1;
        f->index = n ? RSV_INDEX_OCTREE : RSV_INDEX_GRID;
        return 0;
    }
    if (!strcmp(key, "leaf"))
        return get_bool(v, key, &f->leaf_mode);
    if (!strcmp(key, "threads")) {
        if (get_int(v, key, 0, 4096, &n))
            return -1;
        f->threads = p->threads = n;
        return 0;
    }
    if (!strcmp(key, "median"))
        return get_bool(v, key, &s->median);
    if (!strcmp(key, "median_radius"))
        return get_double(v, key, 0, big, &s->median_radius);
    if (!strcmp(key, "median_sigma"))
        return get_double(v, key, 0, big, &s->median_sigma);
    if (!strcmp(key, "size")) {
        double wh[2];
        if (pyrsv_vec(v, 2, key, wh))
            return -1;
        if (!(wh[0] >= 1 && wh[0] <= RSV_MAX_IMAGE_SIDE && wh[1] >= 1 &&
              wh[1] <= RSV_MAX_IMAGE_SIDE && wh[0] == floor(wh[0]) && wh[1] == floor(wh[1])))
            return bad(key, "needs (width, height), whole numbers from 1 to 16384", v);
        p->width = (int)wh[0];
        p->height = (int)wh[1];
        s->resolution_set = 1;
        return 0;
    }
    if (!strcmp(key, "fov")) {
        if (get_double(v, key, -INFINITY, INFINITY, &p->fov_deg))
            return -1;
        return p->fov_deg > 0 && p->fov_deg < 180
                   ? 0
                   : bad(key, "needs a number in (0, 180) degrees", v);
    }
    if (!strcmp(key, "step"))
        return get_double(v, key, 1e-300, big, &p->step);
    if (!strcmp(key, "mode")) {
        if (get_choice(v, key, rsv_render_mode_names(), &n))
            return -1;
        p->mode = (rsv_render_mode)n;
        return 0;
    }
    if (!strcmp(key, "skip")) {
        if (get_choice(v, key, rsv_skip_method_names(), &n))
            return -1;
        p->skip = (rsv_skip_method)n;
        return 0;
    }
    if (!strcmp(key, "step_factor"))
        return get_double(v, key, 1, big, &p->step_factor);
    if (!strcmp(key, "step_limit"))
        return get_double(v, key, 1, big, &p->step_limit);
    if (!strcmp(key, "opacity_threshold"))
        return get_double(v, key, 0, 1, &p->opacity_threshold);
    if (!strcmp(key, "background")) {
        if (pyrsv_vec(v, 3, key, p->background))
            return -1;
        for (int a = 0; a < 3; a++)
            if (!(p->background[a] >= 0 && p->background[a] <= 1))
                return bad(key, "needs 3 numbers in [0, 1]", v);
        return 0;
    }
    if (!strcmp(key, "transparent"))
        return get_bool(v, key, &p->transparent);
    if (!strcmp(key, "device")) {
        if (get_choice(v, key, device_names, &n))
            return -1;
        p->device = n == 0 ? RSV_DEVICE_AUTO : n == 1 ? RSV_DEVICE_CPU : RSV_DEVICE_CUDA;
        return 0;
    }
    if (!strcmp(key, "eye")) {
        w->eye_set = 1;
        return pyrsv_vec(v, 3, key, w->eye);
    }
    if (!strcmp(key, "forward")) {
        w->forward_set = 1;
        return pyrsv_vec(v, 3, key, w->forward);
    }
    if (!strcmp(key, "look_at")) {
        w->look_at_set = 1;
        return pyrsv_vec(v, 3, key, w->look_at);
    }
    if (!strcmp(key, "tf")) {
        if (PyUnicode_Check(v) || PyBytes_Check(v) || PyObject_HasAttrString(v, "__fspath__"))
            return get_text(v, key, w->tf_path, sizeof w->tf_path);
        return get_tf_points(v, w);
    }
    if (!strcmp(key, "colormap")) {
        if (get_text(v, key, w->colormap, sizeof w->colormap))
            return -1;
        for (int k = 0; k < rsv_colormap_count(); k++)
            if (!strcmp(w->colormap, rsv_colormap_name(k)))
                return 0;
        PyErr_Format(pyrsv_ArgumentError, "colormap=%R: needs one of %s", v, rsv_colormap_names());
        return -1;
    }
    if (!strcmp(key, "tf_range")) {
        PyObject *seq = PySequence_Fast(v, "");
        const Py_ssize_t m = seq ? PySequence_Fast_GET_SIZE(seq) : 0;
        Py_XDECREF(seq);
        PyErr_Clear();
        w->tf_range[2] = 1;
        if ((m != 2 && m != 3) || pyrsv_vec(v, (int)m, key, w->tf_range)) {
            PyErr_Clear();
            return bad(key, "needs (low, high) or (low, high, steps), in counts", v);
        }
        if (!(w->tf_range[0] >= 0 && w->tf_range[0] < w->tf_range[1] && isfinite(w->tf_range[1])))
            return bad(key, "needs 0 <= low < high, finite (counts)", v);
        if (!(w->tf_range[2] >= 1 && w->tf_range[2] <= 1e6))
            return bad(key, "steps must be 1 to 1e6", v);
        w->tf_range_set = 1;
        return 0;
    }
    PyErr_Format(pyrsv_ArgumentError, "unknown setting '%s'", key);
    return -1;
}

PyObject *pyrsv_setting_names(int render)
{
    PyObject *t = PyList_New(0);
    for (int pass = 0; t && pass < 1 + (render != 0); pass++)
        for (const char *const *k = pass ? render_keys : field_keys; *k; k++) {
            PyObject *name = PyUnicode_FromString(*k);
            if (!name || PyList_Append(t, name) < 0) {
                Py_XDECREF(name);
                Py_DECREF(t);
                return NULL;
            }
            Py_DECREF(name);
        }
    return t;
}

int pyrsv_settings_from_dict(PyObject *kw, int render, rsv_settings *s, pyrsv_view *w)
{
    rsv_settings_init(s);
    memset(w, 0, sizeof *w);
    if (!kw)
        return 0;
    if (!PyDict_Check(kw)) {
        PyErr_SetString(PyExc_TypeError, "settings: needs a dict");
        return -1;
    }
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (PyDict_Next(kw, &pos, &key, &value)) {
        const char *k = PyUnicode_Check(key) ? PyUnicode_AsUTF8(key) : NULL;
        if (!k) {
            PyErr_Clear();
            PyErr_Format(pyrsv_ArgumentError, "setting %R: names are strings", key);
            return -1;
        }
        if (value == Py_None)
            continue; /* not given */
        if (!render && known(k, render_keys)) {
            PyErr_Format(pyrsv_ArgumentError,
                         "'%s' is a render setting: a field (probe, slice) does not take it", k);
            return -1;
        }
        if (!known(k, field_keys) && !known(k, render_keys)) {
            PyErr_Format(pyrsv_ArgumentError, "unknown setting '%s' (known: %s)", k,
                         render ? "those of docs/python.md"
                                : "the field settings of docs/python.md");
            return -1;
        }
        if (one(k, value, s, w))
            return -1;
    }
    if (w->forward_set && w->look_at_set) {
        PyErr_SetString(pyrsv_ArgumentError,
                        "forward= and look_at= both set the view direction: give one");
        return -1;
    }
    if ((w->tf_path[0] || w->tf_n) && (w->colormap[0] || w->tf_range_set)) {
        PyErr_SetString(pyrsv_ArgumentError,
                        "tf= and colormap=/tf_range= both set the transfer function: give one");
        return -1;
    }
    return 0;
}
