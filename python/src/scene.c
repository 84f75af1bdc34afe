/* scene.c — rsv._rsv.Scene: what rsv render does with a dataset and its settings, for Python
 * (behind rsv.Field and rsv.Renderer): the settings not given chosen from the data
 * (rsv_settings_choose, rsv_suggestion_tf_range, rsv_camera_resolve), the threshold and the
 * median filter on a copy (the caller's samples never change), the field, and for renders the
 * transfer function, the renderer and its view note (rsv_renderer_note_inputs): the very
 * image and PNG of the CLI. Renders run in a thread of their own while the calling thread
 * waits without the GIL, reports progress and turns Ctrl-C into rsv_renderer_cancel. */
#include <math.h>
#include <pthread.h>
#include <string.h>
#include <time.h>

#include "pyrsv.h"

#define DEFAULT_COLORMAP "viridis"
#define POLL_NS 20000000L /* the waiting thread looks at progress and signals every 20 ms */

typedef struct scene {
    PyObject_HEAD rsv_field *field;
    rsv_tf *tf;
    rsv_renderer *renderer; /* NULL for a field only */
    rsv_settings s;
    double lo[3], hi[3]; /* the box the default camera frames (the signal's, or the data's) */
    double data_lo[3], data_hi[3]; /* the bounds of the samples the field holds */
    PyObject *chosen;              /* dict: what was chosen from the data */
    PyThread_type_lock lock;
} scene;

static void scene_dealloc(scene *c)
{
    rsv_renderer_free(c->renderer);
    rsv_tf_free(c->tf);
    rsv_field_free(c->field);
    Py_XDECREF(c->chosen);
    if (c->lock)
        PyThread_free_lock(c->lock);
    Py_TYPE(c)->tp_free((PyObject *)c);
}

static int put(PyObject *d, const char *key, PyObject *v)
{
    const int rc = v ? PyDict_SetItemString(d, key, v) : -1;
    Py_XDECREF(v);
    return rc;
}

/* 1 if the threshold t drops some of the samples ds, filtered at `at` so far. */
static int drops(const rsv_dataset *ds, double at, double t)
{
    double imin, imax;
    rsv_dataset_intensity_range(ds, &imin, &imax);
    return t > at && t > imin;
}

/* A copy of the samples of src with I >= t, median filtered when `median` (the settings'
 * radius and sigma): NULL with an exception set. */
static rsv_dataset *thinned(const rsv_dataset *src, double t, int median, const rsv_settings *s)
{
    rsv_dataset *ds = rsv_dataset_create(NULL);
    if (!ds) {
        PyErr_NoMemory();
        return NULL;
    }
    PyThreadState *ts = PyEval_SaveThread();
    rsv_status st = rsv_dataset_copy(ds, src, t);
    if (st == RSV_OK && median)
        st = rsv_dataset_median_filter(ds,
                                       s->median_radius > 0 ? s->median_radius : s->field.radius,
                                       s->median_sigma, s->field.threads);
    if (st == RSV_OK && rsv_dataset_count(ds) == 0)
        st = RSV_ERR_EMPTY;
    PyEval_RestoreThread(ts);
    if (st != RSV_OK) {
        pyrsv_raise(st, st == RSV_ERR_EMPTY && median ? "the median filter removed every sample"
                                                      : rsv_dataset_error(ds));
        rsv_dataset_free(ds);
        return NULL;
    }
    return ds;
}

/* The transfer function as rsv render makes it: a color.txt, points, or a colormap over the
 * range given or chosen from the analysis g (may be NULL). */
