/*
 * rsv.h — the public API of RSV, direct volume rendering of reciprocal space maps.
 *
 * This header is the whole public interface of librsv; the `rsv` command-line tool uses
 * nothing else. Conventions (see shared SPEC.md for the science):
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
#define RSV_VERSION_MINOR 1
#define RSV_VERSION_PATCH 0
#define RSV_VERSION_NUMBER (RSV_VERSION_MAJOR * 10000 + RSV_VERSION_MINOR * 100 + RSV_VERSION_PATCH)
#define RSV_VERSION_STRING "0.1.0"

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
    RSV_ERR_INTERNAL = 8     /* a bug in RSV: please report it */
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

typedef struct rsv_load_options {
    double threshold;  /* FILTERING_THRESHOLD: samples with I < threshold are dropped (0) */
    size_t batch_size; /* BATCH_SIZE: samples read and filtered at a time (10,000,000) */
    int keep_frames;   /* keep frame indices when the input has them (1) */
} rsv_load_options;

/* Fills *options with the defaults above. */
RSV_API void rsv_load_options_init(rsv_load_options *options);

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

/* Loads `path` (SPEC §1), appending its filtered samples:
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

/* Number of kept samples. */
RSV_API size_t rsv_dataset_count(const rsv_dataset *dataset);
/* The double origin the float32 coordinates are relative to. */
RSV_API void rsv_dataset_origin(const rsv_dataset *dataset, double origin[3]);
/* The kept samples' columns (owned by the dataset; valid until it changes or is freed). */
RSV_API void rsv_dataset_columns(const rsv_dataset *dataset, const float **x, const float **y,
                                 const float **z, const float **intensity);
/* Axis-aligned bounds of the kept samples (absolute coordinates). All 0 when empty. */
RSV_API void rsv_dataset_bounds(const rsv_dataset *dataset, double lo[3], double hi[3]);
/* Smallest and largest kept intensity (I_max of SPEC §2). 0 when empty. */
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

/* ---------------------------------------------------------------------------------------
 * Field estimates (SPEC §3): neighbours within r, IDW or kriging, anisotropic metric
 * ------------------------------------------------------------------------------------- */

typedef enum rsv_interp_method {
    RSV_INTERP_IDW = 0,    /* inverse distance weighting with power `power` */
    RSV_INTERP_KRIGING = 1 /* ordinary kriging, exponential variogram */
} rsv_interp_method;

typedef struct rsv_field_params {
    rsv_index_kind index;    /* DATA_STRUCTURE (grid) */
    double radius;           /* INTERPOLATION_RADIUS r; must be set (> 0) */
    rsv_interp_method method;
    double power;            /* IDW power u (1); 1 and 2 take fast paths */
    double aniso[9];         /* ANISO_MATRIX A, row-major, symmetric positive definite (I) */
    double variogram_radius; /* VARIOGRAM_RADIUS R of gamma(h) = 1 - exp(-h/R) (0: = r) */
    int kriging_max;         /* kriging keeps the K nearest neighbours within r (64) */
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
    size_t memory;          /* bytes of the index and its copy of the samples */
    double build_seconds;
    size_t cells;           /* grid: occupied cells; octree: leaves */
    int depth;              /* octree: deepest leaf (and h in max_depth) */
    int max_depth;
    uint64_t estimates;     /* points estimated */
    uint64_t fallbacks;     /* kriging systems that were singular: IDW used instead */
} rsv_field_stats;

RSV_API rsv_field *rsv_field_create(void);
RSV_API void rsv_field_free(rsv_field *field);
RSV_API const char *rsv_field_error(const rsv_field *field);

/* Builds the index for `params` over the dataset's kept samples (copied: the dataset may
 * change or be freed afterwards). Validates the parameters: radius > 0 and finite, power
 * finite and > 0, A symmetric positive definite, K >= 1, leaf mode only with the octree. */
RSV_API rsv_status rsv_field_build(rsv_field *field, const rsv_dataset *dataset,
                                   const rsv_field_params *params);

/* Estimates the field (raw intensity, SPEC §3) at n points (absolute coordinates, xyz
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

/* "viridis, magma, inferno, plasma, cividis, gray". */
RSV_API const char *rsv_colormap_names(void);

typedef struct rsv_slice_params {
    double origin[3], u[3], v[3]; /* point (i, j) = origin + i u / W + j v / H */
    int width, height;            /* W, H: 1 to 16384 */
    const char *colormap;         /* a named colormap ("viridis") */
} rsv_slice_params;

RSV_API void rsv_slice_params_init(rsv_slice_params *params);

/* Estimates the field at the W x H points of the patch: values[j * W + i] and, if not
 * NULL, neighbours[j * W + i]. */
RSV_API rsv_status rsv_field_slice(rsv_field *field, const rsv_slice_params *params,
                                   double *values, uint32_t *neighbours);

/* Writes a slice as a PNG figure: the field with the log scale of SPEC §4 through the
 * colormap (v pointing up; points with no sample within r in grey), axes in the data's
 * units, a colour bar in counts and a line with the settings. Atomic (temporary + rename). */
RSV_API rsv_status rsv_field_slice_png(rsv_field *field, const rsv_slice_params *params,
                                       const double *values, const uint32_t *neighbours,
                                       const char *path);

/* Writes a slice as CSV: i,j,x,y,z,value,neighbours a line, with a header. Atomic. */
RSV_API rsv_status rsv_field_slice_csv(rsv_field *field, const rsv_slice_params *params,
                                       const double *values, const uint32_t *neighbours,
                                       const char *path);

/* The median filter of SPEC §2: drops each sample whose intensity differs from the median m
 * of it and its neighbours within `radius` by more than sigma * sqrt(max(m, 1)); decisions
 * use the unfiltered neighbourhood, so the result is deterministic and order-independent.
 * Counts go to the load report (dropped_median). `threads`: 0 for all. */
RSV_API rsv_status rsv_dataset_median_filter(rsv_dataset *dataset, double radius, double sigma,
                                             int threads);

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
    double peak_width;      /* in-plane (mosaic) width of peaks, 1/angstrom (rms) */
    double peak_counts;     /* counts at the strongest peak */
    double background;      /* mean diffuse background, counts */
    int noise;              /* 1: Poisson noise */
    int hot_pixels;         /* number of hot detector pixels */
    uint64_t seed;
    int float64;            /* 1: write Q as float64 (as xrayutilities does), 0: float32 */
    int compress;           /* 1: gzip + shuffle, chunked */
} rsv_sim_params;

/* Fills *params with a preset: "film", "film-small", "sparse" or "powder".
 * RSV_ERR_ARGUMENT for an unknown name (params untouched). */
RSV_API rsv_status rsv_sim_params_init(rsv_sim_params *params, const char *preset);
/* "film, film-small, sparse, powder". */
RSV_API const char *rsv_sim_preset_names(void);

typedef struct rsv_simulator rsv_simulator;

typedef struct rsv_sim_report {
    uint64_t samples;   /* samples written */
    uint64_t bytes;     /* size of the file written */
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
