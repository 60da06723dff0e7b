/*
 * cli_ticker.h - "still working" progress for library calls that report
 * none (svdag_reencode_file): a thread redraws "LABEL 12 s" on stderr
 * twice a second until the call returns. Shown under the same rule as
 * cli_progress: stderr a terminal, or --progress; never with --quiet.
 */
#ifndef SVDAG_CLI_TICKER_H
#define SVDAG_CLI_TICKER_H

typedef struct cli_ticker cli_ticker;

/* Starts the ticker; returns NULL (and shows nothing) when progress is off
 * or the thread cannot start: the work goes on without it. */
cli_ticker *cli_ticker_start(const char *label, int quiet);

/* Stops the thread, erases the line and frees the ticker; NULL is allowed. */
void cli_ticker_stop(cli_ticker *ticker);

#endif /* SVDAG_CLI_TICKER_H */
