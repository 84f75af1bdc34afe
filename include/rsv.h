/*
 * rsv.h — the public API of RSV, direct volume rendering of reciprocal space maps.
 *
 * This header is the whole public interface of librsv; the `rsv` command-line tool uses
 * nothing else. Conventions (see shared docs/conventions.md for the science):
 *   - Every call that can fail returns an rsv_status; RSV_OK is 0. The numeric values of
 *     rsv_status never change. rsv_status_string() gives a static name; each handle keeps
 *     the detail of its last failure (file, dataset, line, value), read with *_error().
 *   - Handles are opaque, made by *_create() and released by *_free(); free accepts NULL.
 *   - Settings come in plain structs filled with defaults by *_init().
 *   - Thread safety: a handle may be used by one thread at a time; different handles are
 *     independent. Read-only accessors of a loaded dataset may be called from any number of
 *     threads at once.
 */
#ifndef RSV_H
#define RSV_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RSV_VERSION_MAJOR 0
#define RSV_VERSION_MINOR 3
#define RSV_VERSION_PATCH 0
#define RSV_VERSION_NUMBER (RSV_VERSION_MAJOR * 10000 + RSV_VERSION_MINOR * 100 + RSV_VERSION_PATCH)
#define RSV_VERSION_STRING "0.3.0"

#if defined(RSV_BUILDING_LIBRARY) && defined(__GNUC__)
#define RSV_API __attribute__((visibility("default")))
#else
#define RSV_API
#endif

/* ---------------------------------------------------------------------------------------
 * Status codes and version
 * ------------------------------------------------------------------------------------- */

typedef enum rsv_status {
    RSV_OK = 0,
    RSV_ERR_ARGUMENT = 1,    /* an argument or setting is out of range or malformed */
    RSV_ERR_NOMEM = 2,       /* an allocation failed */
    RSV_ERR_IO = 3,          /* a file could not be opened, read or written */
    RSV_ERR_FORMAT = 4,      /* a file's content is not what RSV can read */
    RSV_ERR_EMPTY = 5,       /* no samples (e.g. none left after filtering) */
    RSV_ERR_UNSUPPORTED = 6, /* a valid request this build cannot serve */
    RSV_ERR_CANCELLED = 7,   /* stopped by the caller */
    RSV_ERR_INTERNAL = 8,    /* a bug in RSV: please report it */
    RSV_ERR_DEVICE = 9       /* the GPU failed (a CUDA call returned an error) */
} rsv_status;

/* A static, human-readable name for a status ("invalid argument", ...). Never NULL. */
RSV_API const char *rsv_status_string(rsv_status status);

/* The library's version at run time, e.g. "0.1.0"; compare with RSV_VERSION_STRING. */
RSV_API const char *rsv_version_string(void);
/* RSV_VERSION_NUMBER of the library at run time. */
RSV_API unsigned rsv_version_number(void);

/* ---------------------------------------------------------------------------------------
 * Dataset: the kept samples (Qx, Qy, Qz, I)
 *
 * Storage is structure-of-arrays: float32 coordinates relative to a double origin (so
 * |Q| ~ 5 1/A keeps ~1e-7 1/A absolute precision), float32 intensity: 16 bytes a sample.
 * Frame indices, when the input has them, are kept as runs (frame, first sample), which
 * costs nothing per sample for files written frame after frame.
 * ------------------------------------------------------------------------------------- */

typedef struct rsv_dataset rsv_dataset;

typedef enum rsv_q_units {
    RSV_UNITS_FILE = 0,     /* as the input says (1/angstrom when it says nothing) */
    RSV_UNITS_ANGSTROM = 1, /* 1/angstrom */
    RSV_UNITS_NM = 2        /* 1/nm: converted to 1/angstrom while loading */
} rsv_q_units;

/* The units a name means ("1/angstrom", "angstrom^-1", "1/A", "Å⁻¹", "1/nm", "nm^-1", ...,
 * case and spaces aside), or RSV_UNITS_FILE if it is none of them. */
RSV_API rsv_q_units rsv_q_units_parse(const char *name);

typedef struct rsv_load_options {
    double threshold;  /* FILTERING_THRESHOLD: samples with I < threshold are dropped (0) */
    size_t batch_size; /* BATCH_SIZE: samples read and filtered at a time (10,000,000) */
    int keep_frames;   /* keep frame indices when the input has them (1) */
    rsv_q_units units; /* the units of Q in the input: RSV_UNITS_FILE (the default: a NeXus
                          'units' attribute of the Q datasets says, 1/angstrom without one;
                          units it does not know are an error), or 1/angstrom or 1/nm whatever
                          the file says. Samples are kept in 1/angstrom (1/nm: x 0.1). */
    char columns[272]; /* which columns are Qx, Qy, Qz, I: "qx,qy,qz,I" (names: a text file's
                          header or a group's datasets) or "0,1,2,5" (0-based numbers: a text
                          file's fields or an (N, M) dataset's columns); "" (the default): by
                          the names RSV knows, else the first four of a text file */
} rsv_load_options;

/* Fills *options with the defaults above. */
RSV_API void rsv_load_options_init(rsv_load_options *options);

/* Checks *options as a load does (BATCH_SIZE, the threshold, the units, the columns' choice),
 * so that a caller can reject them before reading anything: RSV_OK, or RSV_ERR_ARGUMENT with
 * the reason in error (may be NULL). */
RSV_API rsv_status rsv_load_options_check(const rsv_load_options *options, char *error,
                                          size_t size);

/* What a load (or the appends so far) did. Counts are samples. */
typedef struct rsv_load_report {
    uint64_t read;              /* samples read from the input */
    uint64_t kept;              /* samples kept */
    uint64_t dropped_threshold; /* I < threshold */
    uint64_t dropped_nonfinite; /* a coordinate or the intensity was NaN or infinite */
    uint64_t dropped_median;    /* removed by rsv_dataset_median_filter() */
    uint64_t bytes_read;        /* bytes of sample data read from the file */
    uint64_t batches;           /* batches read */
    double seconds;             /* wall time of reading and filtering */
} rsv_load_report;

/* A new, empty dataset that will filter with *options (NULL: defaults). NULL if out of
 * memory. Invalid options (batch_size 0, NaN threshold) make the first load fail. */
RSV_API rsv_dataset *rsv_dataset_create(const rsv_load_options *options);
RSV_API void rsv_dataset_free(rsv_dataset *dataset);

/* The detail of the dataset's last failure ("" if none). Valid until the next call. */
RSV_API const char *rsv_dataset_error(const rsv_dataset *dataset);

/* Loads `path` (conventions §1), appending its filtered samples:
 *   - "FILE.h5" auto-detects a group of 1-D qx, qy, qz, intensity datasets (NeXus NXdata
 *     `signal` honoured) or else the single (N,4) dataset;
 *   - "FILE.h5:/path" names the (N,4) dataset or the column group;
 *   - ".csv", ".txt", ".xyz", ".dat": text, 4 numbers a line (comma or whitespace), # comments.
 * A failure leaves the dataset as it was before the call (no partial load). */
RSV_API rsv_status rsv_dataset_load(rsv_dataset *dataset, const char *path);

/* Appends `count` samples from the caller's arrays (copied; filtered with the dataset's
 * options; NaN/Inf dropped and counted). `frame` may be NULL. The caller keeps ownership. */
RSV_API rsv_status rsv_dataset_append(rsv_dataset *dataset, size_t count, const double *qx,
                                      const double *qy, const double *qz, const double *intensity,
                                      const int32_t *frame);

/* Makes an empty dataset use the caller's float32 arrays without a copy: sample i is at
 * origin + (x[i], y[i], z[i]) (origin may be NULL for 0) with intensity[i]. The arrays are
 * borrowed: they must stay valid and unchanged until the dataset is freed. No filtering is
 * done (the caller has filtered); any non-finite value is an RSV_ERR_ARGUMENT. */
RSV_API rsv_status rsv_dataset_share_f32(rsv_dataset *dataset, size_t count, const double origin[3],
                                         const float *x, const float *y, const float *z,
                                         const float *intensity);

/* Fills an empty `dataset` with its own copy of the kept samples of `source` that have
 * I >= threshold (-INFINITY: all), in their order, with source's origin, units, source
 * description and frames: a filtered view of data loaded once, e.g. for a higher threshold,
 * without reloading. source is only read (other threads may read it meanwhile). The copy's
 * report counts source's samples as read and those below the threshold as
 * dropped_threshold; its threshold option is the higher of the two. RSV_ERR_EMPTY when no
 * sample passes, RSV_ERR_ARGUMENT when dataset is not empty (or is source) or the threshold
 * is NaN, RSV_ERR_NOMEM; the detail in dataset's error, and dataset empty on any failure. */