static int make_tf(scene *c, const pyrsv_view *v, const rsv_dataset *ds, const rsv_suggestion *g,
                   char colormap[32], double range[3])
{
    c->tf = rsv_tf_create();
    if (!c->tf) {
        PyErr_NoMemory();
        return -1;
    }
    colormap[0] = 0;
    rsv_status st = RSV_OK;
    if (v->tf_path[0])
        st = rsv_tf_load(c->tf, v->tf_path, c->s.color_bands);
    else if (v->tf_n)
        st = rsv_tf_set_points(c->tf, v->tf_n, v->tf_x, (const double(*)[4])v->tf_rgba);
    else if (v->colormap[0])
        st = rsv_tf_set_colormap(c->tf, v->colormap);
    if (st != RSV_OK) {
        pyrsv_raise(st, rsv_tf_error(c->tf));
        return -1;
    }
    if (v->tf_path[0] || v->tf_n || (!v->tf_range_set && !g))
        return 0;
    if (v->tf_range_set)
        memcpy(range, v->tf_range, 3 * sizeof *range);
    else
        rsv_suggestion_tf_range(g, c->s.threshold_set ? c->s.load.threshold : 0,
                                rsv_render_step(c->s.render.step, c->s.field.radius), range);
    double imin, imax;
    rsv_dataset_intensity_range(ds, &imin, &imax);
    const char *name = v->colormap[0] ? v->colormap : DEFAULT_COLORMAP;
    st = rsv_tf_set_colormap_counts(c->tf, name, range[0], range[1], range[2], imax);
    if (st == RSV_ERR_EMPTY && !v->tf_range_set)
        return 0; /* nothing stands above the background: the colormap as it is */
    if (st != RSV_OK) {
        PyErr_Format(st == RSV_ERR_EMPTY ? pyrsv_ArgumentError : pyrsv_Error, "tf_range: %s",
                     rsv_tf_error(c->tf));
        return -1;
    }
    snprintf(colormap, 32, "%s", name);
    if (!v->tf_range_set &&
        put(c->chosen, "tf_range", Py_BuildValue("(ddd)", range[0], range[1], range[2])) < 0)
        return -1;
    return 0;
}

/* The camera as rsv render resolves it, then the renderer set up with its view note. */
static int make_renderer(scene *c, const pyrsv_view *v, const rsv_dataset *ds,
                         const rsv_suggestion *g)
{
    char colormap[32];
    double range[3] = {0, 0, 0};
    if (make_tf(c, v, ds, g, colormap, range) < 0)
        return -1;
    rsv_render_params *p = &c->s.render;
    if (v->eye_set || v->forward_set || v->look_at_set || g) {
        char why[300];
        if (rsv_camera_resolve(c->lo, c->hi, p->fov_deg, p->width, p->height,
                               v->eye_set ? v->eye : NULL, v->forward_set ? v->forward : NULL,
                               v->look_at_set ? v->look_at : NULL, p->eye, p->forward, why,
                               sizeof why) != RSV_OK) {
            pyrsv_raise(RSV_ERR_ARGUMENT, why);
            return -1;
        }
        p->camera_set = 1;
        if (!v->eye_set && !v->forward_set && !v->look_at_set &&
            (put(c->chosen, "eye", Py_BuildValue("(ddd)", p->eye[0], p->eye[1], p->eye[2])) < 0 ||
             put(c->chosen, "look_at",
                 Py_BuildValue("(ddd)", 0.5 * (c->lo[0] + c->hi[0]), 0.5 * (c->lo[1] + c->hi[1]),
                               0.5 * (c->lo[2] + c->hi[2]))) < 0))
            return -1;
    }
    c->renderer = rsv_renderer_create();
    if (!c->renderer) {
        PyErr_NoMemory();
        return -1;
    }
    PyThreadState *ts = PyEval_SaveThread();
    rsv_status st = rsv_renderer_setup(c->renderer, c->field, c->tf, p);
    if (st == RSV_OK)
        st = rsv_renderer_note_inputs(c->renderer, ds, &c->s, colormap[0] ? colormap : NULL, range);
    PyEval_RestoreThread(ts);
    if (st != RSV_OK) {
        pyrsv_raise(st, rsv_renderer_error(c->renderer));
        return -1;
    }
    return 0;
}

