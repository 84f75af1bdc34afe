/* cmd_simulate.c — rsv simulate --preset NAME -o OUT.h5: a synthetic experiment. */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "options.h"
#include "rsv.h"

static const char *const simulate_help =
    "usage: rsv simulate --preset NAME [options] -o OUT.h5\n"
    "\n"
    "Simulates an omega (rocking) scan with a flat area detector: every pixel of every frame\n"
    "becomes one sample (Qx, Qy, Qz, I) in the sample frame, so each frame is one curved\n"
    "layer (a patch of the Ewald sphere). Writes NeXus HDF5 (/entry/data: qx, qy, qz,\n"
    "intensity, frame). Geometry and physics: docs/simulation.md.\n"
    "\n"
    "Presets:\n"
    "  film        thin film (Pilatus 100K, 60 frames, 5.7 M samples): substrate and film\n"
    "              Bragg peaks, truncation rod with thickness fringes, domain satellites\n"
    "  film-small  the same physics, 2x2-binned pixels and 16 frames (383 k samples)\n"
    "  sparse      a crystal on a Pilatus 2M, 53 frames (121 M samples, nearly all I < 10)\n"
    "  crystal     a small-molecule crystal (a = 3 A) turned 360 deg in 1-deg frames on a\n"
    "              Pilatus 2M: a sparse lattice of spots in a +-10 1/A box over a background\n"
    "              of 0.004 counts a pixel, only pixels with counts >= 1 written (~3.5 M);\n"
    "              /entry/sample/ub_matrix says where every spot is\n"
    "  powder      gold powder rings on a Pilatus 300K: spherical shells (5.7 M samples)\n"
    "\n"
    "  --preset NAME      one of the presets above (required)\n"
    "  -o, --output FILE  the HDF5 file to write (required; written atomically)\n"
    "  --frames F         number of frames (scales the data set; same omega step)\n"
    "  --detector WxH     detector pixels (columns x rows), centre kept in the middle\n"
    "  --seed S           random seed (default 1); the same seed gives the same file\n"
    "  --float32          write Q as float32 (default float64, as xrayutilities does)\n"
    "  --compress         chunked, gzip + shuffle compressed datasets\n"
    "  --no-noise         expected counts instead of Poisson deviates\n"
    "  --min-counts C     write only the pixels with counts >= C, as photon-counting detectors'\n"
    "                     sparse files hold them (crystal: 1; others: 0, every pixel)\n"
    "  --threads N        threads (default: all cores)\n"
    "  -h, --help         this help\n";

int cmd_simulate(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"preset", required_argument, 0, 'p'},     {"output", required_argument, 0, 'o'},
        {"frames", required_argument, 0, 'f'},     {"detector", required_argument, 0, 'd'},
        {"seed", required_argument, 0, 's'},       {"float32", no_argument, 0, '4'},
        {"compress", no_argument, 0, 'z'},         {"no-noise", no_argument, 0, 'N'},
        {"threads", required_argument, 0, 'n'},    {"help", no_argument, 0, 'h'},
        {"min-counts", required_argument, 0, 'm'}, {0, 0, 0, 0}};
    const char *preset = NULL, *out = NULL;
    int frames = 0, cols = 0, rows = 0, threads = 0, float32 = 0, compress = 0, no_noise = 0;
    uint64_t seed = 0;
    int seed_set = 0, min_set = 0;
    double min_counts = 0;
    int c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "o:h", longopts, NULL)) != -1) {
        switch (c) {
        case 'p': preset = optarg; break;
        case 'o': out = optarg; break;
        case 'f':
            if (opt_int("simulate", "--frames", optarg, 1, 100000, &frames))
                return EXIT_USAGE;
            break;
        case 'd':
            if (opt_wxh("simulate", "--detector", optarg, 1, 20000, &cols, &rows))
                return EXIT_USAGE;
            break;
        case 's':
            if (opt_u64("simulate", "--seed", optarg, &seed))
                return EXIT_USAGE;
            seed_set = 1;
            break;
        case '4': float32 = 1; break;
        case 'z': compress = 1; break;
        case 'N': no_noise = 1; break;
        case 'm':
            if (opt_double("simulate", "--min-counts", optarg, 0, 1e9, &min_counts))
                return EXIT_USAGE;
            min_set = 1;
            break;
        case 'n':
            if (opt_int("simulate", "--threads", optarg, 1, 4096, &threads))
                return EXIT_USAGE;
            break;
        case 'h': fputs(simulate_help, stdout); return 0;
        default:
            return usage_error("simulate", "unknown or incomplete option '%s'",
                               opt_rejected(argc, argv));
        }
    }
    if (optind < argc)
        return usage_error("simulate", "unexpected argument '%s'", argv[optind]);
    if (!preset)
        return usage_error("simulate", "--preset is required (%s)", rsv_sim_preset_names());
    if (!out)
        return usage_error("simulate", "-o OUT.h5 is required");
    if (check_output("simulate", "-o", out))
        return 1;
    rsv_sim_params p;
    if (rsv_sim_params_init(&p, preset) != RSV_OK)
        return usage_error("simulate", "unknown preset '%s' (presets: %s)", preset,
                           rsv_sim_preset_names());
    if (frames)
        p.frames = frames;
    if (cols) {
        p.detector_cols = cols;
        p.detector_rows = rows;
        p.centre_col = (cols - 1) / 2.0;
        p.centre_row = (rows - 1) / 2.0;
    }
    if (seed_set)
        p.seed = seed;
    if (float32)
        p.float64 = 0;
    if (compress)
        p.compress = 1;
    if (no_noise)
        p.noise = 0;
    if (min_set)
        p.min_counts = min_counts;

    char why[512];
    rsv_simulator *sim = rsv_simulator_create(&p, why, sizeof why);
    if (!sim) {
        fprintf(stderr, "rsv simulate: %s\n", why);
        return 1;
    }
    fprintf(stderr, "rsv simulate: %s, %d frames of %zu samples -> %s\n", preset, p.frames,
            rsv_simulator_frame_samples(sim), out);
    rsv_sim_report rep;
    rsv_status st = rsv_simulator_write(sim, out, threads, &rep);
    if (st != RSV_OK) {
        fprintf(stderr, "rsv simulate: %s\n", rsv_simulator_error(sim));
        rsv_simulator_free(sim);
        return 1;
    }
    printf("wrote %s: %llu samples, %d frames, %.1f MB in %.2f s\n", out,
           (unsigned long long)rep.samples, rep.frames, (double)rep.bytes / 1e6, rep.seconds);
    printf("Q bounds [%.4f, %.4f] x [%.4f, %.4f] x [%.4f, %.4f] 1/angstrom, I max %g\n",
           rep.q_lo[0], rep.q_hi[0], rep.q_lo[1], rep.q_hi[1], rep.q_lo[2], rep.q_hi[2],
           rep.intensity_max);
    rsv_simulator_free(sim);
    return 0;
}
