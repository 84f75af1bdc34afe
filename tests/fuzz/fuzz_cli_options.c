/* fuzz_cli_options.c — the option parsing of rsv render (the render and field options:
 * numbers, vectors, WxH sizes, 3x3 matrices, choices). The input is argv, one argument per
 * line. Accepted options leave settings in their promised ranges; rejected ones print a
 * message and give the usage exit status. `--config` and `--tf` (which read files) are
 * dropped, abbreviated too. */
#include <getopt.h>
#include <string.h>

#include "../../cli/options.h"
#include "../../cli/render_options.h"
#include "fuzz.h"

#define MAX_ARGS 64

/* 1 if getopt could read tok as `name` (a file-reading option): the name, an abbreviation
 * of it, either with =VALUE. */
static int names_option(const char *tok, const char *name)
{
    const size_t n = strcspn(tok, "=");
    return n > 2 && n <= strlen(name) && strncmp(tok, name, n) == 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 4096)
        return 0;
    char *text = malloc(size + 1);
    FUZZ_CHECK(text != NULL);
    memcpy(text, data, size);
    text[size] = '\0';
    char *argv[MAX_ARGS + 1];
    int argc = 0;
    argv[argc++] = "render";
    for (char *save = NULL, *tok = strtok_r(text, "\n", &save); tok && argc < MAX_ARGS;
         tok = strtok_r(NULL, "\n", &save))
        if (!names_option(tok, "--config") && !names_option(tok, "--tf"))
            argv[argc++] = tok;
    argv[argc] = NULL;

    static const struct option own[] = {{"output", required_argument, 0, 'o'},
                                        {"quiet", no_argument, 0, 'q'},
                                        {0, 0, 0, 0}};
    struct option longopts[96];
    field_options fo;
    render_options ro;
    int rc = command_begin("render", "o:", argc, argv, own, longopts, 96, &fo, &ro);
    FUZZ_CHECK(rc == 0);
    int c;
    while (rc == 0 && (c = getopt_long(argc, argv, "o:", longopts, NULL)) != -1)
        if (c != 'o' && c != 'q')
            rc = other_option("render", c, argc, argv, &fo, &ro);
    FUZZ_CHECK(rc == 0 || rc == EXIT_USAGE);
    fuzz_check_settings(&fo.s);
    for (int k = 0; k < 3; k++)
        FUZZ_CHECK(isfinite(ro.look_at[k]));
    if (rc == 0) {
        const char *input = NULL;
        rc = command_input("render", argc, argv, 0, &input);
        FUZZ_CHECK(rc == 0 || rc == EXIT_USAGE);
        rsv_tf *tf = render_tf("render", &fo, &ro, &rc);
        FUZZ_CHECK(tf != NULL || rc == EXIT_USAGE || rc == 1);
        rsv_tf_free(tf);
    }
    free(text);
    return 0;
}