/* Scene(dataset, settings, render): the field (and, render true, the renderer) of rsv render. */
static int scene_init(scene *c, PyObject *args, PyObject *kw)
{
    static char *names[] = {"dataset", "settings", "render", NULL};
    pyrsv_samples *src;
    PyObject *dict;
    int render = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O!O|p", names, &pyrsv_SamplesType, &src, &dict,
                                     &render))
        return -1;
    if (c->field) {
        pyrsv_raise(RSV_ERR_ARGUMENT, "Scene: already initialised");
        return -1;
    }
    pyrsv_view v;
    if (!src->ds || pyrsv_settings_from_dict(dict, render, &c->s, &v) < 0)
        return -1;
    c->lock = PyThread_allocate_lock();
    c->chosen = PyDict_New();
    c->field = rsv_field_create();
    if (!c->lock || !c->chosen || !c->field) {
        PyErr_NoMemory();
        return -1;
    }
    if (!c->s.threshold_set && src->threshold_given) { /* as `rsv render --threshold T` */
        c->s.load.threshold = src->threshold;
        c->s.threshold_set = 1;
    } else if (!c->s.threshold_set) {
        c->s.load.threshold = src->threshold;
    }
    rsv_field_params early = c->s.field; /* checked before any work, as the CLI does */
    if (!c->s.radius_set)
        early.radius = 1;
    char why[400];
    if (rsv_field_params_check(&early, why, sizeof why) != RSV_OK) {
        pyrsv_raise(RSV_ERR_ARGUMENT, why);
        return -1;
    }
    if (rsv_dataset_count(src->ds) == 0) {
        pyrsv_raise(RSV_ERR_EMPTY, "no samples");
        return -1;
    }
    /* the samples as `rsv render --threshold T` reads them: those below the threshold given
     * are gone before the analysis */
    pyrsv_lock(src->lock);
    rsv_dataset *base = src->ds, *ds = NULL;
    double base_threshold = src->threshold;
    int rc = -1;
    if (c->s.threshold_set && drops(src->ds, src->threshold, c->s.load.threshold)) {
        base = thinned(src->ds, c->s.load.threshold, 0, &c->s);
        base_threshold = c->s.load.threshold;
    }
    rsv_suggestion sug;
    const rsv_suggestion *g = NULL;
    if (base && (render || !c->s.threshold_set || !c->s.radius_set)) {
        if (c->s.radius_set && rsv_dataset_count(base) >= 2) {
            /* as the CLI analyses with a radius given: no spacing, the rest with that radius */
            PyThreadState *ts = PyEval_SaveThread();
            g = rsv_dataset_suggest_parts(base, c->s.field.threads,
                                          RSV_SUGGEST_FEATURES | RSV_SUGGEST_BOUNDS,
                                          c->s.field.radius, &sug) == RSV_OK
                    ? &sug
                    : NULL;
            PyEval_RestoreThread(ts);
        } else if (base == src->ds) {
            g = pyrsv_samples_suggestion(src);
            if (g)
                sug = *g; /* the samples' own may be recomputed by another thread later */
        } else if (rsv_dataset_count(base) >= 2) {
            PyThreadState *ts = PyEval_SaveThread();
            g = rsv_dataset_suggest(base, c->s.field.threads, &sug) == RSV_OK ? &sug : NULL;
            PyEval_RestoreThread(ts);
        }
    }
    unsigned chosen = 0;
    if (!base)
        ; /* the exception is set */
    else if (rsv_settings_choose(&c->s, g ? &sug : NULL, &chosen, why, sizeof why) != RSV_OK)
        PyErr_Format(pyrsv_ArgumentError, "%s, %zu sample(s): give radius=", why,
                     rsv_dataset_count(base));
    else if ((chosen & RSV_CHOSE_THRESHOLD) &&
             put(c->chosen, "threshold", PyFloat_FromDouble(c->s.load.threshold)) < 0)
        ;
    else if ((chosen & RSV_CHOSE_RADIUS) &&
             put(c->chosen, "radius", PyFloat_FromDouble(c->s.field.radius)) < 0)
        ;
    else if ((ds = c->s.median || drops(base, base_threshold, c->s.load.threshold)
                       ? thinned(base, c->s.load.threshold, c->s.median, &c->s)
                       : base) != NULL) {
        PyThreadState *ts = PyEval_SaveThread();
        const rsv_status st = rsv_field_build(c->field, ds, &c->s.field);
        PyEval_RestoreThread(ts);
        rsv_dataset_bounds(ds, c->data_lo, c->data_hi);
        if (g) {
            memcpy(c->lo, sug.lo, sizeof c->lo);
            memcpy(c->hi, sug.hi, sizeof c->hi);
        } else {
            rsv_dataset_bounds(ds, c->lo, c->hi);
        }
        if (st != RSV_OK)
            pyrsv_raise(st, rsv_field_error(c->field));
        else
            rc = render ? make_renderer(c, &v, ds, g ? &sug : NULL) : 0;
    }
    PyThread_release_lock(src->lock);
    if (ds != base && ds != src->ds)
        rsv_dataset_free(ds);
    if (base != src->ds)
        rsv_dataset_free(base);
    return rc;
}