RSV_API rsv_status rsv_dataset_copy(rsv_dataset *dataset, const rsv_dataset *source,
                                    double threshold);

/* Number of kept samples. */
RSV_API size_t rsv_dataset_count(const rsv_dataset *dataset);
/* The double origin the float32 coordinates are relative to. */
RSV_API void rsv_dataset_origin(const rsv_dataset *dataset, double origin[3]);
/* The kept samples' columns (owned by the dataset; valid until it changes or is freed). */
RSV_API void rsv_dataset_columns(const rsv_dataset *dataset, const float **x, const float **y,
                                 const float **z, const float **intensity);
/* Axis-aligned bounds of the kept samples (absolute coordinates). All 0 when empty. */
RSV_API void rsv_dataset_bounds(const rsv_dataset *dataset, double lo[3], double hi[3]);
/* Smallest and largest kept intensity (I_max of conventions §2). 0 when empty. */
RSV_API void rsv_dataset_intensity_range(const rsv_dataset *dataset, double *min, double *max);
/* 1 if frame indices are known for every kept sample. */
RSV_API int rsv_dataset_has_frames(const rsv_dataset *dataset);
/* The frame of kept sample i, or -1 when frames are unknown or i is out of range. */
RSV_API int32_t rsv_dataset_frame(const rsv_dataset *dataset, size_t i);
/* Units of Q as the file states them ("1/angstrom" unless the file says otherwise). */
RSV_API const char *rsv_dataset_units(const rsv_dataset *dataset);
/* Where the samples came from, e.g. "a.h5:/entry/data (columns qx,qy,qz,intensity)". */
RSV_API const char *rsv_dataset_source(const rsv_dataset *dataset);
/* Totals over every load/append into this dataset. */
RSV_API void rsv_dataset_report(const rsv_dataset *dataset, rsv_load_report *report);
/* Bytes of memory the dataset holds for its samples (owned arrays only). */
RSV_API size_t rsv_dataset_memory(const rsv_dataset *dataset);

/* The spatial index behind neighbour searches (DATA_STRUCTURE: 0 octree, 1 grid). */
typedef enum rsv_index_kind {
    RSV_INDEX_GRID = 0,  /* sparse uniform grid, cells of side r (the default) */
    RSV_INDEX_OCTREE = 1 /* the legacy octree: leaves of <= 8 samples, depth log2(R/r)+2 */
} rsv_index_kind;

/* ---------------------------------------------------------------------------------------
 * Dataset statistics (rsv info)
 * ------------------------------------------------------------------------------------- */

#define RSV_PERCENTILE_COUNT 7
/* The percentiles reported, in percent: 1, 5, 25, 50, 75, 95, 99. */
RSV_API const double *rsv_percentile_levels(void);

typedef struct rsv_intensity_stats {
    double min, max, mean;
    double percentile[RSV_PERCENTILE_COUNT]; /* at rsv_percentile_levels() (nearest rank) */
} rsv_intensity_stats;

/* Exact statistics of the kept intensities. RSV_ERR_EMPTY for an empty dataset. */
RSV_API rsv_status rsv_dataset_intensity_stats(rsv_dataset *dataset, rsv_intensity_stats *stats);

typedef enum rsv_spacing_method {
    RSV_SPACING_FRAMES = 1, /* from neighbours within a frame and in the adjacent frames */
    RSV_SPACING_KNN = 2     /* from k-nearest-neighbour statistics and local layer normals */
} rsv_spacing_method;

typedef struct rsv_spacing {
    double in_layer;         /* median nearest-neighbour distance within a layer */
    double between_layer;    /* median distance to the nearest sample of the next layer */
    double suggested_radius; /* an interpolation radius that connects the layers */
    double suggested_step;   /* a ray step: suggested_radius / 2 */
    rsv_spacing_method method;
    size_t probes; /* samples the medians were taken over */
} rsv_spacing;

/* Estimates the sample spacing from up to `probes` samples chosen deterministically
 * (0: 4000), with `threads` OpenMP threads (0: all). Needs at least 2 samples. */
RSV_API rsv_status rsv_dataset_spacing(rsv_dataset *dataset, size_t probes, int threads,
                                       rsv_spacing *spacing);

/* The settings a careful user would pick, chosen from the data (docs/suggest.md says which
 * rule picks what, and why). Intensities in counts, lengths in the data's units. */
typedef struct rsv_suggestion {
    double background;          /* the background level: the median intensity */
    double background_sigma;    /* its spread: the larger of 1.4826 MAD and, for integer
                                   counts, Poisson's sqrt(max(level, 1)) */
    double frame_background[2]; /* the lowest and highest per-frame median (frames known) */
    double threshold;           /* background + 3 sigma: removes the background, keeps the
                                   signal (the smallest intensity if nothing stands above) */
    size_t signal;              /* samples at or above the threshold */
    double bright;              /* the spacing is probed at the samples at or above this:
                                   the 40,000 brightest (half of a smaller data set) */
    rsv_spacing spacing;        /* measured there, against every sample */
    double radius, step;        /* spacing.suggested_radius and suggested_step */
    double tf_low, tf_high;     /* the transfer function's range in counts: opacity 0 up to
                                   tf_low (the top of the background), rising to tf_high (I_max) */
    double feature_size;        /* the signal's mean chord (4 V / S of the space within cells
                                   of side 2r that hold a signal sample) */
    double feature_steps;       /* feature_size / step, in [1, 64]: the TF's opacity is that
                                   of a ray crossing a typical feature */
    double lo[3], hi[3];        /* the signal's robust bounds (0.5 % cut at each end of each
                                   axis, widened by the radius): what the camera frames */
    size_t examined;            /* intensities the background was measured on (<= 2^20) */
    double seconds;             /* what the analysis took */
    unsigned parts;             /* what was measured beyond the background (RSV_SUGGEST_*) */
} rsv_suggestion;

/* Analyses the kept samples and fills *out (nothing in the dataset changes): the
 * background and a threshold above it, the spacing where the signal is, the radius, the
 * transfer function's range and the signal's bounds. `threads`: 0 for all. */
RSV_API rsv_status rsv_dataset_suggest(rsv_dataset *dataset, int threads, rsv_suggestion *out);

/* The parts of the analysis beyond the background, the threshold and the TF's range in
 * counts (which are always measured): */
#define RSV_SUGGEST_SPACING 1u  /* the spacing where the signal is: radius, step (O(N)) */
#define RSV_SUGGEST_FEATURES 2u /* the signal's feature size (the TF's opacity steps) */
#define RSV_SUGGEST_BOUNDS 4u   /* the signal's robust bounds (the default camera) */
#define RSV_SUGGEST_ALL 7u

/* rsv_dataset_suggest's analysis, only the parts asked for: without RSV_SUGGEST_SPACING
 * the spacing is left 0 and `radius` (> 0: the caller's) is the radius the features' cells
 * and the bounds' widening use (out->radius); without RSV_SUGGEST_FEATURES feature_size is
 * 0 (feature_steps 1); without RSV_SUGGEST_BOUNDS lo, hi are the samples' bounds.
 * out->parts says what was measured. rsv_dataset_suggest is RSV_SUGGEST_ALL. */
RSV_API rsv_status rsv_dataset_suggest_parts(rsv_dataset *dataset, int threads, unsigned parts,
                                             double radius, rsv_suggestion *out);

/* Drops the kept samples with I < threshold, as FILTERING_THRESHOLD does while loading
 * (counted in the report's dropped_threshold; later loads filter with the higher of the two
 * thresholds). */
RSV_API rsv_status rsv_dataset_threshold(rsv_dataset *dataset, double threshold);

/* What `rsv info --json` prints about a loaded dataset, as one JSON object (pretty-printed,
 * malloc'ed: free()): its source, units, load report, memory, frames, bounds and the
 * intensity statistics *stats; the spacing (may be NULL) and the settings chosen from the
 * data (sug, may be NULL) where given. NULL when out of memory. */
RSV_API char *rsv_dataset_info_json(const rsv_dataset *dataset, const rsv_intensity_stats *stats,
                                    const rsv_spacing *spacing, const rsv_suggestion *sug);

/* ---------------------------------------------------------------------------------------
 * Field estimates (conventions §3): neighbours within r, IDW or kriging, anisotropic metric
 * ------------------------------------------------------------------------------------- */

typedef enum rsv_interp_method {
    RSV_INTERP_IDW = 0,    /* inverse distance weighting with power `power` */
    RSV_INTERP_KRIGING = 1 /* ordinary kriging, exponential variogram */
} rsv_interp_method;

