/*
 * cli_limits.c - resource limits of the svdag tool (see cli_limits.h).
 */
#include "cli_limits.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli_common.h"

uint64_t cli_default_max_memory(void) {
    long pages = sysconf(_SC_PHYS_PAGES);
    long page_size = sysconf(_SC_PAGE_SIZE);
    uint64_t half;
    if (pages <= 0 || page_size <= 0) return (uint64_t)4 << 30;
    half = (uint64_t)pages * (uint64_t)page_size / 2;
    return half < ((uint64_t)256 << 20) ? (uint64_t)256 << 20 : half;
}

int cli_parse_size(const char *command, const char *option, const char *text, uint64_t *out_bytes) {
    char *end = NULL;
    double value, scale = 1, bytes;
    if (strcmp(text, "none") == 0) {
        *out_bytes = UINT64_MAX;
        return 0;
    }
    /* strtod alone would also take "inf", "nan", hex and leading blanks. */
    if (!(text[0] >= '0' && text[0] <= '9') && text[0] != '.') goto bad;
    errno = 0;
    value = strtod(text, &end);
    if (errno == ERANGE || end == text) goto bad;
    switch (*end) {
    case '\0': break;
    case 'k':
    case 'K': scale = 1024.0; break;
    case 'm':
    case 'M': scale = 1024.0 * 1024; break;
    case 'g':
    case 'G': scale = 1024.0 * 1024 * 1024; break;
    case 't':
    case 'T': scale = 1024.0 * 1024 * 1024 * 1024; break;
    default: goto bad;
    }
    if (*end) {
        ++end;
        if (strcmp(end, "iB") == 0 || strcmp(end, "ib") == 0 || strcmp(end, "B") == 0 ||
            strcmp(end, "b") == 0)
            end += strlen(end);
        if (*end) goto bad;
    }
    bytes = value * scale;
    /* At least one byte; the largest double below 2^64, so the cast is exact. */
    if (!(bytes >= 1) || bytes > 18446744073709549568.0) goto bad;
    *out_bytes = (uint64_t)bytes;
    return 0;
bad:
    cli_usage_error(command, "%s needs a size such as 512M, 1.5G or 2T (or 'none'), not '%s'",
                    option, text);
    return -1;
}

void cli_format_bytes(double bytes, char *out, size_t out_size) {
    static const char *const units[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    int unit = -1;
    if (bytes < 1024) {
        snprintf(out, out_size, "%.0f bytes", bytes);
        return;
    }
    while (bytes >= 1024 && unit < 5) {
        bytes /= 1024;
        ++unit;
    }
    snprintf(out, out_size, "%.1f %s", bytes, units[unit]);
}