static int ready(scene *c, int render)
{
    if (c->field && (!render || c->renderer))
        return 1;
    pyrsv_raise(RSV_ERR_ARGUMENT,
                render ? "Scene: no renderer (a field only)" : "Scene: not initialised");
    return 0;
}

/* probe(points) -> (values, neighbours): points an (N, 3) float64 C-contiguous array. */
static PyObject *scene_probe(scene *c, PyObject *args)
{
    PyArrayObject *pts;
    if (!ready(c, 0) || !PyArg_ParseTuple(args, "O!", &PyArray_Type, &pts))
        return NULL;
    if (PyArray_TYPE(pts) != NPY_DOUBLE || PyArray_NDIM(pts) != 2 || PyArray_DIM(pts, 1) != 3 ||
        !PyArray_IS_C_CONTIGUOUS(pts))
        return pyrsv_raise(RSV_ERR_ARGUMENT, "points: needs an (N, 3) float64 C-contiguous array");
    npy_intp n = PyArray_DIM(pts, 0);
    PyArrayObject *val = (PyArrayObject *)PyArray_SimpleNew(1, &n, NPY_DOUBLE);
    PyArrayObject *nb = (PyArrayObject *)PyArray_SimpleNew(1, &n, NPY_UINT32);
    if (!val || !nb) {
        Py_XDECREF(val);
        Py_XDECREF(nb);
        return NULL;
    }
    pyrsv_lock(c->lock);
    PyThreadState *ts = PyEval_SaveThread();
    const rsv_status st = n ? rsv_field_probe(c->field, (size_t)n, PyArray_DATA(pts),
                                              PyArray_DATA(val), PyArray_DATA(nb))
                            : RSV_OK;
    PyEval_RestoreThread(ts);
    PyThread_release_lock(c->lock);
    if (st != RSV_OK) {
        Py_DECREF(val);
        Py_DECREF(nb);
        return pyrsv_raise(st, rsv_field_error(c->field));
    }
    return Py_BuildValue("(NN)", val, nb);
}

/* A UB matrix (None: none, *hkl 0; else 9 numbers, *hkl 1, checked by the caller's params
 * check). -1 with the error set. */
static int lattice(PyObject *ub, int *hkl, double m[9])
{
    *hkl = 0;
    if (ub == Py_None)
        return 0;
    PyObject *a = PyArray_FROMANY(ub, NPY_DOUBLE, 1, 2,
                                  NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_FORCECAST);
    if (!a || PyArray_SIZE((PyArrayObject *)a) != 9) {
        Py_XDECREF(a);
        PyErr_Clear();
        return pyrsv_raise(RSV_ERR_ARGUMENT, "ub: needs a 3x3 matrix"), -1;
    }
    memcpy(m, PyArray_DATA((PyArrayObject *)a), 9 * sizeof *m);
    Py_DECREF(a);
    *hkl = 1;
    return 0;
}

/* slice(origin, u, v, width, height, ub) -> (values, neighbours), each height x width: point
 * (i, j) at origin + i u / W + j v / H in [j, i] (in h, k, l when ub is not None). */