#define RSV_KRIGING_MAX 512

typedef struct rsv_field_params {
    rsv_index_kind index; /* DATA_STRUCTURE (grid) */
    double radius;        /* INTERPOLATION_RADIUS r; must be set (> 0) */
    rsv_interp_method method;
    double power;            /* IDW power u (1); 1 and 2 take fast paths */
    double aniso[9];         /* ANISO_MATRIX A, row-major, symmetric positive definite (I) */
    double variogram_radius; /* VARIOGRAM_RADIUS R of gamma(h) = 1 - exp(-h/R) (0: = r) */
    int kriging_max;         /* kriging keeps the K nearest neighbours within r (64; at most
                                RSV_KRIGING_MAX: each point solves a (K+1)^2 system) */
    int leaf_mode;           /* NEIGHBOUR_MODE = 0: the neighbours are the octree leaf (0) */
    int threads;             /* OpenMP threads for probes (0: all) */
} rsv_field_params;

/* Fills *params with the defaults above (radius 0: the caller must choose one, e.g. from
 * rsv_dataset_spacing()). */
RSV_API void rsv_field_params_init(rsv_field_params *params);

typedef struct rsv_field rsv_field;

/* What a field holds and has done. */
typedef struct rsv_field_stats {
    rsv_index_kind index;
    size_t samples;
    size_t memory; /* bytes of the index and its copy of the samples */
    double build_seconds;
    size_t cells; /* grid: occupied cells; octree: leaves */
    int depth;    /* octree: deepest leaf (and h in max_depth) */
    int max_depth;
    uint64_t estimates; /* points estimated */
    uint64_t fallbacks; /* kriging systems that were singular: IDW used instead */
} rsv_field_stats;

RSV_API rsv_field *rsv_field_create(void);
RSV_API void rsv_field_free(rsv_field *field);
RSV_API const char *rsv_field_error(const rsv_field *field);

/* Builds the index for `params` over the dataset's kept samples (copied: the dataset may
 * change or be freed afterwards). Validates the parameters: radius > 0 and finite, power
 * finite and > 0, A symmetric positive definite, K >= 1, leaf mode only with the octree. */
RSV_API rsv_status rsv_field_build(rsv_field *field, const rsv_dataset *dataset,
                                   const rsv_field_params *params);

/* Checks `params` as rsv_field_build does, without data, so that a caller can reject them
 * before loading anything: RSV_OK, or RSV_ERR_ARGUMENT with the reason in error (may be
 * NULL). */
RSV_API rsv_status rsv_field_params_check(const rsv_field_params *params, char *error, size_t size);

/* The name of an interpolation, as --interp, the view JSON and the viewer's API write it:
 * "idw1", "idw2", "idw:U" for any other power U (%.17g: read back exactly), "kriging".
 * Returns the length snprintf would write (the name is cut to fit size). */
RSV_API int rsv_interp_format(const rsv_field_params *params, char *name, size_t size);

/* Sets params->method and params->power from such a name ("idw" is idw1; U in [1e-6, 64]).
 * RSV_ERR_ARGUMENT otherwise, with a message naming the accepted forms in error. */
RSV_API rsv_status rsv_interp_parse(rsv_field_params *params, const char *name, char *error,
                                    size_t size);

/* Estimates the field (raw intensity, conventions §3) at n points (absolute coordinates, xyz
 * interleaved) into values[n]; neighbours[n] (may be NULL) gets the neighbour counts used.
 * Runs on params.threads threads; the result does not depend on the thread count. */
RSV_API rsv_status rsv_field_probe(rsv_field *field, size_t n, const double *xyz, double *values,
                                   uint32_t *neighbours);

/* The exact neighbour set at point xyz (absolute): the dataset indices of the samples within
 * r (or of the leaf in leaf mode), ascending, into out[0..capacity). Returns how many there
 * are (which may exceed capacity). */
RSV_API size_t rsv_field_neighbours(const rsv_field *field, const double xyz[3], size_t *out,
                                    size_t capacity);

RSV_API void rsv_field_stats_get(const rsv_field *field, rsv_field_stats *stats);

/* A one-line description of the settings, e.g. "idw1, r 0.0036 1/angstrom, grid index". */
RSV_API void rsv_field_describe(const rsv_field *field, char *buf, size_t size);

/* ---------------------------------------------------------------------------------------
 * Slices: the field on a plane patch (rsv slice)
 * ------------------------------------------------------------------------------------- */

/* The named colormaps, from the library's one table: how many there are (6), the name of
 * colormap `index` in [0, count) (static; NULL outside), and all of them joined by ", "
 * ("viridis, magma, inferno, plasma, cividis, gray"; static). viridis is the first. A
 * program that lists or offers the colormaps (a CLI's help, a menu) takes them from here.
 * Thread-safe. */
RSV_API int rsv_colormap_count(void);
RSV_API const char *rsv_colormap_name(int index);
RSV_API const char *rsv_colormap_names(void);

typedef struct rsv_slice_params {
    double origin[3], u[3], v[3]; /* point (i, j) = origin + i u / W + j v / H */
    int width, height;            /* W, H: 1 to 16384 */
    const char *colormap;         /* a named colormap ("viridis") */
    int hkl;      /* 1: origin, u and v are in h, k, l (r.l.u.): the point p is at Q = 2 pi ub p,
                     the figure's axes and the CSV speak in h, k, l (0) */
    double ub[9]; /* UB (rsv_ub_from_cell), row-major, when hkl */
} rsv_slice_params;

RSV_API void rsv_slice_params_init(rsv_slice_params *params);

/* Checks a slice's parameters without a field (size, finite and non-parallel u and v, the
 * colormap), so that a caller can reject them before loading anything: RSV_OK, or
 * RSV_ERR_ARGUMENT with the reason in error (may be NULL). rsv_field_slice checks the same. */
RSV_API rsv_status rsv_slice_params_check(const rsv_slice_params *params, char *error, size_t size);

/* Estimates the field at the W x H points of the patch: values[j * W + i] and, if not
 * NULL, neighbours[j * W + i]. */
RSV_API rsv_status rsv_field_slice(rsv_field *field, const rsv_slice_params *params, double *values,
                                   uint32_t *neighbours);

/* Writes a slice as a PNG figure: the field with the log scale of conventions §4 through the
 * colormap (v pointing up; points with no sample within r in grey), axes in the data's
 * units, a colour bar in counts and a line with the settings. Atomic (temporary + rename). */
RSV_API rsv_status rsv_field_slice_png(rsv_field *field, const rsv_slice_params *params,
                                       const double *values, const uint32_t *neighbours,
                                       const char *path);

/* The figure rsv_field_slice_png writes, as the PNG's bytes in memory (the same bytes):
 * *png is malloc'ed (free()), *length its size. Writes the field's error, as a slice does. */
RSV_API rsv_status rsv_field_slice_png_encode(rsv_field *field, const rsv_slice_params *params,
                                              const double *values, const uint32_t *neighbours,
                                              uint8_t **png, size_t *length);

/* Where the field lies in the slice figure of params (rsv_field_slice_png): the plot's left
 * and top pixel and its width and height in rect[4]; the figure's point (x, y) inside it is
 * the slice's point origin + (x - left) / width u + (1 - (y - top) / height) v (v up). */
RSV_API void rsv_slice_figure_plot(const rsv_slice_params *params, int rect[4]);

/* Writes a slice as CSV: i,j,x,y,z,value,neighbours a line (i,j,h,k,l,x,y,z,... with hkl),
 * with a header. Atomic. */
RSV_API rsv_status rsv_field_slice_csv(rsv_field *field, const rsv_slice_params *params,
                                       const double *values, const uint32_t *neighbours,
                                       const char *path);

/* Progress: called with the fraction of the work done (after each finished tile of a render,
 * each slab of a grid) by the thread that finished it, one call at a time; a nonzero return
 * cancels the work. */
typedef int (*rsv_progress_fn)(void *user, double fraction);

/* ---------------------------------------------------------------------------------------
 * Reciprocal-lattice units (h, k, l): Q = 2 pi UB h (docs/conventions.md's UB, Busing & Levy)
 * ------------------------------------------------------------------------------------- */

/* UB = U B for the cell a, b, c (angstrom), alpha, beta, gamma (degrees), cell[6] in that
 * order: B is Busing & Levy's (a* along x, b* in the x-y plane; in 1/angstrom, without the
 * 2 pi), U the orientation (row-major 3x3, a rotation; NULL: the identity): one whose rows'
 * dot products lie within 1e-3 of the identity (a U printed to 4 decimals) is taken as the
 * rotation nearest to it. ub row-major. RSV_ERR_ARGUMENT for lengths not > 0, angles
 * outside (0, 180) or that close no cell, or a U that is no rotation (farther, or a
 * reflection), with the reason in error (may be NULL). */
