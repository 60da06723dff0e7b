/*
 * cli_output.c - whole-or-nothing output files (see cli_output.h).
 */
#define _GNU_SOURCE /* syscall(SYS_getdents64): directory reading that is async-signal-safe */
#include "cli_output.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "cli_common.h"

/* What the signal handler needs, set up before it can run. */
#define MAX_OUTPUTS 4
static struct {
    volatile sig_atomic_t used;
    int directory_fd;
    char directory[4096];
} registered[MAX_OUTPUTS];

static const int handled_signals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGXCPU, SIGXFSZ};
static int handlers_installed;

/* Unlinks every entry of the folder, then the folder. System calls only. */
static void remove_folder(int directory_fd, const char *directory) {
    /* struct linux_dirent64 laid out by hand: d_ino u64, d_off s64,
     * d_reclen u16, d_type u8, then the name. */
    char buffer[4096];
    for (int round = 0; round < 64; ++round) {
        long n;
        int removed = 0;
        lseek(directory_fd, 0, SEEK_SET);
        n = syscall(SYS_getdents64, directory_fd, buffer, sizeof buffer);
        if (n <= 0) break;
        for (long at = 0; at < n;) {
            unsigned short length;
            const char *name = buffer + at + 19;
            memcpy(&length, buffer + at + 16, sizeof length);
            if (length == 0) break;
            if (!(name[0] == '.' && (name[1] == '\0' || (name[1] == '.' && name[2] == '\0'))))
                if (unlinkat(directory_fd, name, 0) == 0) removed = 1;
            at += length;
        }
        if (!removed) break;
    }
    rmdir(directory);
}

static void on_signal(int signal_number) {
    for (int s = 0; s < MAX_OUTPUTS; ++s)
        if (registered[s].used) remove_folder(registered[s].directory_fd, registered[s].directory);
    /* End as the signal would have. */
    signal(signal_number, SIG_DFL);
    raise(signal_number);
}

static void install_handlers(void) {
    struct sigaction action;
    if (handlers_installed) return;
    handlers_installed = 1;
    memset(&action, 0, sizeof action);
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    for (size_t i = 0; i < sizeof handled_signals / sizeof handled_signals[0]; ++i)
        sigaddset(&action.sa_mask, handled_signals[i]);
    for (size_t i = 0; i < sizeof handled_signals / sizeof handled_signals[0]; ++i) {
        struct sigaction previous;
        /* A signal ignored by whoever started us stays ignored (nohup). */
        if (sigaction(handled_signals[i], NULL, &previous) == 0 && previous.sa_handler == SIG_IGN)
            continue;
        sigaction(handled_signals[i], &action, NULL);
    }
}

/* Signals held off while the registry changes, so the handler never sees
 * half an entry. */
static void block_signals(sigset_t *saved) {
    sigset_t set;
    sigemptyset(&set);
    for (size_t i = 0; i < sizeof handled_signals / sizeof handled_signals[0]; ++i)
        sigaddset(&set, handled_signals[i]);
    sigprocmask(SIG_BLOCK, &set, saved);
}

int cli_output_begin(const char *command, const char *final_path, cli_output *output) {
    const char *slash = strrchr(final_path, '/');
    const char *name = slash ? slash + 1 : final_path;
    size_t folder_length = slash ? (size_t)(slash - final_path) + 1 : 0;
    size_t name_length = strlen(name);
    sigset_t saved;
    memset(output, 0, sizeof *output);
    output->final_path = final_path;
    output->directory_fd = -1;
    output->slot = -1;
    if (name_length == 0) {
        cli_error(command, final_path, "the output path names a folder, not a file");
        return CLI_EXIT_USAGE;
    }
    output->directory = malloc(folder_length + name_length + 16);
    output->path = malloc(folder_length + 2 * name_length + 18);
    if (!output->directory || !output->path) {
        free(output->directory);
        free(output->path);
        cli_error(command, NULL, "out of memory");
        return CLI_EXIT_RUNTIME;
    }
    memcpy(output->directory, final_path, folder_length);
    sprintf(output->directory + folder_length, ".%s.tmp-XXXXXX", name);
    install_handlers();
    block_signals(&saved);
    if (!mkdtemp(output->directory)) {
        int error = errno;
        sigprocmask(SIG_SETMASK, &saved, NULL);
        cli_error(command, final_path, "cannot create a temporary folder beside it: %s",
                  strerror(error));
        free(output->directory);
        free(output->path);
        output->directory = output->path = NULL;
        return CLI_EXIT_IO;
    }
    output->directory_fd = open(output->directory, O_RDONLY | O_DIRECTORY);
    sprintf(output->path, "%s/%s", output->directory, name);
    for (int s = 0; s < MAX_OUTPUTS && output->directory_fd >= 0; ++s) {
        if (registered[s].used || strlen(output->directory) >= sizeof registered[s].directory)
            continue;
        registered[s].directory_fd = output->directory_fd;
        strcpy(registered[s].directory, output->directory);
        registered[s].used = 1;
        output->slot = s;
        break;
    }
    sigprocmask(SIG_SETMASK, &saved, NULL);
    return 0;
}

static void release(cli_output *output) {
    sigset_t saved;
    block_signals(&saved);
    if (output->slot >= 0) registered[output->slot].used = 0;
    output->slot = -1;
    sigprocmask(SIG_SETMASK, &saved, NULL);
    if (output->directory_fd >= 0) close(output->directory_fd);
    output->directory_fd = -1;
    free(output->directory);
    free(output->path);
    output->directory = output->path = NULL;
}

int cli_output_commit(const char *command, cli_output *output) {
    int status = 0;
    if (!output->directory) return CLI_EXIT_IO;
    if (rename(output->path, output->final_path) != 0) {
        cli_error(command, output->final_path, "cannot move the finished file into place: %s",
                  strerror(errno));
        status = CLI_EXIT_IO;
    }
    if (output->directory_fd >= 0)
        remove_folder(output->directory_fd, output->directory);
    else
        rmdir(output->directory);
    release(output);
    return status;
}

void cli_output_abort(cli_output *output) {
    if (!output->directory) return;
    if (output->directory_fd >= 0)
        remove_folder(output->directory_fd, output->directory);
    else {
        unlink(output->path);
        rmdir(output->directory);
    }
    release(output);
}

void cli_output_abort_all(void) {
    for (int s = 0; s < MAX_OUTPUTS; ++s)
        if (registered[s].used) remove_folder(registered[s].directory_fd, registered[s].directory);
}