static PyObject *scene_slice(scene *c, PyObject *args)
{
    PyObject *o[3], *ub;
    rsv_slice_params sp;
    rsv_slice_params_init(&sp);
    if (!ready(c, 0) ||
        !PyArg_ParseTuple(args, "OOOiiO", &o[0], &o[1], &o[2], &sp.width, &sp.height, &ub) ||
        pyrsv_vec(o[0], 3, "origin", sp.origin) < 0 || pyrsv_vec(o[1], 3, "u", sp.u) < 0 ||
        pyrsv_vec(o[2], 3, "v", sp.v) < 0 || lattice(ub, &sp.hkl, sp.ub) < 0)
        return NULL;
    char why[300];
    if (rsv_slice_params_check(&sp, why, sizeof why) != RSV_OK)
        return pyrsv_raise(RSV_ERR_ARGUMENT, why);
    npy_intp dims[2] = {sp.height, sp.width};
    PyArrayObject *val = (PyArrayObject *)PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    PyArrayObject *nb = (PyArrayObject *)PyArray_SimpleNew(2, dims, NPY_UINT32);
    if (!val || !nb) {
        Py_XDECREF(val);
        Py_XDECREF(nb);
        return NULL;
    }
    pyrsv_lock(c->lock);
    PyThreadState *ts = PyEval_SaveThread();
    const rsv_status st = rsv_field_slice(c->field, &sp, PyArray_DATA(val), PyArray_DATA(nb));
    PyEval_RestoreThread(ts);
    PyThread_release_lock(c->lock);
    if (st != RSV_OK) {
        Py_DECREF(val);
        Py_DECREF(nb);
        return pyrsv_raise(st, rsv_field_error(c->field));
    }
    return Py_BuildValue("(NN)", val, nb);
}

/* The grid of bounds (None: the samples'), shape or voxel (one of them None). */
static int grid_params(scene *c, PyObject *bounds, PyObject *shape, PyObject *voxel, int force,
                       PyObject *ub, rsv_grid_params *gp)
{
    rsv_grid_params_init(gp);
    gp->force = force;
    if (lattice(ub, &gp->hkl, gp->ub) < 0)
        return -1;
    double b[6], v[3];
    if (bounds != Py_None) {
        if (pyrsv_vec(bounds, 6, "bounds", b) < 0)
            return -1;
        memcpy(gp->lo, b, sizeof gp->lo);
        memcpy(gp->hi, b + 3, sizeof gp->hi);
    } else {
        char why[200];
        if (gp->hkl && rsv_ub_check(gp->ub, why, sizeof why) != RSV_OK)
            return pyrsv_raise(RSV_ERR_ARGUMENT, why), -1;
        rsv_grid_params_fit(gp, c->data_lo, c->data_hi, c->s.field.radius);
    }
    char why[300];
    if (shape != Py_None) {
        if (pyrsv_vec(shape, 3, "shape", v) < 0)
            return -1;
        for (int a = 0; a < 3; a++) {
            if (!(v[a] >= 1 && v[a] <= 9e15) || v[a] != floor(v[a])) {
                PyErr_Format(pyrsv_ArgumentError, "shape=%R: needs 3 whole numbers >= 1", shape);
                return -1;
            }
            gp->shape[a] = (int64_t)v[a];
        }
    } else if (pyrsv_vec(voxel, 3, "voxel", v) < 0 ||
               rsv_grid_params_from_voxel(gp, v, why, sizeof why) != RSV_OK) {
        if (!PyErr_Occurred())
            pyrsv_raise(RSV_ERR_ARGUMENT, why);
        return -1;
    }
    if (rsv_grid_params_check(gp, why, sizeof why) != RSV_OK) {
        pyrsv_raise(RSV_ERR_ARGUMENT, why);
        return -1;
    }
    return 0;
}

/* grid(bounds, shape, voxel, force, path, format, note, ub) -> (values, lo, hi, shape): the
 * values (NX, NY, NZ) float32 when path is None, else None with the file written. */