RSV_API rsv_status rsv_ub_from_cell(const double cell[6], const double *u, double ub[9],
                                    char *error, size_t size);

/* Checks a UB matrix (row-major): finite and invertible. */
RSV_API rsv_status rsv_ub_check(const double ub[9], char *error, size_t size);

/* q = 2 pi UB hkl, and its inverse hkl = (2 pi UB)^-1 q. */
RSV_API void rsv_hkl_to_q(const double ub[9], const double hkl[3], double q[3]);
RSV_API void rsv_q_to_hkl(const double ub[9], const double q[3], double hkl[3]);

/* The smallest box in h, k, l that holds the dataset's kept samples (each sample's h, k, l;
 * tighter than the box of the Q box's corners when the lattice is not aligned with Q);
 * zeros for an empty dataset. */
RSV_API void rsv_dataset_hkl_bounds(const rsv_dataset *dataset, const double ub[9], double lo[3],
                                    double hi[3]);

/* ---------------------------------------------------------------------------------------
 * Volumes (rsv grid): the field at the voxel centres of a box, in memory or streamed to a file
 * ------------------------------------------------------------------------------------- */

typedef struct rsv_grid_params {
    double lo[3], hi[3]; /* the box; voxel (i, j, k)'s centre is lo + (i + 1/2, j + 1/2,
                            k + 1/2) * (hi - lo) / shape */
    int64_t shape[3];    /* NX, NY, NZ: voxels along Qx, Qy, Qz (>= 1 each) */
    int force;           /* allow more than 2^31 voxels (0) */
    int hkl;             /* 1: lo, hi and the voxels are in h, k, l (the axes "h", "k", "l");
                            a voxel's centre is at Q = 2 pi ub (h, k, l) */
    double ub[9];        /* UB (rsv_ub_from_cell), row-major, when hkl */
} rsv_grid_params;

/* The largest grid without force: 2^31 voxels (8 GiB as float32). */
#define RSV_GRID_MAX_VOXELS ((int64_t)1 << 31)

RSV_API void rsv_grid_params_init(rsv_grid_params *params);

/* The shape of voxels of side voxel[a] over [lo, hi] (rounded up; hi moved to lo + shape *
 * voxel so that the voxels are exactly that size). RSV_ERR_ARGUMENT for a voxel that is not
 * finite and > 0, or a box that is not, with the reason in error (may be NULL). */
RSV_API rsv_status rsv_grid_params_from_voxel(rsv_grid_params *params, const double voxel[3],
                                              char *error, size_t size);

/* Checks a grid's box and shape: finite lo < hi, shape >= 1 on every axis, at most
 * RSV_GRID_MAX_VOXELS voxels unless force. RSV_ERR_ARGUMENT with the reason otherwise. */
RSV_API rsv_status rsv_grid_params_check(const rsv_grid_params *params, char *error, size_t size);

/* Sets the box to hold the Q box [lo, hi] (a samples' bounds): an axis of no extent (one
 * layer) widened by pad (e.g. the radius) either side; with params->hkl (and its ub) the box
 * in h, k, l that holds it (its 8 corners'). */
RSV_API void rsv_grid_params_fit(rsv_grid_params *params, const double lo[3], const double hi[3],
                                 double pad);

/* The centre of voxel `index` along `axis` (0: Qx, 1: Qy, 2: Qz). */
RSV_API double rsv_grid_centre(const rsv_grid_params *params, int axis, int64_t index);

/* The field (conventions §3, raw intensity) at every voxel centre, as float32 in C order:
 * values[(i * NY + j) * NZ + k] (i along Qx); NaN where no sample lies within r. Computed by
 * slabs on the field's threads; the values are rsv_field_probe's at the centres, rounded to
 * float32. progress (may be NULL) after each slab; nonzero cancels (RSV_ERR_CANCELLED). */
RSV_API rsv_status rsv_field_grid(rsv_field *field, const rsv_grid_params *params, float *values,
                                  rsv_progress_fn progress, void *user);

typedef enum rsv_grid_format {
    RSV_GRID_AUTO = 0,  /* from the path: .npy, .vti, else NeXus HDF5 */
    RSV_GRID_NEXUS = 1, /* /entry/data (NXdata): intensity (NX, NY, NZ) float32 and the axes
                           qx, qy, qz (voxel centres, 1/angstrom); chunked, gzip */
    RSV_GRID_NPY = 2,   /* numpy's .npy: float32 (NX, NY, NZ), C order */
    RSV_GRID_VTI = 3    /* VTK XML ImageData (ParaView): point data "intensity", x fastest */
} rsv_grid_format;

/* The field on the grid written to path as `format`, slab by slab (memory: the index and a
 * slab, ~64 MiB, whatever the grid's size), through a temporary file renamed at the end.
 * note (may be NULL): a JSON object of the settings that made the field, kept in the file
 * (NeXus: the "rsv_settings" attribute). NaN marks voxels with no sample within r. */
RSV_API rsv_status rsv_field_grid_write(rsv_field *field, const rsv_grid_params *params,
                                        rsv_grid_format format, const char *path, const char *note,
                                        rsv_progress_fn progress, void *user);

/* The grid as the bytes of a .npy file in memory (what a server sends): *npy malloc'ed
 * (free()), *length its size. */
RSV_API rsv_status rsv_field_grid_npy(rsv_field *field, const rsv_grid_params *params,
                                      uint8_t **npy, size_t *length);

/* ---------------------------------------------------------------------------------------
 * Line profiles (rsv profile) and regions (rsv roi)
 * ------------------------------------------------------------------------------------- */

#define RSV_PROFILE_MAX_POINTS 1000000

/* The field at n points (2 to RSV_PROFILE_MAX_POINTS) evenly along the segment from -> to
 * (point i at from + i / (n - 1) (to - from)): s[i] its distance from `from` (data units),
 * values[i] and neighbours[i] (may be NULL) as rsv_field_probe gives them. RSV_ERR_ARGUMENT
 * for a bad n, a non-finite point or from == to. */
RSV_API rsv_status rsv_field_profile(rsv_field *field, const double from[3], const double to[3],
                                     int n, double *s, double *values, uint32_t *neighbours);

/* The profile as CSV (`s,qx,qy,qz,value,neighbours`, a header line, 17 digits; with ub (may
 * be NULL) also each point's h,k,l after s) and as a PNG plot of the value against s on a
 * log axis (points with no sample within r left out, the gaps they make drawn as gaps), with
 * the line's ends (in h, k, l with ub) and the settings in the title. Atomic. */
RSV_API rsv_status rsv_field_profile_csv(rsv_field *field, const double from[3], const double to[3],
                                         int n, const double *s, const double *values,
                                         const uint32_t *neighbours, const double *ub,
                                         const char *path);
RSV_API rsv_status rsv_field_profile_png(rsv_field *field, const double from[3], const double to[3],
                                         int n, const double *s, const double *values,
                                         const uint32_t *neighbours, const double *ub,
                                         const char *path);

/* A region: the box [lo, hi] (inclusive), or with sphere the ball |q - centre| <= radius. */
typedef struct rsv_roi {
    int sphere;
    double lo[3], hi[3];
    double centre[3], radius;
} rsv_roi;

/* Checks a region: a finite box with lo < hi, or a finite centre and radius > 0. */
RSV_API rsv_status rsv_roi_check(const rsv_roi *roi, char *error, size_t size);

/* The kept samples inside a region: how many, the sum, mean and largest of their intensities
 * (0 when none is). */
typedef struct rsv_roi_stats {
    uint64_t count;
    double sum, mean, max;
} rsv_roi_stats;

RSV_API rsv_status rsv_dataset_roi(rsv_dataset *dataset, const rsv_roi *roi, rsv_roi_stats *stats);

/* The field's integral over a region: the sum of the field at the centres of a grid of
 * shape[3] voxels over the region's box (a sphere: those whose centres lie in it) times a
 * voxel's volume (counts x data units^3). *voxels: the voxels in the region; *empty: those
 * of them with no sample within r, left out of the sum (either may be NULL). */
RSV_API rsv_status rsv_field_roi_integral(rsv_field *field, const rsv_roi *roi,
                                          const int64_t shape[3], double *integral,
                                          uint64_t *voxels, uint64_t *empty);

/* The median filter of conventions §2: drops each sample whose intensity differs from the median m
 * of it and its neighbours within `radius` by more than sigma * sqrt(max(m, 1)); decisions
 * use the unfiltered neighbourhood, so the result is deterministic and order-independent.
 * Counts go to the load report (dropped_median). `threads`: 0 for all. */
