/*
 * cli_output.h - output files that appear whole or not at all, also when
 * the command is interrupted.
 *
 * A command writes OUTPUT through a private folder beside it
 * (".OUTPUT.tmp-XXXXXX"): writers (the library's own atomic writes
 * included, which make temporaries of their own) create their files there,
 * and commit renames the finished file onto OUTPUT in one step. If the
 * command fails, or is stopped by SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGXCPU
 * or SIGXFSZ, the folder and whatever is in it is removed (the signal
 * handler does it with system calls only, then lets the signal end the
 * process as it would have). Only SIGKILL and a power cut can leave the
 * folder behind; its name says what it is.
 */
#ifndef SVDAG_CLI_OUTPUT_H
#define SVDAG_CLI_OUTPUT_H

typedef struct cli_output {
    const char *final_path; /* OUTPUT */
    char *directory;        /* the private folder */
    char *path;             /* where to write: directory + "/" + OUTPUT's name */
    int directory_fd;
    int slot; /* registration for the signal handler, -1 none */
} cli_output;

/* Creates the private folder. Returns 0, or CLI_EXIT_IO after printing why. */
int cli_output_begin(const char *command, const char *final_path, cli_output *output);

/* Renames the written file onto OUTPUT and removes the folder. Returns 0, or
 * CLI_EXIT_IO after printing why (nothing is left behind then). */
int cli_output_commit(const char *command, cli_output *output);

/* Removes the folder and everything in it (after a failure). */
void cli_output_abort(cli_output *output);

/* Removes the folders of every output still open; for a parent process
 * whose child was writing (svdag convert runs OpenVDB's reader in one). */
void cli_output_abort_all(void);

#endif /* SVDAG_CLI_OUTPUT_H */