static PyObject *scene_grid(scene *c, PyObject *args)
{
    PyObject *bounds, *shape, *voxel, *path_o, *ub;
    int force, format;
    const char *note;
    if (!ready(c, 0) || !PyArg_ParseTuple(args, "OOOpOizO", &bounds, &shape, &voxel, &force,
                                          &path_o, &format, &note, &ub))
        return NULL;
    rsv_grid_params gp;
    if (grid_params(c, bounds, shape, voxel, force, ub, &gp) < 0)
        return NULL;
    PyObject *path = NULL;
    if (path_o != Py_None && !PyUnicode_FSConverter(path_o, &path))
        return NULL;
    PyArrayObject *vals = NULL;
    if (!path) {
        npy_intp dims[3] = {(npy_intp)gp.shape[0], (npy_intp)gp.shape[1], (npy_intp)gp.shape[2]};
        vals = (PyArrayObject *)PyArray_SimpleNew(3, dims, NPY_FLOAT32);
        if (!vals)
            return NULL;
    }
    pyrsv_lock(c->lock);
    PyThreadState *ts = PyEval_SaveThread();
    const rsv_status st = path ? rsv_field_grid_write(c->field, &gp, (rsv_grid_format)format,
                                                      PyBytes_AS_STRING(path), note, NULL, NULL)
                               : rsv_field_grid(c->field, &gp, PyArray_DATA(vals), NULL, NULL);
    PyEval_RestoreThread(ts);
    PyThread_release_lock(c->lock);
    Py_XDECREF(path);
    if (st != RSV_OK) {
        Py_XDECREF(vals);
        return pyrsv_raise(st, rsv_field_error(c->field));
    }
    return Py_BuildValue("(N(ddd)(ddd)(LLL))", vals ? (PyObject *)vals : Py_NewRef(Py_None),
                         gp.lo[0], gp.lo[1], gp.lo[2], gp.hi[0], gp.hi[1], gp.hi[2],
                         (long long)gp.shape[0], (long long)gp.shape[1], (long long)gp.shape[2]);
}

/* ---- a render in its own thread --------------------------------------------------------- */

typedef struct job {
    rsv_renderer *r;
    uint8_t *rgba;
    rsv_render_stats st;
    rsv_status status;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int done;
    double fraction;
} job;

static int on_progress(void *user, double fraction)
{
    job *j = user;
    pthread_mutex_lock(&j->mu);
    j->fraction = fraction;
    pthread_mutex_unlock(&j->mu);
    return 0;
}

static void *run_job(void *user)
{
    job *j = user;
    const rsv_status st = rsv_renderer_render(j->r, j->rgba, &j->st, on_progress, j);
    pthread_mutex_lock(&j->mu);
    j->status = st;
    j->done = 1;
    pthread_cond_signal(&j->cv);
    pthread_mutex_unlock(&j->mu);
    return NULL;
}

/* Waits for the job without the GIL, taking it every POLL_NS to run Python's signal handlers
 * (Ctrl-C: KeyboardInterrupt) and the progress callable; either raising cancels the render.
 * Returns 0, or -1 with the exception set (the render has stopped either way). */
static int wait_job(job *j, PyObject *progress)
{
    int failed = 0;
    double shown = -1;
    PyThreadState *ts = PyEval_SaveThread();
    pthread_mutex_lock(&j->mu);
    while (!j->done) {
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_nsec += POLL_NS;
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec++;
            until.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&j->cv, &j->mu, &until);
        if (j->done || failed)
            continue;
        const double f = j->fraction;
        pthread_mutex_unlock(&j->mu);
        PyEval_RestoreThread(ts);
        int bad = PyErr_CheckSignals() < 0;
        if (!bad && progress && f != shown) {
            PyObject *r = PyObject_CallFunction(progress, "d", f);
            bad = r == NULL;
            Py_XDECREF(r);
            shown = f;
        }
        ts = PyEval_SaveThread();
        if (bad) {
            failed = 1;
            rsv_renderer_cancel(j->r);
        }
        pthread_mutex_lock(&j->mu);
    }
    pthread_mutex_unlock(&j->mu);
    PyEval_RestoreThread(ts);
    if (!failed && progress && j->status == RSV_OK) {
        PyObject *r = PyObject_CallFunction(progress, "d", 1.0);
        failed = r == NULL;
        Py_XDECREF(r);
    }
    return failed ? -1 : 0;
}

static PyObject *stats_dict(const rsv_render_stats *s)
{
    return Py_BuildValue("{s:d,s:K,s:K,s:K,s:K,s:K,s:K,s:K,s:d}", "seconds", s->seconds, "rays",
                         (unsigned long long)s->rays, "estimates", (unsigned long long)s->estimates,
                         "skipped", (unsigned long long)s->skipped, "terminated",
                         (unsigned long long)s->terminated, "fallbacks",
                         (unsigned long long)s->fallbacks, "candidates",
                         (unsigned long long)s->candidates, "neighbours",
                         (unsigned long long)s->neighbours, "device_seconds", s->device_seconds);
}

