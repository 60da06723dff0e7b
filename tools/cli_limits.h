/*
 * cli_limits.h - the resource limits of commands that work on untrusted or
 * very large input: the --max-memory option and its default, sizes with
 * units, and byte counts for messages.
 */
#ifndef SVDAG_CLI_LIMITS_H
#define SVDAG_CLI_LIMITS_H

#include <stddef.h>
#include <stdint.h>

/* The --max-memory default: half of the machine's physical memory (at
 * least 256 MiB), so a hostile or mistaken input is refused with a message
 * before it can push the machine into swapping or the OOM killer. */
uint64_t cli_default_max_memory(void);

/* Parses a size: a decimal number of bytes ("1234", "1.5G"; at least 1),
 * optionally followed by K, M, G or T (powers of 1024, "KiB"... and "KB"...
 * mean the same), or
 * "none" for no limit (UINT64_MAX, what the converters' max_memory takes
 * for none). Prints a usage error naming the option and returns -1 on bad
 * input. */
int cli_parse_size(const char *command, const char *option, const char *text, uint64_t *out_bytes);

/* "12.5 GiB", "3.0 MiB", "512 bytes". */
void cli_format_bytes(double bytes, char *out, size_t out_size);

#endif /* SVDAG_CLI_LIMITS_H */