RSV_API rsv_status rsv_dataset_median_filter(rsv_dataset *dataset, double radius, double sigma,
                                             int threads);

/* ---------------------------------------------------------------------------------------
 * Transfer functions (conventions §4): piecewise-linear RGBA over s in [0, 1]
 * ------------------------------------------------------------------------------------- */

#define RSV_TF_MAX_POINTS 1024

typedef struct rsv_tf rsv_tf;

/* A new transfer function: the viridis colormap with the default opacity ramp. */
RSV_API rsv_tf *rsv_tf_create(void);
RSV_API void rsv_tf_free(rsv_tf *tf);
RSV_API const char *rsv_tf_error(const rsv_tf *tf);

/* Reads color.txt: `x r g b a` a line (channels 0-255, x strictly increasing in [0, 1]) or
 * the legacy form `r g b a` a line at evenly spaced x = k/(n-1); '#' comments. If
 * `color_bands` > 0 a legacy file must have exactly that many lines (COLOR_BANDS). On
 * failure the function is unchanged and the message names the file and line. */
RSV_API rsv_status rsv_tf_load(rsv_tf *tf, const char *path, int color_bands);

/* rsv_tf_load() over the text of a color.txt in memory (`length` bytes, no NUL needed; what
 * a program gets uploaded): `name` (NULL: "color.txt") stands for the file in messages. */
RSV_API rsv_status rsv_tf_parse(rsv_tf *tf, const char *text, size_t length, const char *name,
                                int color_bands);

/* A named colormap (rsv_colormap_names()) with the opacity ramp
 * alpha(s) = ((s - 0.15) / 0.85)^2 for s > 0.15, else 0 (low intensities transparent). */
RSV_API rsv_status rsv_tf_set_colormap(rsv_tf *tf, const char *name);

/* A named colormap spread over s in [s_low, s_high] (0 <= s_low < s_high <= 1), the first
 * colour below and the last above, with the opacity of a step
 * alpha = 1 - (1 - sqrt(u))^(1/steps), u = (s - s_low) / (s_high - s_low) in [0, 1]: a ray
 * that crosses `steps` steps (>= 1) of value s gathers opacity sqrt(u), so every decade
 * above the background stays visible, and a feature many steps deep does not hide what
 * lies behind it. rsv_normalised_intensity()
 * gives the s of an intensity. */
RSV_API rsv_status rsv_tf_set_colormap_range(rsv_tf *tf, const char *name, double s_low,
                                             double s_high, double steps);

/* conventions §4's normalised value of intensity v for a dataset whose largest intensity is i_max:
 * log(v) / log(i_max) for v > 1, else 0, clamped to [0, 1]. */
RSV_API double rsv_normalised_intensity(double v, double i_max);

/* rsv_tf_set_colormap_range over intensities in counts: [low, high] of data whose largest
 * intensity is i_max, through rsv_normalised_intensity (high >= i_max is s = 1). What
 * --tf-range LOW,HIGH,STEPS sets. RSV_ERR_EMPTY when the range is empty on that log scale
 * (e.g. high <= 1 count, or low >= high), RSV_ERR_ARGUMENT as rsv_tf_set_colormap_range. */
RSV_API rsv_status rsv_tf_set_colormap_counts(rsv_tf *tf, const char *name, double low, double high,
                                              double steps, double i_max);

/* Sets n control points: x[k] strictly increasing in [0, 1], rgba[k] channels in [0, 1]. */
RSV_API rsv_status rsv_tf_set_points(rsv_tf *tf, int n, const double *x, const double (*rgba)[4]);

/* The RGBA (each in [0, 1]) at s. */
RSV_API void rsv_tf_eval(const rsv_tf *tf, double s, double rgba[4]);

/* Number of control points, and point k. */
RSV_API int rsv_tf_count(const rsv_tf *tf);
RSV_API void rsv_tf_point(const rsv_tf *tf, int k, double *x, double rgba[4]);

/* Writes the points as `x r g b a` lines (channels 0-255) to path, atomically; an existing
 * file is kept as path~ first. */
RSV_API rsv_status rsv_tf_save(rsv_tf *tf, const char *path);

/* ---------------------------------------------------------------------------------------
 * Rendering (conventions §5-§6): camera rays through the bounds, DVR / MIP / sum
 * ------------------------------------------------------------------------------------- */

#define RSV_MAX_IMAGE_SIDE 16384

typedef enum rsv_render_mode {
    RSV_MODE_DVR = 0, /* front-to-back compositing with early ray termination */
    RSV_MODE_MIP = 1, /* the largest s along the ray */
    RSV_MODE_SUM = 2  /* the mean s along the ray ("X-ray") */
} rsv_render_mode;

typedef enum rsv_skip_method {
    RSV_SKIP_EXACT = 0,  /* skip macrocells that are provably transparent: same image */
    RSV_SKIP_LEGACY = 1, /* the legacy heuristic: longer steps where nothing is found
                            (STEP_FACTOR, STEP_LIMIT); approximate */
    RSV_SKIP_NONE = 2
} rsv_skip_method;

/* The names of the modes and skip methods, indexed by value, NULL after the last: "dvr",
 * "mip", "sum" and "exact", "legacy", "none" (what --mode, --skip, a view's JSON and the
 * viewer's API spell). */
RSV_API const char *const *rsv_render_mode_names(void);
RSV_API const char *const *rsv_skip_method_names(void);

/* Where rays are cast. AUTO (the default) uses a CUDA GPU when one is found and the
 * settings fit it, else the CPU, saying why in rsv_device_info.note. */
typedef enum rsv_device {
    RSV_DEVICE_AUTO = 0,
    RSV_DEVICE_CPU = 1,
    RSV_DEVICE_CUDA = 2 /* a CUDA GPU, or an error saying why there is none */
} rsv_device;

typedef struct rsv_render_params {
    int width, height;         /* RESOLUTION: 1 to 16384 a side (512 x 512) */
    int camera_set;            /* 0: the default camera of conventions §5 */
    double eye[3], forward[3]; /* EYE_INITIAL, FORWARD_INITIAL (when camera_set) */
    double fov_deg;            /* full vertical field of view, (0, 180) (30) */
    double step;               /* STEP_SIZE d (0: radius / 2) */
    rsv_render_mode mode;
    rsv_skip_method skip;
    double step_factor;       /* STEP_FACTOR of legacy skipping (2) */
    double step_limit;        /* STEP_LIMIT: the longest legacy step, in steps (8) */
    double opacity_threshold; /* OPACITY_THRESHOLD of early termination (0.99; 1: off) */
    double background[3];     /* in [0, 1] (black) */
    int transparent;          /* 1: RGBA with alpha = accumulated opacity */
    int threads;              /* NUM_THREADS (0: all) */
    rsv_device device;        /* AUTO, CPU or CUDA (AUTO) */
} rsv_render_params;

RSV_API void rsv_render_params_init(rsv_render_params *params);

/* The ray step a render takes: STEP_SIZE `step` where given (> 0), else radius / 2. */
RSV_API double rsv_render_step(double step, double radius);

typedef struct rsv_render_stats {
    double seconds;
    uint64_t rays;         /* rays cast (pixels computed) */
    uint64_t estimates;    /* field estimates made */
    uint64_t skipped;      /* lattice points skipped as provably transparent */
    uint64_t terminated;   /* rays ended by early termination */
    uint64_t fallbacks;    /* singular kriging systems (IDW used there) */
    int levels;            /* progressive levels completed */
    uint64_t candidates;   /* samples the index handed over, tested against r */
    uint64_t neighbours;   /* of them within r (candidates / neighbours: the search's waste) */
    double device_seconds; /* GPU: time in the kernels (CUDA events); 0 on the CPU */
} rsv_render_stats;


/* Progressive rendering: called after each level with the image so far (W x H RGBA, each
 * computed pixel standing for its stride x stride block); nonzero cancels. */
typedef int (*rsv_level_fn)(void *user, int level, int stride, const uint8_t *rgba);

typedef struct rsv_renderer rsv_renderer;

RSV_API rsv_renderer *rsv_renderer_create(void);
RSV_API void rsv_renderer_free(rsv_renderer *renderer);
RSV_API const char *rsv_renderer_error(const rsv_renderer *renderer);

/* Binds a built field and a transfer function (both must outlive the renderer's use; they
 * are borrowed) and validates *params (copied): sizes, fov in (0, 180), step > 0, a
 * non-zero forward vector, thresholds in range. Builds the macrocells of exact skipping. */
RSV_API rsv_status rsv_renderer_setup(rsv_renderer *renderer, rsv_field *field, const rsv_tf *tf,
                                      const rsv_render_params *params);