/* render(eye, forward, look_at, fov, progress) -> (rgba, view, stats): the camera changed where
 * given (the others resolved as at set-up), then an H x W x 4 uint8 image. */
static PyObject *scene_render(scene *c, PyObject *args, PyObject *kw)
{
    static char *names[] = {"eye", "forward", "look_at", "fov", "progress", NULL};
    PyObject *eo = Py_None, *fo = Py_None, *lo = Py_None, *fovo = Py_None, *progress = Py_None;
    if (!ready(c, 1) ||
        !PyArg_ParseTupleAndKeywords(args, kw, "|OOOOO", names, &eo, &fo, &lo, &fovo, &progress))
        return NULL;
    double e[3], f[3], l[3], fov;
    double cur_eye[3], cur_fwd[3], cur_fov;
    rsv_renderer_camera(c->renderer, cur_eye, cur_fwd, &cur_fov);
    fov = cur_fov;
    if ((eo != Py_None && pyrsv_vec(eo, 3, "eye", e) < 0) ||
        (fo != Py_None && pyrsv_vec(fo, 3, "forward", f) < 0) ||
        (lo != Py_None && pyrsv_vec(lo, 3, "look_at", l) < 0))
        return NULL;
    if (fovo != Py_None) {
        fov = PyFloat_AsDouble(fovo);
        if (fov == -1.0 && PyErr_Occurred())
            return NULL;
    }
    if (progress != Py_None && !PyCallable_Check(progress)) {
        PyErr_SetString(PyExc_TypeError, "progress: needs a callable(fraction) or None");
        return NULL;
    }
    const rsv_render_params *p = &c->s.render;
    npy_intp dims[3] = {p->height, p->width, 4};
    PyArrayObject *img = (PyArrayObject *)PyArray_SimpleNew(3, dims, NPY_UINT8);
    if (!img)
        return NULL;
    pyrsv_lock(c->lock);
    rsv_status st = RSV_OK;
    char why[300] = "";
    if (eo != Py_None || fo != Py_None || lo != Py_None || fovo != Py_None) {
        double ne[3], nf[3];
        st = rsv_camera_resolve(c->lo, c->hi, fov, p->width, p->height, eo != Py_None ? e : NULL,
                                fo != Py_None ? f : NULL, lo != Py_None ? l : NULL, ne, nf, why,
                                sizeof why);
        if (st == RSV_OK && eo == Py_None && fo == Py_None && lo == Py_None) {
            memcpy(ne, cur_eye, sizeof ne); /* the field of view alone: the camera stays */
            memcpy(nf, cur_fwd, sizeof nf);
        }
        if (st == RSV_OK && rsv_renderer_set_camera(c->renderer, ne, nf, fov) != RSV_OK) {
            st = RSV_ERR_ARGUMENT;
            snprintf(why, sizeof why, "%s", rsv_renderer_error(c->renderer));
        }
    }
    job j = {.r = c->renderer, .rgba = PyArray_DATA(img)};
    int rc = 0;
    if (st == RSV_OK) {
        pthread_mutex_init(&j.mu, NULL);
        pthread_cond_init(&j.cv, NULL);
        pthread_t t;
        if (pthread_create(&t, NULL, run_job, &j) != 0) {
            st = RSV_ERR_NOMEM;
            snprintf(why, sizeof why, "cannot start the render's thread");
        } else {
            rc = wait_job(&j, progress == Py_None ? NULL : progress);
            PyThreadState *ts = PyEval_SaveThread();
            pthread_join(t, NULL);
            PyEval_RestoreThread(ts);
            st = j.status;
            if (st != RSV_OK)
                snprintf(why, sizeof why, "%s", rsv_renderer_error(c->renderer));
        }
        pthread_cond_destroy(&j.cv);
        pthread_mutex_destroy(&j.mu);
    }
    char *view = st == RSV_OK && rc == 0 ? rsv_renderer_view(c->renderer) : NULL;
    PyThread_release_lock(c->lock);
    if (rc < 0 || st != RSV_OK) {
        Py_DECREF(img);
        free(view);
        return rc < 0 ? NULL : pyrsv_raise(st, why);
    }
    PyObject *out = Py_BuildValue("(NsN)", img, view ? view : "{}", stats_dict(&j.st));
    free(view);
    return out;
}

