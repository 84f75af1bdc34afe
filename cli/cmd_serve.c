/* cmd_serve.c — rsv serve INPUT [--host 127.0.0.1] [--port 8080]: the browser viewer. */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "commands.h"
#include "field_options.h"
#include "hkl_options.h"
#include "options.h"
#include "render_options.h"

static const char *const serve_help_head =
    "usage: rsv serve [INPUT] [--host 127.0.0.1] [--port 8080] [options]\n"
    "\n"
    "Loads INPUT and builds its index once, then serves the interactive viewer: open the\n"
    "printed address in any browser (over SSH: ssh -L 8080:127.0.0.1:8080 host). Binds to\n"
    "loopback by default; on any other address every API request needs the random access\n"
    "token printed in the address. The render and field options set the initial view\n"
    "(its image is 1024x1024 unless --size says otherwise).\n"
    "\n"
    "  --host ADDR            IPv4 address to bind (default 127.0.0.1)\n"
    "  --port N               TCP port (default 8080; 0: any free port)\n"
    "  --timeout S            close connections idle or slow for S seconds (default 30)\n"
    "  --max-memory MB        the views' images at once (default 1024 MiB, 10 bytes a pixel);\n"
    "                         a view waits for room\n"
    "  --ub, --cell           (below) the viewer starts in h, k, l: its readout, box, slices\n"
    "                         and profiles (its Lattice panel changes it)\n"
    "  -h, --help             this help\n\n";

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

int cmd_serve(int argc, char **argv)
{
    static const struct option own[] = {{"host", required_argument, 0, 'H'},
                                        {"port", required_argument, 0, 'p'},
                                        {"timeout", required_argument, 0, 't'},
                                        {"max-memory", required_argument, 0, 'M'},
                                        {"help", no_argument, 0, 'h'},
                                        HKL_LONGOPTS,
                                        {0, 0, 0, 0}};
    static const char shortopts[] = "h";
    struct option longopts[96];
    field_options fo;
    render_options ro;
    hkl_options hk = {0};
    rsv_server_params sp;
    rsv_server_params_init(&sp);
    int c;
    int rc = command_begin("serve", shortopts, argc, argv, own, longopts, 96, &fo, &ro);
    if (rc != 0)
        return rc;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        switch (c) {
        case 'H': sp.host = optarg; break;
        case 'p':
            if (opt_int("serve", "--port", optarg, 0, 65535, &sp.port))
                return EXIT_USAGE;
            break;
        case 't':
            if (opt_int("serve", "--timeout", optarg, 1, 3600, &sp.timeout))
                return EXIT_USAGE;
            break;
        case 'M': {
            int mb;
            if (opt_int("serve", "--max-memory", optarg, 16, 1 << 20, &mb))
                return EXIT_USAGE;
            sp.max_memory = (size_t)mb << 20;
            break;
        }
        case 'h': return print_hkl_command_help(serve_help_head, 1);
        default: {
            const int rc_opt = hkl_or_other_option("serve", c, argc, argv, &hk, &fo, &ro);
            if (rc_opt)
                return rc_opt;
        }
        }
    }
    if ((rc = hkl_resolve("serve", &hk, sp.ub, &sp.hkl)) != 0) /* the viewer's h, k, l */
        return rc;
    char bad[160]; /* the address checked now, not after loading the data */
    if (rsv_server_params_check(&sp, bad, sizeof bad) != RSV_OK)
        return usage_error("serve", "%s", bad);
    const char *input;
    if ((rc = command_input("serve", argc, argv, 0, &input)) != 0)
        return rc;
    if (!fo.s.resolution_set) /* the viewer's default image: 1024 x 1024 */
        fo.s.render.width = fo.s.render.height = 1024;
    sp.threads = fo.s.render.threads;
    rsv_tf *tf = render_tf("serve", &fo, &ro, &rc);
    if (!tf)
        return rc;
    render_needs(&fo, &ro, 0);
    rsv_dataset *ds;
    rsv_field *f;
    rc = field_open_input("serve", input, &fo, &ds, &f);
    if (rc != 0) {
        rsv_tf_free(tf);
        return rc;
    }
    rsv_field_free(f); /* the server keeps its own fields; this one validated the settings */
    char gpu_info[256];
    const int gpu = fo.s.render.device != RSV_DEVICE_CPU &&
                    rsv_cuda_available(gpu_info, sizeof gpu_info);
    if (fo.s.render.device == RSV_DEVICE_CUDA && !gpu) { /* say so now, not at the first frame */
        fprintf(stderr, "rsv serve: --device cuda: cannot render on the GPU: %s\n", gpu_info);
        rsv_dataset_free(ds);
        rsv_tf_free(tf);
        return 1;
    }
    if ((rc = resolve_camera("serve", ds, tf, &fo, &ro)) != 0) { /* --eye alone, --look-at too */
        rsv_dataset_free(ds);
        rsv_tf_free(tf);
        return rc;
    }
    char why[512];
    rsv_server *server = rsv_server_create(ds, &fo.s, tf, &sp, why, sizeof why);
    if (!server || rsv_server_start(server, why, sizeof why) != RSV_OK) {
        fprintf(stderr, "rsv serve: %s\n", why);
        rsv_server_free(server);
        rsv_dataset_free(ds);
        rsv_tf_free(tf);
        return 1;
    }
    /* Ctrl-C or a kill stops the server. A process's signal goes to any of its threads (the
     * server's, OpenMP's), so the main thread looks at the flag a few times a second rather
     * than waiting in pause() for a signal that may never reach it. */
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    printf("RSV viewer: open %s\n", rsv_server_url(server));
    printf("(%zu samples; Ctrl-C stops the server)\n", rsv_dataset_count(ds));
    if (fo.s.render.device == RSV_DEVICE_CPU)
        printf("device: CPU\n");
    else if (gpu)
        printf("device: GPU %s\n", gpu_info);
    else
        printf("device: CPU (auto: %s; rendering on the CPU)\n", gpu_info);
    fflush(stdout);
    while (!stop) {
        const struct timespec tick = {0, 100 * 1000 * 1000};
        nanosleep(&tick, NULL);
    }
    fprintf(stderr, "rsv serve: stopping\n");
    rsv_server_free(server);
    rsv_dataset_free(ds);
    rsv_tf_free(tf);
    return 0;
}
