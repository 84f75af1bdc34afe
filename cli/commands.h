/* commands.h — the subcommands of the rsv tool. Each returns the process exit status:
 * 0 success, 1 failure, 2 usage error (conventions §8). */
#ifndef RSV_CLI_COMMANDS_H
#define RSV_CLI_COMMANDS_H

int cmd_info(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_probe(int argc, char **argv);
int cmd_slice(int argc, char **argv);
int cmd_grid(int argc, char **argv);
int cmd_profile(int argc, char **argv);
int cmd_roi(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_movie(int argc, char **argv);
int cmd_serve(int argc, char **argv);

#endif