static PyObject *scene_camera(scene *c, PyObject *args)
{
    (void)args;
    if (!ready(c, 1))
        return NULL;
    double e[3], f[3], fov;
    rsv_renderer_camera(c->renderer, e, f, &fov);
    return Py_BuildValue("{s:(ddd),s:(ddd),s:d}", "eye", e[0], e[1], e[2], "forward", f[0], f[1],
                         f[2], "fov", fov);
}

static PyObject *scene_view(scene *c, PyObject *args)
{
    (void)args;
    if (!ready(c, 1))
        return NULL;
    char *view = rsv_renderer_view(c->renderer);
    if (!view)
        return PyErr_NoMemory();
    PyObject *out = PyUnicode_FromString(view);
    free(view);
    return out;
}

static PyObject *scene_describe(scene *c, PyObject *args)
{
    (void)args;
    if (!ready(c, 0))
        return NULL;
    char text[400];
    rsv_field_describe(c->field, text, sizeof text);
    rsv_field_stats fs;
    rsv_field_stats_get(c->field, &fs);
    return Py_BuildValue("{s:s,s:d,s:d,s:n,s:n,s:d,s:n}", "description", text, "radius",
                         c->s.field.radius, "threshold", c->s.load.threshold, "samples",
                         (Py_ssize_t)fs.samples, "memory", (Py_ssize_t)fs.memory, "build_seconds",
                         fs.build_seconds, "cells", (Py_ssize_t)fs.cells);
}

static PyObject *scene_chosen(scene *c, void *unused)
{
    (void)unused;
    if (!ready(c, 0))
        return NULL;
    return PyDict_Copy(c->chosen);
}

static PyObject *scene_device(scene *c, void *unused)
{
    (void)unused;
    if (!ready(c, 1))
        return NULL;
    rsv_device_info d;
    rsv_renderer_device_info(c->renderer, &d);
    return Py_BuildValue("{s:s,s:s,s:s}", "device", d.device == RSV_DEVICE_CUDA ? "cuda" : "cpu",
                         "name", d.name, "note", d.note);
}

static PyMethodDef scene_methods[] = {
    {"probe", (PyCFunction)scene_probe, METH_VARARGS, "probe(points) -> (values, neighbours)."},
    {"slice", (PyCFunction)scene_slice, METH_VARARGS, "slice(origin, u, v, w, h)."},
    {"grid", (PyCFunction)scene_grid, METH_VARARGS,
     "grid(bounds, shape, voxel, force, path, format, note, ub)."},
    {"render", (PyCFunction)(void (*)(void))scene_render, METH_VARARGS | METH_KEYWORDS,
     "render(eye, forward, look_at, fov, progress) -> (rgba, view, stats)."},
    {"camera", (PyCFunction)scene_camera, METH_NOARGS, "The camera in use."},
    {"view", (PyCFunction)scene_view, METH_NOARGS, "The view JSON of the next image."},
    {"describe", (PyCFunction)scene_describe, METH_NOARGS, "The field's settings and index."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef scene_getset[] = {{"chosen", (getter)scene_chosen, NULL,
                                      "What was chosen from the data.", NULL},
                                     {"device", (getter)scene_device, NULL,
                                      "Where the rays are cast.", NULL},
                                     {NULL, NULL, NULL, NULL, NULL}};

PyTypeObject pyrsv_SceneType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "rsv._rsv.Scene",
    .tp_basicsize = sizeof(scene),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "The field (and renderer) rsv render makes of a dataset. Use rsv.Field and "
              "rsv.Renderer.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)scene_init,
    .tp_dealloc = (destructor)scene_dealloc,
    .tp_methods = scene_methods,
    .tp_getset = scene_getset,
};