/* conventions §5's default camera for bounds [lo, hi]: it looks at the centre from outside along
 * (1, -0.8, 0.5), at the distance where the bounding sphere fits the narrower field of view. */
RSV_API void rsv_default_camera(const double lo[3], const double hi[3], double fov_deg, int width,
                                int height, double eye[3], double forward[3]);

/* The camera of a render from what was given (each may be NULL): the eye (else the default
 * camera's over [lo, hi]) and the direction, forward or towards look_at (else towards the
 * centre of [lo, hi]): what rsv render does with --eye, --forward, --look-at over the
 * signal's box of the analysis. RSV_ERR_ARGUMENT (the reason in error, may be NULL) when
 * look_at is the eye, both forward and look_at are given, or a vector is not finite. */
RSV_API rsv_status rsv_camera_resolve(const double lo[3], const double hi[3], double fov_deg,
                                      int width, int height, const double *eye,
                                      const double *forward, const double *look_at,
                                      double eye_out[3], double forward_out[3], char *error,
                                      size_t size);

/* Changes the camera (eye, forward, fov) without rebuilding anything. Setting the camera
 * rsv_renderer_camera reports keeps the view exactly as it is. */
RSV_API rsv_status rsv_renderer_set_camera(rsv_renderer *renderer, const double eye[3],
                                           const double forward[3], double fov_deg);
/* The camera in use (the default one resolved). */
RSV_API void rsv_renderer_camera(const rsv_renderer *renderer, double eye[3], double forward[3],
                                 double *fov_deg);

/* Renders the whole image into rgba (W x H x 4 bytes, rows top to bottom). */
RSV_API rsv_status rsv_renderer_render(rsv_renderer *renderer, uint8_t *rgba,
                                       rsv_render_stats *stats, rsv_progress_fn progress,
                                       void *user);

/* Renders coarse levels first: every `coarsest`-th pixel (a power of two, e.g. 16), then
 * every half of that, ..., then all, each level casting only the rays not cast before;
 * `on_level` after each. The final image equals rsv_renderer_render()'s. */
RSV_API rsv_status rsv_renderer_render_progressive(rsv_renderer *renderer, uint8_t *rgba,
                                                   int coarsest, rsv_level_fn on_level, void *user,
                                                   rsv_render_stats *stats);

/* The device a set-up renderer casts its rays on. */
typedef struct rsv_device_info {
    rsv_device device;     /* RSV_DEVICE_CPU or RSV_DEVICE_CUDA */
    char name[160];        /* the GPU's name and memory, or "CPU" */
    char note[320];        /* why AUTO chose the CPU ("" otherwise) */
    size_t upload_bytes;   /* GPU: the field's samples and index on the device (copied once
                              per field, shared by its renderers) */
    double upload_seconds; /* GPU: how long that copy took */
} rsv_device_info;

RSV_API void rsv_renderer_device_info(const rsv_renderer *renderer, rsv_device_info *info);

/* 1 if this build has the CUDA backend and a CUDA device is usable, with its name in info;
 * 0 with the reason in info. */
RSV_API int rsv_cuda_available(char *info, size_t size);

/* The instruction set of the CPU's candidate loop (the neighbour search's distance tests):
 * "AVX-512F" where the CPU has it, else "SSE2" on x86-64 (also with RSV_NO_AVX512 set in the
 * environment), "portable" on other CPUs. All give the same images; the first is faster. */
RSV_API const char *rsv_cpu_simd(void);

/* Asks a render running in another thread to stop (it returns RSV_ERR_CANCELLED soon). */
RSV_API void rsv_renderer_cancel(rsv_renderer *renderer);

/* Writes the ray dump of pixel (i, j): `t,x,y,z,value,s,r,g,b,a` a line (conventions §7), the
 * colour accumulated up to each point, through a temporary file. */
RSV_API rsv_status rsv_renderer_trace(rsv_renderer *renderer, int i, int j, const char *path);

/* One point of a traced ray (rsv_renderer_trace_ray). */
typedef struct rsv_trace_point {
    double t;        /* distance from the eye along the ray's unit direction */
    double q[3];     /* the point, absolute coordinates */
    double value;    /* the field's estimate there (counts; SPEC §3) */
    double s;        /* its normalised value, rsv_normalised_intensity(value, I_max) */
    double color[3]; /* DVR: the associated colour C composited up to and including this
                        point (SPEC §6); MIP and sum: 0 */
    double alpha;    /* DVR: the opacity A so far; MIP and sum: 0 */
} rsv_trace_point;

/* Called with each point of a traced ray, in order from the eye; the point is valid during
 * the call only. A nonzero return stops the trace (it returns RSV_ERR_CANCELLED). */
typedef int (*rsv_trace_fn)(void *user, const rsv_trace_point *point);

/* Casts the ray of pixel (i, j) of a set-up renderer on the CPU, in the calling thread,
 * handing each point it estimates to on_point (may be NULL): the lattice points from where
 * the ray enters the bounds to where it leaves them or early termination ends it (exact
 * skipping is off for a trace, which changes no result; legacy skipping's longer steps
 * stay). result (may be NULL) gets the ray's result as a render composites it: DVR: C and
 * A; MIP and sum: the TF colour of the ray's s (the largest, the mean) and 1, or
 * result[3] = 0 where the background shows (a ray that misses the bounds or meets no
 * s > 0). A CPU render that marches its rays has SPEC §6's 8-bit rounding of it over the
 * background as pixel (i, j); the image-order path it takes for large IDW images agrees
 * within a few 1/255 (tests/README.md, test_ray_lists). RSV_ERR_ARGUMENT for a renderer
 * not set up or a pixel outside the image; RSV_ERR_CANCELLED when on_point stops the trace
 * or rsv_renderer_cancel() is called from another thread. Uses the renderer as a render
 * does: one thread at a time. */
RSV_API rsv_status rsv_renderer_trace_ray(rsv_renderer *renderer, int i, int j,
                                          rsv_trace_fn on_point, void *user, double result[4]);

/* Writes W x H RGBA as PNG (RGB unless params.transparent), atomically. */
RSV_API rsv_status rsv_renderer_write_png(rsv_renderer *renderer, const uint8_t *rgba,
                                          const char *path);

/* Writes the image with annotations drawn over it: the bounding box with ticks and labels
 * in the data's units (ticks at grid_base + k * grid_spacing; grid_base NULL: from 0;
 * spacing 0: automatic), a colour bar of the transfer function on the log-intensity scale
 * labelled in counts, and a line with the settings. Atomic. */
RSV_API rsv_status rsv_renderer_write_annotated_png(rsv_renderer *renderer, const uint8_t *rgba,
                                                    const char *path, const double *grid_base,
                                                    double grid_spacing);

/* The reciprocal lattice the annotated figures speak in: ub (row-major, rsv_ub_from_cell)
 * makes the box the one in h, k, l that holds the data's, drawn as a parallelepiped along
 * a*, b*, c* with ticks in r.l.u. and the axes named h, k, l; NULL: Q again. RSV_ERR_ARGUMENT
 * for a UB that rsv_ub_check refuses (the lattice unchanged). */
RSV_API rsv_status rsv_renderer_set_lattice(rsv_renderer *renderer, const double *ub);

/* The size of the annotated figure of a set-up renderer's W x H image: the image with
 * margins for the box's labels, the colour bar's column and the settings line. */
RSV_API void rsv_renderer_figure_size(const rsv_renderer *renderer, int *width, int *height);

/* The annotated figure (as rsv_renderer_write_annotated_png draws it) of the image rgba into
 * figure[4 * FW * FH] (RGBA, FW x FH from rsv_renderer_figure_size): a movie's frame. */
RSV_API rsv_status rsv_renderer_annotate(rsv_renderer *renderer, const uint8_t *rgba,
                                         const double *grid_base, double grid_spacing,
                                         uint8_t *figure);

/* The view of a set-up renderer as one line of JSON: the viewer's view object
 * (docs/api.md: eye, forward, fov, width, height, radius, step, interp, mode, background,
 * tf) with every other setting that shapes the image (aniso, index, skip, opacity
 * threshold, ...) and the members of rsv_renderer_set_view_note(). Every PNG the renderer
 * writes carries it in an iTXt chunk with keyword "rsv:view" (an annotated figure adds
 * "offset", the view's top-left pixel in it, and "figure", its size). malloc'ed (free());
 * NULL if not set up or out of memory. */
RSV_API char *rsv_renderer_view(const rsv_renderer *renderer);

/* Members the caller adds to the view's JSON (a JSON object, e.g. {"threshold": 3}: what
 * the renderer cannot know, such as the load's filtering), replacing the renderer's own of
 * the same name; NULL removes them. */
