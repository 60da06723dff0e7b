/*
 * cli_commands.h - the subcommands of the svdag tool. Each takes the
 * arguments after its name (argv[0] is the subcommand name) and returns an
 * exit code from cli_common.h.
 */
#ifndef SVDAG_CLI_COMMANDS_H
#define SVDAG_CLI_COMMANDS_H

int cmd_info(int argc, char **argv);
int cmd_validate(int argc, char **argv);
int cmd_build(int argc, char **argv);
int cmd_extract(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_encode(int argc, char **argv);
int cmd_compare(int argc, char **argv);
int cmd_voxelize(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_convert(int argc, char **argv);
int cmd_gpu(int argc, char **argv);
int cmd_bake_sg(int argc, char **argv);
int cmd_fit_sg(int argc, char **argv);
int cmd_render_sg(int argc, char **argv);

#endif /* SVDAG_CLI_COMMANDS_H */