RSV_API rsv_status rsv_renderer_set_view_note(rsv_renderer *renderer, const char *json);

/* The view note rsv render sets (rsv_renderer_set_view_note): what shaped the image beyond
 * the renderer's settings: settings->load.threshold, the median filter (settings->median),
 * the colormap spread over tf_range (LOW, HIGH, STEPS in counts; colormap NULL: none) and
 * the dataset's source ("input"). Programs that render as rsv render does (the Python
 * package) set it to write the same PNG. */
struct rsv_settings; /* below */
RSV_API rsv_status rsv_renderer_note_inputs(rsv_renderer *renderer, const rsv_dataset *dataset,
                                            const struct rsv_settings *settings,
                                            const char *colormap, const double tf_range[3]);

/* The keyword of the PNG chunk that holds a render's view (rsv_renderer_view). */
#define RSV_VIEW_PNG_KEY "rsv:view"

/* Encodes width x height 8-bit pixels of `channels` bytes (3: RGB, 4: RGBA), rows `stride`
 * bytes apart, as a PNG in memory at zlib `level` (0 none, 1 fast ... 9 small), with an iTXt
 * chunk `key` holding `text` (UTF-8) when both are given (NULL: none): what a program
 * serving images (the viewer's server) sends. *png is malloc'ed (free()), *length its bytes.
 * RSV_ERR_ARGUMENT for a size outside 1 to 65535, other channels or level, or rows shorter
 * than a row of pixels; RSV_ERR_NOMEM; the reason in error (may be NULL). Thread-safe. */
RSV_API rsv_status rsv_png_encode(int width, int height, int channels, const uint8_t *pixels,
                                  size_t stride, int level, const char *key, const char *text,
                                  uint8_t **png, size_t *length, char *error, size_t size);

/* Reads the text of the PNG chunk (tEXt, zTXt or iTXt) with keyword `key` from the PNG at
 * path into *text (malloc'ed; free()). RSV_ERR_IO if the file cannot be read,
 * RSV_ERR_FORMAT if it is not a PNG or has no such chunk, with the reason in error. */
RSV_API rsv_status rsv_png_read_text(const char *path, const char *key, char **text, char *error,
                                     size_t size);

/* ---------------------------------------------------------------------------------------
 * Camera paths and movies (conventions §7 batch.txt)
 * ------------------------------------------------------------------------------------- */

typedef struct rsv_camera_key {
    double eye[3], forward[3];
    int frames_to_next; /* frames from this key to the next (0 for the last key) */
} rsv_camera_key;

/* Reads batch.txt: lines alternating `xe ye ze xf yf zf` (a key) and `n` (frames to the
 * next key); '#' comments. *keys is allocated (free with free()). Errors name the line. */
RSV_API rsv_status rsv_camera_path_load(const char *path, rsv_camera_key **keys, size_t *count,
                                        char *error, size_t size);

/* Frames of the path: the sum of frames_to_next, plus one for the last key. */
RSV_API size_t rsv_camera_path_frames(const rsv_camera_key *keys, size_t count);

/* The camera of frame f: the eye moves linearly between keys, the forward vector turns at
 * constant angular speed in the plane of the two keys' forward vectors (no turn when they
 * are parallel; about the first key's up vector when they are opposite). */
RSV_API void rsv_camera_path_at(const rsv_camera_key *keys, size_t count, size_t frame,
                                double eye[3], double forward[3]);

/* Frame f of an even 360-degree orbit in `frames` steps around `centre` about the z axis,
 * starting at eye0, looking at the centre. */
RSV_API void rsv_camera_orbit(const double centre[3], const double eye0[3], int frames, int frame,
                              double eye[3], double forward[3]);

/* The same about any axis through `centre` (normalised here; a zero axis is +z): the eye
 * turns by 2 pi frame / frames about it, looking at the centre. */
RSV_API void rsv_camera_orbit_about(const double centre[3], const double axis[3],
                                    const double eye0[3], int frames, int frame, double eye[3],
                                    double forward[3]);

typedef struct rsv_movie rsv_movie;

/* 1 if an `ffmpeg` executable is on the PATH. */
RSV_API int rsv_movie_ffmpeg_available(void);

/* Starts an H.264 MP4 of width x height at fps through ffmpeg, written to a temporary file
 * beside `path` and renamed by rsv_movie_finish(). NULL with the reason in error. */
RSV_API rsv_movie *rsv_movie_open(const char *path, int width, int height, double fps, char *error,
                                  size_t size);
/* Adds one W x H RGBA frame. */
RSV_API rsv_status rsv_movie_add(rsv_movie *movie, const uint8_t *rgba);
/* Finishes the file (commit = 1) or discards it (commit = 0); frees the movie. */
RSV_API rsv_status rsv_movie_finish(rsv_movie *movie, int commit, char *error, size_t size);

/* Writes len bytes to path as every RSV output is written: through a temporary file (one
 * without a name where the file system allows it) renamed into place, so that a failure or
 * a kill leaves the previous file intact. RSV_ERR_IO with the reason in error. */
RSV_API rsv_status rsv_write_file(const char *path, const void *data, size_t len, char *error,
                                  size_t size);

/* Outputs are written to a temporary file and renamed into place. Most temporaries have no
 * name (a killed process leaves nothing); HDF5 outputs need a named one beside the target
 * (".NAME.rsv-tmp-PID-XXXXXX", removed by the next write of NAME once PID is gone and the
 * file has been untouched for a minute). This
 * removes the named temporaries of the writes in progress; it is async-signal-safe, for an
 * application's SIGINT/SIGTERM handler (the rsv tool installs one). */
RSV_API void rsv_discard_temporaries(void);

/* ---------------------------------------------------------------------------------------
 * Settings and the legacy config.txt (conventions §7)
 * ------------------------------------------------------------------------------------- */

/* Everything a render needs to know, as config.txt and the command-line flags set it. */
typedef struct rsv_settings {
    rsv_load_options load;     /* FILTERING_THRESHOLD, BATCH_SIZE */
    int median;                /* MEDIAN_FILTERING (0) */
    double median_radius;      /* MEDIAN_RADIUS (0: the interpolation radius) */
    double median_sigma;       /* THRESHOLD_MEDIAN_FILTER (15) */
    rsv_field_params field;    /* INTERPOLATION_RADIUS, INTERPOLATION_MODE, ANISO_MATRIX, ... */
    int radius_set;            /* INTERPOLATION_RADIUS was given */
    int threshold_set;         /* FILTERING_THRESHOLD was given */
    rsv_render_params render;  /* RESOLUTION, STEP_SIZE, EYE_INITIAL, FORWARD_INITIAL, ... */
    int eye_set, forward_set;  /* EYE_INITIAL / FORWARD_INITIAL given (both: camera_set) */
    int resolution_set;        /* RESOLUTION given */
    char default_folder[1024]; /* DEFAULT_FOLDER: the input when none is named */
    int color_bands;           /* COLOR_BANDS of a legacy color.txt (0: any) */
    double grid_base[3];       /* GRID_BASE: where annotation ticks start */
    int grid_base_set;
    double grid_spacing; /* GRID_SPACING of annotation ticks (0: automatic) */
    int verbose;         /* VERBOSE */
} rsv_settings;

RSV_API void rsv_settings_init(rsv_settings *settings);

/* Reads a legacy config.txt over *settings: `NAME=value` lines, '#' comments, blank lines
 * ignored. An unknown key or a bad value fails with the file, the line and (for unknown
 * keys) the nearest valid key in error[0..size); *settings keeps what came before the bad
 * line. */
RSV_API rsv_status rsv_settings_read_config(rsv_settings *settings, const char *path, char *error,
                                            size_t size);

/* rsv_settings_read_config() over the text of a config.txt in memory (`length` bytes, no
 * NUL needed; what a program gets uploaded): `name` (NULL: "config.txt") stands for the file
 * in messages. Empty text sets nothing. */
RSV_API rsv_status rsv_settings_parse_config(rsv_settings *settings, const char *text,
                                             size_t length, const char *name, char *error,
                                             size_t size);

/* The names of the config keys RSV reads, separated by spaces. */
RSV_API const char *rsv_config_keys(void);

/* What rsv_settings_choose chose from the data (its *chosen, a bit set). */
#define RSV_CHOSE_THRESHOLD 1u /* the analysis's threshold: settings->load.threshold raised */
#define RSV_CHOSE_RADIUS 2u    /* the analysis's radius: settings->field.radius */

/* The settings rsv render, movie, slice, probe and serve (and the Python package) choose from
 * the data where *settings does not give them (threshold_set, radius_set), from the analysis
 * *sug (rsv_dataset_suggest of the loaded samples; NULL: none was possible): the threshold,
 * when the analysis's is above the load's, and the radius. Only decides: the caller drops
 * the samples below the new settings->load.threshold (rsv_dataset_threshold or
 * rsv_dataset_copy). *chosen (may be NULL) gets which were chosen. RSV_ERR_ARGUMENT when no
 * radius is given and none can be chosen (the reason in error, may be NULL). */
RSV_API rsv_status rsv_settings_choose(rsv_settings *settings, const rsv_suggestion *sug,
                                       unsigned *chosen, char *error, size_t size);

/* The transfer function's range a render chooses from the analysis *sug where none is given
 * (docs/suggest.md): range[0] = the user's threshold where one above 1 count was given
 * (`threshold`; 0: none), else sug->tf_low; range[1] = sug->tf_high; range[2] = the steps a
 * typical feature spans at the ray step `step` (sug->feature_size / step in [1, 64];
 * sug->feature_steps when step is 0). For rsv_tf_set_colormap_counts(). */
RSV_API void rsv_suggestion_tf_range(const rsv_suggestion *sug, double threshold, double step,
                                     double range[3]);

/* ---------------------------------------------------------------------------------------
 * The viewer's server (rsv serve): a JSON API over HTTP (docs/api.md) and the page in web/
 * ------------------------------------------------------------------------------------- */

typedef struct rsv_server rsv_server;

typedef struct rsv_server_params {
    const char *host;  /* address to bind ("127.0.0.1"); any other address needs the token */
    int port;          /* 8080; 0: a free port */
    size_t max_body;   /* largest request body accepted (1 MiB) */
    int max_sessions;  /* browsers served at once (16); the least recently used goes first */
    int threads;       /* render threads per frame (0: all) */
    double frame_wait; /* seconds GET /api/frame waits for a newer frame before 204 (10) */
    int timeout;       /* seconds an idle or slow connection is kept (30) */
    size_t max_memory; /* bytes the views' images may take at once (1 GiB; 10 bytes a pixel:
                          the image, its preview and its PNG); a view waits for room */
    int hkl;           /* 1: the viewer starts in h, k, l of ub (its GET /api/info "lattice") */
    double ub[9];      /* UB (rsv_ub_from_cell), row-major, when hkl */
} rsv_server_params;

RSV_API void rsv_server_params_init(rsv_server_params *params);

/* Checks the address and port as rsv_server_start does, and the lattice, so that a caller
 * can refuse them before loading anything: RSV_OK, or RSV_ERR_ARGUMENT with the reason in
 * error (may be NULL). rsv_server_create drops a lattice that this refuses. */
RSV_API rsv_status rsv_server_params_check(const rsv_server_params *params, char *error,
                                           size_t size);

/* A server for `dataset` (borrowed: it must outlive the server) with `defaults` (the
 * initial view: settings.field / settings.render) and the initial transfer function `tf`
 * (copied). NULL with the reason in error. */
RSV_API rsv_server *rsv_server_create(const rsv_dataset *dataset, const rsv_settings *defaults,
                                      const rsv_tf *tf, const rsv_server_params *params,
                                      char *error, size_t size);

/* Binds and starts serving in background threads. */
RSV_API rsv_status rsv_server_start(rsv_server *server, char *error, size_t size);

/* The address to open, e.g. "http://127.0.0.1:8080/" (with "?token=..." when required). */
RSV_API const char *rsv_server_url(const rsv_server *server);

/* Stops serving (if started) and frees everything. */
RSV_API void rsv_server_free(rsv_server *server);

typedef struct rsv_http_response {
    int status;               /* HTTP status */
    const char *content_type; /* static string */
    uint8_t *body;            /* malloc'ed (free with rsv_http_response_free) */
    size_t length;
    char headers[512]; /* extra headers, "Name: value\n" lines */
} rsv_http_response;

/* Handles one request without a socket (the HTTP glue and the tests call this): method
 * "GET"/"POST", path ("/api/view"), query string without '?' (may be NULL), the token the
 * client sent (header or query; may be NULL) and the body. Thread-safe. */
RSV_API void rsv_server_handle(rsv_server *server, const char *method, const char *path,
                               const char *query, const char *token, const uint8_t *body,
                               size_t length, rsv_http_response *response);
RSV_API void rsv_http_response_free(rsv_http_response *response);

/* ---------------------------------------------------------------------------------------
 * Simulator: synthetic experiments with real detector geometry (docs/simulation.md)
 * ------------------------------------------------------------------------------------- */

typedef enum rsv_sim_model {
    RSV_MODEL_THIN_FILM = 0, /* substrate + film Bragg peaks, CTR, fringes, domain satellites */
    RSV_MODEL_CRYSTAL = 1,   /* a lattice of small Bragg peaks in a large volume */
    RSV_MODEL_POWDER = 2     /* Debye-Scherrer rings: spherical shells in Q */
} rsv_sim_model;

typedef struct rsv_sim_params {
    rsv_sim_model model;
    /* Detector: flat, perpendicular to the arm at `two_theta_deg`, `distance_mm` away. */
    int detector_cols, detector_rows;
    double pixel_mm;
    double distance_mm;
    double centre_col, centre_row; /* pixel where the arm axis meets the detector */
    double two_theta_deg;          /* detector arm angle in the vertical scattering plane */
    int module_gaps;               /* 1: Pilatus gaps (487x195-pixel modules; 7 and 17 px) */
    double wavelength_A;           /* X-ray wavelength in angstrom; k = 2 pi / wavelength */
    /* Omega scan: frame f is taken at omega = omega_start_deg + f * omega_step_deg. */
    int frames;
    double omega_start_deg, omega_step_deg;
    /* Sample model. Thin film: substrate lattice a, film lattice c, film thickness in unit
     * cells, domain period (satellites at 2 pi / period in-plane). Crystal / powder: lattice a. */
    double substrate_a_A, film_c_A, film_cells, domain_period_A, lattice_a_A;
    double peak_width;  /* in-plane (mosaic) width of peaks, 1/angstrom (rms) */
    double peak_counts; /* counts at the strongest peak */
    double background;  /* mean diffuse background, counts */
    int noise;          /* 1: Poisson noise */
    int hot_pixels;     /* number of hot detector pixels */
    uint64_t seed;
    int float64;       /* 1: write Q as float64 (as xrayutilities does), 0: float32 */
    int compress;      /* 1: gzip + shuffle, chunked */
    double min_counts; /* > 0: only the pixels with at least these counts are written, as
                               photon-counting detectors' sparse files hold them (0: all) */
} rsv_sim_params;

/* Fills *params with a preset: "film", "film-small", "sparse", "powder" or "crystal".
 * RSV_ERR_ARGUMENT for an unknown name (params untouched). */
RSV_API rsv_status rsv_sim_params_init(rsv_sim_params *params, const char *preset);
/* "film, film-small, sparse, powder, crystal". */
RSV_API const char *rsv_sim_preset_names(void);

typedef struct rsv_simulator rsv_simulator;

typedef struct rsv_sim_report {
    uint64_t samples; /* samples written */
    uint64_t bytes;   /* size of the file written */
    int frames;
    double q_lo[3], q_hi[3]; /* bounds of Q */
    double intensity_max;
    double seconds;
} rsv_sim_report;

/* Creates a simulator for *params (copied). On invalid parameters returns NULL and, if
 * `error` is not NULL, writes why into error[0..error_size). */
RSV_API rsv_simulator *rsv_simulator_create(const rsv_sim_params *params, char *error,
                                            size_t error_size);
RSV_API void rsv_simulator_free(rsv_simulator *simulator);
RSV_API const char *rsv_simulator_error(const rsv_simulator *simulator);

/* Samples per frame (detector pixels minus module gaps). */
RSV_API size_t rsv_simulator_frame_samples(const rsv_simulator *simulator);
/* Computes frame `frame` into the caller's arrays of rsv_simulator_frame_samples() entries:
 * Q in the sample frame (1/angstrom) and the counts. Deterministic for the seed; safe to
 * call for different frames from different threads. */
RSV_API rsv_status rsv_simulator_frame(const rsv_simulator *simulator, int frame, double *qx,
                                       double *qy, double *qz, float *intensity);
/* Writes the whole scan as NeXus HDF5 to `path` (through a temporary file that is renamed
 * into place, so a failure never leaves a partial file). `threads`: 0 for all. */
RSV_API rsv_status rsv_simulator_write(rsv_simulator *simulator, const char *path, int threads,
                                       rsv_sim_report *report);

#ifdef __cplusplus
}
#endif
#endif /* RSV_H */
